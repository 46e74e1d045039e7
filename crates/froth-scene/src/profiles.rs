//! Shipped glass profiles and triangle-mesh loading.
//!
//! A profile is the closed outline, in the (radius, height) half plane, of the glass material:
//! revolving it about the z axis gives the glass. Dimensions in metres, base at z = 0.

use froth_core::DVec3;
use std::path::Path;

pub const NAMES: &[&str] = &["mug", "pint"];

/// Shipped profiles:
/// - `mug`: a straight-sided beer mug (stein), 0.75 l to the rim: inner radius 40 mm, inner
///   height 150 mm above a 15 mm base, 5 mm wall.
/// - `pint`: a conical pint glass, 0.57 l: outer radius 30 mm at the foot widening to 45 mm at
///   the rim 150 mm up, 3 mm wall, 12 mm base.
pub fn named(name: &str) -> Option<Vec<[f64; 2]>> {
    match name {
        "mug" => Some(vec![
            [0.0, 0.0],
            [0.045, 0.0],
            [0.045, 0.165],
            [0.040, 0.165],
            [0.040, 0.015],
            [0.0, 0.015],
        ]),
        "pint" => Some(vec![
            [0.0, 0.0],
            [0.030, 0.0],
            [0.045, 0.150],
            [0.042, 0.150],
            [0.0272, 0.012],
            [0.0, 0.012],
        ]),
        _ => None,
    }
}

/// Vertices and triangles of an OBJ or STL file (see `crate::mesh`).
pub fn load_mesh(path: &Path) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), String> {
    crate::mesh::load(path).map(|m| (m.vertices, m.triangles))
}
