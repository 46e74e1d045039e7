//! Closed, outward-oriented triangle meshes of the solids' shapes, in the body frame.
//!
//! These are the surfaces a renderer draws: a glass is the same revolved profile the liquid
//! feels (`sdf::revolved`), a tank the same walls. Each profile edge gets its own two rings of
//! vertices, so a renderer's smooth vertex normals stay smooth around the axis and sharp at
//! the profile's corners (a glass rim stays a crisp edge, its sides stay round).

use super::{box_corners, Shape};
use glam::DVec3;

/// A triangle mesh: vertices and counter-clockwise (seen from outside) triangles.
#[derive(Clone, Debug, Default)]
pub struct TriMesh {
    pub vertices: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// The enclosed volume (divergence theorem); positive when the mesh faces outwards.
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    fn quad(&mut self, q: [DVec3; 4]) {
        let base = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&q);
        self.triangles.push([base, base + 1, base + 2]);
        self.triangles.push([base, base + 2, base + 3]);
    }

    /// The six faces of the box [lo, hi]; `outward` false turns them inwards (a cavity).
    /// `skip_top` leaves out the +z face.
    fn boxed(&mut self, lo: DVec3, hi: DVec3, outward: bool, skip_top: bool) {
        let c = box_corners(lo, hi);
        // Corner index bits: 1 = x high, 2 = y high, 4 = z high; each face counter-clockwise
        // seen from outside.
        let faces: [([usize; 4], bool); 6] = [
            ([0, 2, 3, 1], false), // z low
            ([4, 5, 7, 6], true),  // z high
            ([0, 1, 5, 4], false), // y low
            ([2, 6, 7, 3], false), // y high
            ([0, 4, 6, 2], false), // x low
            ([1, 3, 7, 5], false), // x high
        ];
        for (f, top) in faces {
            if top && skip_top {
                continue;
            }
            let mut q = f.map(|i| c[i]);
            if !outward {
                q.reverse();
            }
            self.quad(q);
        }
    }
}

/// The shape's surface. `segments`: facets around the axis of a revolved glass.
pub fn surface_mesh(shape: &Shape, segments: usize) -> TriMesh {
    let mut m = TriMesh::default();
    match shape {
        Shape::Box { min, max } => m.boxed(*min, *max, true, false),
        Shape::Container {
            min, max, open_top, ..
        } => {
            let outer = shape.local_bounds();
            m.boxed(outer.0, outer.1, true, *open_top);
            m.boxed(*min, *max, false, *open_top);
            if *open_top {
                // The rim: the ring between outer and inner walls at the top, a quad per side.
                let ring = |lo: DVec3, hi: DVec3| {
                    [(lo.x, lo.y), (hi.x, lo.y), (hi.x, hi.y), (lo.x, hi.y)]
                        .map(|(x, y)| DVec3::new(x, y, max.z))
                };
                let (o, i) = (ring(outer.0, outer.1), ring(*min, *max));
                for k in 0..4 {
                    let n = (k + 1) % 4;
                    m.quad([o[k], o[n], i[n], i[k]]);
                }
            }
        }
        Shape::Revolved { profile } => revolve(&mut m, profile, segments.max(3)),
        Shape::Mesh {
            vertices,
            triangles,
        } => {
            m.vertices = vertices.clone();
            m.triangles = triangles.clone();
        }
    }
    m
}

/// Revolves the closed (radius, height) polygon about z.
fn revolve(m: &mut TriMesh, profile: &[[f64; 2]], n: usize) {
    let k = profile.len();
    // Shoelace area in the (r, z) plane: positive = counter-clockwise, whose outward edge normal
    // (dz, -dr) revolves into the outward surface normal.
    let area: f64 = (0..k)
        .map(|i| {
            let (a, b) = (profile[i], profile[(i + 1) % k]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum();
    let ring = |p: [f64; 2], j: usize| {
        let th = std::f64::consts::TAU * (j % n) as f64 / n as f64;
        DVec3::new(p[0] * th.cos(), p[0] * th.sin(), p[1])
    };
    for i in 0..k {
        let (mut a, mut b) = (profile[i], profile[(i + 1) % k]);
        if area < 0.0 {
            std::mem::swap(&mut a, &mut b);
        }
        if a[0] <= 0.0 && b[0] <= 0.0 {
            continue; // an edge on the axis sweeps no surface
        }
        let base = m.vertices.len() as u32;
        for j in 0..n {
            m.vertices.push(ring(a, j));
            m.vertices.push(ring(b, j));
        }
        for j in 0..n {
            let (aj, bj) = (base + 2 * j as u32, base + 2 * j as u32 + 1);
            let jn = (j + 1) % n;
            let (an, bn) = (base + 2 * jn as u32, base + 2 * jn as u32 + 1);
            if b[0] > 0.0 {
                m.triangles.push([aj, bn, bj]);
            }
            if a[0] > 0.0 {
                m.triangles.push([aj, an, bn]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_revolved_mug_encloses_its_pappus_volume() {
        let profile = crate::solids::TEST_MUG.to_vec();
        let exact = std::f64::consts::PI * (0.045f64.powi(2) * 0.165 - 0.040f64.powi(2) * 0.150);
        let n = 256;
        // A regular n-gon of circumradius r has area n/2 r^2 sin(2 pi / n).
        let polygon =
            n as f64 / 2.0 * (std::f64::consts::TAU / n as f64).sin() / std::f64::consts::PI;
        let m = surface_mesh(
            &Shape::Revolved {
                profile: profile.clone(),
            },
            n,
        );
        assert!(
            (m.volume() / (exact * polygon) - 1.0).abs() < 1e-12,
            "{} vs {}",
            m.volume(),
            exact * polygon
        );
        // Clockwise input gives the same outward mesh.
        let mut cw = profile;
        cw.reverse();
        let m2 = surface_mesh(&Shape::Revolved { profile: cw }, n);
        assert!((m2.volume() / m.volume() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn tank_walls_enclose_the_wall_volume() {
        let (min, max, wall) = (DVec3::ZERO, DVec3::new(0.4, 0.08, 0.35), 0.01);
        for open_top in [true, false] {
            let m = surface_mesh(
                &Shape::Container {
                    min,
                    max,
                    wall,
                    open_top,
                },
                0,
            );
            let top = if open_top { 0.0 } else { wall };
            let outer = (0.4 + 2.0 * wall) * (0.08 + 2.0 * wall) * (0.35 + wall + top);
            let inner = 0.4 * 0.08 * 0.35;
            assert!(
                (m.volume() / (outer - inner) - 1.0).abs() < 1e-12,
                "open_top {open_top}"
            );
        }
        let b = surface_mesh(
            &Shape::Box {
                min: DVec3::splat(-1.0),
                max: DVec3::ONE,
            },
            0,
        );
        assert!((b.volume() - 8.0).abs() < 1e-12);
    }
}
