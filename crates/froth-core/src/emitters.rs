//! Pouring streams.
//!
//! A stream of `diameter` leaves its nozzle along `direction` at `speed`. New particles are laid
//! on a square lattice of the particle spacing d across the nozzle disk, one layer each time the
//! stream has advanced by the layer spacing l. l is chosen so that the mass rate is exactly
//! rho0 * (pi D^2 / 4) * speed: l = n_points * V0 / (pi D^2 / 4), where n_points is the number of
//! lattice points of the disk (at least the disk area over d^2, so l >= V0 / d^2 ~ d and layers
//! never overlap). Particles are guided (held at the nozzle velocity) for a short distance after
//! the nozzle so the pressure solver cannot push them back into it.

use crate::params::PourParams;
use glam::DVec3;
use std::f64::consts::PI;

#[derive(Clone, Debug)]
pub struct Pour {
    pub params: PourParams,
    pub direction: DVec3,
    /// Lattice offsets of one layer, in world coordinates relative to the nozzle centre.
    pub layer: Vec<DVec3>,
    pub layer_spacing: f64,
    /// How far the stream has advanced since the last layer was laid.
    pub advanced: f64,
    /// Guided distance after the nozzle.
    pub guide_length: f64,
}

impl Pour {
    pub fn new(params: PourParams, spacing: f64, particle_volume: f64) -> Self {
        let dir = params.direction.normalize();
        let (e1, e2) = dir.any_orthonormal_pair();
        let radius = 0.5 * params.diameter;
        let area = PI * radius * radius;
        // Grow the inclusion radius until the lattice covers at least the disk area.
        let candidates = |offset: f64, rad: f64| -> Vec<DVec3> {
            let n = (rad / spacing).ceil() as i64 + 1;
            let mut pts = Vec::new();
            for i in -n..=n {
                for j in -n..=n {
                    let a = (i as f64 + offset) * spacing;
                    let b = (j as f64 + offset) * spacing;
                    if a * a + b * b <= rad * rad * (1.0 + 1e-9) {
                        pts.push(e1 * a + e2 * b);
                    }
                }
            }
            pts
        };
        let mut best: Option<Vec<DVec3>> = None;
        for offset in [0.0, 0.5] {
            let mut rad = radius;
            let mut pts = candidates(offset, rad);
            while (pts.len() as f64) * spacing * spacing < area {
                rad += 0.05 * spacing;
                pts = candidates(offset, rad);
            }
            if best.as_ref().is_none_or(|b| pts.len() < b.len()) {
                best = Some(pts);
            }
        }
        let layer = best.unwrap_or_default();
        let layer_spacing = layer.len() as f64 * particle_volume / area;
        Pour {
            params,
            direction: dir,
            layer,
            layer_spacing,
            advanced: 0.0,
            guide_length: 2.0 * spacing,
        }
    }

    pub fn velocity(&self) -> DVec3 {
        self.direction * self.params.speed
    }

    pub fn active(&self, t: f64) -> bool {
        t >= self.params.start && t < self.params.stop
    }

    /// Advances the stream over [t, t + dt] and calls `spawn(position, velocity)` for each new
    /// particle. Positions include how far each layer travelled within the step.
    pub fn emit(&mut self, t: f64, dt: f64, mut spawn: impl FnMut(DVec3, DVec3)) {
        let a = t.max(self.params.start);
        let b = (t + dt).min(self.params.stop);
        if b <= a {
            return;
        }
        self.advanced += self.params.speed * (b - a);
        let vel = self.velocity();
        while self.advanced >= self.layer_spacing {
            self.advanced -= self.layer_spacing;
            let centre = self.params.position + self.direction * self.advanced;
            for &o in &self.layer {
                spawn(centre + o, vel);
            }
        }
    }
}
