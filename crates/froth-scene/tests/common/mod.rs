//! Helpers of the scene tests.
#![allow(dead_code)]

use froth_scene::{LoadedScene, Problem, SceneError};
use std::path::{Path, PathBuf};

/// A small scene that passes: a tank with a block of water.
pub const GOOD: &str = r#"
version = 1
[simulation]
end_time = 0.1
[liquid]
particle_radius = 0.01
[[fluid]]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
[[solid]]
shape = "container"
min = [0, 0, 0]
max = [0.1, 0.1, 0.2]
"#;

pub fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

pub fn shipped_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../python/froth/scenes")
}

/// A fresh directory for one test's files.
pub fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("froth-scene-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a temporary directory");
    d
}

pub fn load(text: &str) -> Result<LoadedScene, SceneError> {
    froth_scene::load_str(text, &data_dir().join("test.toml"), &[], false)
}

pub fn load_set(text: &str, sets: &[(&str, &str)]) -> Result<LoadedScene, SceneError> {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    froth_scene::load_str(text, &data_dir().join("test.toml"), &sets, false)
}

pub fn load_in(dir: &Path, text: &str) -> Result<LoadedScene, SceneError> {
    froth_scene::load_str(text, &dir.join("scene.toml"), &[], false)
}

/// The problems of a scene that must fail.
pub fn problems(r: Result<LoadedScene, SceneError>) -> Vec<Problem> {
    match r {
        Ok(_) => panic!("the scene passed; it must not"),
        Err(e) => {
            assert!(!e.problems.is_empty(), "a SceneError without problems");
            e.problems
        }
    }
}

/// The one problem reported for `field` (its message), failing with the whole report otherwise.
pub fn problem_at(r: Result<LoadedScene, SceneError>, field: &str) -> Problem {
    let e = match r {
        Ok(_) => panic!("the scene passed; `{field}` must be reported"),
        Err(e) => e,
    };
    let at: Vec<&Problem> = e.problems.iter().filter(|p| p.field == field).collect();
    assert_eq!(at.len(), 1, "expected one problem at `{field}`:\n{e}");
    at[0].clone()
}

/// GOOD with `line` added under `[section]` (created at the end when absent).
pub fn with(section: &str, line: &str) -> String {
    let head = format!("[{section}]\n");
    if let Some(i) = GOOD.find(&head) {
        let at = i + head.len();
        format!("{}{line}\n{}", &GOOD[..at], &GOOD[at..])
    } else {
        format!("{GOOD}\n{head}{line}\n")
    }
}
