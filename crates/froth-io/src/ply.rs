//! Binary little-endian PLY of a frame's points: x, y, z, then the frame's columns in order
//! (scalars as float, vectors as three floats NAME_x/_y/_z, counts and flags as uint). A
//! header comment gives each column's SI unit, from the store's column table.

use froth_core::columns::{ColumnData, Frame};

fn property(name: &str, d: &ColumnData, header: &mut String) {
    match d {
        ColumnData::F64(_) => *header += &format!("property float {name}\n"),
        ColumnData::Vec3(_) => {
            for axis in ["x", "y", "z"] {
                *header += &format!("property float {name}_{axis}\n");
            }
        }
        ColumnData::U64(_) | ColumnData::U32(_) | ColumnData::Bool(_) => {
            *header += &format!("property uint {name}\n")
        }
        ColumnData::U8(_) => *header += &format!("property uchar {name}\n"),
    }
}

fn bytes_per_item(d: &ColumnData) -> usize {
    match d {
        ColumnData::Vec3(_) => 12,
        ColumnData::U8(_) => 1,
        _ => 4,
    }
}

fn value(d: &ColumnData, i: usize, out: &mut Vec<u8>) {
    match d {
        ColumnData::F64(v) => out.extend_from_slice(&(v[i] as f32).to_le_bytes()),
        ColumnData::Vec3(v) => {
            for a in 0..3 {
                out.extend_from_slice(&(v[i][a] as f32).to_le_bytes());
            }
        }
        ColumnData::U64(v) => {
            out.extend_from_slice(&(v[i].min(u32::MAX as u64) as u32).to_le_bytes())
        }
        ColumnData::U32(v) => out.extend_from_slice(&v[i].to_le_bytes()),
        ColumnData::Bool(v) => out.extend_from_slice(&(v[i] as u32).to_le_bytes()),
        ColumnData::U8(v) => out.push(v[i]),
    }
}

/// The PLY file of `frame`.
pub fn ply_bytes(frame: &Frame) -> Vec<u8> {
    let n = frame.positions.len();
    let units: Vec<String> = frame
        .columns
        .iter()
        .map(|(name, unit, _)| format!("{name} {unit}"))
        .collect();
    let mut header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment froth {kind} frame, SI units\n\
         comment units: x y z m; {}\nelement vertex {n}\n\
         property float x\nproperty float y\nproperty float z\n",
        units.join("; "),
        kind = frame.kind,
    );
    for (name, _, d) in &frame.columns {
        assert_eq!(
            d.len(),
            n,
            "column {name} has {} values for {n} points",
            d.len()
        );
        property(name, d, &mut header);
    }
    header += "end_header\n";
    let mut out = header.into_bytes();
    let per = 12
        + frame
            .columns
            .iter()
            .map(|(_, _, d)| bytes_per_item(d))
            .sum::<usize>();
    out.reserve(n * per);
    for i in 0..n {
        let p = frame.positions[i];
        for a in 0..3 {
            out.extend_from_slice(&(p[a] as f32).to_le_bytes());
        }
        for (_, _, d) in &frame.columns {
            value(d, i, &mut out);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use froth_core::DVec3;

    #[test]
    fn ply_layout() {
        let pos = [DVec3::new(0.0, 1.0, 2.0), DVec3::new(3.0, 4.0, 5.0)];
        let rho = [1000.0, 1001.0];
        let ids = [7u64, 9];
        let f = Frame {
            kind: "liquid",
            positions: &pos,
            columns: vec![
                ("density", "kg/m^3", ColumnData::F64(&rho)),
                ("id", "1", ColumnData::U64(&ids)),
            ],
        };
        let b = ply_bytes(&f);
        let text = String::from_utf8_lossy(&b);
        assert!(
            text.contains("comment units: x y z m; density kg/m^3; id 1\n"),
            "{text}"
        );
        let end = text.find("end_header\n").unwrap() + "end_header\n".len();
        assert_eq!(b.len() - end, 2 * (12 + 4 + 4));
        let x1 = f32::from_le_bytes(b[end + 20..end + 24].try_into().unwrap());
        assert_eq!(x1, 3.0);
        let id0 = u32::from_le_bytes(b[end + 16..end + 20].try_into().unwrap());
        assert_eq!(id0, 7);
    }

    /// The header names what the frame holds: bubble frames said "froth liquid frame".
    #[test]
    fn the_header_names_the_frame_kind() {
        let f = Frame {
            kind: "bubbles",
            positions: &[],
            columns: vec![],
        };
        let text = String::from_utf8_lossy(&ply_bytes(&f)).to_string();
        assert!(
            text.contains("comment froth bubbles frame, SI units\n"),
            "{text}"
        );
    }
}
