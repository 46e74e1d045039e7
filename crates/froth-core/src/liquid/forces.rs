//! Non-pressure accelerations: gravity, viscosity (physical or artificial), surface tension.

use super::{Ctx, Scratch};
use crate::params::{SurfaceTension, Viscosity};
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Fills `accel` with gravity plus viscosity plus surface tension.
#[allow(clippy::too_many_arguments)]
pub fn non_pressure(
    ctx: &Ctx,
    v: &[DVec3],
    scratch: &mut Scratch,
    gravity: DVec3,
    viscosity: &Viscosity,
    wall_viscosity: f64,
    surface_tension: &SurfaceTension,
    rest_density: f64,
) {
    let k = ctx.kernel;
    let h = k.support();
    let eps = 0.01 * h * h;
    if let SurfaceTension::Akinci2013 { .. } = surface_tension {
        // Akinci 2013 eq. (4): n_i = h sum_j (m_j / rho_j) grad W_ij, with m_j/rho_j = V0 / rho~_j.
        let rho = &scratch.density;
        scratch
            .normal
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, n)| {
                let mut s = DVec3::ZERO;
                for (j, g) in super::pairs(ctx, i) {
                    s += g / rho[j];
                }
                *n = s * h;
            });
    }
    let rho = &scratch.density;
    let normal = &scratch.normal;
    let st_gamma = match surface_tension {
        SurfaceTension::None => 0.0,
        SurfaceTension::Akinci2013 { coefficient } => *coefficient,
    };
    let mass = ctx.volume * rest_density;
    scratch.accel.par_iter_mut().enumerate().for_each(|(i, a)| {
        let xi = ctx.x[i];
        let vi = v[i];
        let mut acc = gravity;
        match viscosity {
            Viscosity::None => {}
            // Monaghan (2005) eq. (6.5) / Morris et al. (1997) with the 2(d+2) = 10 factor of
            // 3-D: a_i = 10 nu sum_j (m_j/rho_j) (v_ij . x_ij) / (|x_ij|^2 + 0.01 h^2) grad W_ij.
            Viscosity::Laminar { kinematic } => {
                let mut s = DVec3::ZERO;
                for (j, g) in super::pairs(ctx, i) {
                    let r = xi - ctx.x[j];
                    let vij = vi - v[j];
                    s += g * (vij.dot(r) / (rho[j] * (r.length_squared() + eps)));
                }
                acc += s * (10.0 * kinematic);
            }
            // Monaghan (1992) artificial viscosity, approaching pairs only:
            // a_i = sum_j V0 alpha c h_s (v_ij . x_ij) / ((|x_ij|^2 + 0.01 h^2) rho~_ij) grad W_ij,
            // h_s = h / 2 the smoothing length.
            Viscosity::Artificial {
                alpha,
                speed_of_sound,
            } => {
                let coeff = alpha * speed_of_sound * 0.5 * h;
                let mut s = DVec3::ZERO;
                for (j, g) in super::pairs(ctx, i) {
                    let r = xi - ctx.x[j];
                    let vr = (vi - v[j]).dot(r);
                    if vr < 0.0 {
                        let rho_ij = 0.5 * (rho[i] + rho[j]);
                        s += g * (vr / ((r.length_squared() + eps) * rho_ij));
                    }
                }
                acc += s * coeff;
            }
        }
        // Wall friction: the laminar form integrated over no-slip solids.
        if wall_viscosity > 0.0 && ctx.contact[i].psi > 0.0 {
            acc += ctx.solids.friction(xi, vi, wall_viscosity);
        }
        if st_gamma > 0.0 {
            // Akinci, Akinci & Teschner (2013) eqs. (1)-(6): cohesion + curvature, symmetrised
            // by K_ij = 2 rho0 / (rho_i + rho_j).
            let mut s = DVec3::ZERO;
            for &j in ctx.fluid_nb.of(i) {
                let j = j as usize;
                let r = xi - ctx.x[j];
                let rl = r.length();
                let kij = 2.0 / (rho[i] + rho[j]);
                let mut f = DVec3::ZERO;
                if rl > 1e-12 {
                    f -= r * (mass * cohesion_spline(rl, h) / rl);
                }
                f -= normal[i] - normal[j];
                s += f * kij;
            }
            acc += s * st_gamma;
        }
        *a = acc;
    });
}

/// Akinci 2013 eq. (2): the cohesion spline C(r).
#[inline]
pub fn cohesion_spline(r: f64, h: f64) -> f64 {
    let norm = 32.0 / (PI * h.powi(9));
    if r > h || r <= 0.0 {
        0.0
    } else if 2.0 * r > h {
        norm * (h - r).powi(3) * r.powi(3)
    } else {
        norm * (2.0 * (h - r).powi(3) * r.powi(3) - h.powi(6) / 64.0)
    }
}
