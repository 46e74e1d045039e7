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
    // A pair enters if its surfaces can meet within the step (gap < skin), or if it is bonded
    // and its bond has not yet stretched to breaking (gap < bond_reach).
    let visit = |i: usize, f: &mut dyn FnMut(usize, bool)| {
        grid.for_each_neighbor(x[i], x, reach, Some(i), |j, d| {
            let gap = d.length() - r[i] - r[j];
            if gap >= skin.max(bond_reach) {
                return;
            }
            let both_dry = dry[i] && dry[j];
            let bonded = both_dry
                && (gap <= 0.0
                    || (gap < bond_reach && bonds.binary_search(&key(id[i], id[j])).is_ok()));
            if gap < skin || bonded {
                f(j, bonded);
            }
        });
    };
    let counts: Vec<u32> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut c = 0;
            visit(i, &mut |_, _| c += 1);
            c
        })
        .collect();
    out.start.clear();
    out.start.push(0);
    let mut acc = 0u32;
    for c in &counts {
        acc += c;
        out.start.push(acc);
    }
    let total = acc as usize;
    out.j.resize(total, 0);
    out.row.resize(total, 0);
    out.bonded.resize(total, false);
    let rows: Vec<(usize, &mut [u32], &mut [u32], &mut [bool])> = {
        let mut v = Vec::with_capacity(n);
        let (mut js, mut rs, mut bs): (&mut [u32], &mut [u32], &mut [bool]) =
            (&mut out.j, &mut out.row, &mut out.bonded);
        for (i, &c) in counts.iter().enumerate() {
            let c = c as usize;
            let (a, ta) = std::mem::take(&mut js).split_at_mut(c);
            let (b, tb) = std::mem::take(&mut rs).split_at_mut(c);
            let (e, te) = std::mem::take(&mut bs).split_at_mut(c);
            v.push((i, a, b, e));
            js = ta;
            rs = tb;
            bs = te;
        }
        v
    };
    rows.into_par_iter().for_each(|(i, js, rs, bs)| {
        let mut k = 0;
        visit(i, &mut |j, b| {
            js[k] = j as u32;
            rs[k] = i as u32;
            bs[k] = b;
            k += 1;
        });
    });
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
