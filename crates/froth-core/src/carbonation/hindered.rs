//! Hindered drag in swarms (Richardson & Zaki 1954): in a cloud of local gas fraction alpha a
//! bubble's liquid drag is multiplied by (1 - alpha)^(1 - n), n the Richardson-Zaki exponent.
//!
//! alpha is the bubbles' gas volume per volume, smoothed over the liquid's kernel support h
//! (the finest scale the liquid resolves), capped at 0.9. It is deposited on a lattice of
//! spacing h/2 by cloud-in-cell (trilinear) weights and read back with the same weights, so
//! each bubble's alpha averages the gas within about h of it, at a cost of 8 nodes a bubble.
//! (A kernel sum over the bubbles within h costs hundreds of neighbours a bubble in a head of
//! 1 mm bubbles under 3 mm liquid particles: it was the bubble phase's largest stage.)
//! The deposit runs in bubble order, so the result does not depend on the thread count.

use crate::kernel::Kernel;
use glam::DVec3;
use rayon::prelude::*;

/// Lattice nodes at most (beyond, the spacing grows).
const MAX_NODES: usize = 1 << 22;

/// The drag factor of every bubble at `x` with gas volumes `gas`, for exponent `n`; `None`
/// when there are no bubbles.
pub fn drag_factors(x: &[DVec3], gas: &[f64], kernel: &Kernel, n: f64) -> Option<Vec<f64>> {
    if x.is_empty() {
        return None;
    }
    let (lo, hi) = x.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let mut c = 0.5 * kernel.support();
    let dims = |c: f64| ((hi - lo) / c).floor().as_uvec3() + 2;
    while {
        let d = dims(c);
        (d.x as usize) * (d.y as usize) * (d.z as usize) > MAX_NODES
    } {
        c *= 1.25;
    }
    let d = dims(c);
    let (nx, ny) = (d.x as usize, d.y as usize);
    let node = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
    // Trilinear weights of the 8 nodes around p.
    let corners = |p: DVec3| {
        let s = (p - lo) / c;
        let b = s.floor();
        let f = s - b;
        let (i, j, k) = (b.x as usize, b.y as usize, b.z as usize);
        let mut out = [(0usize, 0.0f64); 8];
        for (m, o) in out.iter_mut().enumerate() {
            let (di, dj, dk) = (m & 1, (m >> 1) & 1, (m >> 2) & 1);
            let w = (if di == 1 { f.x } else { 1.0 - f.x })
                * (if dj == 1 { f.y } else { 1.0 - f.y })
                * (if dk == 1 { f.z } else { 1.0 - f.z });
            *o = (node(i + di, j + dj, k + dk), w);
        }
        out
    };
    let mut field = vec![0.0f64; nx * ny * d.z as usize];
    let per_volume = 1.0 / (c * c * c);
    for (p, &v) in x.iter().zip(gas) {
        for (at, w) in corners(*p) {
            field[at] += v * w * per_volume;
        }
    }
    Some(
        x.par_iter()
            .map(|p| {
                let alpha: f64 = corners(*p).iter().map(|&(at, w)| field[at] * w).sum();
                (1.0 - alpha.min(0.9)).powf(1.0 - n)
            })
            .collect(),
    )
}
