//! Boundary volumes from signed distances: the half-space form of Koschier & Bender (2017,
//! "Density maps for improved SPH boundary handling") and Bender et al. (2019, "Volume maps").
//!
//! A solid contributes to a liquid particle at signed distance phi from its surface the volume
//! integral of the kernel over the solid, Psi(phi) = integral over the solid of W(x_i - x) dx.
//! For a plane this depends on phi alone; we tabulate it once per kernel and use it for every
//! shape, with phi from the shape's exact signed distance (the planar approximation). The
//! gradient is dPsi/dphi grad(phi) = -A(|phi|) n, where A(u) is the kernel's integral over the
//! plane at distance u and n the outward unit normal. The same integrals of the Morris viscosity
//! term give the wall friction tensor (normal and tangential parts).
//!
//! Calibration. Two things must hold for a lattice particle one radius r from a plane wall:
//!  1. rest density: Psi(r) equals the kernel sum the missing half-lattice would give;
//!  2. rest force: with the energy-consistent pressure force a_i = -sum_j V0 (p_i + p_j) grad W_ij
//!     - p_i grad Psi_i, a uniform pressure leaves it at rest only if grad Psi_i = -2 G_f, where
//!     G_f = sum_j V0 grad W_ij over the liquid (the liquid term counts each pair twice).
//! The raw integral Psi meets neither exactly (it gives grad Psi = -G_f, so a particle at rest
//! density feels a net pull into the wall and a column sinks into its floor). We therefore use
//! the wall potential Psi'(phi) = s Psi(k phi), a kernel integral over the solid with the kernel
//! narrowed by k, and solve for the two numbers (k, s) that meet both conditions. The liquid
//! then rests one radius from every wall, at rest density, with no gap between beer and glass,
//! and the pressure force stays the gradient of an energy (no energy is pumped into a liquid at
//! rest, as a mirrored-pressure wall term does).

use crate::kernel::Kernel;
use std::f64::consts::PI;

const SAMPLES: usize = 1024;

/// `table` at the fractional index `x`, linearly interpolated, held at its ends.
#[inline]
pub(crate) fn lerp(table: &[f64], x: f64) -> f64 {
    if x <= 0.0 {
        return table[0];
    }
    let k = x as usize;
    if k >= table.len() - 1 {
        return table[table.len() - 1];
    }
    let f = x - k as f64;
    table[k] * (1.0 - f) + table[k + 1] * f
}

#[derive(Clone, Debug)]
pub struct VolumeTables {
    h: f64,
    /// Psi at phi = -h + k * step.
    psi: Vec<f64>,
    /// A(|phi|), the plane integral.
    area: Vec<f64>,
    /// Friction tensor parts (normal, tangential), integrals of W'(r) / (r (r^2 + 0.01 h^2)) x x^T.
    t_normal: Vec<f64>,
    t_tangent: Vec<f64>,
    step: f64,
    /// Calibration: amplitude s and narrowing k of the wall potential (see the module header).
    pub scale: f64,
    pub narrow: f64,
}

impl VolumeTables {
    pub fn new(kernel: &Kernel, spacing: f64, particle_volume: f64) -> Self {
        let h = kernel.support();
        let step = 2.0 * h / (SAMPLES - 1) as f64;
        let eps = 0.01 * h * h;
        // Plane integrals over rho at height u, by the midpoint rule.
        let nr = 400;
        let plane = |u: f64| -> (f64, f64, f64) {
            let rmax2 = h * h - u * u;
            if rmax2 <= 0.0 {
                return (0.0, 0.0, 0.0);
            }
            let rmax = rmax2.sqrt();
            let dr = rmax / nr as f64;
            let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
            for k in 0..nr {
                let rho = (k as f64 + 0.5) * dr;
                let r = (rho * rho + u * u).sqrt();
                let w = kernel.w(r);
                // W'(r)/r from the gradient of a vector of length r along x.
                let g = kernel.grad(glam::DVec3::new(r, 0.0, 0.0)).x / r.max(1e-300);
                let ring = 2.0 * PI * rho * dr;
                a += w * ring;
                b += g / (r * r + eps) * u * u * ring;
                c += g / (r * r + eps) * 0.5 * rho * rho * ring;
            }
            (a, b, c)
        };
        let us: Vec<f64> = (0..SAMPLES).map(|k| -h + k as f64 * step).collect();
        let vals: Vec<(f64, f64, f64)> = us.iter().map(|&u| plane(u)).collect();
        let area: Vec<f64> = us.iter().map(|&u| plane(u.abs()).0).collect();
        // Psi(phi) = integral_{u = phi}^{h} A(u) du (solid beyond the plane), trapezoid from the top.
        let mut psi = vec![0.0; SAMPLES];
        let mut t_normal = vec![0.0; SAMPLES];
        let mut t_tangent = vec![0.0; SAMPLES];
        for k in (0..SAMPLES - 1).rev() {
            psi[k] = psi[k + 1] + 0.5 * (vals[k].0 + vals[k + 1].0) * step;
            t_normal[k] = t_normal[k + 1] + 0.5 * (vals[k].1 + vals[k + 1].1) * step;
            t_tangent[k] = t_tangent[k + 1] + 0.5 * (vals[k].2 + vals[k + 1].2) * step;
        }
        let mut t = VolumeTables {
            h,
            psi,
            area,
            t_normal,
            t_tangent,
            step,
            scale: 1.0,
            narrow: 1.0,
        };
        // The discrete half-lattice seen by a particle one radius from the wall.
        let r = 0.5 * spacing;
        let n = (h / spacing).ceil() as i64 + 1;
        let (mut sum, mut gz) = (0.0, 0.0);
        for i in -n..=n {
            for j in -n..=n {
                for k in 0..=n {
                    let off = glam::DVec3::new(
                        i as f64 * spacing,
                        j as f64 * spacing,
                        k as f64 * spacing,
                    );
                    sum += kernel.w(off.length());
                    // gradient at the particle of W(x_i - x_j), x_j = x_i + off
                    gz += kernel.grad(-off).z;
                }
            }
        }
        let missing = 1.0 - particle_volume * sum;
        let g_f = (particle_volume * gz).abs();
        // Solve u A(u) / Psi(u) = 2 r |G_f| / missing for u = k r, by bisection (the left side
        // grows from u = 0 to u -> h).
        let target = 2.0 * r * g_f / missing;
        let f = |u: f64| u * t.lookup(&t.area, u) / t.lookup(&t.psi, u).max(1e-300) - target;
        let (mut lo, mut hi) = (1e-6 * h, 0.999 * h);
        if f(lo) > 0.0 || f(hi) < 0.0 {
            // No exact solution (cannot happen for the shipped kernels): fall back to k = 1.
            t.scale = missing / t.psi_raw(r);
            return t;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let u = 0.5 * (lo + hi);
        t.narrow = u / r;
        t.scale = missing / t.psi_raw(u);
        t
    }

    #[inline]
    fn lookup(&self, table: &[f64], phi: f64) -> f64 {
        lerp(table, (phi + self.h) / self.step)
    }

    fn psi_raw(&self, phi: f64) -> f64 {
        self.lookup(&self.psi, phi)
    }

    /// Calibrated boundary volume Psi'(phi) = s Psi(k phi) (dimensionless).
    #[inline]
    pub fn psi(&self, phi: f64) -> f64 {
        self.scale * self.lookup(&self.psi, self.narrow * phi)
    }
    /// Calibrated |dPsi'/dphi| = s k A(k |phi|) [1/m].
    #[inline]
    pub fn slope(&self, phi: f64) -> f64 {
        self.scale * self.narrow * self.lookup(&self.area, self.narrow * phi)
    }
    /// Friction tensor parts (normal, tangential) [1/m^2], both <= 0, of the narrowed kernel.
    #[inline]
    pub fn friction(&self, phi: f64) -> (f64, f64) {
        let k = self.narrow;
        let f = self.scale * k * k;
        (
            f * self.lookup(&self.t_normal, k * phi),
            f * self.lookup(&self.t_tangent, k * phi),
        )
    }
    /// Range of the walls' influence: the support of the narrowed kernel.
    pub fn support(&self) -> f64 {
        self.h / self.narrow
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::KernelKind;

    #[test]
    fn psi_limits_and_slope() {
        let res = crate::resolution::Resolution::new(KernelKind::CubicSpline, 0.01, 4.0);
        let t = VolumeTables::new(&res.kernel, 0.02, res.volume);
        let raw = |phi: f64| t.psi(phi / t.narrow) / t.scale;
        assert!(raw(0.04).abs() < 1e-9);
        assert!(
            (raw(0.0) - 0.5).abs() < 2e-3,
            "half space at phi=0: {}",
            raw(0.0)
        );
        assert!(
            (raw(-0.04) - 1.0).abs() < 3e-3,
            "full space: {}",
            raw(-0.04)
        );
        assert!(t.narrow >= 1.0 && t.narrow < 3.0, "narrowing {}", t.narrow);
        // Slope matches the derivative of Psi.
        let e = 1e-5;
        for &phi in &[-0.02, -0.005, 0.005, 0.012, 0.03] {
            let d = (t.psi(phi + e) - t.psi(phi - e)) / (2.0 * e);
            assert!(
                (d + t.slope(phi)).abs() < 1e-2 * t.slope(phi).max(1.0),
                "phi {phi}: {d} vs {}",
                t.slope(phi)
            );
        }
        assert!(
            t.scale > 0.3 && t.scale < 3.0,
            "calibration amplitude {}",
            t.scale
        );
        let (n, tt) = t.friction(0.01);
        assert!(n < 0.0 && tt < 0.0);
    }
}
