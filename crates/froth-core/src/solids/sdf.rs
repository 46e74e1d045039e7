//! Signed distance functions of the solid primitives, in the body frame: negative inside the
//! solid, positive outside; `normal` is the outward unit gradient.

use glam::DVec3;

#[derive(Clone, Copy, Debug)]
pub struct Distance {
    pub phi: f64,
    pub normal: DVec3,
}

/// Exact signed distance to an axis-aligned box.
pub fn solid_box(p: DVec3, min: DVec3, max: DVec3) -> Distance {
    let c = 0.5 * (min + max);
    let half = 0.5 * (max - min);
    let d = p - c;
    let q = d.abs() - half;
    let outside = q.max(DVec3::ZERO);
    let ol = outside.length();
    if ol > 0.0 {
        let n = DVec3::new(
            outside.x * d.x.signum(),
            outside.y * d.y.signum(),
            outside.z * d.z.signum(),
        ) / ol;
        Distance { phi: ol, normal: n }
    } else {
        // Inside: the nearest face.
        let (axis, m) = if q.x >= q.y && q.x >= q.z {
            (0, q.x)
        } else if q.y >= q.z {
            (1, q.y)
        } else {
            (2, q.z)
        };
        let mut n = DVec3::ZERO;
        n[axis] = if d[axis] >= 0.0 { 1.0 } else { -1.0 };
        Distance { phi: m, normal: n }
    }
}

/// Signed distance to the solid swept by revolving a closed polygon of (radius, height) points
/// about the z axis.
pub fn revolved(p: DVec3, profile: &[[f64; 2]]) -> Distance {
    let rho = (p.x * p.x + p.y * p.y).sqrt();
    let q = [rho, p.z];
    let n = profile.len();
    let mut best = f64::INFINITY;
    let mut best_vec = [0.0, 0.0];
    let mut inside = false;
    for k in 0..n {
        let a = profile[k];
        let b = profile[(k + 1) % n];
        let e = [b[0] - a[0], b[1] - a[1]];
        let w = [q[0] - a[0], q[1] - a[1]];
        let ee = e[0] * e[0] + e[1] * e[1];
        let t = if ee > 0.0 {
            ((w[0] * e[0] + w[1] * e[1]) / ee).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = [w[0] - e[0] * t, w[1] - e[1] * t];
        let dd = d[0] * d[0] + d[1] * d[1];
        // A segment on the axis closes the polygon but is no surface of the solid.
        let on_axis = a[0].abs() < 1e-12 && b[0].abs() < 1e-12;
        if dd < best && !on_axis {
            best = dd;
            best_vec = d;
        }
        // Even-odd crossing test for a ray along +radius.
        if (a[1] > q[1]) != (b[1] > q[1]) {
            let x = a[0] + (q[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if q[0] < x {
                inside = !inside;
            }
        }
    }
    let dist = best.sqrt();
    let sign = if inside { -1.0 } else { 1.0 };
    let g = if dist > 1e-15 {
        [best_vec[0] / dist * sign, best_vec[1] / dist * sign]
    } else {
        [0.0, 1.0]
    };
    let radial = if rho > 1e-12 {
        DVec3::new(p.x / rho, p.y / rho, 0.0)
    } else {
        DVec3::X
    };
    Distance {
        phi: sign * dist,
        normal: (radial * g[0] + DVec3::Z * g[1]).normalize_or(DVec3::Z),
    }
}

/// The faces of a revolved solid within `reach` of `p` (outside the solid): every profile
/// segment whose nearest point to `p` lies inside the segment, and the nearest point overall
/// (which may be a vertex). So a point in a concave corner (the inside bottom of a glass) sees
/// both faces, and one at a convex corner (a rim) sees the corner once. Inside the solid only
/// the nearest face is reported.
pub fn revolved_faces(p: DVec3, profile: &[[f64; 2]], reach: f64, mut f: impl FnMut(Distance)) {
    let nearest = revolved(p, profile);
    if nearest.phi >= reach {
        return;
    }
    if nearest.phi <= 0.0 {
        f(nearest);
        return;
    }
    let rho = (p.x * p.x + p.y * p.y).sqrt();
    let q = [rho, p.z];
    let radial = if rho > 1e-12 {
        DVec3::new(p.x / rho, p.y / rho, 0.0)
    } else {
        DVec3::X
    };
    let n = profile.len();
    // Orientation of the profile polygon: a face counts only if `p` lies on its outer side
    // (a point inside a cup must not see the underside of the cup's floor through it).
    let area2: f64 = (0..n)
        .map(|k| {
            let (a, b) = (profile[k], profile[(k + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum();
    let orient = if area2 >= 0.0 { 1.0 } else { -1.0 };
    let mut nearest_reported = false;
    for k in 0..n {
        let a = profile[k];
        let b = profile[(k + 1) % n];
        if a[0].abs() < 1e-12 && b[0].abs() < 1e-12 {
            continue;
        }
        let e = [b[0] - a[0], b[1] - a[1]];
        let w = [q[0] - a[0], q[1] - a[1]];
        let ee = e[0] * e[0] + e[1] * e[1];
        let t = if ee > 0.0 {
            (w[0] * e[0] + w[1] * e[1]) / ee
        } else {
            0.0
        };
        if !(t > 0.0 && t < 1.0) {
            continue;
        }
        let d = [w[0] - e[0] * t, w[1] - e[1] * t];
        let outward = [orient * e[1], -orient * e[0]];
        if outward[0] * d[0] + outward[1] * d[1] <= 0.0 {
            continue;
        }
        let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if dist < reach && dist > 1e-15 {
            nearest_reported |= (dist - nearest.phi).abs() <= 1e-12 * (1.0 + dist);
            f(Distance {
                phi: dist,
                normal: (radial * (d[0] / dist) + DVec3::Z * (d[1] / dist)).normalize_or(DVec3::Z),
            });
        }
    }
    if !nearest_reported {
        f(nearest);
    }
}

/// A signed distance field of a triangle mesh sampled on a grid, read by trilinear interpolation.
#[derive(Clone, Debug)]
pub struct MeshSdf {
    origin: DVec3,
    cell: f64,
    dims: [usize; 3],
    values: Vec<f64>,
}

impl MeshSdf {
    /// Samples the field at nodes `cell` apart over the mesh bounds widened by `margin`. The sign
    /// comes from the nearest triangle's orientation (outward counter-clockwise normals).
    pub fn new(
        vertices: &[DVec3],
        triangles: &[[u32; 3]],
        cell: f64,
        margin: f64,
    ) -> Result<Self, String> {
        if triangles.is_empty() {
            return Err("the mesh has no triangles".into());
        }
        if let Some(t) = triangles
            .iter()
            .find(|t| t.iter().any(|&k| k as usize >= vertices.len()))
        {
            return Err(format!(
                "triangle {t:?} names a vertex past the {} the mesh has",
                vertices.len()
            ));
        }
        if let Some(v) = vertices.iter().find(|v| !v.is_finite()) {
            return Err(format!("vertex {v} is not finite"));
        }
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for v in vertices {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        lo -= DVec3::splat(margin);
        hi += DVec3::splat(margin);
        let dims = [
            ((hi.x - lo.x) / cell).ceil() as usize + 2,
            ((hi.y - lo.y) / cell).ceil() as usize + 2,
            ((hi.z - lo.z) / cell).ceil() as usize + 2,
        ];
        let count = dims[0] * dims[1] * dims[2];
        if count > 32 << 20 {
            return Err(format!("the mesh's distance field would need {count} samples: the mesh is too large for the particle size"));
        }
        use rayon::prelude::*;
        let values: Vec<f64> = (0..count)
            .into_par_iter()
            .map(|idx| {
                let i = idx % dims[0];
                let j = (idx / dims[0]) % dims[1];
                let k = idx / (dims[0] * dims[1]);
                let p = lo + DVec3::new(i as f64, j as f64, k as f64) * cell;
                let mut best = f64::INFINITY;
                let mut sign = 1.0;
                for t in triangles {
                    let (a, b, c) = (
                        vertices[t[0] as usize],
                        vertices[t[1] as usize],
                        vertices[t[2] as usize],
                    );
                    let cp = closest_point_triangle(p, a, b, c);
                    let d2 = (p - cp).length_squared();
                    if d2 < best - 1e-18 {
                        best = d2;
                        let n = (b - a).cross(c - a);
                        sign = if (p - cp).dot(n) < 0.0 { -1.0 } else { 1.0 };
                    }
                }
                sign * best.sqrt()
            })
            .collect();
        Ok(MeshSdf {
            origin: lo,
            cell,
            dims,
            values,
        })
    }

    fn at(&self, i: usize, j: usize, k: usize) -> f64 {
        self.values[i + self.dims[0] * (j + self.dims[1] * k)]
    }

    fn value(&self, p: DVec3) -> f64 {
        let g = (p - self.origin) / self.cell;
        let clampi = |v: f64, n: usize| -> (usize, f64) {
            let v = v.clamp(0.0, (n - 1) as f64 - 1e-9);
            let i = v.floor() as usize;
            (i.min(n - 2), v - i.min(n - 2) as f64)
        };
        let (i, fx) = clampi(g.x, self.dims[0]);
        let (j, fy) = clampi(g.y, self.dims[1]);
        let (k, fz) = clampi(g.z, self.dims[2]);
        let l = |a: f64, b: f64, t: f64| a + (b - a) * t;
        let c00 = l(self.at(i, j, k), self.at(i + 1, j, k), fx);
        let c10 = l(self.at(i, j + 1, k), self.at(i + 1, j + 1, k), fx);
        let c01 = l(self.at(i, j, k + 1), self.at(i + 1, j, k + 1), fx);
        let c11 = l(self.at(i, j + 1, k + 1), self.at(i + 1, j + 1, k + 1), fx);
        l(l(c00, c10, fy), l(c01, c11, fy), fz)
    }

    pub fn distance(&self, p: DVec3) -> Distance {
        let phi = self.value(p);
        let e = 0.5 * self.cell;
        let g = DVec3::new(
            self.value(p + DVec3::X * e) - self.value(p - DVec3::X * e),
            self.value(p + DVec3::Y * e) - self.value(p - DVec3::Y * e),
            self.value(p + DVec3::Z * e) - self.value(p - DVec3::Z * e),
        );
        Distance {
            phi,
            normal: g.normalize_or(DVec3::Z),
        }
    }
}

/// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
pub fn closest_point_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_distance() {
        let d = solid_box(DVec3::new(2.0, 0.5, 0.5), DVec3::ZERO, DVec3::ONE);
        assert!((d.phi - 1.0).abs() < 1e-12 && (d.normal - DVec3::X).length() < 1e-12);
        let d = solid_box(DVec3::new(0.5, 0.5, 0.9), DVec3::ZERO, DVec3::ONE);
        assert!((d.phi + 0.1).abs() < 1e-12 && (d.normal - DVec3::Z).length() < 1e-12);
    }

    #[test]
    fn revolved_ring_distance() {
        // A ring of square cross-section: radius 1..2, height 0..1.
        let prof = [[1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0]];
        let d = revolved(DVec3::new(0.0, 0.5, 0.5), &prof);
        assert!((d.phi - 0.5).abs() < 1e-12, "{}", d.phi);
        assert!((d.normal - DVec3::new(0.0, -1.0, 0.0)).length() < 1e-9);
        let d = revolved(DVec3::new(1.5, 0.0, 0.5), &prof);
        assert!((d.phi + 0.5).abs() < 1e-12);
    }

    #[test]
    fn revolved_faces_see_both_walls_of_a_concave_corner_and_a_convex_corner_once() {
        // A cup: floor 0..0.1 thick up to radius 1, wall from radius 1 to 1.1, height 0..2.
        let prof = [
            [0.0, 0.0],
            [1.1, 0.0],
            [1.1, 2.0],
            [1.0, 2.0],
            [1.0, 0.1],
            [0.0, 0.1],
        ];
        // Inside the cup, 0.05 above the floor and 0.05 from the wall: two faces.
        let mut faces = Vec::new();
        revolved_faces(DVec3::new(0.95, 0.0, 0.15), &prof, 0.2, |d| faces.push(d));
        assert_eq!(faces.len(), 2, "{faces:?}");
        assert!(faces
            .iter()
            .any(|d| (d.normal - DVec3::Z).length() < 1e-9 && (d.phi - 0.05).abs() < 1e-12));
        assert!(faces
            .iter()
            .any(|d| (d.normal + DVec3::X).length() < 1e-9 && (d.phi - 0.05).abs() < 1e-12));
        // Above the rim's outer corner, off both faces' ranges: the corner once.
        let mut faces = Vec::new();
        revolved_faces(DVec3::new(1.15, 0.0, 2.05), &prof, 0.2, |d| faces.push(d));
        assert_eq!(faces.len(), 1, "{faces:?}");
        assert!((faces[0].phi - 0.05 * 2f64.sqrt()).abs() < 1e-12);
        // Far away: nothing.
        revolved_faces(DVec3::new(0.5, 0.0, 1.0), &prof, 0.2, |_| {
            panic!("no face is within reach")
        });
    }

    #[test]
    fn mesh_sdf_of_a_cube() {
        let v: Vec<DVec3> = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        // Outward-oriented faces of the unit cube.
        let t: Vec<[u32; 3]> = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        let s = MeshSdf::new(&v, &t, 0.05, 0.3).unwrap();
        let d = s.distance(DVec3::new(1.2, 0.5, 0.5));
        assert!((d.phi - 0.2).abs() < 1e-6 && (d.normal - DVec3::X).length() < 1e-6);
        let d = s.distance(DVec3::new(0.5, 0.5, 0.4));
        assert!((d.phi + 0.4).abs() < 1e-6, "{}", d.phi);
    }
}
