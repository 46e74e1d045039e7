//! Solid walls and bodies, represented by signed distance fields and boundary volume integrals
//! (Koschier & Bender 2017; Bender, Kugelstadt, Weiler & Koschier 2019): exact for boxes and
//! tanks (`box_volume`) and glasses (`section_volume`), the half-space form of `volume` for
//! meshes.
//!
//! Why not boundary particles (Akinci et al. 2012): a single Akinci layer adds about 0.7 rest
//! densities to a liquid particle one radius from the wall, so liquid rests some 2.2 radii off
//! every wall (a visible gap between beer and glass), a lattice filled up to a wall starts
//! 50-80 % over-dense, and closer than q = 1/3 the wall's kernel gradient is weaker than that
//! of the liquid behind, so the pressure solve can push particles into the wall. The volume
//! form has none of these: the rest distance is one radius, the wall gradient is largest at the
//! surface, it needs no boundary neighbour search, and a thin glass wall is as tight as a thick
//! one (a particle is also projected out if it ever ends a step inside a solid). See
//! `docs/design/boundaries.md`.

pub mod box_volume;
pub mod motion;
pub mod sdf;
pub mod section_volume;
pub mod surface_mesh;
pub mod volume;

use crate::error::FrothError;
use crate::resolution::Resolution;
use box_volume::OctantTable;
use section_volume::SectionTable;

use glam::{DQuat, DVec3};
use motion::Motion;
use sdf::{Distance, MeshSdf};
use volume::VolumeTables;

/// The shipped mug's profile (froth-scene's `profiles::named("mug")`), for the solids' tests: a
/// 45 mm outer radius, 165 mm tall, hollowed to 40 mm above a 15 mm base.
#[cfg(test)]
pub(crate) const TEST_MUG: [[f64; 2]; 6] = [
    [0.0, 0.0],
    [0.045, 0.0],
    [0.045, 0.165],
    [0.040, 0.165],
    [0.040, 0.015],
    [0.0, 0.015],
];

/// The eight corners of the box [lo, hi].
pub fn box_corners(lo: DVec3, hi: DVec3) -> [DVec3; 8] {
    std::array::from_fn(|c| {
        DVec3::new(
            if c & 1 == 0 { lo.x } else { hi.x },
            if c & 2 == 0 { lo.y } else { hi.y },
            if c & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// A shape in the body's own frame.
#[derive(Clone, Debug)]
pub enum Shape {
    /// A solid block.
    Box { min: DVec3, max: DVec3 },
    /// A tank whose inside is [min, max], with walls of `wall` thickness outside it.
    Container {
        min: DVec3,
        max: DVec3,
        wall: f64,
        open_top: bool,
    },
    /// A solid of revolution about the local z axis: a closed polygon of (radius, height) points.
    Revolved { profile: Vec<[f64; 2]> },
    /// A closed, outward-oriented triangle mesh.
    Mesh {
        vertices: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
    },
}

impl Shape {
    /// Bounds of the solid in its own frame (a tank's include its walls).
    pub fn local_bounds(&self) -> (DVec3, DVec3) {
        match self {
            Shape::Box { min, max } => (*min, *max),
            Shape::Container {
                min,
                max,
                wall,
                open_top,
            } => {
                let top = if *open_top { max.z } else { max.z + wall };
                (
                    *min - DVec3::splat(*wall),
                    DVec3::new(max.x + wall, max.y + wall, top),
                )
            }
            Shape::Revolved { profile } => {
                let r = profile.iter().map(|q| q[0]).fold(0.0, f64::max);
                let z0 = profile.iter().map(|q| q[1]).fold(f64::INFINITY, f64::min);
                let z1 = profile
                    .iter()
                    .map(|q| q[1])
                    .fold(f64::NEG_INFINITY, f64::max);
                (DVec3::new(-r, -r, z0), DVec3::new(r, r, z1))
            }
            Shape::Mesh { vertices, .. } => vertices.iter().fold(
                (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |(lo, hi), v| (lo.min(*v), hi.max(*v)),
            ),
        }
    }
}

impl Shape {
    /// Area of the solid's surface [m^2] (a tank's inside and outside, a glass's whole
    /// profile revolved: Pappus's theorem, edge length times the path of its midpoint).
    pub fn surface_area(&self) -> f64 {
        let box_area = |e: DVec3| 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x);
        match self {
            Shape::Box { min, max } => box_area(*max - *min),
            Shape::Container {
                min, max, open_top, ..
            } => {
                let (lo, hi) = self.local_bounds();
                let inner = *max - *min;
                let top = if *open_top { inner.x * inner.y } else { 0.0 };
                box_area(inner) - top + box_area(hi - lo)
            }
            Shape::Revolved { profile } => (0..profile.len())
                .map(|k| {
                    let (a, b) = (profile[k], profile[(k + 1) % profile.len()]);
                    let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
                    std::f64::consts::TAU * 0.5 * (a[0] + b[0]) * len
                })
                .sum(),
            Shape::Mesh {
                vertices,
                triangles,
            } => triangles
                .iter()
                .filter(|t| t.iter().all(|&k| (k as usize) < vertices.len()))
                .map(|t| {
                    let [a, b, c] = t.map(|k| vertices[k as usize]);
                    0.5 * (b - a).cross(c - a).length()
                })
                .sum(),
        }
    }
}

#[derive(Clone, Debug)]
pub struct SolidParams {
    pub name: String,
    pub shape: Shape,
    /// Pose of the body frame when it has no motion.
    pub position: DVec3,
    pub rotation: DQuat,
    pub motion: Option<Motion>,
    /// No-slip (wall viscosity applies) or free slip.
    pub no_slip: bool,
}

impl SolidParams {
    /// The body frame's pose (translation, rotation) at time `t`.
    pub fn pose_at(&self, t: f64) -> (DVec3, DQuat) {
        match &self.motion {
            Some(m) => m.pose(t),
            None => (self.position, self.rotation),
        }
    }
}

#[derive(Clone, Debug)]
enum Primitive {
    Box {
        min: DVec3,
        max: DVec3,
    },
    /// Walls between `outer` and `inner` boxes; `slabs` are the same walls as disjoint boxes.
    Container {
        inner: (DVec3, DVec3),
        outer: (DVec3, DVec3),
        slabs: Vec<(DVec3, DVec3)>,
    },
    Revolved {
        profile: Vec<[f64; 2]>,
    },
    Mesh(MeshSdf),
}

impl Primitive {
    /// Signed distance (body frame).
    fn distance(&self, p: DVec3) -> Distance {
        match self {
            Primitive::Box { min, max } => sdf::solid_box(p, *min, *max),
            Primitive::Container { slabs, .. } => {
                let mut best = Distance {
                    phi: f64::INFINITY,
                    normal: DVec3::Z,
                };
                for (a, b) in slabs {
                    let d = sdf::solid_box(p, *a, *b);
                    if d.phi < best.phi {
                        best = d;
                    }
                }
                best
            }
            Primitive::Revolved { profile } => sdf::revolved(p, profile),
            Primitive::Mesh(m) => m.distance(p),
        }
    }

    /// Calls `f` for each face of the primitive within `reach` of `p` (body frame): a tank's
    /// slabs one by one and a glass's profile faces (`sdf::revolved_faces`), so a bubble in a
    /// corner touches both walls; a box or a mesh reports its nearest point.
    fn faces_near(&self, p: DVec3, reach: f64, mut f: impl FnMut(Distance)) {
        match self {
            Primitive::Container { slabs, .. } => {
                let inside = slabs
                    .iter()
                    .any(|(a, b)| sdf::solid_box(p, *a, *b).phi < 0.0);
                if inside {
                    let d = self.distance(p);
                    if d.phi < reach {
                        f(d);
                    }
                    return;
                }
                for (a, b) in slabs {
                    let d = sdf::solid_box(p, *a, *b);
                    if d.phi < reach {
                        f(d);
                    }
                }
            }
            Primitive::Revolved { profile } => sdf::revolved_faces(p, profile, reach, f),
            _ => {
                let d = self.distance(p);
                if d.phi < reach {
                    f(d);
                }
            }
        }
    }

    /// Uncalibrated boundary volume and its gradient (body frame): exact for boxes and tanks,
    /// from the meridian section for glasses (exact at their corners, `section_volume`), the
    /// half-space form of the signed distance for meshes.
    fn volume(
        &self,
        p: DVec3,
        tables: &VolumeTables,
        octant: &OctantTable,
        section: &SectionTable,
    ) -> Option<(f64, DVec3, Distance)> {
        let d = self.distance(p);
        if d.phi >= tables.support() {
            return None;
        }
        // Boxes: the narrowed kernel's integral is the raw one over the box scaled by k about p.
        let k = tables.narrow;
        let scaled = |min: DVec3, max: DVec3| -> (f64, DVec3) {
            let (v, g) = octant.box_volume(p * k, min * k, max * k);
            (v, g * k)
        };
        let (psi, grad) = match self {
            Primitive::Box { min, max } => scaled(*min, *max),
            Primitive::Container { inner, outer, .. } => {
                let (vo, go) = scaled(outer.0, outer.1);
                let (vi, gi) = scaled(inner.0, inner.1);
                (vo - vi, go - gi)
            }
            Primitive::Revolved { profile } => section.revolved(p, profile, k),
            _ => (
                tables.psi(d.phi) / tables.scale,
                -tables.slope(d.phi) / tables.scale * d.normal,
            ),
        };
        Some((psi, grad, d))
    }
}

#[derive(Clone, Debug)]
pub struct Body {
    pub name: String,
    primitives: Vec<Primitive>,
    /// Local bounds of the solid, widened by the kernel support.
    lo: DVec3,
    hi: DVec3,
    pub motion: Option<Motion>,
    pub pose: (DVec3, DQuat),
    /// Pose at the end of the current step (for the body's velocity field).
    next: Option<((DVec3, DQuat), f64)>,
    pub friction: f64,
}

impl Body {
    #[inline]
    fn to_local(&self, x: DVec3) -> DVec3 {
        self.pose.1.inverse() * (x - self.pose.0)
    }
    /// Velocity of the body's material point at world position `x` over the current step.
    #[inline]
    pub fn velocity_at(&self, x: DVec3) -> DVec3 {
        match &self.next {
            None => DVec3::ZERO,
            Some(((p1, q1), dt)) => {
                let moved = *p1 + (*q1 * self.pose.1.inverse()) * (x - self.pose.0);
                (moved - x) / *dt
            }
        }
    }
}

/// What the solids contribute to one liquid particle.
#[derive(Clone, Copy, Debug, Default)]
pub struct Contact {
    /// Boundary volume Psi (adds to the normalised density).
    pub psi: f64,
    /// grad Psi [1/m], pointing into the solids.
    pub grad: DVec3,
    /// sum over solids of v_solid . grad Psi [1/s].
    pub v_dot_grad: f64,
}

#[derive(Clone, Debug)]
pub struct Solids {
    pub bodies: Vec<Body>,
    pub tables: VolumeTables,
    octant: OctantTable,
    section: SectionTable,
    pub any_moving: bool,
}

impl Solids {
    /// The solids as liquid of resolution `res` sees them, posed at time `t0`.
    pub fn new(params: &[SolidParams], res: &Resolution, t0: f64) -> Result<Self, FrothError> {
        let tables = VolumeTables::new(&res.kernel, res.spacing, res.volume);
        let octant = OctantTable::new(&res.kernel);
        let section = SectionTable::new(&res.kernel);
        let spacing = res.spacing;
        let h = tables.support();
        let mut bodies = Vec::new();
        for p in params {
            let primitives = match &p.shape {
                Shape::Box { min, max } => vec![Primitive::Box {
                    min: *min,
                    max: *max,
                }],
                Shape::Container {
                    min,
                    max,
                    wall,
                    open_top,
                } => {
                    let w = *wall;
                    let (a, b) = (*min, *max);
                    // The walls as disjoint slabs (for distances): the bottom under everything,
                    // x walls over the full depth, y walls between them.
                    let mut slabs = vec![
                        (a - DVec3::splat(w), DVec3::new(b.x + w, b.y + w, a.z)),
                        (
                            DVec3::new(a.x - w, a.y - w, a.z),
                            DVec3::new(a.x, b.y + w, b.z),
                        ),
                        (
                            DVec3::new(b.x, a.y - w, a.z),
                            DVec3::new(b.x + w, b.y + w, b.z),
                        ),
                        (DVec3::new(a.x, a.y - w, a.z), DVec3::new(b.x, a.y, b.z)),
                        (DVec3::new(a.x, b.y, a.z), DVec3::new(b.x, b.y + w, b.z)),
                    ];
                    let top = if *open_top { b.z } else { b.z + w };
                    if !open_top {
                        slabs.push((DVec3::new(a.x - w, a.y - w, b.z), b + DVec3::splat(w)));
                    }
                    let outer = (a - DVec3::splat(w), DVec3::new(b.x + w, b.y + w, top));
                    // An open tank's inner box reaches past the rim so the rim is open.
                    let inner = (
                        a,
                        if *open_top {
                            DVec3::new(b.x, b.y, top + 2.0 * h)
                        } else {
                            b
                        },
                    );
                    vec![Primitive::Container {
                        inner,
                        outer,
                        slabs,
                    }]
                }
                Shape::Revolved { profile } => vec![Primitive::Revolved {
                    profile: profile.clone(),
                }],
                Shape::Mesh {
                    vertices,
                    triangles,
                } => {
                    let m = MeshSdf::new(vertices, triangles, 0.5 * spacing, 1.5 * h).map_err(
                        |message| FrothError::Geometry {
                            solid: p.name.clone(),
                            message,
                        },
                    )?;
                    vec![Primitive::Mesh(m)]
                }
            };
            let (lo, hi) = p.shape.local_bounds();
            let pose = p.pose_at(t0);
            bodies.push(Body {
                name: p.name.clone(),
                primitives,
                lo: lo - DVec3::splat(h),
                hi: hi + DVec3::splat(h),
                motion: p.motion.clone(),
                pose,
                next: None,
                friction: if p.no_slip { 1.0 } else { 0.0 },
            });
        }
        let any_moving = bodies.iter().any(|b| b.motion.is_some());
        Ok(Solids {
            bodies,
            tables,
            octant,
            section,
            any_moving,
        })
    }

    /// Calls `f(body, distance in world frame)` for each primitive within the support of `x`.
    #[inline]
    fn for_each_near(&self, x: DVec3, mut f: impl FnMut(&Body, Distance)) {
        let h = self.tables.support();
        for b in &self.bodies {
            let xl = b.to_local(x);
            if xl.cmplt(b.lo).any() || xl.cmpgt(b.hi).any() {
                continue;
            }
            for p in &b.primitives {
                let d = p.distance(xl);
                if d.phi < h {
                    f(
                        b,
                        Distance {
                            phi: d.phi,
                            normal: b.pose.1 * d.normal,
                        },
                    );
                }
            }
        }
    }

    /// Boundary volume, its gradient and the solids' velocity term at a liquid particle.
    #[inline]
    pub fn contact(&self, x: DVec3) -> Contact {
        let mut c = Contact::default();
        let t = &self.tables;
        for b in &self.bodies {
            let xl = b.to_local(x);
            if xl.cmplt(b.lo).any() || xl.cmpgt(b.hi).any() {
                continue;
            }
            for p in &b.primitives {
                if let Some((psi, grad, _)) = p.volume(xl, t, &self.octant, &self.section) {
                    let g = b.pose.1 * grad * t.scale;
                    c.psi += psi * t.scale;
                    c.grad += g;
                    if b.next.is_some() {
                        c.v_dot_grad += b.velocity_at(x).dot(g);
                    }
                }
            }
        }
        c
    }

    /// Wall friction acceleration for kinematic viscosity `nu`: the Morris viscosity term
    /// integrated over each no-slip solid, 10 nu (T_n v_n + T_t v_t) with v relative to the solid.
    pub fn friction(&self, x: DVec3, v: DVec3, nu: f64) -> DVec3 {
        let mut a = DVec3::ZERO;
        let t = &self.tables;
        self.for_each_near(x, |b, d| {
            if b.friction == 0.0 {
                return;
            }
            let rel = v - b.velocity_at(x);
            let vn = rel.dot(d.normal);
            let (tn, tt) = t.friction(d.phi);
            a += (d.normal * (tn * vn) + (rel - d.normal * vn) * tt) * (10.0 * nu * b.friction);
        });
        a
    }

    /// Moves a particle that ended a step inside a solid back onto its surface and removes its
    /// velocity into the solid. Returns whether it had to.
    pub fn push_out(&self, x: &mut DVec3, v: &mut DVec3) -> bool {
        self.push_within(x, 0.0, |b, n, x| {
            let vb = b.velocity_at(x);
            let vn = (*v - vb).dot(n);
            if vn < 0.0 {
                *v -= n * vn;
            }
        })
    }

    /// Moves `x` out of every solid it is in (or within `gap` of) to `gap` outside its surface,
    /// along the distance field's normal. For pictures: a reconstructed liquid surface that
    /// reaches into a glass wall is pulled back to the wall.
    pub fn push_out_by(&self, x: &mut DVec3, gap: f64) -> bool {
        self.push_within(x, gap, |_, _, _| {})
    }

    /// Moves `x` to `gap` outside every solid surface it is closer to than `gap` (inside counts
    /// as negative), calling `moved(body, world normal, new x)` after each move.
    fn push_within(
        &self,
        x: &mut DVec3,
        gap: f64,
        mut moved: impl FnMut(&Body, DVec3, DVec3),
    ) -> bool {
        let mut any = false;
        for b in &self.bodies {
            let xl = b.to_local(*x);
            if xl.cmplt(b.lo).any() || xl.cmpgt(b.hi).any() {
                continue;
            }
            for p in &b.primitives {
                let d = p.distance(b.to_local(*x));
                if d.phi < gap {
                    let n = b.pose.1 * d.normal;
                    *x += n * (gap - d.phi);
                    moved(b, n, *x);
                    any = true;
                }
            }
        }
        any
    }

    /// Calls `f(body, phi, normal, body_velocity)` for every solid surface within `reach` of
    /// `x` (phi: signed distance, normal: unit, out of the solid, world frame). `reach` is at
    /// most the kernel support (the bodies' bounds are padded by it). Used by bubble contacts.
    #[inline]
    pub fn surfaces_near(&self, x: DVec3, reach: f64, mut f: impl FnMut(usize, f64, DVec3, DVec3)) {
        let reach = reach.min(self.tables.support());
        for (k, b) in self.bodies.iter().enumerate() {
            let xl = b.to_local(x);
            if xl.cmplt(b.lo).any() || xl.cmpgt(b.hi).any() {
                continue;
            }
            for p in &b.primitives {
                p.faces_near(xl, reach, |d| {
                    f(k, d.phi, b.pose.1 * d.normal, b.velocity_at(x))
                });
            }
        }
    }

    /// Signed distance and outward normal of body `body` in its own frame (for placing
    /// nucleation sites on its surface).
    pub fn local_distance(&self, body: usize, xl: DVec3) -> (f64, DVec3) {
        let b = &self.bodies[body];
        let mut best = (f64::INFINITY, DVec3::Z);
        for p in &b.primitives {
            let d = p.distance(xl);
            if d.phi < best.0 {
                best = (d.phi, d.normal);
            }
        }
        best
    }

    /// As `to_world`, at the pose the body reaches at the end of the current step (bubbles
    /// released by a moving body join it there, at the step's commit point).
    #[inline]
    pub fn to_world_at_step_end(&self, body: usize, xl: DVec3, nl: DVec3) -> (DVec3, DVec3) {
        let b = &self.bodies[body];
        let (p, q) = b.next.map(|(pose, _)| pose).unwrap_or(b.pose);
        (p + q * xl, q * nl)
    }

    /// World position and normal of a point given in body `body`'s frame, at its current pose.
    #[inline]
    pub fn to_world(&self, body: usize, xl: DVec3, nl: DVec3) -> (DVec3, DVec3) {
        let b = &self.bodies[body];
        (b.pose.0 + b.pose.1 * xl, b.pose.1 * nl)
    }

    /// Signed distance from the nearest solid surface (for tests and fills).
    pub fn distance(&self, x: DVec3) -> f64 {
        let mut best = f64::INFINITY;
        for b in &self.bodies {
            for p in &b.primitives {
                best = best.min(p.distance(b.to_local(x)).phi);
            }
        }
        best
    }

    /// Records the poses at `t + dt` so the bodies have velocities over the step.
    pub fn set_velocities(&mut self, t: f64, dt: f64) {
        for b in &mut self.bodies {
            b.next = b.motion.as_ref().map(|m| (m.pose(t + dt), dt));
        }
    }

    /// Moves the bodies to their poses at time `t`.
    pub fn move_to(&mut self, t: f64) {
        for b in &mut self.bodies {
            if let Some(m) = &b.motion {
                b.pose = m.pose(t);
            }
            b.next = None;
        }
    }

    /// Every body's pose (translation, rotation): the solids' persistent state.
    pub fn poses(&self) -> Vec<(DVec3, DQuat)> {
        self.bodies.iter().map(|b| b.pose).collect()
    }

    /// Sets every body's pose (a restored checkpoint).
    pub fn set_poses(&mut self, poses: &[(DVec3, DQuat)]) -> Result<(), FrothError> {
        if poses.len() != self.bodies.len() {
            return Err(FrothError::State(format!(
                "it has {} solid poses, the scene {} solids",
                poses.len(),
                self.bodies.len()
            )));
        }
        for (b, p) in self.bodies.iter_mut().zip(poses) {
            b.pose = *p;
            b.next = None;
        }
        Ok(())
    }

    /// Largest speed of any solid's surface over [t, t + h] (for the CFL condition, before the
    /// step's length is known): the rigid motion's displacement of the body's bounding-box
    /// corners over each half of the interval, over that half's length.
    pub fn speed_over(&self, t: f64, h: f64) -> f64 {
        let mut v: f64 = 0.0;
        if !(h > 0.0 && h.is_finite()) {
            return v;
        }
        for b in &self.bodies {
            let Some(m) = &b.motion else { continue };
            let poses = [m.pose(t), m.pose(t + 0.5 * h), m.pose(t + h)];
            for w in poses.windows(2) {
                let ((p0, q0), (p1, q1)) = (w[0], w[1]);
                for corner in box_corners(b.lo, b.hi) {
                    v = v.max(((p1 + q1 * corner) - (p0 + q0 * corner)).length() / (0.5 * h));
                }
            }
        }
        v
    }
}
