//! Bubble pairs close enough to touch during a step, and the dry-foam bonds between them.
//!
//! The candidate pairs of a step are those whose surfaces are within a skin of each other
//! (the distance two bubbles can close in one step, or the longest a bond can stretch before
//! it breaks); the sub-steps of `motion` evaluate forces on these only. Each pair appears in
//! both bubbles' rows, so forces are gathered per bubble (no scatter, any thread count gives the
//! same result). Bonds live across steps as a sorted list of id pairs: stable ids, not indices,
//! because bubbles are added, merged and removed between steps.

use froth_nsearch::Grid;
use glam::DVec3;
use rayon::prelude::*;

/// Candidate pairs in compressed rows: the partners of bubble i are `j[start[i]..start[i+1]]`.
#[derive(Clone, Debug, Default)]
pub struct Pairs {
    pub start: Vec<u32>,
    pub j: Vec<u32>,
    /// The row (bubble i) of each entry.
    pub row: Vec<u32>,
    /// A dry-foam bond holds between the two (the same flag in both rows).
    pub bonded: Vec<bool>,
}

impl Pairs {
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        self.start[i] as usize..self.start[i + 1] as usize
    }
}

#[inline]
fn key(a: u64, b: u64) -> (u64, u64) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

/// Builds the pairs whose gap |x_i - x_j| - r_i - r_j is below `skin`, and the bonded pairs
/// whose gap is below `bond_reach`, from `grid` (built on `x`, cell size at least
/// 2 max(r) + max(skin, bond_reach)). A pair is bonded when both bubbles are dry and they touch
/// now or were bonded before (`bonds`, sorted).
pub fn build(
    out: &mut Pairs,
    grid: &Grid,
    x: &[DVec3],
    r: &[f64],
    dry: &[bool],
    id: &[u64],
    bonds: &[(u64, u64)],
    skin: f64,
    bond_reach: f64,
) {
    let n = x.len();
    let reach = grid.cell_size();
    // Each bubble's bonded partners: both directions of every bond, sorted by id, so a bubble
    // finds its partners with one search and checks a candidate against a handful of ids.
    let mut adjacency: Vec<(u64, u64)> =
        bonds.iter().flat_map(|&(a, b)| [(a, b), (b, a)]).collect();
    adjacency.par_sort_unstable();
    // A pair enters if its surfaces can meet within the step (gap < skin), or if it is bonded
    // and its bond has not yet stretched to breaking (gap < bond_reach). One pass, rows in
    // chunks of bubbles (one allocation a chunk, not a bubble), concatenated in bubble order.
    const CHUNK: usize = 256;
    let far = skin.max(bond_reach);
    let chunks: Vec<(Vec<u32>, Vec<u32>, Vec<bool>)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let (lo_i, hi_i) = (c * CHUNK, ((c + 1) * CHUNK).min(n));
            let mut ends = Vec::with_capacity(hi_i - lo_i);
            let mut js = Vec::new();
            let mut bs = Vec::new();
            for i in lo_i..hi_i {
                let lo = adjacency.partition_point(|p| p.0 < id[i]);
                let hi = lo + adjacency[lo..].partition_point(|p| p.0 == id[i]);
                let partners = &adjacency[lo..hi];
                grid.for_each_neighbor(x[i], x, reach, Some(i), |j, d| {
                    let touch = r[i] + r[j];
                    // Beyond reach without the square root (most candidates).
                    if d.length_squared() >= (touch + far) * (touch + far) {
                        return;
                    }
                    let gap = d.length() - touch;
                    if gap >= far {
                        return;
                    }
                    let bonded = dry[i]
                        && dry[j]
                        && (gap <= 0.0
                            || (gap < bond_reach && partners.iter().any(|p| p.1 == id[j])));
                    if gap < skin || bonded {
                        js.push(j as u32);
                        bs.push(bonded);
                    }
                });
                ends.push(js.len() as u32);
            }
            (ends, js, bs)
        })
        .collect();
    out.start.clear();
    out.start.reserve(n + 1);
    out.start.push(0);
    out.j.clear();
    out.row.clear();
    out.bonded.clear();
    let mut i = 0u32;
    for (ends, js, bs) in &chunks {
        let base = out.j.len() as u32;
        let mut from = 0usize;
        for &e in ends {
            out.row.extend(std::iter::repeat_n(i, e as usize - from));
            from = e as usize;
            out.start.push(base + e);
            i += 1;
        }
        out.j.extend_from_slice(js);
        out.bonded.extend_from_slice(bs);
    }
}

/// The bonds that hold after a step: bonded entries whose bubbles are both still dry.
pub fn surviving_bonds(p: &Pairs, id: &[u64], dry: &[bool]) -> Vec<(u64, u64)> {
    let mut out: Vec<(u64, u64)> = (0..p.j.len())
        .filter(|&k| {
            let (i, j) = (p.row[k] as usize, p.j[k] as usize);
            p.bonded[k] && id[i] < id[j] && dry[i] && dry[j]
        })
        .map(|k| key(id[p.row[k] as usize], id[p.j[k] as usize]))
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}
