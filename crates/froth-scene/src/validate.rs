//! The checks that involve more than one field (min < max, keyframe order, names that must
//! differ or exist, mesh files, what lies inside the domain). Each field's own type and range are
//! checked while it is read (`schema.rs`'s declarations, `value.rs`).

use crate::mesh::Mesh;
use crate::schema::*;
use crate::value::{num, Reader};
use crate::Problem;
use std::path::Path;

/// The line where `field` (a dotted path) is written, by searching for its last key.
pub fn locate(text: &str, field: &str) -> Option<usize> {
    let key = field
        .rsplit(['.', '['])
        .find(|s| !s.is_empty() && !s.ends_with(']') && s.parse::<usize>().is_err())?;
    let first = field.split(['.', '[']).next().unwrap_or("");
    let mut in_section = first == key;
    for (n, line) in text.lines().enumerate() {
        let t = line.trim_start();
        if t.starts_with('[') {
            let name = t
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim();
            in_section = name == first || name.starts_with(&format!("{first}."));
            if name.ends_with(&format!(".{key}")) || name == key {
                return Some(n + 1);
            }
            continue;
        }
        let lhs = t.split('=').next().unwrap_or("").trim();
        if t.contains('=')
            && (lhs == key || lhs.ends_with(&format!(".{key}")))
            && (in_section || first == key)
        {
            return Some(n + 1);
        }
    }
    None
}

/// Edit distance of two short keys (for "did you mean").
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let here = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb))
                .min(row[j] + 1)
                .min(here + 1);
            prev = here;
        }
    }
    row[b.len()]
}

/// Reports a key that is not a field of the table at `at`.
pub fn unknown_key(r: &mut Reader, at: &str, here: &str, key: &str, keys: &[&str]) {
    let near = keys
        .iter()
        .map(|k| (distance(key, k), *k))
        .filter(|(d, _)| *d <= 2)
        .min();
    let hint = near
        .map(|(_, k)| format!("did you mean `{k}`? "))
        .unwrap_or_default();
    let what = if at.is_empty() {
        "unknown section or field"
    } else {
        "unknown field"
    };
    let key: String = if key.chars().count() > 60 {
        format!("{}...", key.chars().take(57).collect::<String>())
    } else {
        key.to_string()
    };
    r.fail(
        here,
        format!("{what} `{key}`; {hint}allowed: {}", keys.join(", ")),
    );
}

/// Cross-field checks, reporting into the reader's problems. A check on a field that already
/// has a problem, or inside a list entry that could not be read whole, is skipped: it would
/// only repeat it. Returns the loaded mesh of each solid (None for other shapes).
pub fn check(s: &Scene, dir: &Path, r: &mut Reader) -> Vec<Option<Mesh>> {
    let mut c = Checker { r, first: 0 };
    c.first = c.r.problems.len();
    if s.version != 1 {
        c.fail(
            "version",
            format!(
                "{} is not a scene format version this froth reads; allowed: 1",
                s.version
            ),
        );
    }
    let t = &s.time_step;
    if t.min.si() > t.max.si() {
        c.fail(
            "time_step.min",
            format!(
                "{} s is more than time_step.max ({} s); allowed (0, max]",
                num(t.min.si()),
                num(t.max.si())
            ),
        );
    }
    if let Pressure::Dfsph(p) = &s.liquid.pressure {
        if p.max_iterations < p.min_iterations {
            c.fail(
                "liquid.pressure.max_iterations",
                format!(
                    "need 1 <= min_iterations ({}) <= max_iterations ({})",
                    p.min_iterations, p.max_iterations
                ),
            );
        }
    }
    match (s.domain.min, s.domain.max) {
        (Some(a), Some(b)) => c.boxed("domain", a, b),
        (None, None) => {}
        _ => c.fail(
            "domain",
            "give both domain.min and domain.max, or neither".into(),
        ),
    }
    for (k, b) in s.fluid.iter().enumerate() {
        c.boxed(&format!("fluid[{k}]"), b.min, b.max);
    }
    let meshes = check_solids(&mut c, s, dir);
    let spacing = 2.0 * s.liquid.particle_radius.si();
    for (k, e) in s.emitter.iter().enumerate() {
        let f = format!("emitter[{k}]");
        let dmin = 2.0 * spacing;
        if !(e.diameter.si() >= dmin) {
            c.fail(
                &format!("{f}.diameter"),
                format!(
                    "{} m is out of range; allowed [{}, 10] m (at least two particle spacings)",
                    num(e.diameter.si()),
                    num(dmin)
                ),
            );
        }
        c.start_stop(&f, e.start.si(), e.stop.si());
    }
    if let Some(b) = &s.bubbles {
        check_bubbles(&mut c, b, s);
    }
    check_render(&mut c, &s.render);
    let formats = &s.output.formats;
    if formats.contains(&FormatName::Usd) && !formats.contains(&FormatName::Ply) {
        c.fail(
            "output.formats",
            "\"usd\" without \"ply\": the run's USD stage is made from its PLY frames; allowed: \"usd\" with \"ply\" (e.g. [\"ply\", \"usd\"])".into(),
        );
    }
    meshes
}

struct Checker<'r, 'a> {
    r: &'r mut Reader<'a>,
    /// Problems before this index were found while reading.
    first: usize,
}

impl Checker<'_, '_> {
    /// Reports unless `field` is already reported (itself, a field inside it or the table
    /// holding it), or lies in an entry that could not be read whole.
    fn fail(&mut self, field: &str, message: String) {
        let related = |a: &str, b: &str| {
            a == b || (a.starts_with(b) && matches!(a.as_bytes().get(b.len()), Some(b'.' | b'[')))
        };
        let seen = self.r.problems[..self.first]
            .iter()
            .any(|p| related(&p.field, field) || related(field, &p.field))
            || self
                .r
                .incomplete
                .iter()
                .any(|e| related(field, e) || e == field);
        if !seen {
            self.r.fail(field, message);
        }
    }
    fn boxed(&mut self, field: &str, min: [f64; 3], max: [f64; 3]) {
        if (0..3).any(|a| !(min[a] < max[a])) {
            self.fail(
                field,
                format!(
                    "min {} must be below max {} on every axis",
                    vec3(min),
                    vec3(max)
                ),
            );
        }
    }
    fn start_stop(&mut self, f: &str, start: f64, stop: f64) {
        if !(start < stop) {
            self.fail(
                &format!("{f}.stop"),
                format!(
                    "stop ({} s) must be after start ({} s)",
                    num(stop),
                    num(start)
                ),
            );
        }
    }
}

/// A vector as written in messages, in shortest exact form.
pub fn vec3(v: [f64; 3]) -> String {
    format!("[{}, {}, {}]", num(v[0]), num(v[1]), num(v[2]))
}

/// The name a solid goes by: its own, or `solid<index>`.
pub fn solid_name(k: usize, so: &Solid) -> String {
    if so.name.is_empty() {
        format!("solid{k}")
    } else {
        so.name.clone()
    }
}

fn check_solids(c: &mut Checker, s: &Scene, dir: &Path) -> Vec<Option<Mesh>> {
    let mut meshes = Vec::with_capacity(s.solid.len());
    let mut names: Vec<String> = Vec::new();
    for (k, so) in s.solid.iter().enumerate() {
        let f = format!("solid[{k}]");
        let name = solid_name(k, so);
        if let Some(j) = names.iter().position(|n| *n == name) {
            c.fail(
                &format!("{f}.name"),
                format!("'{name}' is also the name of solid[{j}]; names must differ (solids are referred to by name)"),
            );
        }
        names.push(name);
        let mut mesh = None;
        match so.shape {
            ShapeName::Container | ShapeName::Box => match (so.min, so.max) {
                (Some(a), Some(b)) => c.boxed(&f, a, b),
                _ => c.fail(
                    &format!("{f}.min"),
                    format!("a {} needs min and max [m]", so.shape.name()),
                ),
            },
            ShapeName::Glass => {
                if so.profile.is_none() {
                    c.fail(
                        &format!("{f}.profile"),
                        format!(
                            "a glass needs a profile: one of {} or a list of [radius, height] points",
                            crate::profiles::NAMES.join(", ")
                        ),
                    );
                }
            }
            ShapeName::Mesh => match &so.file {
                None => c.fail(
                    &format!("{f}.file"),
                    "a mesh needs file = \"path.obj\" or \"path.stl\" (relative to the scene file)"
                        .into(),
                ),
                Some(file) => {
                    let path = dir.join(file);
                    match crate::mesh::load(&path) {
                        Err(m) => c.fail(&format!("{f}.file"), m),
                        Ok(m) => {
                            let wrong = crate::mesh::closed_outward(&m, so.scale);
                            if wrong.is_empty() {
                                mesh = Some(m);
                            } else {
                                c.fail(
                                    &format!("{f}.file"),
                                    format!("'{}': {}", path.display(), wrong.join("; ")),
                                );
                            }
                        }
                    }
                }
            },
        }
        if let Some(m) = &so.motion {
            if m.keyframes
                .windows(2)
                .any(|w| !(w[0].time.si() < w[1].time.si()))
            {
                let times: Vec<String> = m.keyframes.iter().map(|f| num(f.time.si())).collect();
                c.fail(
                    &format!("{f}.motion.keyframes"),
                    format!(
                        "keyframe times must increase; they are [{}] s",
                        shorten(&times)
                    ),
                );
            }
        }
        meshes.push(mesh);
    }
    meshes
}

fn shorten(items: &[String]) -> String {
    if items.len() > 8 {
        format!("{}, ... ({} in all)", items[..8].join(", "), items.len())
    } else {
        items.join(", ")
    }
}

fn check_render(c: &mut Checker, r: &Render) {
    let mut names: Vec<&str> = Vec::new();
    for (k, cam) in r.camera.iter().enumerate() {
        let f = format!("render.camera[{k}]");
        if cam.name.trim().is_empty() {
            c.fail(
                &format!("{f}.name"),
                "a camera needs a name (for --camera NAME)".into(),
            );
        } else if names.contains(&cam.name.as_str()) {
            c.fail(
                &format!("{f}.name"),
                format!("'{}' names two cameras; names must differ", cam.name),
            );
        }
        names.push(&cam.name);
        let v = glam::DVec3::from_array;
        let view = v(cam.target) - v(cam.position);
        if !(view.length() > 0.0) {
            c.fail(
                &format!("{f}.target"),
                format!(
                    "{} is the camera's position; it must look somewhere else",
                    vec3(cam.target)
                ),
            );
        } else if !(v(cam.up).cross(view).length()
            > 1e-9 * view.length() * v(cam.up).length().max(1e-300))
        {
            c.fail(
                &format!("{f}.up"),
                format!(
                    "{} is zero or along the view direction; give a direction across it",
                    vec3(cam.up)
                ),
            );
        }
    }
}

/// A table's drawn radii: `max_radius` at least `min_radius`.
fn radius_range(c: &mut Checker, table: &str, min: f64, max: f64) {
    if max < min {
        c.fail(
            &format!("{table}.max_radius"),
            format!(
                "{} m is out of range; allowed [min_radius ({} m), 0.1] m",
                num(max),
                num(min)
            ),
        );
    }
}

fn check_bubbles(c: &mut Checker, b: &Bubbles, s: &Scene) {
    if b.wet_above < b.dry_below {
        c.fail(
            "bubbles.wet_above",
            format!(
                "{} is out of range; allowed [dry_below ({}), 1.5]",
                num(b.wet_above),
                num(b.dry_below)
            ),
        );
    }
    let n = &b.nucleation;
    radius_range(
        c,
        "bubbles.nucleation",
        n.min_radius.si(),
        n.max_radius.si(),
    );
    let e = &b.entrainment;
    radius_range(
        c,
        "bubbles.entrainment",
        e.min_radius.si(),
        e.max_radius.si(),
    );
    let names: Vec<String> = s
        .solid
        .iter()
        .enumerate()
        .map(|(k, so)| solid_name(k, so))
        .collect();
    for name in &n.solids {
        if !names.contains(name) {
            let list = if names.is_empty() {
                "the scene has none".to_string()
            } else {
                format!("the solids are: {}", names.join(", "))
            };
            c.fail(
                "bubbles.nucleation.solids",
                format!("'{name}' is not the name of a solid; {list}"),
            );
        }
    }
    for (k, src) in b.source.iter().enumerate() {
        let f = format!("bubbles.source[{k}]");
        c.boxed(&f, src.min, src.max);
        radius_range(c, &f, src.min_radius.si(), src.max_radius.si());
        c.start_stop(&f, src.start.si(), src.stop.si());
    }
}

/// Checks of what the domain holds, once the domain is known (given, or computed by `build`):
/// bubble sources must lie inside it, and fluid blocks and emitters must not lie wholly outside.
pub fn check_domain(s: &Scene, lo: [f64; 3], hi: [f64; 3], text: &str) -> Vec<Problem> {
    let mut r = Reader::new(text);
    let dom = format!("the domain {} .. {} m", vec3(lo), vec3(hi));
    let given = if s.domain.min.is_some() {
        "domain.min and domain.max"
    } else {
        "the computed domain (the solids, fluid blocks and emitters with a margin)"
    };
    let inside = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| a[i] >= lo[i] && b[i] <= hi[i]);
    let meets = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| a[i] <= hi[i] && b[i] >= lo[i]);
    if let Some(b) = &s.bubbles {
        if b.enabled {
            for (k, src) in b.source.iter().enumerate() {
                if !inside(src.min, src.max) {
                    r.fail(
                        &format!("bubbles.source[{k}]"),
                        format!(
                            "the box {} .. {} m is not inside {dom} ({given}); a source must release its bubbles inside the domain",
                            vec3(src.min),
                            vec3(src.max)
                        ),
                    );
                }
            }
        }
    }
    for (k, b) in s.fluid.iter().enumerate() {
        if !meets(b.min, b.max) {
            r.fail(
                &format!("fluid[{k}]"),
                format!(
                    "the block {} .. {} m lies wholly outside {dom} ({given}): none of its liquid would be made",
                    vec3(b.min),
                    vec3(b.max)
                ),
            );
        }
    }
    for (k, e) in s.emitter.iter().enumerate() {
        if !inside(e.position, e.position) {
            r.fail(
                &format!("emitter[{k}].position"),
                format!(
                    "{} m is outside {dom} ({given}): its liquid would be removed as it is poured",
                    vec3(e.position)
                ),
            );
        }
    }
    r.problems
}
