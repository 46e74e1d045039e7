//! froth-io: frame files and atomic writes.
//!
//! Liquid frames are written as binary little-endian PLY (read by Blender, Houdini, ParaView,
//! meshio, plyfile) and as VTK XML unstructured grids (`.vtu`, vertex cells, read by ParaView
//! and VisIt) indexed by a `.pvd` collection with the frame times. Every file is written to a
//! temporary name in the same folder and renamed into place, so a run that is killed leaves
//! either the old file or the new one, never half of one.
//!
//! Why PLY is written here and not with a PLY crate: the crates model an element as a map of
//! named properties, one heap object per particle; a binary PLY is a short header and a packed
//! array, written here in one pass. VTU goes through vtkio.

use std::io::Write;
use std::path::{Path, PathBuf};
use vtkio::model::*;

/// One column of per-particle data.
pub enum Column<'a> {
    /// Scalars, written as 32-bit floats.
    F64(&'a str, &'a [f64]),
    /// 3-vectors, written as 32-bit floats.
    Vec3(&'a str, &'a [[f64; 3]]),
    /// Integers, written as unsigned 32-bit (PLY) / unsigned 64-bit (VTU).
    U64(&'a str, &'a [u64]),
}

impl Column<'_> {
    fn len(&self) -> usize {
        match self {
            Column::F64(_, v) => v.len(),
            Column::Vec3(_, v) => v.len(),
            Column::U64(_, v) => v.len(),
        }
    }
    fn bytes_per_item(&self) -> usize {
        match self {
            Column::F64(..) | Column::U64(..) => 4,
            Column::Vec3(..) => 12,
        }
    }
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("frame");
    let tmp: PathBuf = dir.join(format!(".{name}.partial"));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

/// Binary PLY of points with the given columns. `positions` become x, y, z.
pub fn ply_bytes(positions: &[[f64; 3]], columns: &[Column]) -> Vec<u8> {
    let n = positions.len();
    let mut header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment froth liquid frame, SI units\nelement vertex {n}\n\
         property float x\nproperty float y\nproperty float z\n"
    );
    for c in columns {
        assert_eq!(c.len(), n, "column length");
        match c {
            Column::F64(name, _) => header += &format!("property float {name}\n"),
            Column::Vec3(name, _) => {
                for axis in ["x", "y", "z"] {
                    header += &format!("property float {name}_{axis}\n");
                }
            }
            Column::U64(name, _) => header += &format!("property uint {name}\n"),
        }
    }
    header += "end_header\n";
    let mut out = header.into_bytes();
    let per = 12 + columns.iter().map(Column::bytes_per_item).sum::<usize>();
    out.reserve(n * per);
    for i in 0..n {
        for a in 0..3 {
            out.extend_from_slice(&(positions[i][a] as f32).to_le_bytes());
        }
        for c in columns {
            match c {
                Column::F64(_, v) => out.extend_from_slice(&(v[i] as f32).to_le_bytes()),
                Column::Vec3(_, v) => {
                    for a in 0..3 {
                        out.extend_from_slice(&(v[i][a] as f32).to_le_bytes());
                    }
                }
                Column::U64(_, v) => {
                    out.extend_from_slice(&(v[i].min(u32::MAX as u64) as u32).to_le_bytes())
                }
            }
        }
    }
    out
}

/// VTK XML unstructured grid (vertex cells) with the columns as point data.
pub fn vtu_bytes(positions: &[[f64; 3]], columns: &[Column]) -> Result<Vec<u8>, String> {
    let n = positions.len();
    let pts: Vec<f32> = positions
        .iter()
        .flat_map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
        .collect();
    let mut attrs = Vec::new();
    for c in columns {
        let (name, elem, data) = match c {
            Column::F64(name, v) => (
                name,
                ElementType::Scalars {
                    num_comp: 1,
                    lookup_table: None,
                },
                IOBuffer::F32(v.iter().map(|&x| x as f32).collect()),
            ),
            Column::Vec3(name, v) => (
                name,
                ElementType::Vectors,
                IOBuffer::F32(
                    v.iter()
                        .flat_map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
                        .collect(),
                ),
            ),
            Column::U64(name, v) => (
                name,
                ElementType::Scalars {
                    num_comp: 1,
                    lookup_table: None,
                },
                IOBuffer::U64(v.to_vec()),
            ),
        };
        attrs.push(Attribute::DataArray(DataArray {
            name: name.to_string(),
            elem,
            data,
        }));
    }
    let vtk = Vtk {
        version: Version::new((1, 0)),
        byte_order: ByteOrder::LittleEndian,
        title: String::from("froth liquid frame"),
        file_path: None,
        data: DataSet::inline(UnstructuredGridPiece {
            points: IOBuffer::F32(pts),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity: (0..n as u64).collect(),
                    offsets: (1..=n as u64).collect(),
                },
                types: vec![CellType::Vertex; n],
            },
            data: Attributes {
                point: attrs,
                cell: Vec::new(),
            },
        }),
    };
    let mut out: Vec<u8> = Vec::new();
    vtk.write_xml(&mut out)
        .map_err(|e| format!("cannot encode VTU: {e}"))?;
    Ok(out)
}

/// A ParaView collection listing `(time, relative file)` entries.
pub fn pvd_bytes(entries: &[(f64, String)]) -> Vec<u8> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, f) in entries {
        s += &format!("    <DataSet timestep=\"{t:.9}\" group=\"\" part=\"0\" file=\"{f}\"/>\n");
    }
    s += "  </Collection>\n</VTKFile>\n";
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ply_layout() {
        let pos = [[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]];
        let rho = [1000.0, 1001.0];
        let ids = [7u64, 9];
        let b = ply_bytes(
            &pos,
            &[Column::F64("density", &rho), Column::U64("id", &ids)],
        );
        let text = String::from_utf8_lossy(&b);
        let end = text.find("end_header\n").unwrap() + "end_header\n".len();
        assert_eq!(b.len() - end, 2 * (12 + 4 + 4));
        let x1 = f32::from_le_bytes(b[end + 20..end + 24].try_into().unwrap());
        assert_eq!(x1, 3.0);
        let id0 = u32::from_le_bytes(b[end + 16..end + 20].try_into().unwrap());
        assert_eq!(id0, 7);
    }

    #[test]
    fn vtu_and_atomic_write() {
        let dir = std::env::temp_dir().join(format!("froth-io-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pos = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let v = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
        let bytes = vtu_bytes(&pos, &[Column::Vec3("velocity", &v)]).unwrap();
        let s = String::from_utf8_lossy(&bytes);
        assert!(s.contains("UnstructuredGrid") && s.contains("velocity"));
        let p = dir.join("a.vtu");
        write_atomic(&p, &bytes).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), bytes);
        assert!(!dir.join(".a.vtu.partial").exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
