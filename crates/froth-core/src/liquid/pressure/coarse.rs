//! A coarse-grid correction for the pressure solve's conjugate gradient: a two-level
//! preconditioner that takes out the smooth mode of the pressure error, which the Jacobi
//! preconditioner alone reduces only by one particle layer an iteration.
//!
//! The solve's operator is A = dt^2 B^T B, with B the map from pressures to velocity changes
//! (`dfsph::apply`: B_kj = V0 grad W_kj for a neighbour j of k, B_kk = G_k + grad Psi_k). The
//! particles are aggregated by cubic cells three kernel supports wide (about 200 particles in a
//! full lattice), P the piecewise-constant prolongation from the aggregates to the active
//! particles, and the coarse operator is Galerkin's, A_c = P^T A P = dt^2 (B P)^T (B P):
//! built in one pass over the neighbours, because the column of B P of aggregate I at particle
//! k is u_kI = sum over the active members j of I among k's neighbours (and k itself) of B_kj,
//! and A_c[I][J] = dt^2 sum_k u_kI . u_kJ. A particle's neighbours lie within one support,
//! so they fall in at most two aggregates an axis: A_c is a 27-point stencil. Two supports wide
//! (64 particles) gave as few iterations in a column at rest but three times the coarse solve's cost.
//!
//! `dfsph::solve` builds it at the start of a constant-density solve of at least 10,000
//! particles in a liquid that moves slowly (`pressure::coarse_pays`, the scene's `coarse_courant`):
//! in a column at rest the error is
//! smooth and Jacobi takes one particle layer an iteration; in a flow the solves converge in
//! one to three iterations, and the build (about four passes over the neighbours, its eight
//! sums by cell for every particle) would cost more than it saves.
//!
//! The preconditioner is the additive two-level one, z = D^-1 r + P A_c^-1 P^T r (D the
//! Jacobi diagonal), with the coarse system solved by its own Jacobi-preconditioned conjugate
//! gradient to a relative residual of `COARSE_TOLERANCE`. An inexact coarse solve makes the
//! preconditioner vary slightly from one iteration to the next, so the outer solve takes the
//! flexible (Polak-Ribiere) form of beta.
//!
//! Everything is summed in a fixed order (the coarse matrix chunk by chunk of particles in
//! their index order, the aggregates' sums over their members in index order), so any thread
//! count gives the same bits.

use crate::liquid::pressure::packed::{self, PosScalar};
use crate::liquid::Ctx;
use crate::reduce;
use glam::DVec3;
use rayon::prelude::*;

/// The aggregates' side, in kernel supports. At least 2, so that a particle's neighbours span
/// at most two aggregates an axis (a margin of 1e-9 keeps that true under rounding).
const AGGREGATE_SUPPORTS: f64 = 3.0;

/// The coarse solve's relative residual.
const COARSE_TOLERANCE: f64 = 1e-3;

const COARSE_MAX_ITERATIONS: usize = 200;

/// From this many aggregates on, the coarse solve's products run in parallel.
const PARALLEL_AGGREGATES: usize = 4096;

/// Particles per chunk of the coarse matrix's assembly (fixed, so the sums' order is too).
const CHUNK: usize = 2048;

/// The low bits of cell coordinates (x, y, z in bits 0, 1, 2): within a 2 x 2 x 2 block they
/// tell its cells apart.
#[inline]
fn low_bits(c: [i32; 3]) -> u8 {
    ((c[0] & 1) | ((c[1] & 1) << 1) | ((c[2] & 1) << 2)) as u8
}

/// Stencil slot of a neighbour offset d in {-1, 0, 1}^3.
#[inline]
fn slot(d: [i32; 3]) -> usize {
    ((d[0] + 1) + 3 * (d[1] + 1) + 9 * (d[2] + 1)) as usize
}

/// sum over the row of k of s_kj (x_k - x_j), by the low bits q of the neighbours' cells: lane
/// q of each axis sums the active neighbours whose record's fourth lane is q (an inactive one's
/// is -1). Each lane is its own chain of additions in the row's order, so the AVX2 version (a
/// lane's term selected by a mask) and the portable one give the same bits.
#[inline]
fn parity_sums(rec: &[PosScalar], k: usize, idx: &[u32], scale: &[f32]) -> [[f64; 8]; 3] {
    assert_eq!(idx.len(), scale.len());
    #[cfg(target_arch = "x86_64")]
    if packed::has_avx2() {
        // SAFETY: the processor has AVX2; the rows have equal lengths (checked here) and every
        // record read is indexed with bounds checks.
        return unsafe { parity_sums_avx2(rec, k, idx, scale) };
    }
    parity_sums_any(rec, k, idx, scale)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn parity_sums_avx2(
    rec: &[PosScalar],
    k: usize,
    idx: &[u32],
    scale: &[f32],
) -> [[f64; 8]; 3] {
    use std::arch::x86_64::*;
    let xk = _mm256_load_pd(rec[k].0.as_ptr());
    let (lanes_lo, lanes_hi) = (
        _mm256_setr_pd(0.0, 1.0, 2.0, 3.0),
        _mm256_setr_pd(4.0, 5.0, 6.0, 7.0),
    );
    let z = _mm256_setzero_pd();
    let (mut x0, mut x1, mut y0, mut y1, mut z0, mut z1) = (z, z, z, z, z, z);
    for (&j, &s) in idx.iter().zip(scale) {
        let r = _mm256_load_pd(rec[j as usize].0.as_ptr());
        // Lane 3 of d is garbage (the codes' difference); only lanes 0-2 are used.
        let d = _mm256_mul_pd(_mm256_sub_pd(xk, r), _mm256_set1_pd(s as f64));
        let code = _mm256_permute4x64_pd(r, 0b11_11_11_11);
        let (m0, m1) = (
            _mm256_cmp_pd(code, lanes_lo, _CMP_EQ_OQ),
            _mm256_cmp_pd(code, lanes_hi, _CMP_EQ_OQ),
        );
        let dx = _mm256_permute4x64_pd(d, 0b00_00_00_00);
        let dy = _mm256_permute4x64_pd(d, 0b01_01_01_01);
        let dz = _mm256_permute4x64_pd(d, 0b10_10_10_10);
        x0 = _mm256_add_pd(x0, _mm256_and_pd(m0, dx));
        x1 = _mm256_add_pd(x1, _mm256_and_pd(m1, dx));
        y0 = _mm256_add_pd(y0, _mm256_and_pd(m0, dy));
        y1 = _mm256_add_pd(y1, _mm256_and_pd(m1, dy));
        z0 = _mm256_add_pd(z0, _mm256_and_pd(m0, dz));
        z1 = _mm256_add_pd(z1, _mm256_and_pd(m1, dz));
    }
    let mut out = [[0.0f64; 8]; 3];
    for (a, (lo, hi)) in [(x0, x1), (y0, y1), (z0, z1)].into_iter().enumerate() {
        _mm256_storeu_pd(out[a].as_mut_ptr(), lo);
        _mm256_storeu_pd(out[a].as_mut_ptr().add(4), hi);
    }
    out
}

#[inline(always)]
fn parity_sums_any(rec: &[PosScalar], k: usize, idx: &[u32], scale: &[f32]) -> [[f64; 8]; 3] {
    let xk = rec[k].0;
    let mut out = [[0.0f64; 8]; 3];
    for (&j, &s) in idx.iter().zip(scale) {
        let r = &rec[j as usize].0;
        let s = s as f64;
        let d = [(xk[0] - r[0]) * s, (xk[1] - r[1]) * s, (xk[2] - r[2]) * s];
        for q in 0..8 {
            let on = r[3] == q as f64;
            for a in 0..3 {
                // The masked lane adds +0, as the AVX2 version's does.
                out[a][q] += if on { d[a] } else { 0.0 };
            }
        }
    }
    out
}

/// The coarse level of one solve.
#[derive(Clone, Debug, Default)]
pub struct Coarse {
    /// Each particle's aggregate, and its cell.
    agg: Vec<u32>,
    cell_of: Vec<[i32; 3]>,
    /// The aggregate of each cell of the particles' box (`u32::MAX`: none).
    id_of_cell: Vec<u32>,
    fill: Vec<u32>,
    /// Each aggregate's cell coordinates, and the aggregates in ascending cell order.
    cells: Vec<[i32; 3]>,
    /// The members of aggregate I are `members[start[I]..start[I + 1]]`, in index order.
    start: Vec<u32>,
    members: Vec<u32>,
    /// Neighbouring aggregates by stencil slot (`u32::MAX`: none).
    stencil: Vec<[u32; 27]>,
    /// The coarse matrix by stencil slot, and its inverse diagonal (0 for an aggregate with no
    /// active member).
    a: Vec<[f64; 27]>,
    inv_diag: Vec<f64>,
    /// Coarse CG vectors.
    q: Vec<f64>,
    y: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    d: Vec<f64>,
    ad: Vec<f64>,
}

impl Coarse {
    /// Number of aggregates.
    pub fn len(&self) -> usize {
        self.cells.len()
    }
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }
    /// The aggregate of particle `k`.
    #[cfg(test)]
    pub fn aggregate(&self, k: usize) -> usize {
        self.agg[k] as usize
    }
    /// A_c[i][j] (zero where j is not in i's stencil).
    #[cfg(test)]
    pub fn entry(&self, i: usize, j: usize) -> f64 {
        self.stencil[i]
            .iter()
            .position(|&s| s == j as u32)
            .map_or(0.0, |s| self.a[i][s])
    }

    /// Aggregates the particles and assembles A_c for the active set `active`.
    /// `pos` holds the particles' positions in its first three lanes; its fourth is scratch.
    pub fn build(&mut self, ctx: &Ctx, pos: &mut [PosScalar], active: &[bool], dt: f64) {
        let n = ctx.x.len();
        if n == 0 {
            *self = Coarse::default();
            return;
        }
        let h = ctx.kernel.support();
        let supports = AGGREGATE_SUPPORTS;
        let inv = 1.0 / (supports * (1.0 + 1e-9) * h);
        // The cells over the particles' box, numbered x fastest; the occupied ones are the
        // aggregates, in that order.
        let (lo, hi) = ctx.x.par_iter().map(|&x| (x, x)).reduce(
            || (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |a, b| (a.0.min(b.0), a.1.max(b.1)),
        );
        let coords = |x: DVec3| -> [i32; 3] {
            // x - lo >= 0: truncation is the floor.
            let c = (x - lo) * inv;
            [c.x as i32, c.y as i32, c.z as i32]
        };
        let top = coords(hi);
        let dims = [
            top[0] as usize + 1,
            top[1] as usize + 1,
            top[2] as usize + 1,
        ];
        let lin = |c: [i32; 3]| c[0] as usize + dims[0] * (c[1] as usize + dims[1] * c[2] as usize);
        ctx.x
            .par_iter()
            .map(|&x| coords(x))
            .collect_into_vec(&mut self.cell_of);
        self.id_of_cell.clear();
        self.id_of_cell
            .resize(dims[0] * dims[1] * dims[2], u32::MAX);
        for &c in &self.cell_of {
            self.id_of_cell[lin(c)] = 0;
        }
        self.cells.clear();
        for (l, id) in self.id_of_cell.iter_mut().enumerate() {
            if *id == 0 {
                *id = self.cells.len() as u32;
                let (x, yz) = (l % dims[0], l / dims[0]);
                self.cells
                    .push([x as i32, (yz % dims[1]) as i32, (yz / dims[1]) as i32]);
            }
        }
        let m = self.cells.len();
        let id_of_cell = &self.id_of_cell;
        let cell_of = &self.cell_of;
        // Each record's fourth lane: its cell's low bits, or -1 if inactive.
        pos.par_iter_mut().enumerate().for_each(|(k, r)| {
            r.0[3] = if active[k] {
                low_bits(cell_of[k]) as f64
            } else {
                -1.0
            };
        });
        let pos: &[PosScalar] = pos;
        cell_of
            .par_iter()
            .map(|&c| id_of_cell[lin(c)])
            .collect_into_vec(&mut self.agg);
        // Members by aggregate (a counting sort, index order within each).
        self.start.clear();
        self.start.resize(m + 1, 0);
        for &a in &self.agg {
            self.start[a as usize + 1] += 1;
        }
        for i in 0..m {
            self.start[i + 1] += self.start[i];
        }
        self.members.resize(n, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..m]);
        for (i, &a) in self.agg.iter().enumerate() {
            self.members[self.fill[a as usize] as usize] = i as u32;
            self.fill[a as usize] += 1;
        }
        // Stencils.
        let cells = &self.cells;
        let inside = |c: [i32; 3]| (0..3).all(|a| c[a] >= 0 && (c[a] as usize) < dims[a]);
        (0..m)
            .into_par_iter()
            .map(|i| {
                let c = cells[i];
                let mut s = [u32::MAX; 27];
                for dz in -1..=1 {
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let o = [c[0] + dx, c[1] + dy, c[2] + dz];
                            if inside(o) {
                                s[slot([dx, dy, dz])] = id_of_cell[lin(o)];
                            }
                        }
                    }
                }
                s
            })
            .collect_into_vec(&mut self.stencil);
        // Galerkin's A_c, chunk by chunk of particles; the chunks' rows added in chunk order.
        // In cell units u = (x - lo) / side, particle k's neighbours lie within h / side < 1/S
        // of u_k (S the aggregates' side in supports, at least 2), so their cells are in the
        // 2 x 2 x 2 block from floor(u_k - 1/S): the columns
        // u_kI of B P at k are eight vectors at most, indexed by their place in that block.
        // Each chunk's rows go in a list, found through a map from aggregate to local row that
        // every thread keeps (and clears after each chunk).
        let reach = 1.0 / supports;
        let chunks: Vec<Vec<(u32, [f64; 27])>> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map_init(
                || vec![u32::MAX; m],
                |at, c| {
                    let mut local: Vec<(u32, [f64; 27])> = Vec::new();
                    for k in c * CHUNK..((c + 1) * CHUNK).min(n) {
                        let u = (ctx.x[k] - lo) * inv - reach;
                        // u > -1: the floor by truncation of u + 1.
                        let fl = |v: f64| (v + 1.0) as i32 - 1;
                        let base = [fl(u.x), fl(u.y), fl(u.z)];
                        // A cell of the block is told by its coordinates' low bits alone.
                        let bits = low_bits(base);
                        // The sums of B_kj over k's active neighbours by the low bits of
                        // their cells (`parity_sums`), then by their place in the block.
                        let (idx, scale) = ctx.row(k);
                        let mut ps = parity_sums(pos, k, idx, scale);
                        if active[k] {
                            let g = ctx.grad_all(k);
                            let q = low_bits(cell_of[k]) as usize;
                            ps[0][q] += g.x;
                            ps[1][q] += g.y;
                            ps[2][q] += g.z;
                        }
                        let mut u8s = [DVec3::ZERO; 8];
                        let mut used = 0u8;
                        for l in 0..8 {
                            let q = l ^ bits as usize;
                            u8s[l] = DVec3::new(ps[0][q], ps[1][q], ps[2][q]);
                            if u8s[l] != DVec3::ZERO {
                                used |= 1 << l;
                            }
                        }
                        // The block's cells' rows in `local`; then each product u_a . u_b
                        // once, into row a at b's place and row b at a's.
                        let mut rows = [0u32; 8];
                        for l in 0..8 {
                            if used & (1 << l) != 0 {
                                let cl = [
                                    base[0] + (l & 1) as i32,
                                    base[1] + ((l >> 1) & 1) as i32,
                                    base[2] + (l >> 2) as i32,
                                ];
                                let i = id_of_cell[lin(cl)] as usize;
                                if at[i] == u32::MAX {
                                    at[i] = local.len() as u32;
                                    local.push((i as u32, [0.0; 27]));
                                }
                                rows[l] = at[i];
                            }
                        }
                        for la in 0..8 {
                            if used & (1 << la) == 0 {
                                continue;
                            }
                            let ua = u8s[la];
                            for lb in la..8 {
                                if used & (1 << lb) == 0 {
                                    continue;
                                }
                                let d = [
                                    (lb & 1) as i32 - (la & 1) as i32,
                                    ((lb >> 1) & 1) as i32 - ((la >> 1) & 1) as i32,
                                    (lb >> 2) as i32 - (la >> 2) as i32,
                                ];
                                let v = ua.dot(u8s[lb]);
                                local[rows[la] as usize].1[slot(d)] += v;
                                if lb != la {
                                    local[rows[lb] as usize].1[slot([-d[0], -d[1], -d[2]])] += v;
                                }
                            }
                        }
                    }
                    for (ia, _) in &local {
                        at[*ia as usize] = u32::MAX;
                    }
                    local
                },
            )
            .collect();
        self.a.clear();
        self.a.resize(m, [0.0; 27]);
        let dt2 = dt * dt;
        for chunk in &chunks {
            for (ia, row) in chunk {
                let dst = &mut self.a[*ia as usize];
                for s in 0..27 {
                    dst[s] += dt2 * row[s];
                }
            }
        }
        self.inv_diag.clear();
        self.inv_diag.extend(self.a.iter().map(|row| {
            let d = row[13];
            if d > 0.0 && d.is_finite() {
                1.0 / d
            } else {
                0.0
            }
        }));
        for v in [
            &mut self.q,
            &mut self.y,
            &mut self.r,
            &mut self.z,
            &mut self.d,
            &mut self.ad,
        ] {
            v.clear();
            v.resize(m, 0.0);
        }
    }

    /// z = D^-1 r + P A_c^-1 P^T r on the active particles, zero elsewhere (`r` is zero there
    /// too); `jacobi(i, r_i)` is the fine Jacobi preconditioner's (D^-1 r)_i.
    pub fn precondition(
        &mut self,
        r: &[f64],
        active: &[bool],
        jacobi: impl Fn(usize, f64) -> f64 + Sync,
        z: &mut [f64],
    ) {
        let m = self.len();
        {
            let (start, members) = (&self.start, &self.members);
            self.q.par_iter_mut().enumerate().for_each(|(a, q)| {
                let mut s = 0.0;
                for &i in &members[start[a] as usize..start[a + 1] as usize] {
                    s += r[i as usize];
                }
                *q = s;
            });
        }
        self.solve_coarse(m);
        let (agg, y) = (&self.agg, &self.y);
        z.par_iter_mut().enumerate().for_each(|(i, zi)| {
            *zi = if active[i] {
                jacobi(i, r[i]) + y[agg[i] as usize]
            } else {
                0.0
            };
        });
    }

    /// y = A_c^-1 q by Jacobi-preconditioned CG from zero, to `COARSE_TOLERANCE`. On one
    /// thread below `PARALLEL_AGGREGATES` (a coarse iteration is then a few microseconds,
    /// less than the parallel regions would cost); which way depends on the size only, so
    /// any thread count gives the same bits.
    fn solve_coarse(&mut self, m: usize) {
        let Coarse {
            stencil,
            a,
            inv_diag,
            q,
            y,
            r,
            z,
            d,
            ad,
            ..
        } = self;
        let par = m >= PARALLEL_AGGREGATES;
        let dot = |u: &[f64], v: &[f64]| -> f64 {
            if par {
                reduce::sum(m, |i| u[i] * v[i])
            } else {
                u.iter().zip(v).map(|(a, b)| a * b).sum()
            }
        };
        let inv: &[f64] = inv_diag;
        y.iter_mut().for_each(|v| *v = 0.0);
        // Aggregates with no active member when A_c was made have no equation; their part of
        // the residual (particles that joined the active set since) is left to Jacobi.
        for i in 0..m {
            r[i] = if inv[i] > 0.0 { q[i] } else { 0.0 };
        }
        for i in 0..m {
            z[i] = r[i] * inv[i];
        }
        d.copy_from_slice(z);
        let norm0 = dot(r, r).sqrt();
        if norm0 == 0.0 {
            return;
        }
        let mut rz = dot(r, z);
        let (st, a): (&[[u32; 27]], &[[f64; 27]]) = (stencil, a);
        let row = |i: usize, d: &[f64]| -> f64 {
            let mut s = 0.0;
            for k in 0..27 {
                let j = st[i][k];
                if j != u32::MAX {
                    s += a[i][k] * d[j as usize];
                }
            }
            s
        };
        for _ in 0..COARSE_MAX_ITERATIONS {
            {
                let dd: &[f64] = d;
                if par {
                    ad.par_iter_mut()
                        .enumerate()
                        .for_each(|(i, o)| *o = row(i, dd));
                } else {
                    for (i, o) in ad.iter_mut().enumerate() {
                        *o = row(i, dd);
                    }
                }
            }
            let dad = dot(d, ad);
            if dad.is_nan() || dad <= 0.0 {
                break;
            }
            let step = rz / dad;
            for i in 0..m {
                y[i] += step * d[i];
                r[i] -= step * ad[i];
                z[i] = r[i] * inv[i];
            }
            if dot(r, r).sqrt() <= COARSE_TOLERANCE * norm0 {
                break;
            }
            let rz_new = dot(r, z);
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..m {
                d[i] = z[i] + beta * d[i];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::uniform;

    /// The AVX2 and portable sums by cell give the same bits (random rows of random records,
    /// a fifth of them inactive).
    #[test]
    fn parity_sums_agree_to_the_bit() {
        let n = 500;
        let rec: Vec<PosScalar> = (0..n as u64)
            .map(|i| {
                let code = if uniform(9, 1, i, 3, 0) < 0.2 {
                    -1.0
                } else {
                    (uniform(9, 1, i, 4, 0) * 8.0).floor().min(7.0)
                };
                PosScalar([
                    uniform(9, 1, i, 0, 0),
                    uniform(9, 1, i, 1, 0),
                    uniform(9, 1, i, 2, 0),
                    code,
                ])
            })
            .collect();
        let idx: Vec<u32> = (0..57u64)
            .map(|t| (uniform(9, 2, t, 0, 0) * n as f64) as u32 % n as u32)
            .collect();
        let scale: Vec<f32> = (0..57u64)
            .map(|t| uniform(9, 3, t, 0, 0) as f32 - 0.5)
            .collect();
        let a = parity_sums_any(&rec, 7, &idx, &scale);
        assert!(a.iter().flatten().any(|&v| v != 0.0));
        #[cfg(target_arch = "x86_64")]
        if packed::has_avx2() {
            // SAFETY: the processor has AVX2.
            let b = unsafe { parity_sums_avx2(&rec, 7, &idx, &scale) };
            for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
                assert_eq!(x.to_bits(), y.to_bits());
            }
        }
    }
}
