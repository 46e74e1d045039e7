//! SPH smoothing kernels with compact support `h` (the support radius, 4 particle radii by
//! default, as in SPlisHSPlasH), normalised in 3-D.
//!
//! - Cubic spline (Monaghan 1992), written with support `h`:
//!   W(q) = 8/(pi h^3) (6q^3 - 6q^2 + 1) for q <= 1/2, 16/(pi h^3) (1-q)^3 for 1/2 < q <= 1.
//! - Wendland C2 (Wendland 1995; Dehnen & Aly 2012): W(q) = 21/(2 pi h^3) (1-q)^4 (1+4q).
//! Kernels are pure functions of the pair offset, so a GPU backend can reuse them unchanged.

use glam::DVec3;
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelKind {
    CubicSpline,
    Wendland,
}

#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    kind: KernelKind,
    h: f64,
    inv_h: f64,
    norm: f64,
    grad_norm: f64,
    w0: f64,
}

impl Kernel {
    pub fn new(kind: KernelKind, support: f64) -> Self {
        let h = support;
        let h3 = h * h * h;
        let (norm, grad_norm) = match kind {
            KernelKind::CubicSpline => (8.0 / (PI * h3), 48.0 / (PI * h3)),
            KernelKind::Wendland => (21.0 / (2.0 * PI * h3), 21.0 / (2.0 * PI * h3)),
        };
        let mut k = Kernel {
            kind,
            h,
            inv_h: 1.0 / h,
            norm,
            grad_norm,
            w0: 0.0,
        };
        k.w0 = k.w(0.0);
        k
    }

    pub fn kind(&self) -> KernelKind {
        self.kind
    }
    /// Support radius.
    #[inline]
    pub fn support(&self) -> f64 {
        self.h
    }
    /// W(0), the self contribution.
    #[inline]
    pub fn w_zero(&self) -> f64 {
        self.w0
    }

    /// Kernel value at distance `r`.
    #[inline]
    pub fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        match self.kind {
            KernelKind::CubicSpline => {
                if q <= 0.5 {
                    let q2 = q * q;
                    self.norm * (6.0 * q2 * q - 6.0 * q2 + 1.0)
                } else if q <= 1.0 {
                    let f = 1.0 - q;
                    self.norm * 2.0 * f * f * f
                } else {
                    0.0
                }
            }
            KernelKind::Wendland => {
                if q <= 1.0 {
                    let f = 1.0 - q;
                    let f2 = f * f;
                    self.norm * f2 * f2 * (1.0 + 4.0 * q)
                } else {
                    0.0
                }
            }
        }
    }

    /// W and (dW/dr)/r at the squared distance `r2` together, bit for bit what
    /// `w(r2.sqrt())` and `grad_over_r(r2)` give, with one square root and no branch on the
    /// distance (the inner and outer pieces are both evaluated and one selected: neighbours fall
    /// on either side of q = 1/2 in no pattern a branch predictor can learn; the choice of
    /// kernel is the same for every pair and predicted).
    #[inline(always)]
    pub fn w_and_grad_over_r(&self, r2: f64) -> (f64, f64) {
        match self.kind {
            KernelKind::CubicSpline => self.cubic_pair(r2),
            KernelKind::Wendland => self.wendland_pair(r2),
        }
    }

    /// `w_and_grad_over_r` of the cubic spline (for loops that chose the kernel outside).
    #[inline(always)]
    pub fn cubic_pair(&self, r2: f64) -> (f64, f64) {
        let rl = r2.sqrt();
        let q = rl * self.inv_h;
        let inner = q <= 0.5;
        let q2 = q * q;
        let f = 1.0 - q;
        let w_in = self.norm * (6.0 * q2 * q - 6.0 * q2 + 1.0);
        let w_out = self.norm * 2.0 * f * f * f;
        let w = if inner { w_in } else { w_out };
        let w = if q <= 1.0 { w } else { 0.0 };
        let g_in = q * (3.0 * q - 2.0);
        let g_out = -(1.0 - q) * (1.0 - q);
        let g = self.grad_norm * (if inner { g_in } else { g_out }) / (rl * self.h);
        let g = if r2 <= 1e-24 || q > 1.0 { 0.0 } else { g };
        (w, g)
    }

    /// `w_and_grad_over_r` of the Wendland kernel.
    #[inline(always)]
    pub fn wendland_pair(&self, r2: f64) -> (f64, f64) {
        let rl = r2.sqrt();
        let q = rl * self.inv_h;
        let f = 1.0 - q;
        let f2 = f * f;
        let w = self.norm * f2 * f2 * (1.0 + 4.0 * q);
        let w = if q <= 1.0 { w } else { 0.0 };
        let g = self.grad_norm * (-20.0 * q * f * f * f) / (rl * self.h);
        let g = if r2 <= 1e-24 || q > 1.0 { 0.0 } else { g };
        (w, g)
    }

    /// Gradient with respect to x_i of W(x_i - x_j), given `r = x_i - x_j`.
    #[inline]
    pub fn grad(&self, r: DVec3) -> DVec3 {
        r * self.grad_over_r(r.length_squared())
    }

    /// (dW/dr) / r at the squared distance `r2`, so that grad W = this * (x_i - x_j). Zero at
    /// r = 0 and beyond the support.
    #[inline]
    pub fn grad_over_r(&self, r2: f64) -> f64 {
        if r2 <= 1e-24 {
            return 0.0;
        }
        let rl = r2.sqrt();
        let q = rl * self.inv_h;
        if q > 1.0 {
            return 0.0;
        }
        match self.kind {
            KernelKind::CubicSpline => {
                // grad = l * q(3q-2) * r/(|r| h) for q <= 1/2, -l (1-q)^2 r/(|r| h) beyond.
                let g = if q <= 0.5 {
                    q * (3.0 * q - 2.0)
                } else {
                    -(1.0 - q) * (1.0 - q)
                };
                self.grad_norm * g / (rl * self.h)
            }
            KernelKind::Wendland => {
                let f = 1.0 - q;
                // d/dq[(1-q)^4 (1+4q)] = -20 q (1-q)^3
                self.grad_norm * (-20.0 * q * f * f * f) / (rl * self.h)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integrate(k: &Kernel, f: impl Fn(DVec3) -> f64) -> f64 {
        // Midpoint rule on a fine lattice over the support cube.
        let n = 80;
        let h = k.support();
        let dx = 2.0 * h / n as f64;
        let mut s = 0.0;
        for i in 0..n {
            for j in 0..n {
                for l in 0..n {
                    let p = DVec3::new(
                        -h + (i as f64 + 0.5) * dx,
                        -h + (j as f64 + 0.5) * dx,
                        -h + (l as f64 + 0.5) * dx,
                    );
                    s += f(p);
                }
            }
        }
        s * dx * dx * dx
    }

    /// The fused, branch-free evaluation gives exactly the separate functions' values.
    #[test]
    fn fused_pair_evaluation_is_exact() {
        for kind in [KernelKind::CubicSpline, KernelKind::Wendland] {
            let k = Kernel::new(kind, 0.037);
            for i in 0..=5000 {
                let r = 0.04 * i as f64 / 5000.0;
                for r2 in [r * r, r * r * (1.0 + 1e-12), 0.0, 1e-25] {
                    let (w, g) = k.w_and_grad_over_r(r2);
                    assert_eq!(w.to_bits(), k.w(r2.sqrt()).to_bits(), "{kind:?} r2 {r2}");
                    assert_eq!(g.to_bits(), k.grad_over_r(r2).to_bits(), "{kind:?} r2 {r2}");
                }
            }
        }
    }

    #[test]
    fn kernels_are_normalised() {
        for kind in [KernelKind::CubicSpline, KernelKind::Wendland] {
            let k = Kernel::new(kind, 0.1);
            let s = integrate(&k, |p| k.w(p.length()));
            assert!((s - 1.0).abs() < 2e-3, "{kind:?}: integral {s}");
        }
    }

    #[test]
    fn gradient_matches_finite_difference() {
        for kind in [KernelKind::CubicSpline, KernelKind::Wendland] {
            let k = Kernel::new(kind, 0.2);
            for &r in &[0.01, 0.05, 0.099, 0.101, 0.15, 0.19] {
                let x = DVec3::new(r * 0.6, -r * 0.8, 0.0);
                let g = k.grad(x);
                let e = 1e-7;
                for a in 0..3 {
                    let mut dp = DVec3::ZERO;
                    dp[a] = e;
                    let fd = (k.w((x + dp).length()) - k.w((x - dp).length())) / (2.0 * e);
                    assert!(
                        (fd - g[a]).abs() < 1e-5 * (1.0 + g.length()),
                        "{kind:?} r={r} axis {a}: {fd} vs {}",
                        g[a]
                    );
                }
            }
            assert_eq!(k.w(0.2000001), 0.0);
            assert_eq!(k.grad(DVec3::new(0.21, 0.0, 0.0)), DVec3::ZERO);
        }
    }

    #[test]
    fn first_moment_of_gradient_is_minus_identity() {
        // Integral of r_a dW/dx_b = -delta_ab: the property the SPH Laplacian relies on.
        let k = Kernel::new(KernelKind::CubicSpline, 0.1);
        let s = integrate(&k, |p| p.x * k.grad(p).x);
        assert!((s + 1.0).abs() < 5e-3, "{s}");
    }
}
