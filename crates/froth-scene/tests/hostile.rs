//! Hostile and broken input: each case once passed `froth check` or misbehaved; now each is a
//! problem naming the file, the field, the value and what is allowed. One test per input.

mod common;
use common::*;
use std::path::Path;

const CUBE_OBJ: &str = include_str!("data/cube.obj");

/// GOOD with a mesh solid of `file` (in `dir`) added.
fn with_mesh(
    dir: &Path,
    file: &str,
    body: &str,
) -> Result<froth_scene::LoadedScene, froth_scene::SceneError> {
    std::fs::write(dir.join(file), body).expect("write the mesh");
    load_in(dir, &format!("{GOOD}\n[[solid]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"{file}\"\nposition = [0.5, 0, 0]\n"))
}

fn mesh_problem(dir: &Path, file: &str, body: &[u8]) -> String {
    std::fs::write(dir.join(file), body).expect("write the mesh");
    let r = load_in(
        dir,
        &format!("{GOOD}\n[[solid]]\nname = \"m\"\nshape = \"mesh\"\nfile = \"{file}\"\n"),
    );
    let p = problem_at(r, "solid[1].file");
    assert_eq!(p.line, Some(18), "{p:?}");
    p.message
}

#[test]
fn dev_zero_is_refused_before_reading() {
    let e = froth_scene::load(Path::new("/dev/zero"), &[], false).unwrap_err();
    assert_eq!(e.file, "/dev/zero");
    assert_eq!(
        e.problems[0].message,
        "'/dev/zero' is not a regular file (a device, pipe or socket); the scene file must be a regular file"
    );
    let d = tmp_dir("dir-scene");
    let e = froth_scene::load(&d, &[], false).unwrap_err();
    assert_eq!(
        e.problems[0].message,
        format!(
            "'{}' is a directory; the scene file must be a regular file",
            d.display()
        )
    );
}

#[test]
fn scene_file_over_16_mib_is_refused_unread() {
    let d = tmp_dir("big-scene");
    let p = d.join("big.toml");
    // Sparse: no 16 MiB is written, and none is read.
    std::fs::File::create(&p)
        .unwrap()
        .set_len((16 << 20) + 1)
        .unwrap();
    let e = froth_scene::load(&p, &[], false).unwrap_err();
    assert_eq!(
        e.problems[0].message,
        format!(
            "'{}' is 16777217 bytes; the scene file may be at most 16 MiB (16777216 bytes)",
            p.display()
        )
    );
}

#[test]
fn scene_file_that_is_not_utf8_is_named() {
    let d = tmp_dir("latin1");
    let p = d.join("s.toml");
    std::fs::write(&p, b"version = 1\nname = \"caf\xe9\"\n").unwrap();
    let e = froth_scene::load(&p, &[], false).unwrap_err();
    assert_eq!(
        e.problems[0].message,
        "not UTF-8 text: byte 23 is not valid UTF-8 (a scene file is TOML text)"
    );
    assert_eq!(e.problems[0].line, Some(2));
}

#[test]
fn ten_um_is_exactly_the_minimum_radius() {
    let l = load(
        &GOOD
            .replace("particle_radius = 0.01", "particle_radius = \"10 um\"")
            .replace("max = [0.1, 0.1, 0.1]", "max = [0.001, 0.001, 0.001]")
            .replace("max = [0.1, 0.1, 0.2]", "max = [0.001, 0.001, 0.002]"),
    );
    assert_eq!(l.unwrap().scene.liquid.particle_radius.si(), 1e-5);
    // Below it, the message prints the value and the bound in shortest exact form.
    let p = problem_at(
        load(&GOOD.replace("particle_radius = 0.01", "particle_radius = \"9.99 um\"")),
        "liquid.particle_radius",
    );
    assert_eq!(p.message, "9.99e-6 m is out of range; allowed [1e-5, 1] m");
}

#[test]
fn values_print_in_shortest_exact_form() {
    let p = problem_at(
        load(&GOOD.replace("end_time = 0.1", "end_time = 0.30000000000000004e7")),
        "simulation.end_time",
    );
    assert_eq!(
        p.message,
        "3.0000000000000005e6 s is out of range; allowed (0, 1e6] s"
    );
    let p = problem_at(
        load(&with("time_step", "min = \"2 ms\"\nmax = \"1 ms\"")),
        "time_step.min",
    );
    assert_eq!(
        p.message,
        "0.002 s is more than time_step.max (0.001 s); allowed (0, max]"
    );
}

#[test]
fn nan_emitter_direction_is_not_called_the_zero_vector() {
    let emitter = "\n[[emitter]]\ntype = \"pour\"\nposition = [0.05, 0.05, 0.15]\ndirection = [nan, 0, -1]\ndiameter = 0.05\nspeed = 1\n";
    let p = problem_at(load(&format!("{GOOD}{emitter}")), "emitter[0].direction");
    assert_eq!(
        p.message,
        "[NaN, 0, -1] is not a finite vector; allowed finite, not zero, length ≤ 1e6"
    );
    let p = problem_at(
        load(&format!(
            "{GOOD}{}",
            emitter.replace("[nan, 0, -1]", "[0, 0, 0]")
        )),
        "emitter[0].direction",
    );
    assert_eq!(
        p.message,
        "[0, 0, 0] is the zero vector; allowed finite, not zero, length ≤ 1e6"
    );
}

#[test]
fn gravity_is_checked() {
    let p = problem_at(
        load(&with("simulation", "gravity = [0, 0, -1e4]")),
        "simulation.gravity",
    );
    assert_eq!(
        p.message,
        "[0, 0, -1e4] m/s² has length 1e4 m/s², more than 1000 m/s²"
    );
    assert_eq!(p.line, Some(4));
    let p = problem_at(
        load(&with("simulation", "gravity = [0, inf, 0]")),
        "simulation.gravity",
    );
    assert_eq!(
        p.message,
        "[0, inf, 0] m/s² is not a finite vector; allowed finite, length ≤ 1000 m/s²"
    );
    // Finite components whose squares overflow.
    let p = problem_at(
        load(&with("simulation", "gravity = [1e200, 0, 0]")),
        "simulation.gravity",
    );
    assert_eq!(
        p.message,
        "[1e200, 0, 0] m/s² has length inf m/s², more than 1000 m/s²"
    );
    assert!(load(&with("simulation", "gravity = [0, 0, -1000]")).is_ok());
}

#[test]
fn nan_keyframe_position_is_rejected() {
    let solid = "\n[[solid]]\nshape = \"box\"\nmin = [0, 0, 0]\nmax = [0.01, 0.01, 0.01]\n[solid.motion]\nkeyframes = [{ time = 0, position = [0.02, 0.02, 0.15] }, { time = 1, position = [nan, 0.02, 0.15] }]\n";
    let p = problem_at(
        load(&format!("{GOOD}{solid}")),
        "solid[1].motion.keyframes[1].position",
    );
    assert_eq!(
        p.message,
        "[NaN, 0.02, 0.15] m is not a finite vector; allowed finite, each within ±1e6 m"
    );
    let p = problem_at(
        load(&format!(
            "{GOOD}{}",
            solid.replace("time = 1,", "time = 0,").replace("nan", "0")
        )),
        "solid[1].motion.keyframes",
    );
    assert_eq!(p.message, "keyframe times must increase; they are [0, 0] s");
    let p = problem_at(
        load(&format!(
            "{GOOD}{}",
            solid.replace(
                "[nan, 0.02, 0.15] }",
                "[0, 0, 0], rotation = [0, -inf, 0] }"
            )
        )),
        "solid[1].motion.keyframes[1].rotation",
    );
    assert_eq!(
        p.message,
        "[0, -inf, 0] deg is not a finite vector; allowed finite, each within ±1e6 deg"
    );
    let p = problem_at(
        load(&format!(
            "{GOOD}{}",
            solid.replace("time = 1,", "time = -1,")
        )),
        "solid[1].motion.keyframes[1].time",
    );
    assert_eq!(p.message, "-1 s is out of range; allowed [0, 1e6] s");
}

/// Every vector and integer that docs/scene-format.md once called "not checked" or gave no
/// range.
#[test]
fn formerly_unchecked_fields_are_checked() {
    let cases: &[(&str, &str, &str, &str)] = &[
        ("fluid", "velocity = [1e9, 0, 0]", "fluid[0].velocity", "[1e9, 0, 0] m/s has length 1e9 m/s, more than 1000 m/s"),
        ("simulation", "sort_interval = 0", "simulation.sort_interval", "0 is out of range; allowed integer in [1, 1000000]"),
        ("liquid.pressure", "min_iterations = 0", "liquid.pressure.min_iterations", "0 is out of range; allowed integer in [1, 100000]"),
        ("liquid.pressure", "max_iterations = 10000000000", "liquid.pressure.max_iterations", "10000000000 is out of range; allowed integer in [1, 100000]"),
        ("domain", "min = [0, 0, -inf]\nmax = [1, 1, 1]", "domain.min", "[0, 0, -inf] m is not a finite vector; allowed finite, each within ±1e6 m"),
        ("domain", "min = [0, 0, -1e7]\nmax = [1, 1, 1]", "domain.min", "[0, 0, -1e7] m is out of range; allowed finite, each within ±1e6 m"),
        ("render", "look = \"ale\"\n[[render.camera]]\nname = \"a\"\nposition = [nan, 0, 0]\ntarget = [0, 0, 0]", "render.camera[0].position", "[NaN, 0, 0] m is not a finite vector; allowed finite, each within ±1e6 m"),
        ("output", "formats = []", "output.formats", "0 entries; allowed 1 to 3 entries"),
    ];
    for (section, line, field, message) in cases {
        let text = if *section == "fluid" {
            GOOD.replace(
                "max = [0.1, 0.1, 0.1]",
                &format!("max = [0.1, 0.1, 0.1]\n{line}"),
            )
        } else {
            with(section, line)
        };
        let p = problem_at(load(&text), field);
        assert_eq!(p.message, *message, "{field}");
    }
    let solid = |extra: &str| {
        format!("{GOOD}\n[[solid]]\nshape = \"box\"\nmin = [0, 0, 0]\nmax = [0.01, 0.01, 0.01]\n{extra}\n")
    };
    let p = problem_at(load(&solid("position = [0, nan, 0]")), "solid[1].position");
    assert_eq!(
        p.message,
        "[0, NaN, 0] m is not a finite vector; allowed finite, each within ±1e6 m"
    );
    let p = problem_at(load(&solid("rotation = [0, 0, inf]")), "solid[1].rotation");
    assert_eq!(
        p.message,
        "[0, 0, inf] deg is not a finite vector; allowed finite, each within ±1e6 deg"
    );
    let p = problem_at(
        load(&solid("").replace(
            "min = [0, 0, 0]\nmax = [0.01",
            "min = [0, 0, nan]\nmax = [0.01",
        )),
        "solid[1].min",
    );
    assert_eq!(
        p.message,
        "[0, 0, NaN] m is not a finite vector; allowed finite, each within ±1e6 m"
    );
    let glass = format!(
        "{GOOD}\n[[solid]]\nshape = \"glass\"\nprofile = [[0, 0], [0.03, nan], [0.03, 0.1]]\n"
    );
    let p = problem_at(load(&glass), "solid[1].profile");
    assert_eq!(p.message, "3 points: a profile needs 3 to 100000 finite [radius, height] points with 0 <= radius <= 1e6 m and |height| <= 1e6 m");
}

#[test]
fn preview_values_are_checked_without_preview() {
    let text =
        format!("{GOOD}\n[preview]\n\"liquid.particle_radius\" = -1\n\"emitter[2].speed\" = 3\n");
    let e = load(&text).unwrap_err();
    let p = &e.problems;
    assert_eq!(p.len(), 2, "{e}");
    let r = p
        .iter()
        .find(|p| p.field == "liquid.particle_radius")
        .expect("the radius");
    assert_eq!(
        r.message,
        "with --preview: -1 m is out of range; allowed [1e-5, 1] m"
    );
    assert_eq!(r.line, Some(16));
    let s = p
        .iter()
        .find(|p| p.field == "preview.emitter[2].speed")
        .expect("the emitter");
    assert_eq!(
        s.message,
        "with --preview: 'emitter' has no entry 2: the scene has no 'emitter' list to index"
    );
    assert_eq!(s.line, Some(17));
    // With --preview they are the scene's own problems.
    let e = froth_scene::load_str(&text, &data_dir().join("test.toml"), &[], true).unwrap_err();
    assert!(
        e.problems
            .iter()
            .any(|p| p.field == "liquid.particle_radius"
                && p.message == "-1 m is out of range; allowed [1e-5, 1] m"),
        "{e}"
    );
}

#[test]
fn set_of_a_huge_integer_seed_is_a_range_message() {
    let p = problem_at(
        load_set(GOOD, &[("simulation.seed", "99999999999999999999999")]),
        "simulation.seed",
    );
    assert_eq!(p.message, "99999999999999999999999 is out of range; allowed integers are at most 9223372036854775807 in size");
    let p = problem_at(
        load_set(GOOD, &[("simulation.seed", "-1")]),
        "simulation.seed",
    );
    assert_eq!(
        p.message,
        "-1 is out of range; allowed integers in [0, 9223372036854775807]"
    );
    let p = problem_at(
        load_set(GOOD, &[("simulation.seed", "1.5")]),
        "simulation.seed",
    );
    assert_eq!(p.message, "1.5 is not an integer");
    let l = load_set(GOOD, &[("simulation.seed", "9223372036854775807")]).unwrap();
    assert_eq!(l.scene.simulation.seed, i64::MAX as u64);
}

#[test]
fn set_key_with_too_many_parts_is_refused() {
    let key = vec!["a"; 100_000].join(".");
    let p = problem_at(load_set(GOOD, &[(&key, "1")]), &key);
    assert_eq!(
        p.message,
        format!("--set {key}=1: the key has 100000 parts; a key has at most 16")
    );
}

const TANK: &str = r#"
version = 1
[liquid]
particle_radius = "5 mm"
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [0.2, 0.08, 0.1]
[[solid]]
name = "tank"
shape = "container"
min = [0.0, 0.0, 0.0]
max = [0.2, 0.08, 0.2]
[bubbles]
[[bubbles.source]]
min = [5.17, 0.005, 0.004]
max = [5.3, 0.075, 0.01]
rate = 10
min_radius = "1 mm"
max_radius = "2 mm"
"#;

#[test]
fn bubble_source_outside_the_domain_fails_check() {
    let p = problem_at(load(TANK), "bubbles.source[0]");
    assert_eq!(
        p.message,
        "the box [5.17, 0.005, 0.004] .. [5.3, 0.075, 0.01] m is not inside the domain [-0.12000000000000001, -0.12000000000000001, -0.12000000000000001] .. [0.32, 0.2, 0.30000000000000004] m (the computed domain (the solids, fluid blocks and emitters with a margin)); a source must release its bubbles inside the domain"
    );
    assert_eq!(p.line, Some(14));
    let given = format!("{TANK}\n[domain]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n");
    let p = problem_at(load(&given), "bubbles.source[0]");
    assert!(
        p.message.contains(
            "is not inside the domain [0, 0, 0] .. [1, 1, 1] m (domain.min and domain.max)"
        ),
        "{}",
        p.message
    );
    assert!(load(&TANK.replace("5.17", "0.01").replace("5.3", "0.19")).is_ok());
}

#[test]
fn emitter_and_fluid_block_outside_the_given_domain_fail_check() {
    let text = format!("{GOOD}\n[domain]\nmin = [1, 1, 1]\nmax = [2, 2, 2]\n[[emitter]]\ntype = \"pour\"\nposition = [0, 0, 3]\ndirection = [0, 0, -1]\ndiameter = 0.05\nspeed = 1\n");
    let e = load(&text).unwrap_err();
    let f = e
        .problems
        .iter()
        .find(|p| p.field == "fluid[0]")
        .expect("fluid[0]");
    assert_eq!(f.message, "the block [0, 0, 0] .. [0.1, 0.1, 0.1] m lies wholly outside the domain [1, 1, 1] .. [2, 2, 2] m (domain.min and domain.max): none of its liquid would be made");
    let m = e
        .problems
        .iter()
        .find(|p| p.field == "emitter[0].position")
        .expect("emitter[0]");
    assert_eq!(m.message, "[0, 0, 3] m is outside the domain [1, 1, 1] .. [2, 2, 2] m (domain.min and domain.max): its liquid would be removed as it is poured");
}

#[test]
fn scene_with_nothing_to_bound_its_domain_fails_check() {
    let p = problem_at(load("version = 1\n"), "domain");
    assert_eq!(p.message, "the scene has no solid, liquid or emitter: nothing bounds its domain; give domain.min and domain.max");
}

#[test]
fn domain_too_large_for_the_neighbour_search_fails_check() {
    let p = problem_at(
        load(&with(
            "domain",
            "min = [-1000, -1000, -1000]\nmax = [1000, 1000, 1000]",
        )),
        "domain",
    );
    assert!(p.message.starts_with("the domain [-1000, -1000, -1000] .. [1000, 1000, 1000] m needs 50001 x 50001 x 50001 cells of the kernel support (0.04 m) for the neighbour search, more than the 67108864 allowed"), "{}", p.message);
}

#[test]
fn duplicate_solid_names_are_rejected() {
    let text = format!("{GOOD}\n[[solid]]\nname = \"solid0\"\nshape = \"box\"\nmin = [0, 0, 0]\nmax = [0.01, 0.01, 0.01]\n[[solid]]\nname = \"solid0\"\nshape = \"box\"\nmin = [0, 0, 0]\nmax = [0.01, 0.01, 0.01]\n");
    let e = load(&text).unwrap_err();
    let names: Vec<(&str, &str)> = e
        .problems
        .iter()
        .map(|p| (p.field.as_str(), p.message.as_str()))
        .collect();
    // The first solid is unnamed: its name is solid0 too.
    assert_eq!(
        names,
        [
            ("solid[1].name", "'solid0' is also the name of solid[0]; names must differ (solids are referred to by name)"),
            ("solid[2].name", "'solid0' is also the name of solid[0]; names must differ (solids are referred to by name)"),
        ]
    );
}

#[test]
fn scene_and_camera_names_cannot_leave_their_directory() {
    let p = problem_at(load(&format!("name = \"../../etc\"\n{GOOD}")), "name");
    assert_eq!(p.message, "\"../../etc\" cannot be part of a file name; allowed at most 100 characters; no `/`, `\\` or control characters; not starting with `.`");
    let cam = "[[render.camera]]\nname = \"a/b\"\nposition = [0, -1, 0]\ntarget = [0, 0, 0]\n";
    let p = problem_at(load(&format!("{GOOD}\n{cam}")), "render.camera[0].name");
    assert!(
        p.message
            .starts_with("\"a/b\" cannot be part of a file name"),
        "{}",
        p.message
    );
}

#[test]
fn unreadable_mesh_file_fails_check() {
    let d = tmp_dir("mesh-dir");
    std::fs::create_dir(d.join("m.obj")).unwrap();
    let p = problem_at(
        load_in(
            &d,
            &format!("{GOOD}\n[[solid]]\nshape = \"mesh\"\nfile = \"m.obj\"\n"),
        ),
        "solid[1].file",
    );
    assert_eq!(
        p.message,
        format!(
            "'{}' is a directory; a mesh file must be a regular file",
            d.join("m.obj").display()
        )
    );
    let p = problem_at(
        load_in(
            &d,
            &format!("{GOOD}\n[[solid]]\nshape = \"mesh\"\nfile = \"none.stl\"\n"),
        ),
        "solid[1].file",
    );
    assert_eq!(
        p.message,
        format!(
            "cannot read a mesh file '{}': it does not exist",
            d.join("none.stl").display()
        )
    );
    let p = problem_at(
        load_in(
            &d,
            &format!("{GOOD}\n[[solid]]\nshape = \"mesh\"\nfile = \"m.ply\"\n"),
        ),
        "solid[1].file",
    );
    assert_eq!(
        p.message,
        format!(
            "'{}' is not an .obj or .stl file",
            d.join("m.ply").display()
        )
    );
}

#[test]
fn garbage_mesh_file_fails_check() {
    let d = tmp_dir("mesh-garbage");
    let junk: Vec<u8> = (0..4000u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    let m = mesh_problem(&d, "g.obj", &junk);
    assert_eq!(
        m,
        format!("'{}' has no triangles", d.join("g.obj").display())
    );
    let m = mesh_problem(&d, "g.stl", &junk);
    assert!(
        m.starts_with(&format!(
            "cannot read '{}': its header says ",
            d.join("g.stl").display()
        )),
        "{m}"
    );
    let m = mesh_problem(&d, "v.obj", b"v 0 0 zero\n");
    assert_eq!(
        m,
        format!(
            "cannot read '{}': line 1: 'zero' is not a number",
            d.join("v.obj").display()
        )
    );
    let m = mesh_problem(&d, "n.obj", b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    assert_eq!(
        m,
        format!(
            "'{}': vertex 1 is [NaN, 0, 0], not a finite point",
            d.join("n.obj").display()
        )
    );
}

#[test]
fn mesh_index_out_of_range_fails_check() {
    let d = tmp_dir("mesh-index");
    let m = mesh_problem(&d, "i.obj", format!("{CUBE_OBJ}f 1 2 9\n").as_bytes());
    assert_eq!(m, format!("cannot read '{}': line 16: vertex index 9 is out of range; 8 vertices are defined so far (indices start at 1, or count back from -1)", d.join("i.obj").display()));
    let m = mesh_problem(&d, "z.obj", format!("{CUBE_OBJ}f 0 1 2\n").as_bytes());
    assert!(m.contains("line 16: vertex index 0 is out of range"), "{m}");
    let m = mesh_problem(&d, "r.obj", format!("{CUBE_OBJ}f -9 1 2\n").as_bytes());
    assert!(
        m.contains("line 16: vertex index -9 is out of range"),
        "{m}"
    );
}

#[test]
fn obj_with_absurd_counts_fails_cleanly() {
    let d = tmp_dir("mesh-absurd");
    let m = mesh_problem(
        &d,
        "a.obj",
        format!("{CUBE_OBJ}f 1 2 99999999999999999999999\n").as_bytes(),
    );
    assert!(
        m.ends_with(
            "line 16: '99999999999999999999999' in '99999999999999999999999' is not an index"
        ),
        "{m}"
    );
    let m = mesh_problem(
        &d,
        "b.obj",
        format!("{CUBE_OBJ}f 1 2 9223372036854775807\n").as_bytes(),
    );
    assert!(
        m.contains("line 16: vertex index 9223372036854775807 is out of range"),
        "{m}"
    );
    let m = mesh_problem(&d, "c.obj", format!("{CUBE_OBJ}f 1/2/3/4 2 3\n").as_bytes());
    assert!(m.contains("line 16: '1/2/3/4' is not a face corner"), "{m}");
}

#[test]
fn degenerate_mesh_fails_check() {
    let d = tmp_dir("mesh-degenerate");
    let m = mesh_problem(
        &d,
        "d.obj",
        b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 3 2\n",
    );
    assert_eq!(
        m,
        format!(
            "'{}': 2 of its 2 triangles are degenerate (zero area), e.g. triangle 1",
            d.join("d.obj").display()
        )
    );
}

#[test]
fn open_mesh_is_rejected() {
    let d = tmp_dir("mesh-open");
    let open: String = CUBE_OBJ
        .lines()
        .filter(|l| *l != "f 5 6 7 8")
        .map(|l| format!("{l}\n"))
        .collect();
    let m = mesh_problem(&d, "o.obj", open.as_bytes());
    assert_eq!(m, format!("'{}': 4 boundary edges: the mesh is open (every edge must be shared by exactly two triangles)", d.join("o.obj").display()));
}

#[test]
fn inward_facing_mesh_is_rejected() {
    let d = tmp_dir("mesh-inward");
    let flipped: String = CUBE_OBJ
        .lines()
        .map(|l| match l.strip_prefix("f ") {
            Some(f) => format!("f {}\n", f.split(' ').rev().collect::<Vec<_>>().join(" ")),
            None => format!("{l}\n"),
        })
        .collect();
    let m = mesh_problem(&d, "in.obj", flipped.as_bytes());
    assert_eq!(
        m,
        format!(
            "'{}': its triangles face inward (signed volume -0.0010000000447034842 m^3): flip them",
            d.join("in.obj").display()
        )
    );
    // One face turned: inconsistent, not inward.
    let one = CUBE_OBJ.replace("f 5 6 7 8", "f 8 7 6 5");
    let m = mesh_problem(&d, "one.obj", one.as_bytes());
    assert!(m.ends_with("4 edges are shared by two triangles that face opposite ways: orient its triangles consistently"), "{m}");
    // A face twice: not one closed surface.
    let twice = format!("{CUBE_OBJ}f 5 6 7 8\n");
    let m = mesh_problem(&d, "two.obj", twice.as_bytes());
    assert!(
        m.contains(
            "edges are shared by more than two triangles: the mesh is not one closed surface"
        ),
        "{m}"
    );
    // The scale enters the volume.
    assert!(with_mesh(&d, "ok.obj", CUBE_OBJ).is_ok());
}

#[test]
fn binary_stl_claiming_billions_of_triangles_does_not_allocate() {
    let d = tmp_dir("stl-billions");
    let mut data = vec![0u8; 80];
    data.extend_from_slice(&u32::MAX.to_le_bytes());
    data.extend_from_slice(&[0u8; 100]);
    let m = mesh_problem(&d, "b.stl", &data);
    assert_eq!(m, format!("cannot read '{}': its header says 4294967295 triangles, 214748364834 bytes, but the file has 184 bytes: a truncated or not a binary STL file", d.join("b.stl").display()));
    let m = mesh_problem(
        &d,
        "s.stl",
        b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n",
    );
    assert!(
        m.ends_with("line 5: expected 'vertex x y z', got ''")
            || m.contains("the file ends inside the facet of line 2"),
        "{m}"
    );
}

#[test]
fn mesh_file_over_the_cap_is_refused_unread() {
    let d = tmp_dir("stl-big");
    std::fs::File::create(d.join("big.stl"))
        .unwrap()
        .set_len((128 << 20) + 1)
        .unwrap();
    let p = problem_at(
        load_in(
            &d,
            &format!("{GOOD}\n[[solid]]\nshape = \"mesh\"\nfile = \"big.stl\"\n"),
        ),
        "solid[1].file",
    );
    assert_eq!(
        p.message,
        format!(
            "'{}' is 134217729 bytes; a mesh file may be at most 128 MiB (134217728 bytes)",
            d.join("big.stl").display()
        )
    );
}

/// Our readers give what the former ones (tobj, stl_io) gave for well-formed files.
#[test]
fn mesh_readers_agree_with_the_former_ones() {
    let obj = data_dir().join("cube.obj");
    let ours = froth_scene::mesh::load(&obj).unwrap();
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj(&obj, &opts).unwrap();
    let m = &models[0].mesh;
    let verts: Vec<[f64; 3]> = m
        .positions
        .chunks(3)
        .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
        .collect();
    let tris: Vec<[u32; 3]> = m.indices.chunks(3).map(|t| [t[0], t[1], t[2]]).collect();
    assert_eq!(
        ours.vertices
            .iter()
            .map(|v| v.to_array())
            .collect::<Vec<_>>(),
        verts
    );
    assert_eq!(ours.triangles, tris);
    let stl = data_dir().join("cube.STL");
    let ours = froth_scene::mesh::load(&stl).unwrap();
    let theirs = stl_io::read_stl(&mut std::fs::File::open(&stl).unwrap()).unwrap();
    let verts: Vec<[f64; 3]> = theirs
        .vertices
        .iter()
        .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
        .collect();
    let tris: Vec<[u32; 3]> = theirs
        .faces
        .iter()
        .map(|f| f.vertices.map(|i| i as u32))
        .collect();
    assert_eq!(
        ours.vertices
            .iter()
            .map(|v| v.to_array())
            .collect::<Vec<_>>(),
        verts
    );
    assert_eq!(ours.triangles, tris);
}

/// Found by the fuzzer: a `[preview]` entry (or `--set`) for `preset` was applied after the
/// preset had been merged, so "0 " passed check and the run's resolved scene did not load.
#[test]
fn preset_set_by_an_override_is_checked_and_used() {
    let text = format!("preset = \"paper\"\n{GOOD}\n[preview]\n\"preset\" = \"0 \"\n");
    let e = froth_scene::load_str(&text, &data_dir().join("test.toml"), &[], true).unwrap_err();
    let p: Vec<_> = e.problems.iter().filter(|p| p.field == "preset").collect();
    assert_eq!(p.len(), 1, "{e}");
    assert_eq!(
        p[0].message,
        "\"0 \" is not a shipped parameter set; allowed: paper, beer, stout"
    );
    let p = problem_at(load_set(GOOD, &[("preset", "nope")]), "preset");
    assert_eq!(
        p.message,
        "\"nope\" is not a shipped parameter set; allowed: paper, beer, stout"
    );
    // The set named by the override is the one merged, under what the file and overrides set.
    let l = load_set(GOOD, &[("preset", "paper"), ("bubbles.restitution", "0.5")]).unwrap();
    let b = l.scene.bubbles.as_ref().expect("the paper set's bubbles");
    assert_eq!(
        (b.restitution, l.scene.liquid.gas_diffusivity.si()),
        (0.5, 5e-5)
    );
}

/// The run's USD stage is made from its PLY frames: "usd" without "ply" is refused, naming both.
#[test]
fn usd_output_needs_ply_frames() {
    let p = problem_at(
        load(&with("output", "formats = [\"vtk\", \"usd\"]")),
        "output.formats",
    );
    assert_eq!(
        p.message,
        "\"usd\" without \"ply\": the run's USD stage is made from its PLY frames; allowed: \"usd\" with \"ply\" (e.g. [\"ply\", \"usd\"])"
    );
    assert!(load(&with("output", "formats = [\"ply\", \"usd\"]")).is_ok());
}
