//! `build` gives exactly the engine parameters it gave when the snapshot was taken, for every
//! shipped scene at full and preview resolution and for the coverage scenes of tests/data (every
//! method, shape, motion and bubble field away from its default). The snapshot is the `Debug`
//! text of `WorldParams`, whose floats print in shortest round-trip form: equal text means equal
//! bits, so the simulation's frames stay byte-identical.
//!
//! After an intended change of the built parameters: `FROTH_BLESS=1 cargo test -p froth-scene
//! --test build_snapshot`, and review the diff of tests/build_snapshot.txt.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The scenes of the snapshot, in a fixed order.
pub fn scene_files() -> Vec<PathBuf> {
    let mut shipped: Vec<PathBuf> = std::fs::read_dir(root().join("python/froth/scenes"))
        .expect("the shipped scenes")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    shipped.sort();
    let mut data: Vec<PathBuf> =
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data"))
            .expect("tests/data")
            .map(|e| e.expect("a directory entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
    data.sort();
    shipped.extend(data);
    shipped
}

fn snapshot() -> String {
    let mut out = String::new();
    for path in scene_files() {
        for preview in [false, true] {
            let loaded = froth_scene::load(&path, &[], preview)
                .unwrap_or_else(|e| panic!("{} does not load: {e}", path.display()));
            let params = froth_scene::build(&loaded, 0, None)
                .unwrap_or_else(|e| panic!("{} does not build: {e}", path.display()));
            let name = path.file_name().unwrap().to_string_lossy();
            out.push_str(&format!("== {name} preview={preview}\n{params:#?}\n"));
        }
    }
    // The thread count and seed arguments of build.
    let loaded = froth_scene::load(&root().join("python/froth/scenes/tank.toml"), &[], true)
        .expect("tank loads");
    let params = froth_scene::build(&loaded, 3, Some(7)).expect("tank builds");
    out.push_str(&format!("== tank.toml threads=3 seed=7\n{params:#?}\n"));
    out
}

#[test]
fn build_gives_the_snapshot_params() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/build_snapshot.txt");
    let now = snapshot();
    if std::env::var_os("FROTH_BLESS").is_some() {
        std::fs::write(&file, &now).expect("write the snapshot");
        return;
    }
    let then =
        std::fs::read_to_string(&file).expect("tests/build_snapshot.txt (FROTH_BLESS=1 writes it)");
    if now != then {
        let first = now
            .lines()
            .zip(then.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(now.lines().count().min(then.lines().count()));
        panic!(
            "build differs from the snapshot from line {}:\n now: {}\nthen: {}",
            first + 1,
            now.lines().nth(first).unwrap_or("(end)"),
            then.lines().nth(first).unwrap_or("(end)")
        );
    }
}
