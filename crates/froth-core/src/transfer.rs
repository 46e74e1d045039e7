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
use froth_nsearch::{Grid, NeighborList};
use glam::DVec3;
use rayon::prelude::*;

/// The liquid a consumer draws from: the consumers' liquid neighbours and their weights.
pub struct Liquid<'a> {
    pub volume: f64,
    pub saturation: f64,
    /// Liquid particles within the kernel support of each consumer, and the weight
    /// w_cb = V0 W(x_c - x_b) of each entry, 0 for a particle on the far side of the consumer's
    /// wall (both built by `neighbours`, read by every stage that follows).
    pub nb: &'a NeighborList,
    pub weights: &'a [f64],
}

/// The liquid neighbours of the consumers at `at` (from the liquid's grid over `liquid_x`,
/// within the kernel's support) and their weights. `side[c]`: only particles b with
/// (x_b - x_c) . side >= 0 count (ZERO: all); the others get weight 0.
#[allow(clippy::too_many_arguments)]
pub fn neighbours(
    nb: &mut NeighborList,
    weights: &mut Vec<f64>,
    grid: &Grid,
    liquid_x: &[DVec3],
    at: &[DVec3],
    side: &[DVec3],
    kernel: &Kernel,
    volume: f64,
) {
    // The weights in the search's own traversal, from the offsets its distance test made.
    let mut none: Vec<()> = Vec::new();
    nb.build_with(
        at,
        grid,
        liquid_x,
        kernel.support(),
        false,
        weights,
        &mut none,
        |c, _, d, row| {
            for (w, d) in row.iter_mut().zip(d) {
                *w = if d.dot(side[c]) > 0.0 {
                    0.0
                } else {
                    volume * kernel.w(d.length())
                };
            }
        },
    );
}

impl Liquid<'_> {
    /// Calls `f(b, w_cb)` for the liquid neighbours of consumer `c` on its side.
    #[inline]
    pub fn each(&self, c: usize, mut f: impl FnMut(usize, f64)) {
        let (lo, hi) = (self.nb.start[c] as usize, self.nb.start[c + 1] as usize);
        for (&b, &w) in self.nb.index[lo..hi].iter().zip(&self.weights[lo..hi]) {
            // A weight of 0 (the far side of a wall, the kernel's edge) adds nothing anywhere
            // it is used: sums, the largest weight.
            if w != 0.0 {
                f(b as usize, w);
            }
        }
    }
}

/// What the liquid looks like at a consumer: Shepard sum, excess concentration, velocity.
#[derive(Clone, Copy, Debug, Default)]
pub struct Sample {
    /// sum_b V0 W (the liquid fraction, without solids).
    pub shepard: f64,
    /// Shepard-normalised excess concentration sum w (G - G_sat)^+ / sum w.
    pub excess: f64,
    /// Shepard-normalised liquid velocity.
    pub velocity: DVec3,
}

/// Samples the liquid at every consumer.
pub fn sample(l: &Liquid, gas: &[f64], v: &[DVec3]) -> Vec<Sample> {
    (0..l.nb.len())
        .into_par_iter()
        .map(|c| {
            let (mut sw, mut se, mut sv) = (0.0, 0.0, DVec3::ZERO);
            l.each(c, |b, w| {
                sw += w;
                se += w * (gas[b] - l.saturation).max(0.0);
                sv += v[b] * w;
            });
            if sw > 0.0 {
                Sample {
                    shepard: sw,
                    excess: se / sw,
                    velocity: sv / sw,
                }
            } else {
                Sample::default()
            }
        })
        .collect()
}

/// Takes gas from the liquid for the consumers asking for `want` [m^3 each]; returns what
/// each received. `gas` is the liquid's concentration column.
pub fn take(l: &Liquid, gas: &mut [f64], want: &[f64]) -> Vec<f64> {
    let v0 = l.volume;
    let sat = l.saturation;
    let excess = |g: f64| (g - sat).max(0.0) * v0;
    let nc = l.nb.len();
    // 1. shares
    let share: Vec<f64> = {
        let g: &[f64] = gas;
        (0..nc)
            .into_par_iter()
            .map(|c| {
                if want[c] <= 0.0 {
                    return 0.0;
                }
                let (mut a, mut wmax) = (0.0, 0.0f64);
                l.each(c, |b, w| {
                    let e = excess(g[b]);
                    a += w * e;
                    if e > 0.0 {
                        wmax = wmax.max(w);
                    }
                });
                if a > 0.0 {
                    (want[c] / a).min(1.0 / wmax)
                } else {
                    0.0
                }
            })
            .collect()
    };
    // 2. asked-for fraction per particle (a scatter in the consumers' fixed order)
    let mut asked = vec![0.0; gas.len()];
    for c in 0..nc {
        if share[c] > 0.0 {
            l.each(c, |b, w| asked[b] += share[c] * w);
        }
    }
    // 3. cap
    let scale: Vec<f64> = asked
        .par_iter()
        .map(|&a| if a > 1.0 { 1.0 / a } else { 1.0 })
        .collect();
    // 4. receive, then lose
    let got: Vec<f64> = {
        let g: &[f64] = gas;
        (0..nc)
            .into_par_iter()
            .map(|c| {
                if share[c] <= 0.0 {
                    return 0.0;
                }
                let mut sum = 0.0;
                l.each(c, |b, w| sum += scale[b] * share[c] * w * excess(g[b]));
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
