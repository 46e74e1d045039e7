//! Triangle meshes from OBJ and STL files, read with bounds on everything a file claims, and the
//! checks that make a mesh usable as a solid: triangles that are not degenerate, a closed surface
//! (every edge shared by exactly two triangles, of opposite orientation) and triangles that face
//! outward (positive signed volume). A mesh that fails them would lose the liquid through its
//! holes, or hold it inside out.
//!
//! The readers give the vertices and triangles in the order the former readers (tobj with
//! `single_index` and `triangulate`, stl_io) gave them: the engine's distance field breaks ties by
//! triangle order, so the same file builds the same solid. Differences from them: OBJ points and
//! lines (`l`, faces of one or two vertices) are skipped instead of made into zero-area
//! triangles, `usemtl` does not split objects and no material file is read; a binary STL whose
//! header starts with "solid " is read as binary when its size says it is.

use froth_core::DVec3;
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

/// The largest mesh file read [bytes]: a binary STL of about 2.7 million triangles.
pub const MAX_MESH_BYTES: u64 = 128 << 20;

/// A triangle mesh as read, in the file's units (metres before `scale`).
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
}

/// Reads a file whole if it is a regular file of at most `cap` bytes; `what` names it in
/// messages ("the scene file", "the mesh").
pub fn read_capped(path: &Path, cap: u64, what: &str) -> Result<Vec<u8>, String> {
    let shown = path.display();
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => format!("cannot read {what} '{shown}': it does not exist"),
        _ => format!("cannot read {what} '{shown}': {e}"),
    })?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a device, pipe or socket)"
        };
        return Err(format!(
            "'{shown}' is {kind}; {what} must be a regular file"
        ));
    }
    let too_big = |n: u64| {
        format!(
            "'{shown}' is {n} bytes; {what} may be at most {} MiB ({cap} bytes)",
            cap >> 20
        )
    };
    if meta.len() > cap {
        return Err(too_big(meta.len()));
    }
    let f = std::fs::File::open(path).map_err(|e| format!("cannot read {what} '{shown}': {e}"))?;
    // The file may grow between the size check and the read: read at most one byte past the cap.
    let mut data = Vec::with_capacity(meta.len() as usize);
    f.take(cap + 1)
        .read_to_end(&mut data)
        .map_err(|e| format!("cannot read {what} '{shown}': {e}"))?;
    if data.len() as u64 > cap {
        return Err(too_big(data.len() as u64));
    }
    Ok(data)
}

/// Reads an OBJ or STL mesh file (by its extension, in any case).
pub fn load(path: &Path) -> Result<Mesh, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext != "obj" && ext != "stl" {
        return Err(format!("'{}' is not an .obj or .stl file", path.display()));
    }
    let data = read_capped(path, MAX_MESH_BYTES, "a mesh file")?;
    let mesh = if ext == "obj" {
        parse_obj(&data)
    } else {
        parse_stl(&data)
    }
    .map_err(|m| format!("cannot read '{}': {m}", path.display()))?;
    if mesh.triangles.is_empty() {
        return Err(format!("'{}' has no triangles", path.display()));
    }
    if let Some(i) = mesh.vertices.iter().position(|v| !v.is_finite()) {
        return Err(format!(
            "'{}': vertex {} is {}, not a finite point",
            path.display(),
            i + 1,
            crate::validate::vec3(mesh.vertices[i].to_array())
        ));
    }
    Ok(mesh)
}

/// OBJ: `v x y z [w | r g b]`, `vt`, `vn`, faces `f a b c ...` (fan-triangulated) with indices
/// `v`, `v/vt`, `v//vn` or `v/vt/vn`, 1-based or negative (relative); `o` and `g` start a new
/// object. Everything else is ignored.
pub fn parse_obj(data: &[u8]) -> Result<Mesh, String> {
    let text = String::from_utf8_lossy(data);
    let mut pos: Vec<[f32; 3]> = Vec::new();
    let (mut n_vt, mut n_vn) = (0usize, 0usize);
    // The faces of the current object, as (v, vt, vn) of each corner (usize::MAX: none).
    let mut faces: Vec<Vec<[usize; 3]>> = Vec::new();
    let mut out = Mesh {
        vertices: Vec::new(),
        triangles: Vec::new(),
    };
    let flush = |faces: &mut Vec<Vec<[usize; 3]>>, pos: &[[f32; 3]], out: &mut Mesh| {
        // One object: its corners numbered in order of first use, as tobj's single index.
        let mut index: HashMap<[usize; 3], u32> = HashMap::new();
        let mut verts: Vec<DVec3> = Vec::new();
        let base = out.vertices.len();
        for face in faces.iter() {
            let mut ids = Vec::with_capacity(face.len());
            for corner in face {
                let id = *index.entry(*corner).or_insert_with(|| {
                    let p = pos[corner[0]];
                    verts.push(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64));
                    (verts.len() - 1) as u32
                });
                ids.push(base as u32 + id);
            }
            for k in 2..ids.len() {
                out.triangles.push([ids[0], ids[k - 1], ids[k]]);
            }
        }
        out.vertices.extend(verts);
        faces.clear();
    };
    for (n, line) in text.lines().enumerate() {
        let at = n + 1;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let vals: Vec<&str> = words.collect();
                let f = |s: &str| {
                    s.parse::<f32>()
                        .map_err(|_| format!("line {at}: '{s}' is not a number"))
                };
                if vals.len() < 3 {
                    return Err(format!("line {at}: a vertex needs x y z"));
                }
                let mut p = [f(vals[0])?, f(vals[1])?, f(vals[2])?];
                match vals.len() {
                    3 | 6 => {}
                    4 => {
                        let w = f(vals[3])?;
                        if w == 0.0 {
                            return Err(format!("line {at}: the vertex's weight w is 0"));
                        }
                        for x in &mut p {
                            *x /= w;
                        }
                    }
                    k => {
                        return Err(format!(
                            "line {at}: a vertex has 3, 4 (x y z w) or 6 (x y z r g b) numbers, not {k}"
                        ))
                    }
                }
                pos.push(p);
            }
            Some("vt") => n_vt += 1,
            Some("vn") => n_vn += 1,
            Some("o") | Some("g") if !faces.is_empty() => flush(&mut faces, &pos, &mut out),
            Some("f") => {
                let mut face = Vec::new();
                for w in words {
                    face.push(corner(w, at, pos.len(), n_vt, n_vn)?);
                }
                // Points and lines have no area: they are not part of a surface.
                if face.len() >= 3 {
                    faces.push(face);
                }
            }
            _ => {}
        }
        if out.triangles.len() + faces.len() > u32::MAX as usize / 4 {
            return Err(format!("line {at}: more faces than a mesh may have"));
        }
    }
    flush(&mut faces, &pos, &mut out);
    if out.vertices.len() > u32::MAX as usize {
        return Err("more vertices than a mesh may have".into());
    }
    Ok(out)
}

/// One corner of an OBJ face, `v[/vt[/vn]]`, resolved to 0-based indices.
fn corner(
    w: &str,
    line: usize,
    n_v: usize,
    n_vt: usize,
    n_vn: usize,
) -> Result<[usize; 3], String> {
    let mut out = [usize::MAX; 3];
    let parts: Vec<&str> = w.split('/').collect();
    if parts.len() > 3 {
        return Err(format!(
            "line {line}: '{w}' is not a face corner (v, v/vt, v//vn or v/vt/vn)"
        ));
    }
    for (k, p) in parts.iter().enumerate() {
        if p.is_empty() {
            if k == 0 {
                return Err(format!("line {line}: '{w}' has no vertex index"));
            }
            continue;
        }
        let count = [n_v, n_vt, n_vn][k];
        let (what, whats) = [
            ("vertex", "vertices"),
            ("texture coordinate", "texture coordinates"),
            ("normal", "normals"),
        ][k];
        let i: i64 = p
            .parse()
            .map_err(|_| format!("line {line}: '{p}' in '{w}' is not an index"))?;
        // 1-based from the start, or negative from the end of what is defined so far.
        let idx = if i > 0 {
            i - 1
        } else if i < 0 {
            count as i64 + i
        } else {
            -1
        };
        if idx < 0 || idx >= count as i64 {
            return Err(format!(
                "line {line}: {what} index {i} is out of range; {count} {} defined so far (indices start at 1, or count back from -1)",
                if count == 1 { format!("{what} is") } else { format!("{whats} are") }
            ));
        }
        out[k] = idx as usize;
    }
    Ok(out)
}

/// STL, binary (80-byte header, triangle count, 50 bytes per triangle) or ASCII
/// (`solid ... facet normal ... outer loop vertex x y z ... endloop endfacet ... endsolid`).
/// Vertices are shared where their coordinates are bit-identical.
pub fn parse_stl(data: &[u8]) -> Result<Mesh, String> {
    let binary_size = |d: &[u8]| -> Option<u64> {
        let n = u32::from_le_bytes(d.get(80..84)?.try_into().ok()?);
        Some(84 + 50 * n as u64)
    };
    let ascii = data.starts_with(b"solid") && binary_size(data) != Some(data.len() as u64);
    let tris: Vec<[[f32; 3]; 3]> = if ascii {
        parse_stl_ascii(data)?
    } else {
        let Some(expect) = binary_size(data) else {
            return Err(format!(
                "{} bytes: too short for a binary STL (84 bytes of header and count) and not ASCII STL (which starts with \"solid\")",
                data.len()
            ));
        };
        // The count is checked against the size before anything is allocated for it.
        if expect != data.len() as u64 {
            let n = (expect - 84) / 50;
            return Err(format!(
                "its header says {n} triangles, {expect} bytes, but the file has {} bytes: a truncated or not a binary STL file",
                data.len()
            ));
        }
        data[84..]
            .chunks_exact(50)
            .map(|c| {
                let f = |o: usize| f32::from_le_bytes([c[o], c[o + 1], c[o + 2], c[o + 3]]);
                let v = |k: usize| [f(12 + 12 * k), f(16 + 12 * k), f(20 + 12 * k)];
                [v(0), v(1), v(2)]
            })
            .collect()
    };
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut out = Mesh {
        vertices: Vec::new(),
        triangles: Vec::with_capacity(tris.len()),
    };
    for t in &tris {
        let mut ids = [0u32; 3];
        for (id, p) in ids.iter_mut().zip(t) {
            *id = *index.entry(p.map(f32::to_bits)).or_insert_with(|| {
                out.vertices
                    .push(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64));
                (out.vertices.len() - 1) as u32
            });
        }
        out.triangles.push(ids);
    }
    Ok(out)
}

fn parse_stl_ascii(data: &[u8]) -> Result<Vec<[[f32; 3]; 3]>, String> {
    let text = String::from_utf8_lossy(data);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(n, l)| (n + 1, l.split_whitespace().collect::<Vec<_>>()))
        .filter(|(_, w)| !w.is_empty());
    lines.next();
    let mut tris = Vec::new();
    let expect = |got: Option<(usize, Vec<&str>)>, want: &[&str]| -> Result<(), String> {
        match got {
            Some((_, w)) if w == want => Ok(()),
            Some((n, w)) => Err(format!(
                "line {n}: expected '{}', got '{}'",
                want.join(" "),
                w.join(" ")
            )),
            None => Err(format!(
                "the file ends where '{}' was expected",
                want.join(" ")
            )),
        }
    };
    loop {
        match lines.next() {
            None => return Err("the file ends before 'endsolid'".into()),
            Some((_, w)) if w[0] == "endsolid" => break,
            Some((n, w)) if w.len() == 5 && w[0] == "facet" && w[1] == "normal" => {
                expect(lines.next(), &["outer", "loop"])?;
                let mut t = [[0f32; 3]; 3];
                for v in &mut t {
                    match lines.next() {
                        Some((m, w)) if w.len() == 4 && w[0] == "vertex" => {
                            for (x, s) in v.iter_mut().zip(&w[1..]) {
                                *x = s
                                    .parse()
                                    .map_err(|_| format!("line {m}: '{s}' is not a number"))?;
                            }
                        }
                        Some((m, w)) => {
                            return Err(format!(
                                "line {m}: expected 'vertex x y z', got '{}'",
                                w.join(" ")
                            ))
                        }
                        None => return Err(format!("the file ends inside the facet of line {n}")),
                    }
                }
                expect(lines.next(), &["endloop"])?;
                expect(lines.next(), &["endfacet"])?;
                tris.push(t);
            }
            Some((n, w)) => {
                return Err(format!(
                    "line {n}: expected 'facet normal nx ny nz' or 'endsolid', got '{}'",
                    w.join(" ")
                ))
            }
        }
    }
    Ok(tris)
}

/// What is wrong with a mesh as a solid (empty: nothing). `scale` multiplies its vertices.
pub fn closed_outward(m: &Mesh, scale: f64) -> Vec<String> {
    let mut wrong = Vec::new();
    // The readers never make such a mesh; a mesh built otherwise is reported, not indexed.
    if let Some((k, t)) = m
        .triangles
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&i| i as usize >= m.vertices.len()))
    {
        wrong.push(format!(
            "triangle {} refers to vertex {:?}; the mesh has {} vertices",
            k + 1,
            t,
            m.vertices.len()
        ));
        return wrong;
    }
    // Corners with the same coordinates are one vertex whatever their index (an OBJ corner with
    // another normal, an STL's -0.0 and 0.0).
    let mut weld: HashMap<[u64; 3], u32> = HashMap::new();
    let id: Vec<u32> = m
        .vertices
        .iter()
        .map(|v| {
            let key = v.to_array().map(|x| (x + 0.0).to_bits());
            let next = weld.len() as u32;
            *weld.entry(key).or_insert(next)
        })
        .collect();
    let mut degenerate = Vec::new();
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for (k, t) in m.triangles.iter().enumerate() {
        let [a, b, c] = t.map(|i| id[i as usize]);
        let [pa, pb, pc] = t.map(|i| m.vertices[i as usize]);
        if a == b || b == c || a == c || (pb - pa).cross(pc - pa) == DVec3::ZERO {
            degenerate.push(k);
            continue;
        }
        for e in [(a, b), (b, c), (c, a)] {
            *edges.entry(e).or_insert(0) += 1;
        }
    }
    if !degenerate.is_empty() {
        wrong.push(format!(
            "{} of its {} triangles are degenerate (zero area), e.g. triangle {}",
            degenerate.len(),
            m.triangles.len(),
            degenerate[0] + 1
        ));
    }
    let (mut open, mut shared, mut flipped) = (0usize, 0usize, 0usize);
    for (&(u, v), &fwd) in &edges {
        let back = edges.get(&(v, u)).copied().unwrap_or(0);
        // Each undirected edge once: from its smaller end, or alone when only one way exists.
        if back > 0 && u > v {
            continue;
        }
        match (fwd, back) {
            (1, 1) => {}
            (f, b) if f + b == 1 => open += 1,
            (f, b) if f + b > 2 => shared += 1,
            _ => flipped += 1,
        }
    }
    if open > 0 {
        wrong.push(format!(
            "{open} boundary edge{}: the mesh is open (every edge must be shared by exactly two triangles)",
            if open == 1 { "" } else { "s" }
        ));
    }
    if shared > 0 {
        wrong.push(format!(
            "{shared} edge{} shared by more than two triangles: the mesh is not one closed surface",
            if shared == 1 { " is" } else { "s are" }
        ));
    }
    if flipped > 0 {
        wrong.push(format!(
            "{flipped} edge{} shared by two triangles that face opposite ways: orient its triangles consistently",
            if flipped == 1 { " is" } else { "s are" }
        ));
    }
    if wrong.is_empty() {
        let volume: f64 = m
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.vertices[i as usize]);
                a.dot(b.cross(c))
            })
            .sum::<f64>()
            / 6.0
            * scale.powi(3);
        if volume < 0.0 {
            wrong.push(format!(
                "its triangles face inward (signed volume {} m^3): flip them",
                crate::value::num(volume)
            ));
        } else if !(volume > 0.0) {
            wrong.push(format!(
                "it encloses no volume (signed volume {} m^3)",
                crate::value::num(volume)
            ));
        }
    }
    wrong
}
