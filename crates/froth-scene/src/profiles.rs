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

/// Vertices and triangles of an OBJ or STL file.
pub fn load_mesh(path: &Path) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "obj" => {
            let opts = tobj::LoadOptions {
                triangulate: true,
                single_index: true,
                ..Default::default()
            };
            let (models, _) = tobj::load_obj(path, &opts)
                .map_err(|e| format!("cannot read '{}': {e}", path.display()))?;
            let mut v = Vec::new();
            let mut t = Vec::new();
            for m in models {
                let base = v.len() as u32;
                let p = &m.mesh.positions;
                for k in 0..p.len() / 3 {
                    v.push(DVec3::new(
                        p[3 * k] as f64,
                        p[3 * k + 1] as f64,
                        p[3 * k + 2] as f64,
                    ));
                }
                for tri in m.mesh.indices.chunks(3) {
                    t.push([base + tri[0], base + tri[1], base + tri[2]]);
                }
            }
            if t.is_empty() {
                return Err(format!("'{}' has no triangles", path.display()));
            }
            Ok((v, t))
        }
        "stl" => {
            let mut f = std::fs::File::open(path)
                .map_err(|e| format!("cannot open '{}': {e}", path.display()))?;
            let mesh = stl_io::read_stl(&mut f)
                .map_err(|e| format!("cannot read '{}': {e}", path.display()))?;
            let v = mesh
                .vertices
                .iter()
                .map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
                .collect();
            let t = mesh
                .faces
                .iter()
                .map(|f| {
                    [
                        f.vertices[0] as u32,
                        f.vertices[1] as u32,
                        f.vertices[2] as u32,
                    ]
                })
                .collect();
            Ok((v, t))
        }
        _ => Err(format!("'{}' is not an .obj or .stl file", path.display())),
    }
}
