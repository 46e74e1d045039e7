//! Bubble pairs close enough to touch during a step, and the dry-foam bonds between them.
//!
//! The candidate pairs of a step are those whose surfaces are within a skin of each other
//! (the distance two bubbles can close in one step, or the longest a bond can stretch before
//! it breaks); the sub-steps of `motion` evaluate forces on these only. Each pair appears in
//! both bubbles' rows (`motion` evaluates it once and gives each bubble its share), so nothing
//! is scattered and any thread count gives the same result. Bonds live across steps as a
//! sorted list of id pairs: stable ids, not indices, because bubbles are added, merged and
//! removed between steps.

use froth_nsearch::{Candidates, Grid};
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

/// How far the pairs of a step reach.
#[derive(Clone, Copy, Debug)]
pub struct Reach<'a> {
    /// How far each bubble can travel within the step [m]: a pair can close by
    /// `travel[i] + travel[j] + margin`, its skin.
    pub travel: &'a [f64],
    pub margin: f64,
    /// The longest a bond stretches before it breaks [m].
    pub bond_reach: f64,
    /// Bubbles with r <= r_cut that travel at most travel_cut are "small": the grid's cells
    /// are at least 2 r_cut + 2 travel_cut + margin.
    pub r_cut: f64,
    pub travel_cut: f64,
}

/// `build_within` with one skin for all pairs, from a grid whose cells fit the largest bubble.
#[allow(clippy::too_many_arguments)]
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
    let travel = vec![0.5 * skin; x.len()];
    let reach = Reach {
        travel: &travel,
        margin: 0.0,
        bond_reach,
        r_cut: 0.5 * (grid.cell_size() - skin),
        travel_cut: 0.5 * skin,
    };
    build_within(out, grid, x, r, dry, id, bonds, &reach);
}

/// Builds the pairs whose gap |x_i - x_j| - r_i - r_j is below their skin (how far the two can
/// close within the step), and the bonded pairs whose gap is below `bond_reach`, from `grid`
/// (built on `x`). A pair is bonded when both bubbles are dry and they touch now or were bonded
/// before (`bonds`, sorted).
///
/// Only new contacts are searched in space: bonded partners are known by id, so a bond
/// stretched beyond the skin is found from the bond list. Nor need the cells fit the largest or
/// the fastest bubble (one such bubble would set the cell, and so the candidates, of all):
/// "small" bubbles (`Reach`) find each other in the 27 cells around them; any other bubble
/// searches as many cells as its reach r_i + r_max + travel_i + travel_max + margin takes, and
/// gives its small partners their entry back. Each pair's skin is its own, so a fast bubble in
/// a pouring stream does not give every bubble of a head fifty partners. Rows list the spatial
/// partners in grid order, then bonded partners beyond the skin by id, then the other partners
/// found by non-small bubbles by index: the same for any thread count.
#[allow(clippy::too_many_arguments)]
pub fn build_within(
    out: &mut Pairs,
    grid: &Grid,
    x: &[DVec3],
    r: &[f64],
    dry: &[bool],
    id: &[u64],
    bonds: &[(u64, u64)],
    reach: &Reach,
) {
    let n = x.len();
    let (travel, margin, bond_reach) = (reach.travel, reach.margin, reach.bond_reach);
    let is_small = |i: usize| r[i] <= reach.r_cut && travel[i] <= reach.travel_cut;
    let r_max = r.iter().copied().fold(0.0, f64::max);
    let t_max = travel.iter().copied().fold(0.0, f64::max);
    // Each bubble's bonded partners by index, in compressed rows (bond order): ids map to
    // indices through a table over the ids when they are dense (they are below the next id),
    // or a sorted list otherwise.
    let id_max = id.iter().copied().max().unwrap_or(0) as usize;
    let table: Vec<u32> = if !bonds.is_empty() && id_max < 8 * n + 1024 {
        let mut t = vec![u32::MAX; id_max + 1];
        for (i, &d) in id.iter().enumerate() {
            t[d as usize] = i as u32;
        }
        t
    } else {
        Vec::new()
    };
    let mut by_id: Vec<(u64, u32)> = Vec::new();
    if !bonds.is_empty() && table.is_empty() {
        by_id = id.iter().enumerate().map(|(i, &d)| (d, i as u32)).collect();
        by_id.par_sort_unstable();
    }
    let index_of = |d: u64| -> Option<u32> {
        if !table.is_empty() {
            table.get(d as usize).copied().filter(|&k| k != u32::MAX)
        } else {
            by_id
                .binary_search_by_key(&d, |e| e.0)
                .ok()
                .map(|k| by_id[k].1)
        }
    };
    let linked: Vec<(u32, u32)> = bonds
        .par_iter()
        .filter_map(|&(a, b)| Some((index_of(a)?, index_of(b)?)))
        .collect();
    let mut adj_start = vec![0u32; n + 1];
    for &(a, b) in &linked {
        adj_start[a as usize + 1] += 1;
        adj_start[b as usize + 1] += 1;
    }
    for i in 0..n {
        adj_start[i + 1] += adj_start[i];
    }
    let mut adj = vec![0u32; adj_start[n] as usize];
    let mut fill = adj_start.clone();
    for &(a, b) in &linked {
        adj[fill[a as usize] as usize] = b;
        fill[a as usize] += 1;
        adj[fill[b as usize] as usize] = a;
        fill[b as usize] += 1;
    }
    // A pair enters if its surfaces can meet within the step (gap < skin), or if it is bonded
    // and its bond has not yet stretched to breaking (gap < bond_reach). One pass, rows in
    // chunks of bubbles (one allocation a chunk, not a bubble), concatenated in bubble order.
    const CHUNK: usize = 256;
    type Chunk = (Vec<u32>, Vec<u32>, Vec<bool>, Vec<(u32, u32, bool)>);
    let chunks: Vec<Chunk> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let (lo_i, hi_i) = (c * CHUNK, ((c + 1) * CHUNK).min(n));
            let mut ends = Vec::with_capacity(hi_i - lo_i);
            let mut js = Vec::new();
            let mut bs = Vec::new();
            let mut back = Vec::new();
            let mut cand = Candidates::default();
            let mut found = Vec::new();
            for i in lo_i..hi_i {
                let partners = &adj[adj_start[i] as usize..adj_start[i + 1] as usize];
                let small = is_small(i);
                let mut visit = |j: usize| {
                    if j == i || (small && !is_small(j)) {
                        return;
                    }
                    let d = x[i] - x[j];
                    let touch = r[i] + r[j];
                    let skin = travel[i] + travel[j] + margin;
                    // Beyond reach without the square root (most candidates).
                    if d.length_squared() >= (touch + skin) * (touch + skin) {
                        return;
                    }
                    let gap = d.length() - touch;
                    if gap >= skin {
                        return;
                    }
                    let bonded = dry[i] && dry[j] && (gap <= 0.0 || partners.contains(&(j as u32)));
                    js.push(j as u32);
                    bs.push(bonded);
                    if !small && is_small(j) {
                        back.push((j as u32, i as u32, bonded));
                    }
                };
                if small {
                    // A small bubble's partners are small (the others come back from their
                    // own search): none is further than r_i + travel_i + margin + r_cut +
                    // travel_cut, so the candidates of its cell's 27 (gathered once a cell)
                    // are cut to that distance by one vectorised test, then judged exactly,
                    // in the same order as a visit of every candidate.
                    let far = r[i] + travel[i] + margin + reach.r_cut + reach.travel_cut;
                    cand.gather(grid, x[i], x);
                    found.clear();
                    cand.collect(x[i], far * (1.0 + 1e-12), i, &mut found, None);
                    for &j in &found {
                        visit(j as usize);
                    }
                } else {
                    let far = r[i] + r_max + travel[i] + t_max + margin;
                    grid.for_each_candidate_within(x[i], far, &mut visit);
                }
                // Bonds stretched beyond the skin (each side adds its own: the same test).
                if dry[i] {
                    for &j in partners {
                        let j = j as usize;
                        if !dry[j] {
                            continue;
                        }
                        let gap = (x[i] - x[j]).length() - (r[i] + r[j]);
                        let skin = travel[i] + travel[j] + margin;
                        if gap >= skin && gap < bond_reach {
                            js.push(j as u32);
                            bs.push(true);
                        }
                    }
                }
                ends.push(js.len() as u32);
            }
            (ends, js, bs, back)
        })
        .collect();
    out.start.clear();
    out.start.reserve(n + 1);
    out.start.push(0);
    out.j.clear();
    out.row.clear();
    out.bonded.clear();
    let mut back: Vec<(u32, u32, bool)> = chunks.iter().flat_map(|c| c.3.iter().copied()).collect();
    back.par_sort_unstable_by_key(|e| (e.0, e.1));
    let mut extra = back.iter().peekable();
    let mut i = 0u32;
    for (ends, js, bs, _) in &chunks {
        let mut from = 0usize;
        for &e in ends {
            let e = e as usize;
            out.j.extend_from_slice(&js[from..e]);
            out.bonded.extend_from_slice(&bs[from..e]);
            while let Some(&&(row, big, bonded)) = extra.peek() {
                if row != i {
                    break;
                }
                out.j.push(big);
                out.bonded.push(bonded);
                extra.next();
            }
            let len = out.j.len() as u32;
            out.row.extend(std::iter::repeat_n(
                i,
                (len - out.start[i as usize]) as usize,
            ));
            out.start.push(len);
            from = e;
            i += 1;
        }
    }
}

/// The bonds that hold after a step: bonded entries whose bubbles are both still dry.
pub fn surviving_bonds(p: &Pairs, id: &[u64], dry: &[bool]) -> Vec<(u64, u64)> {
    // Each bond is in both rows; the row of the lower id gives it (no duplicates to remove).
    let mut out: Vec<(u64, u64)> = (0..p.j.len())
        .into_par_iter()
        .filter_map(|k| {
            let (i, j) = (p.row[k] as usize, p.j[k] as usize);
            (p.bonded[k] && id[i] < id[j] && dry[i] && dry[j]).then(|| (id[i], id[j]))
        })
        .collect();
    out.par_sort_unstable();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::uniform;

    /// A pair's ids in the bond list's order.
    fn key(a: u64, b: u64) -> (u64, u64) {
        (a.min(b), a.max(b))
    }

    /// `n` bubbles at random in a cube of `side` (stream `seed`): 3 % large, of radius
    /// `large(u)` for a uniform u, the rest 0.4-1 mm.
    fn scatter(
        seed: u64,
        n: usize,
        side: f64,
        large: impl Fn(f64) -> f64,
    ) -> (Vec<DVec3>, Vec<f64>) {
        (0..n as u64)
            .map(|i| {
                let x = DVec3::new(
                    uniform(seed, 1, i, 0, 0),
                    uniform(seed, 1, i, 1, 0),
                    uniform(seed, 1, i, 2, 0),
                ) * side;
                let u = uniform(seed, 3, i, 0, 0);
                let r = if uniform(seed, 2, i, 0, 0) < 0.03 {
                    large(u)
                } else {
                    0.4e-3 + 0.6e-3 * u
                };
                (x, r)
            })
            .unzip()
    }

    /// The rows equal a brute-force search over all pairs, with a few bubbles far larger than
    /// the grid's cells are made for (they search further and give their small partners their
    /// entry), and bonds both kept and new: every pair within reach in both rows, with the
    /// same flag, and nothing else.
    #[test]
    fn rows_match_a_search_of_all_pairs_with_large_bubbles_beyond_the_cell() {
        let n = 1500;
        // 3 % large bubbles (2-4 mm).
        let (x, r) = scatter(7, n, 0.03, |u| 2e-3 + 2e-3 * u);
        let dry: Vec<bool> = (0..n).map(|i| i % 3 != 0).collect();
        let id: Vec<u64> = (0..n as u64).map(|i| 1000 + 7 * i).collect();
        let (skin, bond_reach) = (0.2e-3f64, 0.5e-3f64);
        // Old bonds: some pairs just apart (within bond_reach) that stay bonded.
        let mut bonds = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let gap = (x[i] - x[j]).length() - r[i] - r[j];
                if gap > 0.0 && gap < bond_reach && (i + j) % 2 == 0 {
                    bonds.push(key(id[i], id[j]));
                }
            }
        }
        bonds.sort_unstable();
        let far = skin.max(bond_reach);
        let cell = 2.0 * 1e-3 + skin; // fits the small bubbles and the skin only
        let mut grid = Grid::new(DVec3::splat(-0.001), DVec3::splat(0.031), cell).unwrap();
        grid.build(&x);
        let mut p = Pairs::default();
        build(&mut p, &grid, &x, &r, &dry, &id, &bonds, skin, bond_reach);
        let mut got: Vec<(usize, usize, bool)> = (0..p.j.len())
            .map(|k| (p.row[k] as usize, p.j[k] as usize, p.bonded[k]))
            .collect();
        got.sort_unstable();
        let mut want = Vec::new();
        for i in 0..n {
            for j in 0..n {
                if i == j {
                    continue;
                }
                let gap = (x[i] - x[j]).length() - r[i] - r[j];
                if gap >= far {
                    continue;
                }
                let bonded = dry[i]
                    && dry[j]
                    && (gap <= 0.0
                        || (gap < bond_reach && bonds.binary_search(&key(id[i], id[j])).is_ok()));
                if gap < skin || bonded {
                    want.push((i, j, bonded));
                }
            }
        }
        let large_pairs = want
            .iter()
            .filter(|e| r[e.0] > 1e-3 || r[e.1] > 1e-3)
            .count();
        assert!(
            large_pairs > 50,
            "the test needs pairs with large bubbles: {large_pairs}"
        );
        assert!(want.iter().any(|e| e.2), "and bonds");
        assert_eq!(got.len(), want.len());
        assert_eq!(got, want);
        for i in 0..n {
            assert_eq!(p.range(i).len(), want.iter().filter(|e| e.0 == i).count());
            assert!(p.range(i).all(|k| p.row[k] as usize == i));
        }
        // Sparse ids (the sorted-list path of the id lookup) give the same rows.
        let id2: Vec<u64> = id.iter().map(|&d| d * 1_000_003).collect();
        let mut bonds2: Vec<(u64, u64)> = bonds
            .iter()
            .map(|&(a, b)| (a * 1_000_003, b * 1_000_003))
            .collect();
        bonds2.sort_unstable();
        let mut p2 = Pairs::default();
        build(
            &mut p2, &grid, &x, &r, &dry, &id2, &bonds2, skin, bond_reach,
        );
        assert_eq!((&p2.start, &p2.j, &p2.bonded), (&p.start, &p.j, &p.bonded));
    }

    /// Per-pair skins: a few fast bubbles (beyond the cells' travel) and large ones; the rows
    /// equal a search of all pairs with skin_ij = travel_i + travel_j + margin.
    #[test]
    fn rows_match_a_search_of_all_pairs_with_fast_bubbles() {
        let n = 1200;
        let (x, r) = scatter(9, n, 0.025, |_| 2.5e-3);
        // 4 % fast bubbles.
        let travel: Vec<f64> = (0..n as u64)
            .map(|i| {
                if uniform(9, 4, i, 0, 0) < 0.04 {
                    2e-3
                } else {
                    0.1e-3 * uniform(9, 5, i, 0, 0)
                }
            })
            .collect();
        let dry = vec![false; n];
        let id: Vec<u64> = (0..n as u64).collect();
        let (margin, r_cut, travel_cut) = (0.05e-3, 1e-3, 0.1e-3);
        let cell = 2.0 * r_cut + 2.0 * travel_cut + margin;
        let mut grid = Grid::new(DVec3::splat(-0.001), DVec3::splat(0.026), cell).unwrap();
        grid.build(&x);
        let reach = Reach {
            travel: &travel,
            margin,
            bond_reach: 0.0,
            r_cut,
            travel_cut,
        };
        let mut p = Pairs::default();
        build_within(&mut p, &grid, &x, &r, &dry, &id, &[], &reach);
        let mut got: Vec<(usize, usize)> = (0..p.j.len())
            .map(|k| (p.row[k] as usize, p.j[k] as usize))
            .collect();
        got.sort_unstable();
        let mut want = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let gap = (x[i] - x[j]).length() - r[i] - r[j];
                if i != j && gap < travel[i] + travel[j] + margin {
                    want.push((i, j));
                }
            }
        }
        let fast_pairs = want
            .iter()
            .filter(|e| travel[e.0] > travel_cut || travel[e.1] > travel_cut)
            .count();
        assert!(
            fast_pairs > 30,
            "the test needs pairs with fast bubbles: {fast_pairs}"
        );
        assert_eq!(got, want);
    }
}
