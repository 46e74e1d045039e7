//! Gas leaving the liquid for bubbles and nucleation sites: the sinks N_a and E_a of eq. (8).
//!
//! A consumer c (a nucleation site, a growing bubble) at x_c asks for a volume q_c of gas this
//! step. It draws from the liquid particles b within the kernel support, in proportion to
//! w_cb e_b, where w_cb = V0 W(x_c - x_b) and e_b = max(G_b - G_sat, 0) V0 the excess gas the
//! particle holds: the nearest and richest particles give most (the paper's "gas ... from the
//! dissolved gas held by the SPH particle closest to the nucleation site", spread over the
//! kernel so one particle is not drained to zero while its neighbours are full).
//! Steps, all deterministic:
//!  1. per consumer: A_c = sum_b w_cb e_b, the share phi_c = min(q_c / A_c, 1 / max_b w_cb);
//!  2. per particle: L_b = sum_c phi_c w_cb, the fraction of its excess asked for (gathered
//!     over the consumers in their fixed order);
//!  3. s_b = min(1, 1 / L_b): a particle asked for more than it has gives all it has, shared;
//!  4. consumer c receives sum_b s_b phi_c w_cb e_b, particle b loses s_b L_b e_b.
//! What the consumers receive is exactly what the particles lose (to rounding), and no
//! particle goes below the saturation value.
//! A site on a wall gives its outward normal: it draws only from particles on its side of the
//! wall (the kernel support, four particle radii, reaches through a thin glass).

use crate::kernel::Kernel;
use froth_nsearch::Grid;
use glam::DVec3;
use rayon::prelude::*;

/// The liquid a consumer draws from.
pub struct Liquid<'a> {
    pub kernel: &'a Kernel,
    pub grid: &'a Grid,
    pub x: &'a [DVec3],
    pub volume: f64,
    pub saturation: f64,
}

/// What the liquid looks like at a point: Shepard sum and excess concentration.
#[derive(Clone, Copy, Debug, Default)]
pub struct Sample {
    /// sum_b V0 W (the liquid fraction, without solids).
    pub shepard: f64,
    /// Shepard-normalised excess concentration sum w (G - G_sat)^+ / sum w.
    pub excess: f64,
    /// Shepard-normalised liquid velocity.
    pub velocity: DVec3,
}

/// `side`: only particles b with (x_b - x) . side > 0 count (ZERO: all).
pub fn sample(l: &Liquid, gas: &[f64], v: &[DVec3], x: DVec3, side: DVec3) -> Sample {
    let h = l.kernel.support();
    let (mut sw, mut se, mut sv) = (0.0, 0.0, DVec3::ZERO);
    l.grid.for_each_neighbor(x, l.x, h, None, |b, d| {
        if d.dot(side) > 0.0 {
            return;
        }
        let w = l.volume * l.kernel.w(d.length());
        sw += w;
        se += w * (gas[b] - l.saturation).max(0.0);
        sv += v[b] * w;
    });
    if sw > 0.0 {
        Sample { shepard: sw, excess: se / sw, velocity: sv / sw }
    } else {
        Sample::default()
    }
}

/// Takes gas from the liquid for consumers at `at` asking for `want` [m^3 each]; returns what
/// each received. `gas` is the liquid's concentration column; `side[c]` as in `sample`.
pub fn take(l: &Liquid, gas: &mut [f64], at: &[DVec3], side: &[DVec3], want: &[f64]) -> Vec<f64> {
    let h = l.kernel.support();
    let v0 = l.volume;
    let sat = l.saturation;
    let excess = |g: f64| (g - sat).max(0.0) * v0;
    // 1. shares
    let share: Vec<f64> = {
        let g: &[f64] = gas;
        at.par_iter()
            .zip(want.par_iter())
            .enumerate()
            .map(|(c, (&x, &q))| {
                if q <= 0.0 {
                    return 0.0;
                }
                let (mut a, mut wmax) = (0.0, 0.0f64);
                let sd = side[c];
                l.grid.for_each_neighbor(x, l.x, h, None, |b, d| {
                    if d.dot(sd) > 0.0 {
                        return;
                    }
                    let w = v0 * l.kernel.w(d.length());
                    a += w * excess(g[b]);
                    if excess(g[b]) > 0.0 {
                        wmax = wmax.max(w);
                    }
                });
                if a > 0.0 {
                    (q / a).min(1.0 / wmax)
                } else {
                    0.0
                }
            })
            .collect()
    };
    // 2. asked-for fraction per particle (a scatter in the consumers' fixed order)
    let mut asked = vec![0.0; gas.len()];
    for (c, &x) in at.iter().enumerate() {
        if share[c] > 0.0 {
            let sd = side[c];
            l.grid.for_each_neighbor(x, l.x, h, None, |b, d| {
                if d.dot(sd) <= 0.0 {
                    asked[b] += share[c] * v0 * l.kernel.w(d.length());
                }
            });
        }
    }
    // 3. cap
    let scale: Vec<f64> = asked.par_iter().map(|&a| if a > 1.0 { 1.0 / a } else { 1.0 }).collect();
    // 4. receive, then lose
    let got: Vec<f64> = {
        let g: &[f64] = gas;
        at.par_iter()
            .enumerate()
            .map(|(c, &x)| {
                if share[c] <= 0.0 {
                    return 0.0;
                }
                let mut sum = 0.0;
                let sd = side[c];
                l.grid.for_each_neighbor(x, l.x, h, None, |b, d| {
                    if d.dot(sd) > 0.0 {
                        return;
                    }
                    sum += scale[b] * share[c] * v0 * l.kernel.w(d.length()) * excess(g[b]);
                });
                sum
            })
            .collect()
    };
    gas.par_iter_mut().enumerate().for_each(|(b, g)| {
        let a = asked[b];
        if a > 0.0 {
            let lose = scale[b] * a * (*g - sat).max(0.0);
            *g -= lose;
        }
    });
    got
}
