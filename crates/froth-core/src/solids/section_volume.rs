//! Boundary volumes of revolved solids (glasses) from their profile: the kernel integral over
//! the solid's meridian section, exact at the profile's corners.
//!
//! Why: the half-space form of `volume` sees only the nearest face. In a glass's inside bottom
//! corner (a concave 90-degree edge) the solid fills three quarters of a particle's support,
//! the half-space form gives one half, so the corner pulls liquid in: at the paper's scale
//! (r = 0.8 mm) a particle sat 0.3 mm off the floor and 0.5 mm off the wall, its neighbours
//! reached 1.5-1.6 times the rest density and the pour diverged at 2.437 s
//! (docs/reproduction.md, "At the paper's scale: the ale").
//!
//! How: over the few millimetres of a support a glass's wall is flat along the azimuth (its
//! radius is 10-20 supports), so the solid near a particle is its meridian section extruded
//! along the tangent. The kernel integral over it is then a 2-D integral over the section of
//! the line-integrated kernel K2(s) = integral of W(sqrt(s^2 + u^2)) du,
//!   Psi(q) = integral over the section of K2(|y - q|) dy,
//! which a fan of triangles from q turns into one integral per profile edge:
//!   Psi(q) = sum over edges of sign(e) integral G(d_e / cos phi) dphi,
//! G(R) = integral_0^R K2(s) s ds (G_inf beyond the support), d_e the distance of q from the
//! edge's line, phi the angle from its foot (an edge beyond the support adds G_inf times its
//! angle; these sum to the winding number for the far part). The gradient is the boundary
//! integral -sum over edges of n_e integral K2(|y - q|) dl. Both are exact for a flat face
//! (they give the half-space table back) and at corners of any angle; the section is the
//! profile with its mirror image across the axis, so the floor is whole under a particle near
//! the axis.

use crate::kernel::Kernel;
use glam::DVec3;

const SAMPLES: usize = 2048;

/// Gauss-Legendre nodes and weights on [-1, 1], 8 points.
const GL_X: [f64; 8] = [
    -0.960_289_856_497_536_2,
    -0.796_666_477_413_626_7,
    -0.525_532_409_916_329,
    -0.183_434_642_495_649_8,
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_2,
];
const GL_W: [f64; 8] = [
    0.101_228_536_290_376_26,
    0.222_381_034_453_374_47,
    0.313_706_645_877_887_3,
    0.362_683_783_378_362,
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_47,
    0.101_228_536_290_376_26,
];

/// Integral of `f` over [a, b], 8-point Gauss-Legendre.
#[inline]
fn gauss(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (m, hw) = (0.5 * (a + b), 0.5 * (b - a));
    let mut s = 0.0;
    for k in 0..8 {
        s += GL_W[k] * f(m + hw * GL_X[k]);
    }
    s * hw
}

/// Integral of `f` over [a, b] in pieces split at the points of `cuts` inside it (where the
/// integrand's kernel changes its polynomial piece).
#[inline]
fn gauss_split(a: f64, b: f64, cuts: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    let mut s = 0.0;
    let mut lo = a;
    for &c in cuts {
        if c > lo && c < b {
            s += gauss(lo, c, &f);
            lo = c;
        }
    }
    s + gauss(lo, b, &f)
}

/// K2 and G of one kernel, tabulated over [0, h].
#[derive(Clone, Debug)]
pub struct SectionTable {
    h: f64,
    step: f64,
    /// K2(s) [1/m^2].
    k2: Vec<f64>,
    /// G(R) = integral_0^R K2(s) s ds (dimensionless); G(h) = 1 / (2 pi) for a normalised kernel.
    g: Vec<f64>,
    g_inf: f64,
    /// Where the kernel changes its polynomial piece (the cubic spline at h / 2), for the
    /// quadratures.
    knot: f64,
}

impl SectionTable {
    pub fn new(kernel: &Kernel) -> Self {
        let h = kernel.support();
        let step = h / (SAMPLES - 1) as f64;
        let knot = match kernel.kind() {
            crate::kernel::KernelKind::CubicSpline => 0.5 * h,
            crate::kernel::KernelKind::Wendland => h,
        };
        // K2(s) = 2 integral_0^{sqrt(h^2 - s^2)} W(sqrt(s^2 + u^2)) du, in Gauss pieces split
        // where sqrt(s^2 + u^2) crosses the knot.
        let k2: Vec<f64> = (0..SAMPLES)
            .map(|i| {
                let s = i as f64 * step;
                let umax = (h * h - s * s).max(0.0).sqrt();
                let uk = (knot * knot - s * s).max(0.0).sqrt();
                let f = |u: f64| kernel.w((s * s + u * u).sqrt());
                // Finer pieces than the knot alone: W varies fast over [0, umax].
                let mut total = 0.0;
                let pieces = 8;
                for (a, b) in [(0.0, uk), (uk, umax)] {
                    for p in 0..pieces {
                        let lo = a + (b - a) * p as f64 / pieces as f64;
                        let hi = a + (b - a) * (p + 1) as f64 / pieces as f64;
                        if hi > lo {
                            total += gauss(lo, hi, f);
                        }
                    }
                }
                2.0 * total
            })
            .collect();
        // G by the trapezoid rule on the fine table.
        let mut g = vec![0.0; SAMPLES];
        for i in 1..SAMPLES {
            let (s0, s1) = ((i - 1) as f64 * step, i as f64 * step);
            g[i] = g[i - 1] + 0.5 * (k2[i - 1] * s0 + k2[i] * s1) * step;
        }
        let g_inf = g[SAMPLES - 1];
        SectionTable {
            h,
            step,
            k2,
            g,
            g_inf,
            knot,
        }
    }

    #[inline]
    fn lookup(&self, table: &[f64], s: f64) -> f64 {
        super::volume::lerp(table, s / self.step)
    }

    /// The kernel's integral over the polygon `poly` (closed, either orientation) at `q`, and
    /// its gradient with respect to `q`; every vertex scaled by `k` about the origin first (the
    /// narrowed wall kernel of `volume`, applied to `q` too by the caller).
    pub fn polygon(&self, q: [f64; 2], poly: &[[f64; 2]], k: f64) -> (f64, [f64; 2]) {
        let h = self.h;
        let n = poly.len();
        let v = |i: usize| [poly[i % n][0] * k, poly[i % n][1] * k];
        let area2: f64 = (0..n)
            .map(|i| {
                let (a, b) = (v(i), v(i + 1));
                a[0] * b[1] - b[0] * a[1]
            })
            .sum();
        let orient = if area2 >= 0.0 { 1.0 } else { -1.0 };
        let mut psi = 0.0;
        let mut grad = [0.0, 0.0];
        for i in 0..n {
            let (a, b) = (v(i), v(i + 1));
            let e = [b[0] - a[0], b[1] - a[1]];
            let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
            if len <= 0.0 {
                continue;
            }
            let u = [e[0] / len, e[1] / len];
            let w = [q[0] - a[0], q[1] - a[1]];
            // Signed distance of q from the edge's line (> 0 on its left) and the endpoints'
            // coordinates along it, from the foot of the perpendicular.
            let s = u[0] * w[1] - u[1] * w[0];
            let d = s.abs();
            let ta = -(w[0] * u[0] + w[1] * u[1]);
            let tb = ta + len;
            // The fan triangle (q, a, b): its angle, signed, times G_inf where the edge is
            // beyond the support, and the integral of G over the angles where it is within.
            // A triangle of q on the edge's line is empty (d = 0: nothing), so the sum is
            // continuous across every face.
            if d > 1e-12 * h {
                let (pa, pb) = ((ta / d).atan(), (tb / d).atan());
                let mut fan = self.g_inf * (pb - pa);
                if d < h {
                    let pc = (d / h).acos();
                    let (ca, cb) = (pa.max(-pc), pb.min(pc));
                    if cb > ca {
                        let tk = (self.knot * self.knot - d * d).max(0.0).sqrt();
                        let pk = (tk / d).atan();
                        fan += gauss_split(ca, cb, &[-pk, pk], |phi| {
                            self.lookup(&self.g, d / phi.cos()) - self.g_inf
                        });
                    }
                }
                psi += orient * s.signum() * fan;
            }
            if d >= h {
                continue;
            }
            // Gradient: -n_out times the edge's line integral of K2 (the part within the
            // support).
            let half = (h * h - d * d).sqrt();
            let (ca, cb) = (ta.max(-half), tb.min(half));
            if cb <= ca {
                continue;
            }
            let tk = (self.knot * self.knot - d * d).max(0.0).sqrt();
            let line = gauss_split(ca, cb, &[-tk, tk], |t| {
                self.lookup(&self.k2, (d * d + t * t).sqrt())
            });
            let n_out = [orient * u[1], -orient * u[0]];
            grad[0] -= n_out[0] * line;
            grad[1] -= n_out[1] * line;
        }
        (psi, grad)
    }

    /// The kernel volume of the solid swept by revolving `profile` about the z axis, at `p`
    /// (body frame), with the kernel narrowed by `k` (`volume::VolumeTables::narrow`), and its
    /// gradient with respect to `p` [1/m]: the section's integral at (rho, z) plus its mirror
    /// image's, which only a particle within a support of the axis sees.
    pub fn revolved(&self, p: DVec3, profile: &[[f64; 2]], k: f64) -> (f64, DVec3) {
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let q = [rho * k, p.z * k];
        let (mut psi, mut g) = self.polygon(q, profile, k);
        if q[0] < self.h {
            let (pm, gm) = self.polygon([-q[0], q[1]], profile, k);
            psi += pm;
            g[0] -= gm[0];
            g[1] += gm[1];
        }
        let radial = if rho > 1e-12 {
            DVec3::new(p.x / rho, p.y / rho, 0.0)
        } else {
            DVec3::ZERO
        };
        (psi, (radial * g[0] + DVec3::Z * g[1]) * k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::KernelKind;
    use crate::solids::box_volume::OctantTable;
    use crate::solids::volume::VolumeTables;

    const R: f64 = 0.001;
    use crate::solids::TEST_MUG as MUG;

    fn tables() -> (Kernel, SectionTable) {
        let kernel = Kernel::new(KernelKind::CubicSpline, 4.0 * R);
        let t = SectionTable::new(&kernel);
        (kernel, t)
    }

    #[test]
    fn the_kernel_is_whole_over_the_plane() {
        let (_, t) = tables();
        // G(h) = 1 / (2 pi): the normalised kernel integrates to 1.
        assert!(
            (t.g_inf * 2.0 * std::f64::consts::PI - 1.0).abs() < 1e-4,
            "{}",
            t.g_inf
        );
    }

    #[test]
    fn a_flat_face_gives_the_half_space_table_back() {
        let (kernel, t) = tables();
        let vt = VolumeTables::new(
            &kernel,
            2.0 * R,
            crate::resolution::Resolution::new(KernelKind::CubicSpline, R, 4.0).volume,
        );
        // A big square solid; q at distance phi above its top face, far from its corners.
        let sq = [[-1.0, -1.0], [1.0, -1.0], [1.0, 0.0], [-1.0, 0.0]];
        for &phi in &[-0.002, -0.0005, 0.0, 0.0003, 0.0008, 0.002, 0.0035] {
            let (psi, g) = t.polygon([0.1, phi], &sq, 1.0);
            let want = vt.psi(phi / vt.narrow) / vt.scale;
            assert!(
                (psi - want).abs() < 2e-4,
                "phi {phi}: {psi} against the table's {want}"
            );
            let slope = vt.slope(phi / vt.narrow) / (vt.scale * vt.narrow);
            assert!(g[0].abs() < 1e-9, "no sideways gradient: {g:?}");
            assert!(
                (-g[1] - slope).abs() < 1e-3 * (1.0 + slope),
                "phi {phi}: gradient {} against {slope}",
                -g[1]
            );
        }
    }

    #[test]
    fn a_concave_right_angle_matches_the_exact_quarter_space() {
        // The solid {x > 0} union {y < 0} (a glass's inside bottom corner, liquid at x < 0,
        // y > 0), extruded along z: 1 minus the liquid's quarter space, which the box table
        // integrates exactly (OctantTable, an independent computation).
        let (kernel, t) = tables();
        let oct = OctantTable::new(&kernel);
        let big = 1.0;
        let solid = [
            [0.0, 0.0],
            [0.0, big],
            [big, big],
            [big, -big],
            [-big, -big],
            [-big, 0.0],
        ];
        for &(x, y) in &[
            (-0.0005, 0.0003),
            (-0.0008, 0.0008),
            (-0.002, 0.0004),
            (-0.0001, 0.003),
            (0.0002, 0.001),
        ] {
            let (psi, g) = t.polygon([x, y], &solid, 1.0);
            let p = DVec3::new(x, y, 0.0);
            let (liquid, lg) =
                oct.box_volume(p, DVec3::new(-big, 0.0, -big), DVec3::new(0.0, big, big));
            let want = 1.0 - liquid;
            assert!(
                (psi - want).abs() < 3e-3,
                "({x}, {y}): {psi} against {want}"
            );
            let gw = -lg;
            let err = ((g[0] - gw.x).powi(2) + (g[1] - gw.y).powi(2)).sqrt();
            assert!(
                err < 0.02 * gw.length() + 1.0,
                "({x}, {y}): gradient {g:?} against {gw}"
            );
        }
    }

    #[test]
    fn the_gradient_is_the_volumes_derivative() {
        let (_, t) = tables();
        let profile = MUG;
        let e = 1e-7;
        for &(r, z) in &[
            (0.0392, 0.0157),
            (0.039, 0.02),
            (0.02, 0.016),
            (0.0425, 0.1665),
            (0.001, 0.0162),
        ] {
            let p = DVec3::new(r * 0.6, r * 0.8, z);
            let (_, g) = t.revolved(p, &profile, 1.0);
            for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
                let fd = (t.revolved(p + axis * e, &profile, 1.0).0
                    - t.revolved(p - axis * e, &profile, 1.0).0)
                    / (2.0 * e);
                let an = g.dot(axis);
                assert!(
                    (fd - an).abs() < 2e-3 * (1.0 + fd.abs().max(an.abs())) + 0.5,
                    "({r}, {z}) {axis}: {an} against {fd}"
                );
            }
        }
    }

    #[test]
    fn the_floor_is_whole_at_the_axis() {
        // A particle over the middle of the floor sees a flat floor, not the profile's edge
        // along the axis.
        let (_, t) = tables();
        let profile = MUG;
        let sq = [[-1.0, -1.0], [1.0, -1.0], [1.0, 0.015], [-1.0, 0.015]];
        for &r in &[0.0, 0.0005, 0.002, 0.01] {
            let (psi, g) = t.revolved(DVec3::new(r, 0.0, 0.0158), &profile, 1.0);
            let (want, gw) = t.polygon([0.0, 0.0158], &sq, 1.0);
            assert!(
                (psi - want).abs() < 1e-5 * want,
                "r {r}: {psi} against {want}"
            );
            assert!(
                (g.z - gw[1]).abs() < 1e-5 * gw[1].abs() && g.x.abs() < 1e-5 * gw[1].abs(),
                "r {r}: {g}"
            );
        }
    }
}
