//! Hindered drag in swarms (Richardson & Zaki 1954): in a cloud of local gas fraction alpha a
//! bubble's liquid drag is multiplied by (1 - alpha)^(1 - n), n the Richardson-Zaki exponent.
//! alpha is the kernel-weighted gas volume of the bubbles within one kernel support,
//! sum_j V_j W(x_i - x_j), capped at 0.9.

use crate::kernel::Kernel;
use froth_nsearch::Grid;
use glam::DVec3;
use rayon::prelude::*;

/// The drag factor of every bubble at `x` with gas volumes `gas`, for exponent `n`, searching
/// a grid over the domain [lo, hi] with cells of the kernel support. `None`: no grid could be
/// made (then the drag is not hindered).
pub fn drag_factors(
    x: &[DVec3],
    gas: &[f64],
    kernel: &Kernel,
    n: f64,
    lo: DVec3,
    hi: DVec3,
) -> Option<Vec<f64>> {
    let h = kernel.support();
    let mut g = Grid::new(lo, hi, h).ok()?;
    g.build(x);
    Some(
        (0..x.len())
            .into_par_iter()
            .map(|i| {
                let mut alpha = 0.0;
                g.for_each_neighbor(x[i], x, h, None, |j, d| {
                    alpha += gas[j] * kernel.w(d.length())
                });
                (1.0 - alpha.min(0.9)).powf(1.0 - n)
            })
            .collect(),
    )
}
