//! Bubble equations of motion, eqs. (9)-(10), with buoyancy (3), drag (4)-(6) and the contact
//! forces (1), (2), (7).
//!
//! Eq. (9) as printed equates an acceleration with forces; the mass it leaves out matters.
//! A bubble's own mass (CO2) is a thousandth of the liquid it displaces, so its inertia is
//! that of the displaced liquid set in motion: the added mass C_m rho_fluid V (C_m = 0.5 for a
//! sphere). We integrate
//!   (rho_gas + C_m rho_f) V dv/dt = g V (rho_gas - rho_f) + F_d + F_coll + F_coh,
//! with rho_f the density of the fluid around the bubble (eq. (3) in the liquid; in the air,
//! gravity less the air's buoyancy). How far a bubble is immersed is its immersion
//! s in [0, 1], from the SPH liquid fraction at its centre: rho_f = s rho_liq + (1 - s) rho_air,
//! and the drag is s times the liquid's plus (1 - s) times the air's. So a bubble floating at
//! the surface feels the buoyancy of the part of it below the surface, as Archimedes says.
//!
//! Stability at the liquid's time step: the drag relaxes a bubble's slip in
//! m/beta (0.3 ms for a 0.45 mm bubble with its gas mass only; 20 ms with the added mass),
//! and the contact springs oscillate with period 2 pi sqrt(m/k). So
//! (1) the added mass is included (it is physics, and it alone makes the drag's time scale
//!     longer than a step),
//! (2) the drag is implicit: beta is evaluated at the slip at the start of a sub-step and the
//!     velocity solved from (m/dt + beta) v' = m v/dt + F + beta v_fluid. The fixed point of
//!     this update is the exact terminal velocity, whatever the step, and it cannot overshoot;
//! (3) the contact forces are explicit, sub-stepped at 1/25 of the shortest contact time,
//!     with velocity Verlet (half kick, drift, forces, half kick; the dashpot sees the
//!     half-step velocity). Symplectic Euler was tried first: with ten sub-steps per contact
//!     it gave a restitution of 0.21 for a set 0.25, velocity Verlet 0.233; at 1/25 the error
//!     is 3 % or less (tests/bubbles.rs).
//! Forces are gathered per bubble from its rows of `Pairs`, reading only the state at the
//! start of the sub-step, so the result does not depend on the thread count.

use super::collision::{self, Normal};
use super::contacts::Pairs;
use super::drag::{self, Fluid};
use super::BubbleParticles;
use crate::params::BubbleParams;
use crate::solids::Solids;
use glam::DVec3;
use rayon::prelude::*;

/// What the liquid says about each bubble this step.
#[derive(Clone, Debug, Default)]
pub struct Surroundings {
    /// Immersion s in [0, 1] (1: inside the liquid).
    pub immersion: Vec<f64>,
    /// Liquid velocity interpolated at the bubble [m/s].
    pub fluid_velocity: Vec<DVec3>,
    /// Factor on the liquid drag (hindered drag in swarms; 1 = none).
    pub drag_factor: Vec<f64>,
}

impl Surroundings {
    /// A bubble alone in still liquid (s = 1) or in air (s = 0).
    pub fn uniform(n: usize, immersion: f64) -> Self {
        Surroundings {
            immersion: vec![immersion; n],
            fluid_velocity: vec![DVec3::ZERO; n],
            drag_factor: vec![1.0; n],
        }
    }
}

/// The derived constants of the motion.
pub struct Model<'a> {
    pub p: &'a BubbleParams,
    pub gravity: DVec3,
    pub liquid_density: f64,
    zeta: f64,
}

impl<'a> Model<'a> {
    pub fn new(p: &'a BubbleParams, gravity: DVec3, liquid_density: f64) -> Self {
        Model {
            p,
            gravity,
            liquid_density,
            zeta: collision::damping_ratio(p.restitution),
        }
    }
    #[inline]
    fn fluid_density(&self, s: f64) -> f64 {
        s * self.liquid_density + (1.0 - s) * self.p.air_density
    }
    /// Density of what the bubble carries: its gas, and out of the liquid its films' liquid.
    #[inline]
    fn own_density(&self, s: f64) -> f64 {
        self.p.gas_density + (1.0 - s) * self.p.foam_liquid_fraction * self.liquid_density
    }
    /// Inertia of a bubble of volume `v` at immersion `s`: what it carries and the added mass.
    #[inline]
    pub fn inertia(&self, v: f64, s: f64) -> f64 {
        v * (self.own_density(s) + self.p.added_mass * self.fluid_density(s))
    }
    /// Buoyancy and weight, eq. (3) with the fluid density at immersion `s` [N].
    #[inline]
    pub fn buoyancy(&self, v: f64, s: f64) -> DVec3 {
        self.gravity * (v * (self.own_density(s) - self.fluid_density(s)))
    }
    /// Contact stiffnesses (collision, cohesion) for a pair whose smaller radius is `r`.
    #[inline]
    pub fn stiffness(&self, r: f64) -> (f64, f64) {
        let floor = if self.p.overlap_limit > 0.0 {
            self.liquid_density * self.gravity.length() * 4.0 / 3.0 * std::f64::consts::PI * r * r
                / self.p.overlap_limit
        } else {
            0.0
        };
        (
            self.p.collision_stiffness.max(floor),
            self.p.cohesion_stiffness.max(floor),
        )
    }
    fn liquid(&self) -> Fluid {
        Fluid {
            density: self.liquid_density,
            viscosity: self.p.liquid_viscosity,
            density_difference: self.liquid_density - self.p.gas_density,
            surface_tension: self.p.surface_tension,
            gravity: self.gravity.length(),
        }
    }
    fn air(&self) -> Fluid {
        Fluid {
            density: self.p.air_density,
            viscosity: self.p.air_viscosity,
            density_difference: (self.p.gas_density - self.p.air_density).abs(),
            surface_tension: self.p.surface_tension,
            gravity: self.gravity.length(),
        }
    }
    /// Drag coefficients per slip speed in the liquid and in the air [kg/s].
    #[inline]
    pub fn betas(&self, r: f64, slip_liquid: f64, slip_air: f64) -> (f64, f64) {
        (
            drag::beta(&self.p.drag, &self.liquid(), r, slip_liquid),
            drag::beta(&self.p.drag, &self.air(), r, slip_air),
        )
    }
    /// Shortest contact time of bubble of inertia `m` and radius `r` with any partner: a pair's
    /// stiffness is set by its smaller bubble, whose mass bounds the pair's effective mass
    /// from below by m/2.
    pub fn contact_time(&self, m: f64, r: f64) -> f64 {
        let (kc, kh) = self.stiffness(r);
        collision::contact_time(kc.max(kh), 0.5 * m, self.zeta)
    }
    /// Sub-steps for a step `dt`: 1/25 of the shortest contact time, at most `cap` (the
    /// restitution of a wall contact is then within 3 % of the set value; at 1/10 it was 7 %).
    pub fn substeps(&self, dt: f64, shortest_contact: f64, cap: usize) -> usize {
        if !(shortest_contact > 0.0 && shortest_contact.is_finite()) {
            return 1;
        }
        ((dt / (0.04 * shortest_contact)).ceil() as usize).clamp(1, cap)
    }
}

/// Everything a sub-step reads.
struct Step<'a> {
    radius: &'a [f64],
    solids: Option<&'a Solids>,
    env: &'a Surroundings,
    model: &'a Model<'a>,
    mass: &'a [f64],
    /// Bubbles that may touch a wall during this step (the others skip the wall search).
    near_wall: &'a [bool],
    /// Per pair entry: collision and cohesion stiffness, collision and cohesion damping (fixed
    /// over the step: radii and masses do not change within it).
    springs: &'a [[f64; 4]],
    /// The same for each bubble against a wall (effective mass: the bubble's).
    wall_springs: &'a [[f64; 4]],
    strength: f64,
    external: Option<&'a [DVec3]>,
}

impl Step<'_> {
    /// Buoyancy, contacts, walls and external forces at the current state; then breaks the
    /// bonds stretched beyond their strength (both rows of a pair decide alike: the overlap
    /// and the bond flag are the same from either side).
    fn forces(
        &self,
        b: &BubbleParticles,
        pairs: &mut Pairs,
        force: &mut [DVec3],
        wall_holds: &mut [bool],
    ) {
        let (radius, model, strength) = (self.radius, self.model, self.strength);
        {
            let (x, v, dry, wb) = (&b.x, &b.v, &b.dry, &b.wall_bond);
            let pr: &Pairs = pairs;
            force
                .par_iter_mut()
                .zip(wall_holds.par_iter_mut())
                .enumerate()
                .for_each(|(i, (f, holds))| {
                    let mut sum = model.buoyancy(b.gas[i], self.env.immersion[i]);
                    for k in pr.range(i) {
                        let j = pr.j[k] as usize;
                        let d = x[i] - x[j];
                        let dist = d.length();
                        if dist <= 0.0 {
                            continue;
                        }
                        let nrm = d / dist;
                        let overlap = radius[i] + radius[j] - dist;
                        let vn = (v[i] - v[j]).dot(nrm);
                        let [kc, kh, cc, ch] = self.springs[k];
                        let nf = collision::normal_force(
                            overlap,
                            vn,
                            kc,
                            kh,
                            cc,
                            ch,
                            pr.bonded[k],
                            strength,
                        );
                        sum += nrm * nf.force;
                        if pr.bonded[k] && nf.bond_holds {
                            // Bonded dry foam resists shear through its films: a tangential dashpot
                            // with the normal damping constant (wet contacts have none, as the
                            // paper says: the liquid between them lubricates).
                            let vt = (v[i] - v[j]) - nrm * vn;
                            sum -= vt * ch;
                        }
                    }
                    let mut bond_kept = false;
                    if let (Some(s), true) = (self.solids, self.near_wall[i]) {
                        let bonded = wb[i] && dry[i];
                        let [kc, kh, cc, ch] = self.wall_springs[i];
                        let reach = radius[i]
                            + if bonded && kh > 0.0 {
                                strength / kh
                            } else {
                                0.0
                            };
                        s.surfaces_near(x[i], reach, |_, phi, nrm, vw| {
                            let overlap = radius[i] - phi;
                            let vn = (v[i] - vw).dot(nrm);
                            let Normal { force, bond_holds } = collision::normal_force(
                                overlap, vn, kc, kh, cc, ch, bonded, strength,
                            );
                            sum += nrm * force;
                            if bonded && bond_holds {
                                let vt = (v[i] - vw) - nrm * vn;
                                sum -= vt * ch;
                            }
                            bond_kept |= bond_holds;
                        });
                    }
                    if let Some(e) = self.external {
                        sum += e[i];
                    }
                    *f = sum;
                    *holds = bond_kept;
                });
        }
        let x = &b.x;
        let (row, js) = (&pairs.row, &pairs.j);
        pairs
            .bonded
            .par_iter_mut()
            .enumerate()
            .for_each(|(k, bonded)| {
                if *bonded {
                    let (i, j) = (row[k] as usize, js[k] as usize);
                    let overlap = radius[i] + radius[j] - (x[i] - x[j]).length();
                    let (_, kh) = model.stiffness(radius[i].min(radius[j]));
                    if overlap < 0.0 && -kh * overlap > strength {
                        *bonded = false;
                    }
                }
            });
    }

    /// v <- v + tau F / m with the drag implicit: (m/tau + beta) v' = m v/tau + F + beta v_f.
    fn kick(&self, b: &mut BubbleParticles, force: &[DVec3], impulse: &mut [DVec3], tau: f64) {
        let (env, model, radius, mass) = (self.env, self.model, self.radius, self.mass);
        b.v.par_iter_mut()
            .zip(impulse.par_iter_mut())
            .enumerate()
            .for_each(|(i, (vi, ji))| {
                let s = env.immersion[i];
                let vf = env.fluid_velocity[i];
                let (bl, ba) = model.betas(radius[i], (*vi - vf).length(), vi.length());
                let bl = s * bl * env.drag_factor[i];
                let ba = (1.0 - s) * ba;
                let m = mass[i];
                let vnew = (*vi * (m / tau) + force[i] + vf * bl) / (m / tau + bl + ba);
                *ji += (vf - vnew) * (bl * tau);
                *vi = vnew;
            });
    }
}

/// What a call to `advance` did.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub substeps: usize,
    /// Momentum the liquid gave each bubble through the drag over the step [N s] (its
    /// reaction is what two-way coupling gives back to the liquid).
    pub liquid_impulse: Vec<DVec3>,
}

/// Advances the bubbles over `dt`. `solids` (walls) may be absent; `external` adds forces [N]
/// (tests push and pull foam with it).
#[allow(clippy::too_many_arguments)]
pub fn advance(
    b: &mut BubbleParticles,
    radius: &[f64],
    pairs: &mut Pairs,
    solids: Option<&Solids>,
    env: &Surroundings,
    model: &Model,
    dt: f64,
    external: Option<&[DVec3]>,
    substep_cap: usize,
) -> Report {
    let n = b.len();
    let p = model.p;
    let mass: Vec<f64> = (0..n)
        .into_par_iter()
        .map(|i| model.inertia(b.gas[i], env.immersion[i]))
        .collect();
    let shortest = -crate::reduce::max(n, f64::NEG_INFINITY, |i| {
        -model.contact_time(mass[i], radius[i])
    });
    let subs = model.substeps(dt, shortest, substep_cap);
    let h = dt / subs as f64;
    let zeta = model.zeta;
    let strength = p.bond_strength;
    let mut impulse = vec![DVec3::ZERO; n];
    let mut force = vec![DVec3::ZERO; n];
    let mut wall_holds = vec![false; n];
    // Which bubbles can reach a wall within this step: their radius, the longest bond, twice
    // what they travel at their present speed, and half a radius to spare.
    let near_wall: Vec<bool> = match solids {
        None => vec![false; n],
        Some(s) => (0..n)
            .into_par_iter()
            .map(|i| {
                let (_, kh) = model.stiffness(radius[i]);
                let bond = if kh > 0.0 { strength / kh } else { 0.0 };
                let reach = 1.5 * radius[i] + bond + 2.0 * b.v[i].length() * dt;
                let mut near = false;
                s.surfaces_near(b.x[i], reach, |_, _, _, _| near = true);
                near
            })
            .collect(),
    };
    let spring = |r: f64, m: f64| -> [f64; 4] {
        let (kc, kh) = model.stiffness(r);
        [
            kc,
            kh,
            collision::damping(kc, m, zeta),
            collision::damping(kh, m, zeta),
        ]
    };
    let springs: Vec<[f64; 4]> = (0..pairs.j.len())
        .into_par_iter()
        .map(|k| {
            let (i, j) = (pairs.row[k] as usize, pairs.j[k] as usize);
            spring(
                radius[i].min(radius[j]),
                collision::pair_mass(mass[i], mass[j]),
            )
        })
        .collect();
    let wall_springs: Vec<[f64; 4]> = (0..n)
        .into_par_iter()
        .map(|i| spring(radius[i], mass[i]))
        .collect();
    let ctx = Step {
        radius,
        solids,
        env,
        model,
        mass: &mass,
        near_wall: &near_wall,
        springs: &springs,
        wall_springs: &wall_springs,
        strength,
        external,
    };
    ctx.forces(b, pairs, &mut force, &mut wall_holds);
    for _ in 0..subs {
        // Velocity Verlet: half kick, drift, forces at the new positions (damping with the
        // half-step velocities), half kick. The drag is implicit in each half kick.
        ctx.kick(b, &force, &mut impulse, 0.5 * h);
        b.x.par_iter_mut()
            .zip(b.v.par_iter())
            .for_each(|(x, &v)| *x += v * h);
        ctx.forces(b, pairs, &mut force, &mut wall_holds);
        ctx.kick(b, &force, &mut impulse, 0.5 * h);
        let dry = &b.dry;
        b.wall_bond.par_iter_mut().enumerate().for_each(|(i, wb)| {
            if *wb && dry[i] {
                *wb = wall_holds[i];
            }
        });
    }
    // A bubble that ended the step inside a solid is put back on its surface (the contact
    // springs normally keep it out).
    if let Some(s) = solids {
        let (x, v) = (&mut b.x, &mut b.v);
        x.par_iter_mut().zip(v.par_iter_mut()).for_each(|(xi, vi)| {
            s.push_out(xi, vi);
        });
    }
    b.age.par_iter_mut().for_each(|a| *a += dt);
    Report {
        substeps: subs,
        liquid_impulse: impulse,
    }
}

#[cfg(test)]
mod tests {
    use super::super::{volume_of, BubbleParticles};
    use super::*;
    use crate::params::{BubbleParams, DragLaw};

    fn one_bubble(r: f64) -> BubbleParticles {
        let mut b = BubbleParticles::default();
        b.push(super::super::Bubble {
            gas: volume_of(r),
            ..Default::default()
        });
        b
    }

    /// Rises a bubble in still liquid for `t` with steps of `dt`; returns its speed.
    fn rise(p: &BubbleParams, r: f64, dt: f64, t: f64) -> f64 {
        let model = Model::new(p, DVec3::new(0.0, 0.0, -9.81), 1000.0);
        let mut b = one_bubble(r);
        let env = Surroundings::uniform(1, 1.0);
        let mut pairs = Pairs {
            start: vec![0, 0],
            ..Default::default()
        };
        let steps = (t / dt).round() as usize;
        for _ in 0..steps {
            advance(&mut b, &[r], &mut pairs, None, &env, &model, dt, None, 1000);
        }
        b.v[0].z
    }

    /// Terminal velocity from eqs. (3)-(6), for a bubble of radius r in water-like liquid:
    /// Stokes: 6 pi r mu u = (rho_l - rho_g) g V  ->  u = 2 (rho_l - rho_g) g r^2 / (9 mu);
    /// quadratic: 0.5 C_d rho_l pi r^2 u^2 = (rho_l - rho_g) g V  ->
    ///   u = sqrt(8 (rho_l - rho_g) g r / (3 C_d rho_l)).
    #[test]
    fn terminal_velocity_matches_eqs_3_to_6_at_any_step() {
        let mut p = BubbleParams::default();
        let g = 9.81;
        // Stokes regime: a viscous liquid (1 Pa s, glycerol-like), r = 0.5 mm -> Re << 1.
        p.liquid_viscosity = 1.0;
        let r = 0.5e-3;
        let u_stokes = 2.0 * (1000.0 - p.gas_density) * g * r * r / (9.0 * 1.0);
        let re = 2.0 * 1000.0 * u_stokes * r / 1.0;
        assert!(re < 1.0, "Re {re}");
        for dt in [1e-5, 1e-4, 1e-3, 5e-3] {
            let u = rise(&p, r, dt, 0.05);
            assert!(
                (u / u_stokes - 1.0).abs() < 1e-6,
                "Stokes dt {dt}: {u} vs {u_stokes}"
            );
        }
        // Quadratic regime: water viscosity, r = 1 mm -> Re ~ 700.
        p.liquid_viscosity = 1e-3;
        let r = 1.0e-3;
        let cd = match p.drag {
            DragLaw::Cleary2008 { coefficient, .. } => coefficient,
            _ => unreachable!(),
        };
        let u_quad = (8.0 * (1000.0 - p.gas_density) * g * r / (3.0 * cd * 1000.0)).sqrt();
        let re = 2.0 * 1000.0 * u_quad * r / 1e-3;
        assert!(re > 120.0, "Re {re}");
        for dt in [1e-4, 1e-3, 5e-3] {
            let u = rise(&p, r, dt, 1.0);
            assert!(
                (u / u_quad - 1.0).abs() < 1e-6,
                "quadratic dt {dt}: {u} vs {u_quad}"
            );
        }
    }

    /// Two bubbles (no drag, no gravity) meet head on; the ratio of separation to approach speed
    /// is the restitution. Same against a wall-less "bubble at rest" of equal mass.
    #[test]
    fn restitution_of_bubble_bubble_collision_matches_the_coefficient() {
        for e in [0.25, 0.5, 0.9] {
            let mut p = BubbleParams::default();
            p.restitution = e;
            p.liquid_viscosity = 1e-30;
            p.air_viscosity = 1e-30;
            p.drag = DragLaw::Cleary2008 {
                coefficient: 0.0,
                switch_reynolds: f64::INFINITY,
            };
            let model = Model::new(&p, DVec3::ZERO, 1000.0);
            let r = 1e-3;
            let mut b = BubbleParticles::default();
            b.push(super::super::Bubble {
                id: 0,
                x: DVec3::new(-1.05 * r, 0.0, 0.0),
                v: DVec3::new(0.01, 0.0, 0.0),
                gas: volume_of(r),
                ..Default::default()
            });
            b.push(super::super::Bubble {
                id: 1,
                x: DVec3::new(1.05 * r, 0.0, 0.0),
                v: DVec3::new(-0.01, 0.0, 0.0),
                gas: volume_of(r),
                ..Default::default()
            });
            let env = Surroundings::uniform(2, 1.0);
            let mut pairs = Pairs {
                start: vec![0, 1, 2],
                j: vec![1, 0],
                row: vec![0, 1],
                bonded: vec![false, false],
            };
            for _ in 0..2000 {
                advance(
                    &mut b,
                    &[r, r],
                    &mut pairs,
                    None,
                    &env,
                    &model,
                    1e-4,
                    None,
                    10_000,
                );
            }
            let rel = b.v[1].x - b.v[0].x;
            assert!(
                ((rel / 0.02) - e).abs() < 0.01 * e,
                "e {e}: measured {}",
                rel / 0.02
            );
        }
    }
}
