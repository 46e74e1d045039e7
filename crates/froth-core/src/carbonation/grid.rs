//! The bubbles' own neighbour grid, which follows them.
//!
//! Its cells are at least the contact reach of the common bubbles (2 r_95, r_95 the radius 95 %
//! of the bubbles do not exceed, plus the larger of the step's skin and the longest a bond
//! stretches before it breaks; larger bubbles search more cells, `bubbles::contacts`), and at
//! most 1.6 times that; it covers the bubbles' bounding box with
//! a margin rather than the whole domain, with at most about 2^18 cells, because building it
//! touches every cell. It is made again when a bubble leaves it or its cells are too small or
//! needlessly large. The box it covers decides the bubbles' Z-order and so the order of every
//! per-bubble sum: it is persistent state (`GridBox`), not workspace, and a restored run builds
//! the same grid from it.

use froth_nsearch::Grid;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// The box and cell size of the bubble grid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridBox {
    pub lo: DVec3,
    pub hi: DVec3,
    pub cell: f64,
}

impl GridBox {
    pub fn grid(&self) -> Result<Grid, froth_nsearch::GridError> {
        Grid::new(self.lo, self.hi, self.cell)
    }
}

/// Whether the grid `current` (with `cells` cells) must be made anew for bubbles spanning
/// [b_lo, b_hi] (`None`: no bubbles) that need cells of `need`.
pub fn must_rebuild(
    current: Option<(&GridBox, usize)>,
    bounds: Option<(DVec3, DVec3)>,
    need: f64,
) -> bool {
    match (current, bounds) {
        (None, _) => true,
        (Some(_), None) => false,
        (Some((g, cells)), Some((b_lo, b_hi))) => {
            g.cell < need
                || (g.cell > 1.6 * need && cells >= 4096)
                || b_lo.cmplt(g.lo).any()
                || b_hi.cmpgt(g.hi).any()
        }
    }
}

/// The box of a new grid: the bubbles' bounds padded by a quarter of their extent (at least
/// four cells of `need`), inside the domain [lo, hi]; the whole domain when there are none.
pub fn new_box(bounds: Option<(DVec3, DVec3)>, domain: (DVec3, DVec3), need: f64) -> GridBox {
    let (lo, hi) = domain;
    let (g_lo, g_hi) = match bounds {
        None => (lo, hi),
        Some((b_lo, b_hi)) => {
            let pad = ((b_hi - b_lo) * 0.25).max(DVec3::splat(4.0 * need));
            ((b_lo - pad).max(lo), (b_hi + pad).min(hi))
        }
    };
    let e = (g_hi - g_lo).max(DVec3::splat(1e-6));
    let coarsest = (e.x * e.y * e.z / 262_144.0).cbrt();
    GridBox {
        lo: g_lo,
        hi: g_hi,
        cell: (1.15 * need).max(coarsest).max(1e-5),
    }
}
