//! VTK XML unstructured grid of a frame's points (vertex cells), the frame's columns as point
//! data: scalars and vectors as 32-bit floats, counts and flags as unsigned 64-bit integers.

use froth_core::columns::{ColumnData, Frame};
use vtkio::model::*;

fn scalars() -> ElementType {
    ElementType::Scalars {
        num_comp: 1,
        lookup_table: None,
    }
}

/// The VTU file of `frame`.
pub fn vtu_bytes(frame: &Frame) -> Result<Vec<u8>, String> {
    let n = frame.positions.len();
    let pts: Vec<f32> = frame
        .positions
        .iter()
        .flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])
        .collect();
    let mut attrs = Vec::new();
    for (name, _, d) in &frame.columns {
        let (elem, data) = match d {
            ColumnData::F64(v) => (
                scalars(),
                IOBuffer::F32(v.iter().map(|&x| x as f32).collect()),
            ),
            ColumnData::Vec3(v) => (
                ElementType::Vectors,
                IOBuffer::F32(
                    v.iter()
                        .flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])
                        .collect(),
                ),
            ),
            ColumnData::U64(v) => (scalars(), IOBuffer::U64(v.to_vec())),
            ColumnData::U32(v) => (
                scalars(),
                IOBuffer::U64(v.iter().map(|&x| x as u64).collect()),
            ),
            ColumnData::Bool(v) => (
                scalars(),
                IOBuffer::U64(v.iter().map(|&x| x as u64).collect()),
            ),
            ColumnData::U8(v) => (
                scalars(),
                IOBuffer::U64(v.iter().map(|&x| x as u64).collect()),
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
        title: format!("froth {} frame", frame.kind),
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
    if n == 0 {
        out = with_zero_cells(out);
    }
    Ok(out)
}

/// vtkio leaves `NumberOfCells` out of a piece without cells, and VTK's XML reader (so
/// ParaView and pyvista) and meshio then refuse the file; an empty frame (no liquid poured
/// yet, no bubble released yet) must read as zero points and zero cells.
fn with_zero_cells(xml: Vec<u8>) -> Vec<u8> {
    const POINTS: &[u8] = b"NumberOfPoints=\"0\"";
    let has_cells = xml.windows(14).any(|w| w == b"NumberOfCells=");
    match xml.windows(POINTS.len()).position(|w| w == POINTS) {
        Some(at) if !has_cells => {
            let end = at + POINTS.len();
            [&xml[..end], b" NumberOfCells=\"0\"", &xml[end..]].concat()
        }
        _ => xml,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use froth_core::DVec3;

    #[test]
    fn vtu_holds_the_columns() {
        let pos = [DVec3::ZERO, DVec3::X];
        let v = [DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.0, 5.0, 6.0)];
        let f = Frame {
            kind: "liquid",
            positions: &pos,
            columns: vec![("velocity", "m/s", ColumnData::Vec3(&v))],
        };
        let bytes = vtu_bytes(&f).unwrap();
        let s = String::from_utf8_lossy(&bytes);
        assert!(s.contains("UnstructuredGrid") && s.contains("velocity"));
    }

    /// An empty frame names its zero cells: without `NumberOfCells` VTK and meshio refuse it
    /// (the ale's first frames, before the stream lands and the first bubble is released).
    #[test]
    fn an_empty_frame_has_zero_cells() {
        let r: [f64; 0] = [];
        let f = Frame {
            kind: "bubbles",
            positions: &[],
            columns: vec![("radius", "m", ColumnData::F64(&r))],
        };
        let s = String::from_utf8(vtu_bytes(&f).unwrap()).unwrap();
        assert!(s.contains(r#"NumberOfPoints="0" NumberOfCells="0""#), "{s}");
        assert_eq!(s.matches("NumberOfCells").count(), 1);
    }
}
