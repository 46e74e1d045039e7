//! froth-io: what a run writes, and how it is written.
//!
//! - frames (`frames`): for every moment written, the liquid and (when the scene has bubbles)
//!   the bubbles as binary little-endian PLY (read by Blender, Houdini, ParaView, meshio,
//!   plyfile) and as VTK XML unstructured grids (`.vtu`, vertex cells, ParaView and VisIt),
//!   indexed by `.pvd` collections with the frame times. The columns and their order come from
//!   the stores' column tables (`froth_core::columns`), so a new attribute reaches the files
//!   without any change here;
//! - checkpoints (`checkpoint`): the whole persistent state of a world, versioned, with a
//!   checksum, read back before the previous one is deleted;
//! - atomic writes: every file is written to a temporary name in the same folder and renamed
//!   into place, so a run that is killed leaves either the old file or the new one, never
//!   half of one.
//!
//! Why PLY is written here and not with a PLY crate: the crates model an element as a map of
//! named properties, one heap object per particle; a binary PLY is a short header and a packed
//! array, written here in one pass. VTU goes through vtkio.

pub mod checkpoint;
pub mod frames;
pub mod ply;
pub mod vtu;

use std::io::Write;
use std::path::{Path, PathBuf};

/// A file that could not be written or read, with its path (the message names it).
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct IoError {
    pub path: PathBuf,
    pub message: String,
    #[source]
    pub source: Option<std::io::Error>,
}

impl IoError {
    /// "PATH: what is wrong with it".
    pub fn new(path: &Path, what: impl std::fmt::Display) -> Self {
        IoError {
            path: path.to_path_buf(),
            message: format!("{}: {what}", path.display()),
            source: None,
        }
    }
    /// "cannot write PATH: the system's reason".
    pub fn write(path: &Path, e: std::io::Error) -> Self {
        IoError {
            path: path.to_path_buf(),
            message: format!("cannot write {}: {e}", path.display()),
            source: Some(e),
        }
    }
    /// "cannot read PATH: the system's reason".
    pub fn read(path: &Path, e: std::io::Error) -> Self {
        IoError {
            path: path.to_path_buf(),
            message: format!("cannot read {}: {e}", path.display()),
            source: Some(e),
        }
    }
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, flushed to disk,
/// then renamed). On failure the temporary file is removed and `path` is untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("frame");
    let tmp: PathBuf = dir.join(format!(".{name}.partial"));
    let written = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        IoError::write(path, e)
    })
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
    fn atomic_write_replaces_or_leaves_the_file() {
        let dir = std::env::temp_dir().join(format!("froth-io-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.bin");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert!(!dir.join(".a.bin.partial").exists());
        // Into a folder that does not exist: an error naming the path, nothing left behind.
        let bad = dir.join("missing").join("b.bin");
        let e = write_atomic(&bad, b"x").unwrap_err();
        assert_eq!(e.path, bad);
        std::fs::remove_dir_all(&dir).ok();
    }
}
