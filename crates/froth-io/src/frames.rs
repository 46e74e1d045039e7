//! The frame files of a run directory: `liquid_NNNNN.{ply,vtu}` and, when the scene has
//! bubbles, `bubbles_NNNNN.{ply,vtu}`, each written atomically, with the `.pvd` collections
//! that index the VTU files by time.

use crate::{ply, vtu, write_atomic, IoError};
use froth_core::columns::Frame;
use froth_core::World;
use std::path::{Path, PathBuf};

/// A frame file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Ply,
    Vtk,
}

impl Format {
    /// "ply" or "vtk", as scene files name them.
    pub fn parse(name: &str) -> Option<Format> {
        match name {
            "ply" => Some(Format::Ply),
            "vtk" => Some(Format::Vtk),
            _ => None,
        }
    }
    pub fn extension(self) -> &'static str {
        match self {
            Format::Ply => "ply",
            Format::Vtk => "vtu",
        }
    }
}

/// The file name of frame `index` of `kind` ("liquid", "bubbles") in `format`.
pub fn file_name(kind: &str, index: usize, format: Format) -> String {
    format!("{kind}_{index:05}.{}", format.extension())
}

/// The bytes of `frame` in `format`.
pub fn encode(frame: &Frame, format: Format) -> Result<Vec<u8>, String> {
    match format {
        Format::Ply => Ok(ply::ply_bytes(frame)),
        Format::Vtk => vtu::vtu_bytes(frame),
    }
}

/// Writes frame `index` of `world` into `dir` in each format (bubbles first, then the liquid,
/// per format), every file atomically; returns the paths written.
pub fn write_frame(
    world: &mut World,
    dir: &Path,
    index: usize,
    formats: &[Format],
) -> Result<Vec<PathBuf>, IoError> {
    let derived = world.derived();
    let frames = world.frames(&derived);
    let mut written = Vec::new();
    for &f in formats {
        for frame in frames.iter().rev() {
            let path = dir.join(file_name(frame.kind, index, f));
            let bytes = encode(frame, f).map_err(|m| IoError::new(&path, m))?;
            write_atomic(&path, &bytes)?;
            written.push(path);
        }
    }
    Ok(written)
}
