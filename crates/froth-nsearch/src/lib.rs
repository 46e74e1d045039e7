//! Neighbour search for particle sets of one interaction radius.
//!
//! A uniform grid whose cells are one search radius wide covers a fixed box. Cells are ranked in
//! Z-order (Morton order of their integer coordinates) once, when the grid is made; each rebuild
//! is then a counting sort of the particles by the rank of their cell. The same ranks give the
//! permutation that re-sorts a particle store so that particles close in space are close in
//! memory, which is what makes the neighbour loops cache friendly.
//!
//! Design choices (see `docs/design/neighbour-search.md`):
//! - no hash maps and no per-cell vectors: `slot` (one `u32` per cell), the occupied cells'
//!   ranks and starts, and `order` (one `u32` per particle) are all the grid holds; a rebuild
//!   costs O(N log N) in the particles and nothing in the empty cells, so a large domain with
//!   little liquid in it (a pour into a glass) pays only for its particles;
//! - particles outside the box are clamped into the border cells, so a query never misses them
//!   (the distance test decides), and the engine removes particles that leave its domain anyway;
//! - neighbour lists are compressed rows (CSR) filled in parallel, each query particle writing
//!   only its own row, in a fixed cell and particle order: the result does not depend on the
//!   number of threads.
//! - `naive_neighbors` is the O(N^2) oracle the tests compare against.

use glam::DVec3;
use rayon::prelude::*;

/// Error raised when a grid cannot be made for the requested box and radius.
#[derive(Debug, Clone, PartialEq)]
pub struct GridError(pub String);

impl std::fmt::Display for GridError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for GridError {}

/// `Grid::slot` of a cell without particles.
const EMPTY: u32 = u32::MAX;

/// Largest number of cells a grid may have (1 GiB of `u32` would be 256 M; we stop well before).
pub const MAX_CELLS: usize = 64 << 20;

/// Spreads the lower 21 bits of `v` so that there are two zero bits between any two of them.
#[inline]
fn spread_bits(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Morton (Z-order) code of integer cell coordinates.
#[inline]
pub fn morton3(ix: u32, iy: u32, iz: u32) -> u64 {
    spread_bits(ix as u64) | (spread_bits(iy as u64) << 1) | (spread_bits(iz as u64) << 2)
}

/// Cells per axis of a grid of `cell_size` over [lo, hi] (the same count `Grid::new` makes),
/// and whether a grid may have that many: at most `MAX_CELLS` in all and 2^21 per axis (the
/// Morton code's reach). Callers check a scene with it before making anything.
pub fn grid_dims(lo: DVec3, hi: DVec3, cell_size: f64) -> ([usize; 3], bool) {
    let ext = hi - lo;
    // `as` saturates, so an absurd box gives usize::MAX, never a wrapped count.
    let dims = ext
        .to_array()
        .map(|e| ((e / cell_size).floor() as usize).saturating_add(1).max(1));
    let n = dims[0]
        .checked_mul(dims[1])
        .and_then(|v| v.checked_mul(dims[2]));
    let fits = matches!(n, Some(n) if n <= MAX_CELLS) && dims.iter().all(|&d| d <= 1 << 21);
    (dims, fits)
}

/// A uniform grid over a box, cells ranked in Z-order.
#[derive(Clone, Debug)]
pub struct Grid {
    origin: DVec3,
    cell_size: f64,
    inv_cell_size: f64,
    dims: [usize; 3],
    /// Z-order rank of each cell, indexed by the linear index `ix + nx * (iy + ny * iz)`.
    rank_of_cell: Vec<u32>,
    /// For each cell rank, its index in `occupied`, or `EMPTY` (reset cell by cell at each
    /// build, only where the last build had particles).
    slot: Vec<u32>,
    /// Ranks of the cells the last build found particles in, ascending.
    occupied: Vec<u32>,
    /// For occupied cell `k`, its particles are `order[occupied_start[k]..occupied_start[k + 1]]`.
    occupied_start: Vec<u32>,
    /// Particle indices sorted by cell rank (equal ranks keep their index order).
    order: Vec<u32>,
    /// Scratch of `build`: (rank << 32 | index) of every particle.
    keys: Vec<u64>,
}

impl Grid {
    /// Makes a grid covering `[lo, hi]` with cells of `cell_size` (the search radius).
    pub fn new(lo: DVec3, hi: DVec3, cell_size: f64) -> Result<Self, GridError> {
        if !(cell_size.is_finite() && cell_size > 0.0) {
            return Err(GridError(format!(
                "grid cell size must be positive, got {cell_size}"
            )));
        }
        let ext = hi - lo;
        if !(ext.x >= 0.0 && ext.y >= 0.0 && ext.z >= 0.0) || !ext.is_finite() {
            return Err(GridError(format!(
                "grid box is empty or not finite: {lo} .. {hi}"
            )));
        }
        let (dims, fits) = grid_dims(lo, hi, cell_size);
        let n_cells = dims[0]
            .checked_mul(dims[1])
            .and_then(|v| v.checked_mul(dims[2]))
            .unwrap_or(usize::MAX);
        if !fits {
            return Err(GridError(format!(
                "the domain {} x {} x {} m needs {} x {} x {} = {} grid cells of {} m, \
                 more than the {} allowed: make the domain smaller or the particles larger",
                ext.x, ext.y, ext.z, dims[0], dims[1], dims[2], n_cells, cell_size, MAX_CELLS
            )));
        }
        // Rank the cells by Morton code once.
        let mut codes: Vec<(u64, u32)> = Vec::with_capacity(n_cells);
        for iz in 0..dims[2] {
            for iy in 0..dims[1] {
                for ix in 0..dims[0] {
                    let lin = ix + dims[0] * (iy + dims[1] * iz);
                    codes.push((morton3(ix as u32, iy as u32, iz as u32), lin as u32));
                }
            }
        }
        codes.par_sort_unstable();
        let mut rank_of_cell = vec![0u32; n_cells];
        for (rank, &(_, lin)) in codes.iter().enumerate() {
            rank_of_cell[lin as usize] = rank as u32;
        }
        Ok(Grid {
            origin: lo,
            cell_size,
            inv_cell_size: 1.0 / cell_size,
            dims,
            rank_of_cell,
            slot: vec![EMPTY; n_cells],
            occupied: Vec::new(),
            occupied_start: vec![0],
            order: Vec::new(),
            keys: Vec::new(),
        })
    }

    pub fn cell_size(&self) -> f64 {
        self.cell_size
    }
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }
    pub fn n_cells(&self) -> usize {
        self.rank_of_cell.len()
    }

    /// Integer cell coordinates of a point, clamped into the grid.
    #[inline]
    pub fn cell_coords(&self, x: DVec3) -> [usize; 3] {
        let r = (x - self.origin) * self.inv_cell_size;
        let c = |v: f64, n: usize| -> usize {
            if v.is_nan() || v <= 0.0 {
                0
            } else {
                (v as usize).min(n - 1)
            }
        };
        [
            c(r.x, self.dims[0]),
            c(r.y, self.dims[1]),
            c(r.z, self.dims[2]),
        ]
    }

    #[inline]
    fn rank(&self, c: [usize; 3]) -> u32 {
        self.rank_of_cell[c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])]
    }

    /// Sorts the particles into the cells by cell rank, equal ranks in index order. The keys
    /// (rank << 32 | index) are unique, so the parallel sort's result is fixed; a store sorted
    /// at the last build is nearly sorted, which the sort takes in close to one pass. Only the
    /// cells that hold particles are touched (a counting sort over every cell of a glass's
    /// domain cost more than the particles themselves).
    pub fn build(&mut self, positions: &[DVec3]) {
        let n = positions.len();
        assert!(
            n < u32::MAX as usize,
            "too many particles for the grid's u32 indices"
        );
        let mut keys = std::mem::take(&mut self.keys);
        positions
            .par_iter()
            .enumerate()
            .map(|(i, &x)| ((self.rank(self.cell_coords(x)) as u64) << 32) | i as u64)
            .collect_into_vec(&mut keys);
        self.keys = keys;
        self.keys.par_sort_unstable();
        for &r in &self.occupied {
            self.slot[r as usize] = EMPTY;
        }
        self.occupied.clear();
        self.occupied_start.clear();
        self.order.resize(n, 0);
        for (k, &key) in self.keys.iter().enumerate() {
            let r = (key >> 32) as u32;
            self.order[k] = key as u32;
            if self.occupied.last() != Some(&r) {
                self.slot[r as usize] = self.occupied.len() as u32;
                self.occupied.push(r);
                self.occupied_start.push(k as u32);
            }
        }
        self.occupied_start.push(n as u32);
    }

    /// The permutation that lists particles in Z-order of their cells, from the last `build`:
    /// `perm[new_index] = old_index`. Apply it to every particle column, then `build` again (or
    /// call `assume_sorted`).
    pub fn sorted_permutation(&self) -> &[u32] {
        &self.order
    }

    /// After the particle columns were permuted by `sorted_permutation`, the order is the identity.
    pub fn assume_sorted(&mut self) {
        for (k, o) in self.order.iter_mut().enumerate() {
            *o = k as u32;
        }
    }

    /// Calls `f(j)` for every particle `j` of the last build that lies in the 27 cells around `x`.
    /// Candidates only: the caller tests the distance. Cells are visited in a fixed order.
    #[inline]
    pub fn for_each_candidate(&self, x: DVec3, f: impl FnMut(usize)) {
        self.for_each_in_cells(x, 1, f);
    }

    /// Like `for_each_candidate`, for a reach that may exceed the cell size: every particle in
    /// the cells within `reach` of `x`'s cell, in a fixed order.
    #[inline]
    pub fn for_each_candidate_within(&self, x: DVec3, reach: f64, f: impl FnMut(usize)) {
        let k = ((reach * self.inv_cell_size).ceil() as usize).max(1);
        self.for_each_in_cells(x, k, f);
    }

    /// The particles of each occupied cell up to `k` cells from `x`'s cell along each axis, as
    /// slices of `order`, in `for_each_in_cells`'s order.
    #[inline]
    fn for_each_cell_slice(&self, x: DVec3, k: usize, mut f: impl FnMut(&[u32])) {
        let c = self.cell_coords(x);
        let lo = |v: usize| v.saturating_sub(k);
        let hi = |v: usize, n: usize| (v + k).min(n - 1);
        for iz in lo(c[2])..=hi(c[2], self.dims[2]) {
            for iy in lo(c[1])..=hi(c[1], self.dims[1]) {
                let row = self.dims[0] * (iy + self.dims[1] * iz);
                for ix in lo(c[0])..=hi(c[0], self.dims[0]) {
                    let slot = self.slot[self.rank_of_cell[row + ix] as usize];
                    if slot == EMPTY {
                        continue;
                    }
                    let (a, b) = (
                        self.occupied_start[slot as usize] as usize,
                        self.occupied_start[slot as usize + 1] as usize,
                    );
                    f(&self.order[a..b]);
                }
            }
        }
    }

    /// Every particle in the cells up to `k` cells from `x`'s cell along each axis.
    #[inline]
    fn for_each_in_cells(&self, x: DVec3, k: usize, mut f: impl FnMut(usize)) {
        self.for_each_cell_slice(x, k, |cell| cell.iter().for_each(|&j| f(j as usize)));
    }
}

/// Whether this processor has AVX2 (asked once), unless `FROTH_NO_AVX2` is set (to compare the
/// versions, which give the same results). The engine's one detection: the liquid's passes
/// ask it too.
#[cfg(target_arch = "x86_64")]
pub fn has_avx2() -> bool {
    static HAS: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *HAS.get_or_init(|| {
        std::env::var_os("FROTH_NO_AVX2").is_none() && is_x86_feature_detected!("avx2")
    })
}

/// The particles of the 27 cells around one cell, gathered into flat coordinate columns: the
/// candidates of every query in that cell. Consecutive queries of a Z-sorted store mostly share
/// their cell, so the gather (cell lookups, index indirection, scattered position loads) is done
/// once a cell rather than once a query, and each query's distance test runs over contiguous
/// columns that the compiler vectorises.
/// Public so that other searches over a grid (the bubbles' pairs) share it.
#[derive(Default)]
pub struct Candidates {
    /// Cell coordinates the columns were gathered for (None: nothing gathered yet).
    cell: Option<[usize; 3]>,
    j: Vec<u32>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
}

impl Candidates {
    /// Makes the columns hold the candidates of `x`'s cell (a no-op if they already do).
    pub fn gather(&mut self, grid: &Grid, x: DVec3, positions: &[DVec3]) {
        let c = grid.cell_coords(x);
        if self.cell == Some(c) {
            return;
        }
        self.cell = Some(c);
        // Each cell's particles are a slice of the grid's order: copied whole, then the
        // positions read into columns sized once (a push a value cost a capacity check each).
        self.j.clear();
        grid.for_each_cell_slice(x, 1, |s| self.j.extend_from_slice(s));
        let n = self.j.len();
        self.x.resize(n, 0.0);
        self.y.resize(n, 0.0);
        self.z.resize(n, 0.0);
        for (k, &j) in self.j.iter().enumerate() {
            let p = positions[j as usize];
            self.x[k] = p.x;
            self.y[k] = p.y;
            self.z[k] = p.z;
        }
    }

    /// Appends to `out` every candidate `j != skip` within `radius` of `x`, in candidate order
    /// (the cells' order of `Grid::for_each_candidate`). With `offsets`, also fills it with
    /// x - x_j of the neighbours this call appends, in their order (the same subtraction the
    /// distance test made, so a caller's pair terms need not load the positions again).
    ///
    /// The test runs over the columns in blocks of 64 candidates, each making a bit mask; the
    /// kept candidates are then read off the mask's set bits. About one candidate in six is a
    /// neighbour, in no pattern a branch predictor can learn: a branch on each test spent most
    /// of the search in mispredictions, and a branch-free compaction that wrote every candidate
    /// and advanced over the kept ones still cost a store and an update per candidate.
    pub fn collect(
        &self,
        x: DVec3,
        radius: f64,
        skip: usize,
        out: &mut Vec<u32>,
        offsets: Option<&mut Vec<DVec3>>,
    ) {
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the processor has AVX2.
            return unsafe { self.collect_avx2(x, radius, skip, out, offsets) };
        }
        self.collect_any(x, radius, skip, out, offsets)
    }

    /// `collect` compiled for AVX2: four distance tests a lane group. The same IEEE operations
    /// (no fused multiply-add), so the same lists.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn collect_avx2(
        &self,
        x: DVec3,
        radius: f64,
        skip: usize,
        out: &mut Vec<u32>,
        offsets: Option<&mut Vec<DVec3>>,
    ) {
        self.collect_any(x, radius, skip, out, offsets)
    }

    #[inline(always)]
    fn collect_any(
        &self,
        x: DVec3,
        radius: f64,
        skip: usize,
        out: &mut Vec<u32>,
        mut offsets: Option<&mut Vec<DVec3>>,
    ) {
        let r2 = radius * radius;
        let n = self.j.len();
        if let Some(d) = offsets.as_mut() {
            d.clear();
        }
        let (cx, cy, cz) = (&self.x[..n], &self.y[..n], &self.z[..n]);
        for blk in (0..n).step_by(64) {
            let end = (blk + 64).min(n);
            let mut mask = 0u64;
            for (b, ((&px, &py), &pz)) in cx[blk..end]
                .iter()
                .zip(&cy[blk..end])
                .zip(&cz[blk..end])
                .enumerate()
            {
                let (dx, dy, dz) = (x.x - px, x.y - py, x.z - pz);
                mask |= ((dx * dx + dy * dy + dz * dz < r2) as u64) << b;
            }
            while mask != 0 {
                let k = blk + mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let j = self.j[k];
                if j as usize == skip {
                    continue;
                }
                out.push(j);
                if let Some(d) = offsets.as_mut() {
                    d.push(DVec3::new(x.x - cx[k], x.y - cy[k], x.z - cz[k]));
                }
            }
        }
    }
}

/// Splits `data` into consecutive rows of the given lengths, so that rows can be filled in
/// parallel, each by its own task (the lengths must sum to at most `data.len()`).
pub fn split_rows<T>(data: &mut [T], lens: impl Iterator<Item = usize>) -> Vec<&mut [T]> {
    let mut rows = Vec::with_capacity(lens.size_hint().0);
    let mut rest = data;
    for len in lens {
        let (row, tail) = std::mem::take(&mut rest).split_at_mut(len);
        rows.push(row);
        rest = tail;
    }
    rows
}

/// Neighbour lists in compressed rows: the neighbours of query `i` are
/// `index[start[i]..start[i + 1]]`.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    pub start: Vec<u32>,
    pub index: Vec<u32>,
}

impl NeighborList {
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.index[self.start[i] as usize..self.start[i + 1] as usize]
    }
    pub fn len(&self) -> usize {
        self.start.len().saturating_sub(1)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn total(&self) -> usize {
        self.index.len()
    }
    /// `data` (one value per entry, `total()` long) split into the lists' rows.
    pub fn rows_mut<'a, T>(&self, data: &'a mut [T]) -> Vec<&'a mut [T]> {
        split_rows(
            data,
            (0..self.len()).map(|i| (self.start[i + 1] - self.start[i]) as usize),
        )
    }

    /// Fills the lists of `queries` against the set in `grid` (built from `set_positions`).
    /// With `same_set`, a query does not list itself. Deterministic for any thread count.
    pub fn build(
        &mut self,
        queries: &[DVec3],
        grid: &Grid,
        set_positions: &[DVec3],
        radius: f64,
        same_set: bool,
    ) {
        self.build_impl(
            queries,
            grid,
            set_positions,
            radius,
            same_set,
            None::<&mut RowData<'_, f32, (), NoRow>>,
        );
    }

    /// `build`, and in the same traversal, while each row's candidates are in cache, `row(i,
    /// nb, d, out)` for every query i: `nb` its neighbours, `d` the offsets x_i - x_j in the
    /// same order, `out` its row of `pair_data` (one value a neighbour, which `row` fills). Its
    /// return value goes to `per_query[i]`. Fusing the per-pair work a caller needs anyway
    /// (kernel values and gradients) into the search saves a second pass that would load
    /// every neighbour's position again.
    #[allow(clippy::too_many_arguments)]
    pub fn build_with<T, Q, F>(
        &mut self,
        queries: &[DVec3],
        grid: &Grid,
        set_positions: &[DVec3],
        radius: f64,
        same_set: bool,
        pair_data: &mut Vec<T>,
        per_query: &mut Vec<Q>,
        row: F,
    ) where
        T: Send + Sync + Copy + Default,
        Q: Send + Sync + Copy + Default,
        F: Fn(usize, &[u32], &[DVec3], &mut [T]) -> Q + Sync,
    {
        let mut data = RowData {
            pair_data,
            per_query,
            row,
        };
        self.build_impl(
            queries,
            grid,
            set_positions,
            radius,
            same_set,
            Some(&mut data),
        );
    }

    fn build_impl<T, Q, F>(
        &mut self,
        queries: &[DVec3],
        grid: &Grid,
        set_positions: &[DVec3],
        radius: f64,
        same_set: bool,
        mut data: Option<&mut RowData<'_, T, Q, F>>,
    ) where
        T: Send + Sync + Copy + Default,
        Q: Send + Sync + Copy + Default,
        F: Fn(usize, &[u32], &[DVec3], &mut [T]) -> Q + Sync,
    {
        assert!(
            radius <= grid.cell_size() * (1.0 + 1e-12),
            "search radius exceeds the cell size"
        );
        let n = queries.len();
        let row = data.as_ref().map(|d| &d.row);
        // One traversal: chunks of queries fill their own buffers in parallel (one allocation
        // a chunk), which are then copied into place in parallel. (Counting first and filling
        // after took two traversals of the cells.)
        const CHUNK: usize = 512;
        let parts: Vec<Part<T, Q>> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let range = c * CHUNK..((c + 1) * CHUNK).min(n);
                let mut part = Part {
                    ends: Vec::with_capacity(range.len()),
                    ..Default::default()
                };
                let mut near = Candidates::default();
                let mut d = Vec::new();
                for i in range {
                    let skip = if same_set { i } else { usize::MAX };
                    near.gather(grid, queries[i], set_positions);
                    let a = part.idx.len();
                    match row {
                        None => near.collect(queries[i], radius, skip, &mut part.idx, None),
                        Some(f) => {
                            near.collect(queries[i], radius, skip, &mut part.idx, Some(&mut d));
                            let b = part.idx.len();
                            part.pair.resize(b, T::default());
                            let q = f(i, &part.idx[a..b], &d, &mut part.pair[a..b]);
                            part.query.push(q);
                        }
                    }
                    part.ends.push(part.idx.len() as u32);
                }
                part
            })
            .collect();
        self.start.clear();
        self.start.reserve(n + 1);
        self.start.push(0);
        let mut base = 0u32;
        for part in &parts {
            self.start.extend(part.ends.iter().map(|e| base + e));
            base += part.idx.len() as u32;
        }
        self.index.resize(base as usize, 0);
        split_rows(&mut self.index, parts.iter().map(|p| p.idx.len()))
            .into_par_iter()
            .zip(parts.par_iter())
            .for_each(|(slot, p)| slot.copy_from_slice(&p.idx));
        if let Some(data) = data.as_mut() {
            data.pair_data.resize(base as usize, T::default());
            split_rows(data.pair_data, parts.iter().map(|p| p.pair.len()))
                .into_par_iter()
                .zip(parts.par_iter())
                .for_each(|(slot, p)| slot.copy_from_slice(&p.pair));
            data.per_query.resize(n, Q::default());
            data.per_query
                .par_chunks_mut(CHUNK)
                .zip(parts.par_iter())
                .for_each(|(slot, p)| slot.copy_from_slice(&p.query));
        }
    }
}

/// What `build_with` fills besides the lists.
struct RowData<'a, T, Q, F> {
    pair_data: &'a mut Vec<T>,
    per_query: &'a mut Vec<Q>,
    row: F,
}

/// The row callback of a plain `build` (never called).
type NoRow = fn(usize, &[u32], &[DVec3], &mut [f32]);

/// One chunk's rows, made in parallel and copied into place after.
#[derive(Default)]
struct Part<T, Q> {
    ends: Vec<u32>,
    idx: Vec<u32>,
    pair: Vec<T>,
    query: Vec<Q>,
}

/// O(N^2) oracle: the sorted neighbour indices of each query.
pub fn naive_neighbors(
    queries: &[DVec3],
    set_positions: &[DVec3],
    radius: f64,
    same_set: bool,
) -> Vec<Vec<u32>> {
    let r2 = radius * radius;
    queries
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            set_positions
                .iter()
                .enumerate()
                .filter(|&(j, &y)| !(same_set && i == j) && (x - y).length_squared() < r2)
                .map(|(j, _)| j as u32)
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Small deterministic generator so the tests need no dependency.
    fn lcg_points(n: usize, seed: u64, lo: DVec3, hi: DVec3) -> Vec<DVec3> {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| lo + (hi - lo) * DVec3::new(next(), next(), next()))
            .collect()
    }

    #[test]
    fn morton_interleaves_bits() {
        assert_eq!(morton3(1, 0, 0), 1);
        assert_eq!(morton3(0, 1, 0), 2);
        assert_eq!(morton3(0, 0, 1), 4);
        assert_eq!(morton3(3, 3, 3), 63);
        assert_eq!(morton3(2, 0, 0), 8);
    }

    #[test]
    fn grid_matches_naive_oracle() {
        let lo = DVec3::ZERO;
        let hi = DVec3::new(1.0, 0.7, 0.4);
        let pts = lcg_points(3000, 7, lo, hi);
        // Some points outside the box: they must still be found (clamped into border cells).
        let mut pts2 = pts.clone();
        pts2.push(DVec3::new(-0.02, 0.3, 0.2));
        pts2.push(DVec3::new(1.03, 0.69, 0.41));
        let radius = 0.08;
        let mut grid = Grid::new(lo, hi, radius).unwrap();
        grid.build(&pts2);
        let mut nl = NeighborList::default();
        nl.build(&pts2, &grid, &pts2, radius, true);
        let oracle = naive_neighbors(&pts2, &pts2, radius, true);
        let mut total = 0;
        for i in 0..pts2.len() {
            let mut got: Vec<u32> = nl.of(i).to_vec();
            got.sort();
            assert_eq!(got, oracle[i], "particle {i}");
            total += got.len();
        }
        assert!(
            total > 3000 * 5,
            "test should exercise many pairs, got {total}"
        );
    }

    /// `build_with` makes the same lists as `build`, hands each row its exact offsets, and puts
    /// the row's pair data and per-query value in place, for any thread count.
    #[test]
    fn build_with_fills_rows_in_place() {
        let (lo, hi) = (DVec3::ZERO, DVec3::new(1.0, 0.7, 0.4));
        let pts = lcg_points(3000, 11, lo, hi);
        let radius = 0.08;
        let mut grid = Grid::new(lo, hi, radius).unwrap();
        grid.build(&pts);
        let mut plain = NeighborList::default();
        plain.build(&pts, &grid, &pts, radius, true);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let (mut nl, mut data, mut per) = (NeighborList::default(), vec![], vec![]);
                nl.build_with(
                    &pts,
                    &grid,
                    &pts,
                    radius,
                    true,
                    &mut data,
                    &mut per,
                    |i, nb: &[u32], d: &[DVec3], row: &mut [f32]| {
                        assert_eq!(
                            (nb.len(), d.len(), row.len()),
                            (nb.len(), nb.len(), nb.len())
                        );
                        for ((&j, &dij), slot) in nb.iter().zip(d).zip(row.iter_mut()) {
                            assert_eq!(dij, pts[i] - pts[j as usize]);
                            *slot = (i * 10_000 + j as usize) as f32;
                        }
                        (i as u32, nb.len() as u32)
                    },
                );
                (nl, data, per)
            })
        };
        let (nl, data, per) = run(1);
        assert_eq!((&nl.start, &nl.index), (&plain.start, &plain.index));
        assert_eq!(data.len(), nl.total());
        for i in 0..pts.len() {
            assert_eq!(per[i], (i as u32, nl.of(i).len() as u32));
            let (a, b) = (nl.start[i] as usize, nl.start[i + 1] as usize);
            for (k, &j) in (a..b).zip(nl.of(i)) {
                assert_eq!(data[k], (i * 10_000 + j as usize) as f32);
            }
        }
        let (nl4, data4, per4) = run(4);
        assert_eq!(
            (&nl4.start, &nl4.index, &data4, &per4),
            (&nl.start, &nl.index, &data, &per)
        );
    }

    #[test]
    fn cross_set_lists_match_oracle() {
        let lo = DVec3::splat(-0.5);
        let hi = DVec3::splat(0.5);
        let a = lcg_points(800, 1, lo, hi);
        let b = lcg_points(1200, 2, lo, hi);
        let radius = 0.1;
        let mut grid = Grid::new(lo, hi, radius).unwrap();
        grid.build(&b);
        let mut nl = NeighborList::default();
        nl.build(&a, &grid, &b, radius, false);
        let oracle = naive_neighbors(&a, &b, radius, false);
        for i in 0..a.len() {
            let mut got = nl.of(i).to_vec();
            got.sort();
            assert_eq!(got, oracle[i]);
        }
    }

    #[test]
    fn permutation_sorts_by_z_order_and_keeps_neighbours() {
        let lo = DVec3::ZERO;
        let hi = DVec3::ONE;
        let pts = lcg_points(2000, 3, lo, hi);
        let mut grid = Grid::new(lo, hi, 0.1).unwrap();
        grid.build(&pts);
        let perm = grid.sorted_permutation().to_vec();
        let mut seen = vec![false; pts.len()];
        for &p in &perm {
            assert!(!seen[p as usize]);
            seen[p as usize] = true;
        }
        let sorted: Vec<DVec3> = perm.iter().map(|&p| pts[p as usize]).collect();
        grid.assume_sorted();
        // Ranks must be non-decreasing along the new order.
        let ranks: Vec<u32> = sorted
            .iter()
            .map(|&x| grid.rank(grid.cell_coords(x)))
            .collect();
        assert!(ranks.windows(2).all(|w| w[0] <= w[1]));
        let mut nl = NeighborList::default();
        nl.build(&sorted, &grid, &sorted, 0.1, true);
        let oracle = naive_neighbors(&sorted, &sorted, 0.1, true);
        for i in 0..sorted.len() {
            let mut got = nl.of(i).to_vec();
            got.sort();
            assert_eq!(got, oracle[i]);
        }
    }

    #[test]
    fn lists_do_not_depend_on_thread_count() {
        let pts = lcg_points(5000, 9, DVec3::ZERO, DVec3::ONE);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut grid = Grid::new(DVec3::ZERO, DVec3::ONE, 0.06).unwrap();
                grid.build(&pts);
                let mut nl = NeighborList::default();
                nl.build(&pts, &grid, &pts, 0.06, true);
                nl
            })
        };
        let a = run(1);
        let b = run(2);
        assert_eq!(a.start, b.start);
        assert_eq!(a.index, b.index);
    }

    #[test]
    fn oversized_domain_is_a_clear_error() {
        let e = Grid::new(DVec3::ZERO, DVec3::splat(100.0), 0.001).unwrap_err();
        assert!(e.0.contains("grid cells"), "{}", e.0);
    }

    /// Regression: the message said "grid cells of 0.0000 m" for cells below 0.1 mm.
    #[test]
    fn grid_cells_of_small_size_are_named_exactly() {
        let e = Grid::new(DVec3::ZERO, DVec3::splat(1.0), 2e-5).unwrap_err();
        assert!(e.0.contains("grid cells of 0.00002 m"), "{}", e.0);
        assert!(e.0.contains("the domain 1 x 1 x 1 m"), "{}", e.0);
    }
}
