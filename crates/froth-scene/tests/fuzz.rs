//! Fuzzed input: mutations of the shipped scenes' text, random `--set` pairs, random `[preview]`
//! tables, random unit strings, and random or structured-but-wrong OBJ and STL files.
//!
//! Properties: loading never panics, aborts or hangs (each case runs on its own thread and must
//! finish within `LIMIT`); every rejection is a `SceneError` whose problems all have a message;
//! every scene that loads builds, and its resolved text (`to_toml`) loads again to the same
//! scene. The mesh readers never panic, and what they accept has every index in range.
//!
//! `cargo test --release -p froth-scene --test fuzz` runs 256 cases per property (8 properties,
//! 2,048 inputs, about a second). For a long run:
//! `PROPTEST_CASES=20000 cargo test --release -p froth-scene --test fuzz` (160,000 inputs).

mod common;
use common::*;
use proptest::prelude::*;
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;

/// The most one case may take: a scene check is milliseconds; this is a hang.
const LIMIT: Duration = Duration::from_secs(20);

/// Runs `f` on its own thread: Err with the panic's message, or on a hang.
fn bounded<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Result<T, String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
        let _ = tx.send(r);
    });
    match rx.recv_timeout(LIMIT) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(p)) => Err(format!(
            "panicked: {}",
            p.downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default()
        )),
        Err(_) => Err(format!("ran past {LIMIT:?}")),
    }
}

/// The shipped scenes and the coverage scenes, with their paths (meshes resolve beside them).
fn seeds() -> &'static [(PathBuf, String)] {
    static SEEDS: std::sync::OnceLock<Vec<(PathBuf, String)>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut v = Vec::new();
        for dir in [shipped_dir(), data_dir()] {
            let mut d: Vec<PathBuf> = std::fs::read_dir(dir)
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|e| e == "toml"))
                .collect();
            d.sort();
            for p in d {
                let t = std::fs::read_to_string(&p).unwrap();
                v.push((p, t));
            }
        }
        v
    })
}

/// Every field's dotted path (list tables at index 0 and 1), for random keys.
fn field_paths() -> &'static [String] {
    static PATHS: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    PATHS.get_or_init(|| {
        let lists = [
            "fluid",
            "solid",
            "emitter",
            "bubbles.source",
            "render.camera",
            "solid.motion.keyframes",
        ];
        let mut v = Vec::new();
        for (_, prefix, fields) in froth_scene::docs::tables() {
            for f in fields {
                let mut p = if prefix.is_empty() {
                    f.key.to_string()
                } else {
                    format!("{prefix}.{}", f.key)
                };
                for l in lists {
                    let l0 = l.replace("solid.motion.keyframes", "solid[0].motion.keyframes");
                    if p.starts_with(&format!("{l}.")) {
                        p = p.replacen(l, &format!("{l0}[0]"), 1);
                    }
                }
                v.push(p);
            }
        }
        v.push("emitter[1].speed".into());
        v.push("solid.0.position".into());
        v
    })
}

/// Values that have broken parsers elsewhere: extremes, non-numbers, units, wrong types.
const VALUES: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "1e308",
    "-1e308",
    "1e-320",
    "5e-324",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "99999999999999999999999",
    "18446744073709551615",
    "0.1",
    "3.0",
    "1e6",
    "1e30",
    "true",
    "false",
    "\"\"",
    "\"x\"",
    "\"10 um\"",
    "\"-4 mm\"",
    "\"1e999 m\"",
    "\"nan m\"",
    "\"1.5 km/h\"",
    "\"3 mN/m\"",
    "\"2 kg\"",
    "\"5 1/cm^2\"",
    "\"1 min\"",
    "\"0.5 mPa s\"",
    "\"mug\"",
    "\"pint\"",
    "\"wcsph\"",
    "\"dfsph\"",
    "\"laminar\"",
    "\"mesh\"",
    "\"box\"",
    "\"glass\"",
    "\"container\"",
    "\"pour\"",
    "\"../x\"",
    "\"cube.obj\"",
    "\"cube.STL\"",
    "[]",
    "[0]",
    "[0, 0]",
    "[0, 0, 0]",
    "[1, 2, 3]",
    "[nan, 0, 0]",
    "[inf, 0, -1]",
    "[1e300, 1e300, 1e300]",
    "[\"a\", 1, 2]",
    "[[0, 0], [0.03, 0], [0.03, 0.1]]",
    "[\"ply\"]",
    "[\"ply\", \"vtk\", \"ply\"]",
    "{}",
    "{ x = 1 }",
    "{ model = \"laminar\", kinematic = 1e-4 }",
    "{ solver = \"wcsph\" }",
    "[{ time = 0 }]",
    "[{ time = 1 }, { time = 0 }]",
    "1979-05-27",
    "07:32:00",
    "'lit'",
];

const UNITS: &[&str] = &[
    "", "m", "cm", "mm", "um", "s", "ms", "us", "min", "m/s", "km/h", "kg/m^3", "g/L", "Pa s",
    "mPa*s", "cP", "N/m", "mN/m", "N", "uN", "1/s", "Hz", "1/min", "1/cm^2", "cSt", "m^2/s", "deg",
    "rad", "e", "em", "  mm", "mm ", "M", "µm", "m m", "/", "^", "1e", "é",
];

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => proptest::sample::select(VALUES).prop_map(str::to_string),
        1 => any::<f64>().prop_map(|f| if f.is_finite() { format!("{f:?}") } else { "nan".into() }),
        1 => any::<i64>().prop_map(|i| i.to_string()),
        1 => (any::<f64>(), proptest::sample::select(UNITS)).prop_map(|(f, u)| format!("\"{f} {u}\"")),
        1 => "[ -~]{0,12}".prop_map(|s| format!("{s:?}")),
    ]
}

#[derive(Clone, Debug)]
enum Mutation {
    FlipByte(usize, u8),
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    SetValue(usize, String),
    SwapValues(usize, usize),
    InsertKey(usize, String, String),
    Truncate(usize),
    /// Every number of a value line times a factor: mostly still a valid scene, so the build
    /// and the round trip are exercised too.
    Scale(usize, f64),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let key = prop_oneof![
        3 => proptest::sample::select(field_paths().to_vec()).prop_map(|p| p.rsplit('.').next().unwrap_or("x").to_string()),
        1 => "[a-z_]{1,12}",
        1 => "\"[a-z_.\\[\\]0-9]{1,20}\"",
    ];
    prop_oneof![
        2 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::FlipByte(i, b)),
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        4 => (any::<usize>(), value()).prop_map(|(i, v)| Mutation::SetValue(i, v)),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapValues(a, b)),
        2 => (any::<usize>(), key, value()).prop_map(|(i, k, v)| Mutation::InsertKey(i, k, v)),
        1 => any::<usize>().prop_map(Mutation::Truncate),
        6 => (any::<usize>(), 0.25f64..4.0).prop_map(|(i, f)| Mutation::Scale(i, f)),
    ]
}

/// The lines with a value (`key = value`), by index into `lines`.
fn value_lines(lines: &[String]) -> Vec<usize> {
    lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.contains('=') && !l.trim_start().starts_with('#'))
        .map(|(i, _)| i)
        .collect()
}

fn apply(text: &str, muts: &[Mutation]) -> Vec<u8> {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut bytes: Option<Vec<u8>> = None;
    for m in muts {
        let n = lines.len().max(1);
        match m {
            Mutation::FlipByte(i, b) => {
                let mut v = bytes
                    .take()
                    .unwrap_or_else(|| lines.join("\n").into_bytes());
                if !v.is_empty() {
                    let k = i % v.len();
                    v[k] ^= b | 1;
                }
                lines = String::from_utf8_lossy(&v)
                    .lines()
                    .map(str::to_string)
                    .collect();
                bytes = Some(v);
                continue;
            }
            Mutation::DeleteLine(i) if !lines.is_empty() => {
                lines.remove(i % n);
            }
            Mutation::DuplicateLine(i) if !lines.is_empty() => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Mutation::SwapLines(a, b) if !lines.is_empty() => lines.swap(a % n, b % n),
            Mutation::SetValue(i, v) => {
                let vl = value_lines(&lines);
                if !vl.is_empty() {
                    let k = vl[i % vl.len()];
                    let key = lines[k].split('=').next().unwrap_or("").to_string();
                    lines[k] = format!("{key}= {v}");
                }
            }
            Mutation::SwapValues(a, b) => {
                let vl = value_lines(&lines);
                if !vl.is_empty() {
                    let (x, y) = (vl[a % vl.len()], vl[b % vl.len()]);
                    let split = |l: &str| {
                        let (k, v) = l.split_once('=').unwrap_or((l, ""));
                        (k.to_string(), v.to_string())
                    };
                    let ((kx, vx), (ky, vy)) = (split(&lines[x]), split(&lines[y]));
                    lines[x] = format!("{kx}={vy}");
                    lines[y] = format!("{ky}={vx}");
                }
            }
            Mutation::InsertKey(i, k, v) => {
                lines.insert(i % (lines.len() + 1), format!("{k} = {v}"))
            }
            Mutation::Scale(i, f) => {
                let vl = value_lines(&lines);
                if !vl.is_empty() {
                    let k = vl[i % vl.len()];
                    lines[k] = scale_numbers(&lines[k], *f);
                }
            }
            Mutation::Truncate(i) => {
                let t = lines.join("\n");
                let mut cut = i % (t.len() + 1);
                while !t.is_char_boundary(cut) {
                    cut -= 1;
                }
                lines = t[..cut].lines().map(str::to_string).collect();
            }
            _ => {}
        }
        bytes = None;
    }
    bytes.unwrap_or_else(|| lines.join("\n").into_bytes())
}

/// `line` with each number after its `=` multiplied by `f`.
fn scale_numbers(line: &str, f: f64) -> String {
    let Some((key, value)) = line.split_once('=') else {
        return line.to_string();
    };
    let mut out = String::new();
    let mut num = String::new();
    let flush = |num: &mut String, out: &mut String| {
        if !num.is_empty() {
            match num.parse::<f64>() {
                Ok(x) => out.push_str(&format!("{:?}", x * f)),
                Err(_) => out.push_str(num),
            }
            num.clear();
        }
    };
    for c in value.chars() {
        if c.is_ascii_digit()
            || c == '.'
            || (!num.is_empty() && matches!(c, 'e' | 'E'))
            || (matches!(c, '-' | '+') && (num.is_empty() || num.ends_with(['e', 'E'])))
        {
            num.push(c);
        } else {
            flush(&mut num, &mut out);
            out.push(c);
        }
    }
    flush(&mut num, &mut out);
    format!("{key}={out}")
}

/// Loads, and checks the properties of the result: a rejection has problems with messages; a
/// scene that passes builds and round-trips.
fn check_load(
    text: String,
    path: PathBuf,
    sets: Vec<(String, String)>,
    preview: bool,
) -> Result<(), String> {
    let desc = format!("{} preview={preview} sets={sets:?}", path.display());
    let r = bounded(move || -> Result<(), String> {
        match froth_scene::load_str(&text, &path, &sets, preview) {
            Err(e) => {
                if e.problems.is_empty() {
                    return Err(format!("a SceneError without problems: {e}"));
                }
                if let Some(p) = e.problems.iter().find(|p| p.message.trim().is_empty()) {
                    return Err(format!("a problem without a message: {p:?}"));
                }
                let _ = e.to_string();
                Ok(())
            }
            Ok(l) => {
                froth_scene::build(&l, 1, None)
                    .map_err(|e| format!("passed load but not build: {e}"))?;
                let resolved = l.to_toml();
                let again = froth_scene::load_str(&resolved, &path, &[], false)
                    .map_err(|e| format!("the resolved scene does not load: {e}\n{resolved}"))?;
                let mut a = l.scene.clone();
                a.preview = toml::Table::new();
                for (so, sb) in a.solid.iter_mut().zip(&again.scene.solid) {
                    so.file = sb.file.clone();
                }
                if a != again.scene {
                    return Err(format!("the resolved scene differs:\n{resolved}"));
                }
                Ok(())
            }
        }
    });
    match r {
        Ok(Ok(())) => Ok(()),
        Ok(Err(m)) | Err(m) => Err(format!("{desc}: {m}")),
    }
}

fn config() -> ProptestConfig {
    // PROPTEST_CASES sets the cases per property (the default config reads it).
    ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_shipped_scenes(seed in 0usize..64, muts in proptest::collection::vec(mutation(), 1..5), preview in any::<bool>()) {
        let (path, text) = &seeds()[seed % seeds().len()];
        let bytes = apply(text, &muts);
        // Text that is not UTF-8 goes through `load`'s own check, from a file.
        let text = match String::from_utf8(bytes) {
            Ok(t) => t,
            Err(e) => {
                let d = tmp_dir("fuzz-utf8");
                let p = d.join("s.toml");
                std::fs::write(&p, e.as_bytes()).unwrap();
                let r = bounded(move || froth_scene::load(&p, &[], false).map(|_| ()));
                match r {
                    Ok(Err(e)) => prop_assert!(!e.problems.is_empty() && !e.problems[0].message.is_empty()),
                    Ok(Ok(())) => prop_assert!(false, "not UTF-8 but loaded"),
                    Err(m) => prop_assert!(false, "{m}"),
                }
                return Ok(());
            }
        };
        let r = check_load(text.clone(), path.clone(), Vec::new(), preview);
        prop_assert!(r.is_ok(), "{}\n--- scene:\n{text}", r.unwrap_err());
    }

    /// Numbers scaled only: mostly valid scenes, so what passes is built and round-tripped.
    #[test]
    fn scaled_shipped_scenes(seed in 0usize..64, scales in proptest::collection::vec((any::<usize>(), 0.25f64..4.0), 1..4), preview in any::<bool>()) {
        let (path, text) = &seeds()[seed % seeds().len()];
        let muts: Vec<Mutation> = scales.into_iter().map(|(i, f)| Mutation::Scale(i, f)).collect();
        let text = String::from_utf8(apply(text, &muts)).expect("scaling keeps UTF-8");
        let r = check_load(text.clone(), path.clone(), Vec::new(), preview);
        prop_assert!(r.is_ok(), "{}\n--- scene:\n{text}", r.unwrap_err());
    }

    #[test]
    fn random_set_pairs(seed in 0usize..64, pairs in proptest::collection::vec((
        prop_oneof![
            4 => proptest::sample::select(field_paths().to_vec()),
            1 => "[a-z_.\\[\\]0-9]{0,24}",
        ],
        prop_oneof![4 => value(), 1 => "[ -~]{0,16}"],
    ), 1..5), preview in any::<bool>()) {
        let (path, text) = &seeds()[seed % seeds().len()];
        let sets: Vec<(String, String)> = pairs.into_iter().map(|(k, v)| (k, v.trim_matches('"').to_string())).collect();
        let r = check_load(text.clone(), path.clone(), sets, preview);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    #[test]
    fn random_preview_tables(seed in 0usize..64, entries in proptest::collection::vec((
        prop_oneof![
            4 => proptest::sample::select(field_paths().to_vec()),
            1 => "[a-z_.\\[\\]0-9]{1,24}",
        ],
        value(),
    ), 0..5), preview in any::<bool>()) {
        let (path, text) = &seeds()[seed % seeds().len()];
        // The shipped [preview] table is replaced by the random one.
        let base = match text.find("\n[preview]") {
            Some(i) => {
                let rest = &text[i + 1..];
                let end = rest[1..].find("\n[").map(|j| i + 2 + j).unwrap_or(text.len());
                format!("{}{}", &text[..i], &text[end..])
            }
            None => text.clone(),
        };
        let mut table = String::from("\n[preview]\n");
        for (k, v) in &entries {
            table.push_str(&format!("{:?} = {v}\n", k));
        }
        let r = check_load(format!("{base}{table}"), path.clone(), Vec::new(), preview);
        prop_assert!(r.is_ok(), "{}\n--- preview:\n{table}", r.unwrap_err());
    }

    #[test]
    fn random_unit_strings(num in prop_oneof![
        any::<f64>().prop_map(|f| format!("{f}")),
        any::<i64>().prop_map(|i| i.to_string()),
        "[0-9.eE+-]{0,12}",
        "[ -~]{0,8}",
    ], unit in prop_oneof![proptest::sample::select(UNITS).prop_map(str::to_string), "[ -~]{0,6}"], space in any::<bool>()) {
        let s = format!("{num}{}{unit}", if space { " " } else { "" });
        let t = s.clone();
        let r = bounded(move || {
            use froth_scene::units::*;
            let _ = parse_quantity::<LengthDim>(&t);
            let _ = parse_quantity::<TimeDim>(&t);
            let _ = parse_quantity::<SpeedDim>(&t);
            let _ = parse_quantity::<FrequencyDim>(&t);
            let _ = parse_quantity::<AngleDim>(&t);
            parse_quantity::<AreaDensityDim>(&t).err().map(|e| e.is_empty())
        });
        prop_assert!(matches!(r, Ok(None) | Ok(Some(false))), "{s:?}: {r:?}");
        // Decimal factors are exact: k um is the double nearest k·1e-6.
        if let Ok(k) = num.parse::<f64>() {
            if k.is_finite() && !num.contains(['e', 'E']) && num.len() < 24 {
                let got = froth_scene::units::parse_quantity::<froth_scene::units::LengthDim>(&format!("{num} um"));
                let want: f64 = format!("{num}e-6").parse().unwrap();
                prop_assert_eq!(got, Ok(want), "{} um", num);
            }
        }
    }

    #[test]
    fn random_and_structured_obj_files(lines in proptest::collection::vec(obj_line(), 0..40), raw in proptest::collection::vec(any::<u8>(), 0..200), kind in 0u8..3, edits in proptest::collection::vec((any::<usize>(), obj_line(), 0u8..3), 0..3)) {
        let data = match kind {
            0 => raw,
            1 => lines.join("\n").into_bytes(),
            // The closed cube with a few lines deleted, replaced or added: some still pass.
            _ => {
                let mut cube: Vec<String> = include_str!("data/cube.obj").lines().map(str::to_string).collect();
                for (at, line, op) in edits {
                    let n = cube.len();
                    match op {
                        0 => { cube.remove(at % n); }
                        1 => cube[at % n] = line,
                        _ => cube.insert(at % (n + 1), line),
                    }
                }
                cube.join("\n").into_bytes()
            }
        };
        check_mesh_bytes(data, "m.obj")?;
    }

    #[test]
    fn random_and_structured_stl_files(kind in 0u8..4, count in any::<u32>(), tris in proptest::collection::vec(any::<[f32; 9]>(), 0..20), raw in proptest::collection::vec(any::<u8>(), 0..300), ascii in proptest::collection::vec(stl_line(), 0..30)) {
        let data = match kind {
            0 => raw,
            1 => binary_stl(count, &tris),
            2 => binary_stl(tris.len() as u32, &tris),
            _ => format!("solid x\n{}\n", ascii.join("\n")).into_bytes(),
        };
        check_mesh_bytes(data, "m.stl")?;
    }

    /// Well-formed meshes are read as the former readers (tobj, stl_io) read them.
    #[test]
    fn well_formed_meshes_read_as_before(verts in proptest::collection::vec(any::<[i16; 3]>(), 3..12), faces in proptest::collection::vec((any::<usize>(), any::<usize>(), any::<usize>(), any::<usize>(), 3usize..5), 1..12), groups in proptest::collection::vec(any::<usize>(), 0..3)) {
        let n = verts.len();
        let mut text = String::new();
        for v in &verts {
            text.push_str(&format!("v {} {} {}\n", v[0] as f32 / 64.0, v[1] as f32 / 64.0, v[2] as f32 / 64.0));
        }
        for (k, (a, b, c, d, arity)) in faces.iter().enumerate() {
            if groups.contains(&k) {
                text.push_str(&format!("o part{k}\n"));
            }
            let idx = [a % n + 1, b % n + 1, c % n + 1, d % n + 1];
            // Relative indices too: -1 is the last vertex.
            let shown: Vec<String> = idx[..*arity].iter().enumerate()
                .map(|(j, i)| if (k + j) % 3 == 0 { format!("-{}", n + 1 - i) } else { i.to_string() }).collect();
            text.push_str(&format!("f {}\n", shown.join(" ")));
        }
        let ours = froth_scene::mesh::parse_obj(text.as_bytes()).map_err(TestCaseError::fail)?;
        let d = tmp_dir("fuzz-tobj");
        let p = d.join("m.obj");
        std::fs::write(&p, &text).unwrap();
        let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
        let (models, _) = tobj::load_obj(&p, &opts).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let mut verts_t = Vec::new();
        let mut tris_t = Vec::new();
        for m in models {
            let base = verts_t.len() as u32;
            verts_t.extend(m.mesh.positions.chunks(3).map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]));
            tris_t.extend(m.mesh.indices.chunks(3).map(|t| [base + t[0], base + t[1], base + t[2]]));
        }
        prop_assert_eq!(ours.vertices.iter().map(|v| v.to_array()).collect::<Vec<_>>(), verts_t, "{}", text);
        prop_assert_eq!(&ours.triangles, &tris_t, "{}", text);
        // And a binary STL of the same triangles as stl_io reads it.
        let tris: Vec<[f32; 9]> = ours.triangles.iter().map(|t| {
            let mut a = [0f32; 9];
            for (j, i) in t.iter().enumerate() {
                let v = ours.vertices[*i as usize];
                a[3 * j..3 * j + 3].copy_from_slice(&[v.x as f32, v.y as f32, v.z as f32]);
            }
            a
        }).collect();
        let stl = binary_stl(tris.len() as u32, &tris);
        let ours = froth_scene::mesh::parse_stl(&stl).map_err(TestCaseError::fail)?;
        let theirs = stl_io::read_stl(&mut std::io::Cursor::new(stl)).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(ours.vertices.iter().map(|v| v.to_array()).collect::<Vec<_>>(), theirs.vertices.iter().map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]).collect::<Vec<_>>());
        prop_assert_eq!(ours.triangles, theirs.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect::<Vec<_>>());
    }
}

fn obj_line() -> impl Strategy<Value = String> {
    let num = prop_oneof![
        4 => (-100i32..100).prop_map(|i| format!("{}", i as f32 / 10.0)),
        1 => proptest::sample::select(&["nan", "inf", "-inf", "1e39", "1e-50", "x", "", "0x1", "1,5"][..]).prop_map(str::to_string),
    ];
    let index = prop_oneof![
        4 => (1i64..12).prop_map(|i| i.to_string()),
        1 => proptest::sample::select(&["0", "-1", "-12", "99999999999999999999", "9223372036854775807", "-9223372036854775808", "1/2", "1//3", "1/2/3", "/1", "1/2/3/4", "a", ""][..]).prop_map(str::to_string),
    ];
    prop_oneof![
        4 => proptest::collection::vec(num, 0..8).prop_map(|v| format!("v {}", v.join(" "))),
        4 => proptest::collection::vec(index, 0..7).prop_map(|v| format!("f {}", v.join(" "))),
        1 => Just("vt 0 0".to_string()),
        1 => Just("vn 0 0 1".to_string()),
        1 => proptest::sample::select(&["o a", "g", "usemtl x", "mtllib nowhere.mtl", "# c", "l 1 2", "s off", "\\", "v", "f"][..]).prop_map(str::to_string),
        1 => "[ -~]{0,20}",
    ]
}

fn stl_line() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => Just("facet normal 0 0 1".to_string()),
        2 => Just("outer loop".to_string()),
        4 => proptest::collection::vec(proptest::sample::select(&["0", "1", "-1", "nan", "inf", "1e39", "x", "0.5"][..]), 0..5)
            .prop_map(|v| format!("vertex {}", v.join(" "))),
        2 => Just("endloop".to_string()),
        2 => Just("endfacet".to_string()),
        1 => Just("endsolid x".to_string()),
        1 => "[ -~]{0,20}",
    ]
}

fn binary_stl(count: u32, tris: &[[f32; 9]]) -> Vec<u8> {
    let mut d = b"froth fuzz".to_vec();
    d.resize(80, b' ');
    d.extend_from_slice(&count.to_le_bytes());
    for t in tris {
        d.extend_from_slice(&[0u8; 12]);
        for x in t {
            d.extend_from_slice(&x.to_le_bytes());
        }
        d.extend_from_slice(&[0u8; 2]);
    }
    d
}

/// A mesh file's bytes: the readers never panic, what they accept indexes only its vertices,
/// the checks never panic, and a scene naming the file loads or is rejected with a message.
fn check_mesh_bytes(data: Vec<u8>, name: &'static str) -> Result<(), TestCaseError> {
    let d = data.clone();
    let r = bounded(move || {
        let m = if name.ends_with(".obj") {
            froth_scene::mesh::parse_obj(&d)
        } else {
            froth_scene::mesh::parse_stl(&d)
        };
        if let Ok(m) = &m {
            let n = m.vertices.len() as u32;
            assert!(
                m.triangles.iter().flatten().all(|&i| i < n),
                "an index past the vertices"
            );
            let _ = froth_scene::mesh::closed_outward(m, 1.0);
        }
    });
    prop_assert!(
        r.is_ok(),
        "{:?}: {}",
        String::from_utf8_lossy(&data),
        r.unwrap_err()
    );
    let dir =
        tmp_dir(&format!("fuzz-mesh-{:?}", std::thread::current().id()).replace(['(', ')'], ""));
    std::fs::write(dir.join(name), &data).unwrap();
    let text =
        format!("{GOOD}\n[[solid]]\nshape = \"mesh\"\nfile = \"{name}\"\nposition = [0.3, 0, 0]\n");
    let r = check_load(text, dir.join("scene.toml"), Vec::new(), false);
    prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    Ok(())
}
