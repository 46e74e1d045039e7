//! Dissolved gas: diffusion between liquid particles (the paper's eq. (8), section 3.4).
//!
//! Convection needs no work: every particle carries its gas. Diffusion uses the conservative
//! SPH Laplacian (Cleary & Monaghan 1999):
//!   dG_a/dt = 2 D sum_b V0 (G_a - G_b) (r_ab . grad_a W_ab) / (r_ab^2 + eta^2),  eta^2 = 0.01 h^2.
//! Eq. (8) as printed has G_a where (G_a - G_b) belongs: its pair term then does not vanish for a
//! uniform G (a uniform concentration would decay by itself) and is not antisymmetric in a and b
//! (gas would not be conserved). With (G_a - G_b) and equal rest volumes V0, the pair exchange
//! V0 dG_a = -V0 dG_b is exactly antisymmetric, so the total sum_a G_a V0 is conserved to
//! rounding. The printed factor 2 m_b / (rho_a rho_b) is replaced by 2 V0: G is a volume per
//! volume, and the extra 1 / rho_a would give the rate the wrong unit. The nucleation and growth
//! sinks N_a, E_a of eq. (8) act on the same G.
//! Time integration is explicit, sub-stepped so that each sub-step obeys
//! dt D / (eta_min^2) <= 0.1 with the particle spacing as the length (the usual explicit limit).

use super::{pairs, Ctx};
use rayon::prelude::*;

/// Advances the dissolved gas `g` over `dt` with diffusivity `d` [m^2/s]; `scratch` is a buffer
/// of the particle count. Returns the number of sub-steps taken.
pub fn diffuse(
    ctx: &Ctx,
    g: &mut [f64],
    scratch: &mut Vec<f64>,
    d: f64,
    dt: f64,
    spacing: f64,
) -> usize {
    if d <= 0.0 || g.is_empty() {
        return 0;
    }
    let h = ctx.kernel.support();
    let eta2 = 0.01 * h * h;
    let stable = 0.1 * spacing * spacing / d;
    let n = (dt / stable).ceil().max(1.0) as usize;
    let sub = dt / n as f64;
    scratch.resize(g.len(), 0.0);
    for _ in 0..n {
        {
            let g_ro: &[f64] = g;
            scratch.par_iter_mut().enumerate().for_each(|(i, out)| {
                let xi = ctx.x[i];
                let gi = g_ro[i];
                let mut rate = 0.0;
                for (j, grad) in pairs(ctx, i) {
                    let r = xi - ctx.x[j];
                    rate += (gi - g_ro[j]) * r.dot(grad) / (r.length_squared() + eta2);
                }
                *out = gi + sub * 2.0 * d * rate;
            });
        }
        g.copy_from_slice(scratch);
    }
    n
}

/// Free-surface degassing: a particle loses its excess gas at `rate` times its surface weight,
/// clamp((0.99 - rho~) / 0.04, 0, 1): 0 inside the liquid and at walls, where the normalised
/// density (walls included) is 1 to within the solver tolerance; 1 in spray and on a moving
/// surface; about 1/3 for the top layer of a surface at rest, which the pressure solve packs to
/// rho~ = 0.95-1. (The neighbour count was tried as the indicator and marks liquid in tank
/// corners as surface: a wall's boundary volume is a kernel-weighted share, not a count.)
/// Returns the concentration summed over the particles that lost it (times V0: the gas given
/// to the air).
pub fn degas(g: &mut [f64], density: &[f64], rate: f64, saturation: f64, dt: f64) -> f64 {
    let lost: Vec<f64> = g
        .par_iter_mut()
        .enumerate()
        .map(|(i, g)| {
            let w = ((0.99 - density[i]) / 0.04).clamp(0.0, 1.0);
            if w <= 0.0 || *g <= saturation {
                return 0.0;
            }
            let d = (*g - saturation) * crate::random::chance(rate * w, dt);
            *g -= d;
            d
        })
        .collect();
    crate::reduce::sum(lost.len(), |i| lost[i])
}
