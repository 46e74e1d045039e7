//! Reading scenes: the resolved scene round-trips, the pressure table is tagged by its solver,
//! messages name the field, its line, the value and what is allowed.

mod common;
use common::*;
use froth_scene::schema::Pressure;
use std::path::PathBuf;

fn every_scene() -> Vec<PathBuf> {
    let mut v = Vec::new();
    for dir in [shipped_dir(), data_dir()] {
        let mut d: Vec<PathBuf> = std::fs::read_dir(dir)
            .expect("a scene directory")
            .map(|e| e.expect("an entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        d.sort();
        v.extend(d);
    }
    v
}

/// Loading the resolved scene (`to_toml`) again gives the same scene and the same engine
/// parameters, for every shipped and test scene at full and preview resolution.
#[test]
fn resolved_scene_round_trips() {
    for path in every_scene() {
        for preview in [false, true] {
            let a = froth_scene::load(&path, &[], preview)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let text = a.to_toml();
            let b = froth_scene::load_str(&text, &path, &[], false).unwrap_or_else(|e| {
                panic!("{} resolved does not load: {e}\n{text}", path.display())
            });
            // Mesh files are written by absolute path; all else is the same scene.
            let mut sa = a.scene.clone();
            for (so, sb) in sa.solid.iter_mut().zip(&b.scene.solid) {
                if let (Some(fa), Some(fb)) = (&so.file, &sb.file) {
                    assert_eq!(
                        std::fs::canonicalize(path.parent().unwrap().join(fa)).unwrap(),
                        PathBuf::from(fb)
                    );
                    so.file = sb.file.clone();
                }
            }
            sa.preview = toml::Table::new();
            assert_eq!(sa, b.scene, "{} preview={preview}", path.display());
            let pa = froth_scene::build(&a, 1, None).unwrap();
            let pb = froth_scene::build(&b, 1, None).unwrap();
            assert_eq!(format!("{pa:?}"), format!("{pb:?}"), "{}", path.display());
            assert_eq!(
                b.to_toml(),
                text,
                "{}: to_toml is not a fixed point",
                path.display()
            );
        }
    }
}

#[test]
fn pressure_fields_of_the_other_solver_are_named_as_its() {
    let p = problem_at(
        load(&with("liquid.pressure", "speed_of_sound = 30")),
        "liquid.pressure.speed_of_sound",
    );
    assert_eq!(
        p.message,
        "`speed_of_sound` belongs to solver = \"wcsph\"; this table has solver = \"dfsph\", whose fields are max_density_error, max_divergence_error, min_iterations, max_iterations, divergence_solve, warm_start, coarse_courant"
    );
    assert_eq!(p.line, Some(16));
    let text = with(
        "liquid.pressure",
        "solver = \"wcsph\"\nmax_iterations = 10\nexponent = 7",
    );
    let p = problem_at(load(&text), "liquid.pressure.max_iterations");
    assert!(p.message.starts_with("`max_iterations` belongs to solver = \"dfsph\"; this table has solver = \"wcsph\", whose fields are speed_of_sound, exponent"), "{}", p.message);
    let p = problem_at(
        load(&with("liquid.pressure", "solver = \"sph\"")),
        "liquid.pressure.solver",
    );
    assert_eq!(
        p.message,
        "\"sph\" is not one of the names allowed: \"dfsph\", \"wcsph\""
    );
    // Each solver's own fields, and --set switching the solver as before.
    let l = load_set(
        GOOD,
        &[
            ("liquid.pressure.solver", "wcsph"),
            ("liquid.pressure.speed_of_sound", "30"),
        ],
    )
    .unwrap();
    match &l.scene.liquid.pressure {
        Pressure::Wcsph(w) => assert_eq!((w.speed_of_sound.si(), w.exponent), (30.0, 7.0)),
        other => panic!("{other:?}"),
    }
    let w = froth_scene::build(&l, 1, None).unwrap();
    assert_eq!(
        w.liquid.pressure,
        froth_core::params::PressureSolver::Wcsph {
            speed_of_sound: 30.0,
            exponent: 7.0
        }
    );
    // No solver: DFSPH's table.
    let l = load(&with("liquid.pressure", "max_iterations = 20")).unwrap();
    match &l.scene.liquid.pressure {
        Pressure::Dfsph(d) => assert_eq!((d.min_iterations, d.max_iterations), (1, 20)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn messages_name_file_field_line_value_and_what_is_allowed() {
    let text = GOOD
        .replace("end_time = 0.1", "end_time = -2")
        .replace("particle_radius = 0.01", "particle_radius = \"5 m\"");
    let e = load(&text).unwrap_err();
    assert_eq!(e.problems.len(), 2, "{e}");
    let shown = e.to_string();
    assert!(
        shown.starts_with(&format!(
            "{}: 2 problems found\n",
            data_dir().join("test.toml").display()
        )),
        "{shown}"
    );
    assert!(
        shown.contains(
            "  - simulation.end_time: -2 s is out of range; allowed (0, 1e6] s (line 4)\n"
        ),
        "{shown}"
    );
    assert!(
        shown.contains(
            "  - liquid.particle_radius: 5 m is out of range; allowed [1e-5, 1] m (line 6)\n"
        ),
        "{shown}"
    );
    let p = problem_at(
        load(&GOOD.replace("particle_radius = 0.01", "particle_radus = 0.01")),
        "liquid.particle_radus",
    );
    assert!(p.message.starts_with("unknown field `particle_radus`; did you mean `particle_radius`? allowed: particle_radius, rest_density,"), "{}", p.message);
    assert_eq!(p.line, Some(6));
    let p = problem_at(
        load(&GOOD.replace("particle_radius = 0.01", "particle_radius = \"2 kg\"")),
        "liquid.particle_radius",
    );
    assert_eq!(
        p.message,
        "'2 kg': unit 'kg' is not a length; use one of m, cm, mm, um"
    );
    let p = problem_at(
        load(&GOOD.replace("end_time = 0.1", "end_time = [1]")),
        "simulation.end_time",
    );
    assert_eq!(
        p.message,
        "[1] is not a time (a number of s, or a string with a unit such as '1.5 s')"
    );
    let p = problem_at(load(&format!("{GOOD}\n[oops]\n")), "oops");
    assert!(
        p.message
            .starts_with("unknown section or field `oops`; allowed: version, name,"),
        "{}",
        p.message
    );
    let p = problem_at(
        load(&GOOD.replace("max = [0.1, 0.1, 0.1]", "max = [0.1, 0.1]")),
        "fluid[0].max",
    );
    assert_eq!(
        p.message,
        "[0.1, 0.1] is not a vector of 3 plain numbers in m (vectors take no unit strings)"
    );
    let p = problem_at(
        load(&GOOD.replace("max = [0.1, 0.1, 0.1]\n", "")),
        "fluid[0].max",
    );
    assert_eq!(p.message, "is required and missing; give max = ...");
    // A bad field keeps its default for the cross-field checks: one report, not two.
    let p = problems(load(&GOOD.replace(
        "min = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]",
        "min = [0, 0, \"x\"]\nmax = [0.1, 0.1, 0.1]",
    )));
    assert_eq!(p.len(), 1, "{p:?}");
}

#[test]
fn set_overrides_are_reported_under_their_key() {
    let p = problem_at(
        load_set(GOOD, &[("emitter.3.speed", "2")]),
        "emitter.3.speed",
    );
    assert_eq!(p.message, "--set emitter.3.speed=2: 'emitter' has no entry 3: the scene has no 'emitter' list to index");
    let p = problem_at(load_set(GOOD, &[("fluid.3.gas", "2")]), "fluid.3.gas");
    assert_eq!(
        p.message,
        "--set fluid.3.gas=2: index 3 is past the end of 'fluid' (1 entries)"
    );
    let p = problem_at(
        load_set(GOOD, &[("liquid.particle_radius", "-1")]),
        "liquid.particle_radius",
    );
    assert_eq!(p.message, "-1 m is out of range; allowed [1e-5, 1] m");
    let l = load_set(
        GOOD,
        &[
            ("liquid.particle_radius", "8mm"),
            ("fluid[0].velocity", "[1, 0, 0]"),
        ],
    )
    .unwrap();
    assert_eq!(l.scene.liquid.particle_radius.si(), 0.008);
    assert_eq!(l.scene.fluid[0].velocity, [1.0, 0.0, 0.0]);
}
