//! Checkpoints: the whole persistent state of a world (`froth_core::State`: every store with
//! every stored column of its table, the bonds, the site states, the body poses, time, step,
//! ids, counters, emitter progress and the bubble grid's box), so that a resumed run continues
//! exactly as the uninterrupted one. Random numbers are counter based (`froth_core::random`):
//! the seed (in the scene) and the step (in the counters) are all their state.
//!
//! File layout (`RUN_DIR/checkpoints/frame_NNNNN.ckpt`):
//!   0   8 bytes  magic "FROTHCKP"
//!   8   u32 LE   format version (`FORMAT`)
//!   12  u64 LE   body length L
//!   20  L bytes  body: postcard (serde) of the header and the state
//!   20+L u32 LE  CRC-32 (IEEE) of everything before it
//! The checksum is verified before the body is read. The header names the engine (its version
//! and a fingerprint of the stores' column tables) and holds the run's resolved scene, so a
//! changed scene or engine is refused with the difference named. A checkpoint is read back
//! and checked before older ones are deleted; the newest two are kept.

use crate::{write_atomic, IoError};
use froth_core::State;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"FROTHCKP";
/// Version of the file layout and of the body's serde shape.
pub const FORMAT: u32 = 2;
/// Checkpoints kept in a run directory.
pub const KEEP: usize = 2;

/// What a checkpoint says about itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// `engine_id()` of the engine that wrote it.
    pub engine: String,
    /// The run's resolved scene (its `scene.toml`).
    pub scene: String,
    /// The frame it was written after, and the times of frames 0..=frame.
    pub frame: u64,
    pub frame_times: Vec<f64>,
    pub time: f64,
    pub steps: u64,
    pub n_liquid: u64,
    pub n_bubbles: u64,
}

#[derive(Serialize, Deserialize)]
struct Body<'a> {
    header: Cow<'a, Header>,
    state: State<'a>,
}

/// The engine's identity: its version and a fingerprint of the stores' column tables (a
/// changed attribute changes the state's layout).
pub fn engine_id() -> String {
    let mut h = crc32fast::Hasher::new();
    for store in froth_core::output::STORES {
        for c in froth_core::output::table(store).expect("a store") {
            h.update(format!("{store}.{}:{}:{};", c.name, c.kind.name(), c.stored).as_bytes());
        }
    }
    format!(
        "froth {} (checkpoint format {FORMAT}, stores {:08x})",
        env!("CARGO_PKG_VERSION"),
        h.finalize()
    )
}

/// The header of a checkpoint of `state` written after frame `frame`.
pub fn header(state: &State, scene: &str, frame: u64, frame_times: Vec<f64>) -> Header {
    Header {
        engine: engine_id(),
        scene: scene.to_string(),
        frame,
        frame_times,
        time: state.time,
        steps: state.counters.steps,
        n_liquid: state.liquid.particles.len() as u64,
        n_bubbles: state.carbonation.bubbles.len() as u64,
    }
}

/// The bytes of a checkpoint file.
pub fn encode(header: &Header, state: &State) -> Vec<u8> {
    let body = postcard::to_stdvec(&Body {
        header: Cow::Borrowed(header),
        state: state.clone(),
    })
    .expect("a state serialises");
    let mut out = Vec::with_capacity(body.len() + 24);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&body);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Reads a checkpoint file's bytes, checking the magic, the version and the checksum first.
pub fn decode(bytes: &[u8]) -> Result<(Header, State<'static>), String> {
    if bytes.len() < 24 || &bytes[..8] != MAGIC {
        return Err("not a froth checkpoint (no FROTHCKP header)".into());
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != FORMAT {
        return Err(format!(
            "checkpoint format {version}; this froth reads format {FORMAT} ({})",
            engine_id()
        ));
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let end = 20u64
        .checked_add(len)
        .filter(|&e| e + 4 == bytes.len() as u64);
    let Some(end) = end else {
        return Err(format!(
            "the file is {} bytes, its header says {} (truncated or damaged)",
            bytes.len(),
            len.saturating_add(24)
        ));
    };
    let end = end as usize;
    let stored = u32::from_le_bytes(bytes[end..end + 4].try_into().expect("4 bytes"));
    let crc = crc32fast::hash(&bytes[..end]);
    if crc != stored {
        return Err(format!(
            "checksum mismatch (stored {stored:08x}, computed {crc:08x}): the file is damaged"
        ));
    }
    let body: Body =
        postcard::from_bytes(&bytes[20..end]).map_err(|e| format!("cannot read its state: {e}"))?;
    Ok((body.header.into_owned(), body.state))
}

/// Reads the checkpoint at `path`.
pub fn read(path: &Path) -> Result<(Header, State<'static>), IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::read(path, e))?;
    decode(&bytes).map_err(|m| IoError::new(path, m))
}

/// The checkpoint folder of a run directory.
pub fn folder(run_dir: &Path) -> PathBuf {
    run_dir.join("checkpoints")
}

/// The checkpoints of a run directory, by frame, oldest first.
pub fn list(run_dir: &Path) -> Vec<(u64, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(folder(run_dir)) else {
        return Vec::new();
    };
    let mut out: Vec<(u64, PathBuf)> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let frame = name
                .strip_prefix("frame_")?
                .strip_suffix(".ckpt")?
                .parse()
                .ok()?;
            Some((frame, e.path()))
        })
        .collect();
    out.sort();
    out
}

/// Writes a checkpoint into `run_dir`, reads it back, and only then deletes all but the newest
/// `KEEP`. Returns its path.
pub fn save(run_dir: &Path, header: &Header, state: &State) -> Result<PathBuf, IoError> {
    let dir = folder(run_dir);
    std::fs::create_dir_all(&dir).map_err(|e| IoError::write(&dir, e))?;
    let path = dir.join(format!("frame_{:05}.ckpt", header.frame));
    let bytes = encode(header, state);
    write_atomic(&path, &bytes)?;
    let (back, _) = read(&path)?;
    if &back != header {
        return Err(IoError::new(
            &path,
            "read back, it differs from what was written",
        ));
    }
    let all = list(run_dir);
    if all.len() > KEEP {
        for (_, old) in &all[..all.len() - KEEP] {
            std::fs::remove_file(old).map_err(|e| {
                IoError::new(old, format!("cannot remove this older checkpoint: {e}"))
            })?;
        }
    }
    Ok(path)
}

/// The newest checkpoint of `run_dir` that reads back whole, and the problems of any newer
/// ones that do not.
#[allow(clippy::type_complexity)]
pub fn latest(run_dir: &Path) -> (Option<(PathBuf, Header, State<'static>)>, Vec<IoError>) {
    let mut damaged = Vec::new();
    for (_, path) in list(run_dir).into_iter().rev() {
        match read(&path) {
            Ok((h, s)) => return (Some((path, h, s)), damaged),
            Err(e) => damaged.push(e),
        }
    }
    (None, damaged)
}

/// Whether a checkpoint with `header` may resume a run of the resolved scene `scene` with
/// this engine; the message says what differs.
pub fn compatible(header: &Header, scene: &str) -> Result<(), String> {
    if header.engine != engine_id() {
        return Err(format!(
            "it was written by {}, this is {}: resume it with that version, or run the scene again",
            header.engine,
            engine_id()
        ));
    }
    if header.scene != scene {
        let (a, b): (Vec<&str>, Vec<&str>) =
            (header.scene.lines().collect(), scene.lines().collect());
        let k = (0..a.len().max(b.len()))
            .find(|&k| a.get(k) != b.get(k))
            .unwrap_or(0);
        return Err(format!(
            "the scene changed since it was written: line {} was `{}`, is `{}`; run the scene again instead",
            k + 1,
            a.get(k).unwrap_or(&"(none)"),
            b.get(k).unwrap_or(&"(none)")
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use froth_core::params::{FluidBlock, WorldParams};
    use froth_core::{DVec3, World};

    fn world() -> World {
        let mut p = WorldParams {
            threads: 1,
            ..Default::default()
        };
        p.liquid.particle_radius = 0.01;
        p.fluid_blocks = vec![FluidBlock {
            min: DVec3::ZERO,
            max: DVec3::splat(0.1),
            velocity: DVec3::ZERO,
            gas: 0.1,
        }];
        World::new(p).unwrap()
    }

    #[test]
    fn round_trip_and_damage_is_found() {
        let mut w = world();
        for _ in 0..3 {
            w.step(1e-3).unwrap();
        }
        let st = w.state();
        let h = header(&st, "scene text", 2, vec![0.0, 1e-3, 2e-3]);
        let bytes = encode(&h, &st);
        let (h2, s2) = decode(&bytes).unwrap();
        assert_eq!(h2, h);
        assert_eq!(s2.liquid.particles.x, w.liquid().x);
        assert_eq!(s2.counters.steps, 3);
        // Every byte flip is caught by the checksum (or the header checks before it).
        for k in [0, 9, 15, 30, bytes.len() / 2, bytes.len() - 1] {
            let mut bad = bytes.clone();
            bad[k] ^= 0x40;
            assert!(decode(&bad).is_err(), "flip at {k} not found");
        }
        assert!(decode(&bytes[..bytes.len() - 10]).is_err());
        assert!(compatible(&h2, "scene text").is_ok());
        let e = compatible(&h2, "other text").unwrap_err();
        assert!(
            e.contains("line 1 was `scene text`, is `other text`"),
            "{e}"
        );
    }

    #[test]
    fn save_keeps_the_newest_two() {
        let dir = std::env::temp_dir().join(format!("froth-ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut w = world();
        for frame in 0..4 {
            w.step(1e-3).unwrap();
            let st = w.state();
            save(&dir, &header(&st, "s", frame, vec![]), &st).unwrap();
        }
        let frames: Vec<u64> = list(&dir).into_iter().map(|(f, _)| f).collect();
        assert_eq!(frames, vec![2, 3]);
        // A damaged newest falls back to the one before, and says why.
        std::fs::write(folder(&dir).join("frame_00003.ckpt"), b"FROTHCKP garbage").unwrap();
        let (ok, damaged) = latest(&dir);
        assert_eq!(ok.unwrap().1.frame, 2);
        assert_eq!(damaged.len(), 1);
        std::fs::remove_dir_all(&dir).ok();
    }
}
