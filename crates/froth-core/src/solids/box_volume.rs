//! Exact boundary volumes of boxes: the kernel integral over the octant {x > a, y > b, z > c},
//! O(a, b, c), tabulated once; any box (a solid block, or a tank as outer box minus inner box)
//! is then an inclusion-exclusion of eight octants,
//!   integral over [a0, a1] x [b0, b1] x [c0, c1] of W = sum over corners (-1)^k O(corner),
//! exact at faces, edges and corners alike. (The half-space form of `volume` double counts the
//! quarter space behind two walls at every edge of a tank and starts the liquid 2-6 % over-dense
//! there.) The kernel is radially symmetric, so O is symmetric in its arguments and one table of
//! dO/da serves all three partial derivatives.

use crate::kernel::Kernel;
use glam::DVec3;

const N: usize = 64;

#[derive(Clone, Debug)]
pub struct OctantTable {
    h: f64,
    step: f64,
    /// O at nodes a, b, c = -h + i * step, i in 0..=N.
    value: Vec<f64>,
    /// dO/da at the same nodes.
    d_da: Vec<f64>,
}

impl OctantTable {
    pub fn new(kernel: &Kernel) -> Self {
        let h = kernel.support();
        let m = N + 1;
        let step = 2.0 * h / N as f64;
        // Fine cells for the integration: `sub` per table cell.
        let sub = 2;
        let nf = N * sub;
        let df = step / sub as f64;
        let centre = |i: usize| -h + (i as f64 + 0.5) * df;
        let mut w = vec![0.0; nf * nf * nf];
        for k in 0..nf {
            for j in 0..nf {
                for i in 0..nf {
                    let r = DVec3::new(centre(i), centre(j), centre(k)).length();
                    w[i + nf * (j + nf * k)] = kernel.w(r) * df * df * df;
                }
            }
        }
        // Reverse cumulative sums along each axis: S[i,j,k] = sum over cells >= (i,j,k).
        let idx = |i: usize, j: usize, k: usize| i + (nf + 1) * (j + (nf + 1) * k);
        let mut s = vec![0.0; (nf + 1).pow(3)];
        for k in (0..nf).rev() {
            for j in (0..nf).rev() {
                for i in (0..nf).rev() {
                    s[idx(i, j, k)] = w[i + nf * (j + nf * k)]
                        + s[idx(i + 1, j, k)]
                        + s[idx(i, j + 1, k)]
                        + s[idx(i, j, k + 1)]
                        - s[idx(i + 1, j + 1, k)]
                        - s[idx(i + 1, j, k + 1)]
                        - s[idx(i, j + 1, k + 1)]
                        + s[idx(i + 1, j + 1, k + 1)];
                }
            }
        }
        let mut value = vec![0.0; m * m * m];
        for k in 0..m {
            for j in 0..m {
                for i in 0..m {
                    value[i + m * (j + m * k)] = s[idx(i * sub, j * sub, k * sub)];
                }
            }
        }
        // dO/da = -(integral over the plane x = a of W, for y > b, z > c), from a plane sum.
        let mut d_da = vec![0.0; m * m * m];
        let nq = 4 * N;
        let dq = 2.0 * h / nq as f64;
        for i in 0..m {
            let a = -h + i as f64 * step;
            // plane cumulative sums on a fine grid of the y-z plane
            let mut p = vec![0.0; (nq + 1) * (nq + 1)];
            for k in (0..nq).rev() {
                for j in (0..nq).rev() {
                    let y = -h + (j as f64 + 0.5) * dq;
                    let z = -h + (k as f64 + 0.5) * dq;
                    let v = kernel.w(DVec3::new(a, y, z).length()) * dq * dq;
                    p[j + (nq + 1) * k] = v + p[j + 1 + (nq + 1) * k] + p[j + (nq + 1) * (k + 1)]
                        - p[j + 1 + (nq + 1) * (k + 1)];
                }
            }
            let per = nq / N;
            for k in 0..m {
                for j in 0..m {
                    d_da[i + m * (j + m * k)] = -p[j * per + (nq + 1) * (k * per)];
                }
            }
        }
        OctantTable {
            h,
            step,
            value,
            d_da,
        }
    }

    #[inline]
    fn interp(&self, t: &[f64], a: f64, b: f64, c: f64) -> f64 {
        let m = N + 1;
        let cell = |v: f64| -> (usize, f64) {
            let x = ((v + self.h) / self.step).clamp(0.0, N as f64);
            let i = (x.floor() as usize).min(N - 1);
            (i, x - i as f64)
        };
        let (i, fx) = cell(a);
        let (j, fy) = cell(b);
        let (k, fz) = cell(c);
        let at = |i: usize, j: usize, k: usize| t[i + m * (j + m * k)];
        let l = |p: f64, q: f64, f: f64| p + (q - p) * f;
        let c00 = l(at(i, j, k), at(i + 1, j, k), fx);
        let c10 = l(at(i, j + 1, k), at(i + 1, j + 1, k), fx);
        let c01 = l(at(i, j, k + 1), at(i + 1, j, k + 1), fx);
        let c11 = l(at(i, j + 1, k + 1), at(i + 1, j + 1, k + 1), fx);
        l(l(c00, c10, fy), l(c01, c11, fy), fz)
    }

    /// O(a, b, c) and its gradient with respect to (a, b, c).
    #[inline]
    pub fn octant(&self, a: f64, b: f64, c: f64) -> (f64, DVec3) {
        let v = self.interp(&self.value, a, b, c);
        // Symmetry: dO/db (a, b, c) = dO/da (b, a, c), dO/dc (a, b, c) = dO/da (c, b, a).
        let ga = self.interp(&self.d_da, a, b, c);
        let gb = self.interp(&self.d_da, b, a, c);
        let gc = self.interp(&self.d_da, c, b, a);
        (v, DVec3::new(ga, gb, gc))
    }

    /// Kernel volume of the box [min, max] around a particle at `p`, and its gradient with
    /// respect to `p`. Zero when the box is out of reach.
    pub fn box_volume(&self, p: DVec3, min: DVec3, max: DVec3) -> (f64, DVec3) {
        let lo = min - p;
        let hi = max - p;
        let h = self.h;
        if lo.x >= h || lo.y >= h || lo.z >= h || hi.x <= -h || hi.y <= -h || hi.z <= -h {
            return (0.0, DVec3::ZERO);
        }
        let mut v = 0.0;
        let mut g = DVec3::ZERO;
        for corner in 0..8 {
            let ax = if corner & 1 == 0 { lo.x } else { hi.x };
            let ay = if corner & 2 == 0 { lo.y } else { hi.y };
            let az = if corner & 4 == 0 { lo.z } else { hi.z };
            // An octant that starts a support or more away is empty: O and its gradient are
            // exactly zero there (the tables' last nodes), so skipping it changes nothing. Near
            // one wall of a tank seven of the eight corners of each box are such.
            if ax >= h || ay >= h || az >= h {
                continue;
            }
            let sign = if (corner as u32).count_ones() % 2 == 0 {
                1.0
            } else {
                -1.0
            };
            let (o, d) = self.octant(ax, ay, az);
            v += sign * o;
            // d/dp of O(min - p, ...) = -dO/d(argument)
            g -= sign * d;
        }
        (v, g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::KernelKind;

    /// The corners a support away are skipped: the result must be the full eight-corner sum.
    #[test]
    fn skipped_corners_change_nothing() {
        let k = Kernel::new(KernelKind::CubicSpline, 0.04);
        let t = OctantTable::new(&k);
        let all_corners = |p: DVec3, min: DVec3, max: DVec3| -> (f64, DVec3) {
            let (lo, hi) = (min - p, max - p);
            let (mut v, mut g) = (0.0, DVec3::ZERO);
            for corner in 0..8 {
                let ax = if corner & 1 == 0 { lo.x } else { hi.x };
                let ay = if corner & 2 == 0 { lo.y } else { hi.y };
                let az = if corner & 4 == 0 { lo.z } else { hi.z };
                let sign = if (corner as u32).count_ones() % 2 == 0 {
                    1.0
                } else {
                    -1.0
                };
                let (o, d) = t.octant(ax, ay, az);
                v += sign * o;
                g -= sign * d;
            }
            (v, g)
        };
        let (min, max) = (DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.5, 0.3));
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut near = 0;
        for _ in 0..20000 {
            let p = DVec3::new(rnd() * 1.1 - 0.05, rnd() * 0.6 - 0.05, rnd() * 0.4 - 0.05);
            let (v, g) = t.box_volume(p, min, max);
            let (lo, hi) = (min - p, max - p);
            let reach = lo.x < 0.04 && lo.y < 0.04 && lo.z < 0.04;
            let reach = reach && hi.x > -0.04 && hi.y > -0.04 && hi.z > -0.04;
            if reach {
                near += 1;
                let (va, ga) = all_corners(p, min, max);
                assert_eq!(v.to_bits(), va.to_bits(), "{p}");
                assert!(g == ga, "{p}: {g} vs {ga}");
            }
        }
        assert!(near > 10000);
    }

    #[test]
    fn octant_limits_and_box_gradient() {
        let k = Kernel::new(KernelKind::CubicSpline, 0.04);
        let t = OctantTable::new(&k);
        let (full, _) = t.octant(-0.04, -0.04, -0.04);
        assert!((full - 1.0).abs() < 2e-3, "{full}");
        let (half, _) = t.octant(0.0, -0.04, -0.04);
        assert!((half - 0.5).abs() < 2e-3, "{half}");
        let (eighth, _) = t.octant(0.0, 0.0, 0.0);
        assert!((eighth - 0.125).abs() < 1e-3, "{eighth}");
        // Gradient of a box volume matches finite differences.
        let (min, max) = (DVec3::new(0.0, 0.0, 0.0), DVec3::new(0.05, 0.03, 0.02));
        for p in [
            DVec3::new(0.06, 0.01, 0.01),
            DVec3::new(-0.01, -0.012, 0.021),
            DVec3::new(0.02, 0.015, 0.01),
        ] {
            let (_, g) = t.box_volume(p, min, max);
            let e = 1e-4;
            for a in 0..3 {
                let mut dp = DVec3::ZERO;
                dp[a] = e;
                let fd = (t.box_volume(p + dp, min, max).0 - t.box_volume(p - dp, min, max).0)
                    / (2.0 * e);
                assert!(
                    (fd - g[a]).abs() < 0.03 * g.length().max(1.0),
                    "p {p} axis {a}: {fd} vs {}",
                    g[a]
                );
            }
        }
    }
}
