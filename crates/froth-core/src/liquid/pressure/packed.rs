//! The two passes over the neighbours that make one application of the DFSPH operator A
//! (`dfsph::apply`), on packed particle records.
//!
//! Each pass reads, for every pair, the neighbour's position and one more quantity of it (its
//! pressure, or its velocity change). From separate columns that is four or six scalar loads a
//! pair besides the index and the pair's scale; the passes are bound by those loads. Packed
//! into one record a particle, [x y z p] (32 bytes) and [x y z - dvx dvy dvz -] (64 bytes, one
//! cache line), they are two or four 16-byte loads, and the arithmetic runs on pairs of lanes
//! (x, y) and (z, p) or (z, -). The records are filled once a solve (positions) and once an
//! application (p, written by the caller; dv, written by the first pass for the second).
//!
//! On x86_64 the lanes are SSE2 registers (part of the architecture, no feature detection); the
//! portable version does the same lane operations in the same order, so both give the same
//! bits. Sums over a row run in two interleaved partial sums per lane, added in a fixed order.

use glam::DVec3;

/// Whether the AVX2 versions run here (the processor has AVX2 and `FROTH_NO_AVX2` is unset).
#[cfg(target_arch = "x86_64")]
pub fn has_avx2() -> bool {
    avx2::available()
}

/// [x, y, z, p] of one particle.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub struct PosScalar(pub [f64; 4]);

/// [x, y, z, 0, vx, vy, vz, 0] of one particle.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub struct PosVector(pub [f64; 8]);

/// sum_j s_ij (x_i - x_j) p_j over the row `idx` with scales `scale` (s_ij = V0 (dW/dr)/r,
/// so s_ij (x_i - x_j) = V0 grad W_ij).
#[inline]
pub fn weighted_offsets(rec: &[PosScalar], i: usize, idx: &[u32], scale: &[f32]) -> DVec3 {
    #[cfg(target_arch = "x86_64")]
    {
        assert_eq!(idx.len(), scale.len());
        // SAFETY: SSE2 is part of x86_64 and AVX2 is used only where the processor has it; the
        // rows have equal lengths (checked here) and every index is checked against the store
        // before its record is read.
        unsafe {
            if avx2::available() {
                avx2::weighted_offsets(rec, i, idx, scale)
            } else {
                sse2::weighted_offsets(rec, i, idx, scale)
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        portable::weighted_offsets(rec, i, idx, scale)
    }
}

/// sum_j s_ij v_j . (x_i - x_j) over the row.
#[inline]
pub fn projected_velocities(rec: &[PosVector], i: usize, idx: &[u32], scale: &[f32]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        assert_eq!(idx.len(), scale.len());
        // SAFETY: as in `weighted_offsets`.
        unsafe {
            if avx2::available() {
                avx2::projected_velocities(rec, i, idx, scale)
            } else {
                sse2::projected_velocities(rec, i, idx, scale)
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        portable::projected_velocities(rec, i, idx, scale)
    }
}

/// Sums `term(j, s)` over a row in two partial sums, the even pairs' and the odd pairs' (an
/// odd row's last pair goes to the even sum), with `add`. Every version's loop: kept in
/// registers, two independent chains of additions.
#[inline(always)]
fn even_odd<A: Copy>(
    idx: &[u32],
    scale: &[f32],
    zero: A,
    add: impl Fn(A, A) -> A,
    term: impl Fn(u32, f32) -> A,
) -> (A, A) {
    let (mut e, mut o) = (zero, zero);
    for (j2, s2) in idx.chunks_exact(2).zip(scale.chunks_exact(2)) {
        e = add(e, term(j2[0], s2[0]));
        o = add(o, term(j2[1], s2[1]));
    }
    if idx.len() % 2 == 1 {
        let k = idx.len() - 1;
        e = add(e, term(idx[k], scale[k]));
    }
    (e, o)
}

#[cfg(target_arch = "x86_64")]
mod sse2 {
    use super::{even_odd, PosScalar, PosVector};
    use glam::DVec3;
    use std::arch::x86_64::*;

    type Lanes = (__m128d, __m128d);

    #[inline(always)]
    unsafe fn add(a: Lanes, b: Lanes) -> Lanes {
        (_mm_add_pd(a.0, b.0), _mm_add_pd(a.1, b.1))
    }

    /// (x, y) and (z, -) of the sum of the even and odd partial sums.
    #[inline(always)]
    unsafe fn total(e: Lanes, o: Lanes) -> [f64; 3] {
        let (s01, s23) = add(e, o);
        [
            _mm_cvtsd_f64(s01),
            _mm_cvtsd_f64(_mm_unpackhi_pd(s01, s01)),
            _mm_cvtsd_f64(s23),
        ]
    }

    /// One row's sum of `term(x_i - x_j, &record_j, s)` in (x, y) and (z, -) lanes, records of
    /// `stride` f64 starting with the position.
    #[inline(always)]
    unsafe fn row_sum<R>(
        rec: &[R],
        stride: usize,
        i: usize,
        idx: &[u32],
        scale: &[f32],
        term: impl Fn(Lanes, *const f64, f32) -> Lanes,
    ) -> [f64; 3] {
        let base = rec.as_ptr() as *const f64;
        let xi = base.add(stride * i);
        let (xi01, xi23) = (_mm_loadu_pd(xi), _mm_set_pd(0.0, *xi.add(2)));
        let zero = (_mm_setzero_pd(), _mm_setzero_pd());
        let (e, o) = even_odd(
            idx,
            scale,
            zero,
            |a, b| add(a, b),
            |j, s| {
                assert!((j as usize) < rec.len(), "neighbour index out of the store");
                let pj = base.add(stride * j as usize);
                let d = (
                    _mm_sub_pd(xi01, _mm_load_pd(pj)),
                    _mm_sub_pd(xi23, _mm_load_pd(pj.add(2))),
                );
                term(d, pj, s)
            },
        );
        total(e, o)
    }

    #[inline]
    pub unsafe fn weighted_offsets(
        rec: &[PosScalar],
        i: usize,
        idx: &[u32],
        scale: &[f32],
    ) -> DVec3 {
        let a = row_sum(rec, 4, i, idx, scale, |(d01, d23), pj, s| {
            // s p_j in both lanes
            let sp = _mm_mul_pd(_mm_set1_pd(s as f64), _mm_load1_pd(pj.add(3)));
            (_mm_mul_pd(d01, sp), _mm_mul_pd(d23, sp))
        });
        DVec3::from_array(a)
    }

    #[inline]
    pub unsafe fn projected_velocities(
        rec: &[PosVector],
        i: usize,
        idx: &[u32],
        scale: &[f32],
    ) -> f64 {
        let a = row_sum(rec, 8, i, idx, scale, |(d01, d23), pj, s| {
            let s2 = _mm_set1_pd(s as f64);
            let v01 = _mm_mul_pd(_mm_load_pd(pj.add(4)), s2);
            let v23 = _mm_mul_pd(_mm_load_pd(pj.add(6)), s2);
            (_mm_mul_pd(d01, v01), _mm_mul_pd(d23, v23))
        });
        (a[0] + a[1]) + a[2]
    }
}

/// The same lanes four wide: a whole record half in one register. AVX2 without FMA, so each
/// lane does the SSE2 version's operations in its order and the bits are the same on any
/// x86_64 (a test checks it).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{even_odd, PosScalar, PosVector};
    use glam::DVec3;
    use std::arch::x86_64::*;

    /// Whether the AVX2 versions run (the neighbour search's detection, one for the engine).
    #[inline]
    pub fn available() -> bool {
        froth_nsearch::has_avx2()
    }

    /// x, y, z of the sum of the even and odd partial sums.
    #[inline(always)]
    unsafe fn total(e: __m256d, o: __m256d) -> [f64; 3] {
        let mut out = [0.0; 4];
        _mm256_storeu_pd(out.as_mut_ptr(), _mm256_add_pd(e, o));
        [out[0], out[1], out[2]]
    }

    /// One row's sum of `term(x_i - x_j, first half of record_j, &record_j, s)` (lanes x, y,
    /// z, -), records of `stride` f64 starting with the position.
    #[inline(always)]
    unsafe fn row_sum<R>(
        rec: &[R],
        stride: usize,
        i: usize,
        idx: &[u32],
        scale: &[f32],
        term: impl Fn(__m256d, __m256d, *const f64, f32) -> __m256d,
    ) -> [f64; 3] {
        let base = rec.as_ptr() as *const f64;
        let xi = base.add(stride * i);
        let xi4 = _mm256_set_pd(0.0, *xi.add(2), *xi.add(1), *xi);
        let add = |a, b| _mm256_add_pd(a, b);
        let (e, o) = even_odd(idx, scale, _mm256_setzero_pd(), add, |j, s| {
            assert!((j as usize) < rec.len(), "neighbour index out of the store");
            let pj = base.add(stride * j as usize);
            let xj = _mm256_load_pd(pj);
            term(_mm256_sub_pd(xi4, xj), xj, pj, s)
        });
        total(e, o)
    }

    #[target_feature(enable = "avx2")]
    pub unsafe fn weighted_offsets(
        rec: &[PosScalar],
        i: usize,
        idx: &[u32],
        scale: &[f32],
    ) -> DVec3 {
        let a = row_sum(rec, 4, i, idx, scale, |d, xj, _, s| {
            // s p_j in every lane
            let sp = _mm256_mul_pd(_mm256_set1_pd(s as f64), _mm256_permute4x64_pd(xj, 0xff));
            _mm256_mul_pd(d, sp)
        });
        DVec3::from_array(a)
    }

    #[target_feature(enable = "avx2")]
    pub unsafe fn projected_velocities(
        rec: &[PosVector],
        i: usize,
        idx: &[u32],
        scale: &[f32],
    ) -> f64 {
        let a = row_sum(rec, 8, i, idx, scale, |d, _, pj, s| {
            let v = _mm256_mul_pd(_mm256_load_pd(pj.add(4)), _mm256_set1_pd(s as f64));
            _mm256_mul_pd(d, v)
        });
        (a[0] + a[1]) + a[2]
    }
}

#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
mod portable {
    use super::{even_odd, PosScalar, PosVector};
    use glam::DVec3;

    fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }

    /// The lanes of the SSE2 version, one by one, in its order.
    pub fn weighted_offsets(rec: &[PosScalar], i: usize, idx: &[u32], scale: &[f32]) -> DVec3 {
        let xi = rec[i].0;
        let (e, o) = even_odd(idx, scale, [0.0; 3], add, |j, s| {
            let xj = rec[j as usize].0;
            let sp = s as f64 * xj[3];
            [0, 1, 2].map(|c| (xi[c] - xj[c]) * sp)
        });
        DVec3::from_array(add(e, o))
    }

    pub fn projected_velocities(rec: &[PosVector], i: usize, idx: &[u32], scale: &[f32]) -> f64 {
        let xi = rec[i].0;
        let (e, o) = even_odd(idx, scale, [0.0; 3], add, |j, s| {
            let r = rec[j as usize].0;
            [0, 1, 2].map(|c| (xi[c] - r[c]) * (r[4 + c] * s as f64))
        });
        let a = add(e, o);
        (a[0] + a[1]) + a[2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    /// Both versions give the same bits, and the sums agree with the plain formula to rounding.
    #[test]
    fn packed_passes_match_the_formula() {
        let mut seed = 7;
        let n = 300;
        let xs: Vec<[f64; 3]> = (0..n)
            .map(|_| [lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)])
            .collect();
        let ps: Vec<f64> = (0..n).map(|_| lcg(&mut seed) * 100.0).collect();
        let vs: Vec<[f64; 3]> = (0..n)
            .map(|_| [lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)])
            .collect();
        let rs: Vec<PosScalar> = (0..n)
            .map(|k| PosScalar([xs[k][0], xs[k][1], xs[k][2], ps[k]]))
            .collect();
        let rv: Vec<PosVector> = (0..n)
            .map(|k| {
                let (x, v) = (xs[k], vs[k]);
                PosVector([x[0], x[1], x[2], 0.0, v[0], v[1], v[2], 0.0])
            })
            .collect();
        for len in [0usize, 1, 2, 5, 37, 64] {
            let i = len % n;
            let idx: Vec<u32> = (0..len).map(|k| ((k * 7 + 3) % n) as u32).collect();
            let scale: Vec<f32> = (0..len).map(|_| lcg(&mut seed) as f32).collect();
            let a = weighted_offsets(&rs, i, &idx, &scale);
            let b = portable::weighted_offsets(&rs, i, &idx, &scale);
            assert_eq!(
                a.to_array().map(f64::to_bits),
                b.to_array().map(f64::to_bits)
            );
            let c = projected_velocities(&rv, i, &idx, &scale);
            let d = portable::projected_velocities(&rv, i, &idx, &scale);
            assert_eq!(c.to_bits(), d.to_bits());
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the rows are valid for the records; AVX2 only where present.
            unsafe {
                let a2 = sse2::weighted_offsets(&rs, i, &idx, &scale);
                let c2 = sse2::projected_velocities(&rv, i, &idx, &scale);
                assert_eq!(
                    a2.to_array().map(f64::to_bits),
                    b.to_array().map(f64::to_bits)
                );
                assert_eq!(c2.to_bits(), d.to_bits());
                if is_x86_feature_detected!("avx2") {
                    let a4 = avx2::weighted_offsets(&rs, i, &idx, &scale);
                    let c4 = avx2::projected_velocities(&rv, i, &idx, &scale);
                    assert_eq!(
                        a4.to_array().map(f64::to_bits),
                        b.to_array().map(f64::to_bits)
                    );
                    assert_eq!(c4.to_bits(), d.to_bits());
                }
            }
            let (mut fa, mut fc) = (DVec3::ZERO, 0.0);
            for (&j, &s) in idx.iter().zip(&scale) {
                let j = j as usize;
                let g = (DVec3::from(xs[i]) - DVec3::from(xs[j])) * s as f64;
                fa += g * ps[j];
                fc += DVec3::from(vs[j]).dot(g);
            }
            assert!((a - fa).length() <= 1e-12 * (1.0 + fa.length()), "{a} {fa}");
            assert!((c - fc).abs() <= 1e-12 * (1.0 + fc.abs()), "{c} {fc}");
        }
    }
}
