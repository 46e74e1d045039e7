//! Checks of a scene: first each section is deserialised on its own (so one typo does not hide
//! the next), then every value is checked against its range.

use crate::schema::*;
use crate::Problem;
use std::path::Path;

const SECTIONS: &[&str] = &[
    "version",
    "name",
    "description",
    "preset",
    "simulation",
    "liquid",
    "time_step",
    "domain",
    "fluid",
    "solid",
    "emitter",
    "bubbles",
    "output",
    "render",
    "preview",
];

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

/// Deserialises one section; on an error, records it, removes the offending field and tries
/// again, so every bad field of the section is reported. Returns the repaired value (bad fields
/// removed), which `check` can still range-check.
fn section<T: serde::de::DeserializeOwned>(
    name: &str,
    v: &toml::Value,
    text: &str,
    out: &mut Vec<Problem>,
) -> Option<toml::Value> {
    let mut value = v.clone();
    let mut removed: Vec<String> = Vec::new();
    for _ in 0..32 {
        match serde_path_to_error::deserialize::<_, T>(value.clone()) {
            Ok(_) => return Some(value),
            Err(e) => {
                let inner = e.path().to_string();
                let mut message = e.inner().to_string();
                if let Some(i) = message.find("\nin `") {
                    message.truncate(i);
                }
                let message = message.trim().to_string();
                let field = if inner == "." || inner.is_empty() {
                    name.to_string()
                } else {
                    format!("{name}.{inner}")
                };
                let field = field.replace(".[", "[");
                // A field we removed ourselves shows up again as missing: already reported.
                if !(message.starts_with("missing field")
                    && removed
                        .iter()
                        .any(|r| field.starts_with(r.as_str()) || r.starts_with(&field)))
                {
                    out.push(Problem {
                        line: locate(text, &field),
                        field: field.clone(),
                        message: message.clone(),
                    });
                }
                // Unknown fields are reported at the table that holds them; name the key.
                let key = message
                    .strip_prefix("unknown field `")
                    .and_then(|m| m.split('`').next())
                    .map(str::to_string);
                let parts: Vec<String> = if inner == "." || inner.is_empty() {
                    Vec::new()
                } else {
                    inner
                        .replace('[', ".")
                        .replace(']', "")
                        .split('.')
                        .map(str::to_string)
                        .collect()
                };
                let mut parts = parts;
                if let Some(k) = key {
                    parts.push(k);
                }
                if parts.is_empty() || !remove_path(&mut value, &parts) {
                    return None;
                }
                removed.push(field);
            }
        }
    }
    None
}

fn remove_path(v: &mut toml::Value, parts: &[String]) -> bool {
    match (v, parts) {
        (toml::Value::Table(t), [last]) => t.remove(last).is_some(),
        (toml::Value::Table(t), [first, rest @ ..]) => {
            t.get_mut(first).is_some_and(|c| remove_path(c, rest))
        }
        (toml::Value::Array(a), [idx, rest @ ..]) => {
            let Ok(i) = idx.parse::<usize>() else {
                return false;
            };
            if rest.is_empty() {
                if i < a.len() {
                    a.remove(i);
                    return true;
                }
                return false;
            }
            a.get_mut(i).is_some_and(|c| remove_path(c, rest))
        }
        _ => false,
    }
}

/// Type-checks every section; returns the problems and the table with bad fields removed.
pub fn deserialize_sections(table: &toml::Table, text: &str) -> (Vec<Problem>, toml::Table) {
    let mut out = Vec::new();
    let mut repaired = toml::Table::new();
    for (k, v) in table {
        let fixed: Option<toml::Value> = match k.as_str() {
            "version" => section::<u32>(k, v, text, &mut out),
            "name" | "description" | "preset" => section::<String>(k, v, text, &mut out),
            "bubbles" => section::<Bubbles>(k, v, text, &mut out),
            "simulation" => section::<Simulation>(k, v, text, &mut out),
            "liquid" => section::<Liquid>(k, v, text, &mut out),
            "time_step" => section::<TimeStep>(k, v, text, &mut out),
            "domain" => section::<Domain>(k, v, text, &mut out),
            "output" => section::<Output>(k, v, text, &mut out),
            "render" => section::<Render>(k, v, text, &mut out),
            "preview" => section::<toml::Table>(k, v, text, &mut out),
            "fluid" | "solid" | "emitter" => match v.as_array() {
                None => {
                    out.push(Problem {
                        field: k.clone(),
                        message: format!("must be a list of tables, written [[{k}]]"),
                        line: locate(text, k),
                    });
                    None
                }
                Some(items) => {
                    let mut kept = Vec::new();
                    for (i, item) in items.iter().enumerate() {
                        let name = format!("{k}[{i}]");
                        let f = match k.as_str() {
                            "fluid" => section::<FluidBlock>(&name, item, text, &mut out),
                            "solid" => section::<Solid>(&name, item, text, &mut out),
                            _ => section::<Emitter>(&name, item, text, &mut out),
                        };
                        kept.extend(f);
                    }
                    Some(toml::Value::Array(kept))
                }
            },
            _ => {
                out.push(Problem {
                    field: k.clone(),
                    message: format!("unknown section or field; allowed: {}", SECTIONS.join(", ")),
                    line: locate(text, k),
                });
                None
            }
        };
        if let Some(f) = fixed {
            repaired.insert(k.clone(), f);
        }
    }
    (out, repaired)
}

struct Checker<'a> {
    text: &'a str,
    out: Vec<Problem>,
}

impl Checker<'_> {
    fn fail(&mut self, field: &str, message: String) {
        self.out.push(Problem {
            field: field.into(),
            line: locate(self.text, field),
            message,
        });
    }
    /// lo < v <= hi (or lo <= v when `closed_low`).
    fn range(&mut self, field: &str, v: f64, lo: f64, hi: f64, closed_low: bool, unit: &str) {
        let ok = v.is_finite() && (if closed_low { v >= lo } else { v > lo }) && v <= hi;
        if !ok {
            let low = if closed_low { "[" } else { "(" };
            self.fail(
                field,
                format!("{v} {unit} is out of range; allowed {low}{lo}, {hi}] {unit}")
                    .replace("  ", " "),
            );
        }
    }
    fn boxed(&mut self, field: &str, min: [f64; 3], max: [f64; 3]) {
        if (0..3).any(|a| !(min[a] < max[a])) {
            self.fail(
                field,
                format!("min {min:?} must be below max {max:?} on every axis"),
            );
        }
    }
}

pub fn check(s: &Scene, dir: &Path, text: &str) -> Vec<Problem> {
    let mut c = Checker {
        text,
        out: Vec::new(),
    };
    if s.version != 1 {
        c.fail(
            "version",
            format!(
                "{} is not a scene format version this froth reads; allowed: 1",
                s.version
            ),
        );
    }
    let sim = &s.simulation;
    c.range(
        "simulation.end_time",
        sim.end_time.si(),
        0.0,
        1e6,
        false,
        "s",
    );
    c.range("simulation.fps", sim.fps.si(), 0.0, 1e4, false, "1/s");
    if sim.sort_interval == 0 {
        c.fail(
            "simulation.sort_interval",
            "0 is out of range; allowed 1 or more steps".into(),
        );
    }
    let l = &s.liquid;
    c.range(
        "liquid.particle_radius",
        l.particle_radius.si(),
        1e-5,
        1.0,
        true,
        "m",
    );
    c.range(
        "liquid.rest_density",
        l.rest_density.si(),
        1.0,
        1e5,
        true,
        "kg/m^3",
    );
    c.range(
        "liquid.support_factor",
        l.support_factor,
        3.0,
        6.0,
        true,
        "",
    );
    c.range(
        "liquid.wall_viscosity",
        l.wall_viscosity.si(),
        0.0,
        10.0,
        true,
        "m^2/s",
    );
    let p = &l.pressure;
    c.range(
        "liquid.pressure.max_density_error",
        p.max_density_error,
        0.0,
        0.1,
        false,
        "",
    );
    c.range(
        "liquid.pressure.max_divergence_error",
        p.max_divergence_error,
        0.0,
        0.1,
        false,
        "",
    );
    if p.min_iterations == 0 || p.max_iterations < p.min_iterations {
        c.fail(
            "liquid.pressure.max_iterations",
            format!(
                "need 1 <= min_iterations ({}) <= max_iterations ({})",
                p.min_iterations, p.max_iterations
            ),
        );
    }
    c.range(
        "liquid.pressure.speed_of_sound",
        p.speed_of_sound.si(),
        0.0,
        1e4,
        false,
        "m/s",
    );
    c.range("liquid.pressure.exponent", p.exponent, 1.0, 10.0, true, "");
    let v = &l.viscosity;
    c.range(
        "liquid.viscosity.kinematic",
        v.kinematic.si(),
        0.0,
        10.0,
        true,
        "m^2/s",
    );
    c.range("liquid.viscosity.alpha", v.alpha, 0.0, 10.0, true, "");
    c.range(
        "liquid.viscosity.speed_of_sound",
        v.speed_of_sound.si(),
        0.0,
        1e4,
        false,
        "m/s",
    );
    c.range(
        "liquid.surface_tension.coefficient",
        l.surface_tension.coefficient,
        0.0,
        1e3,
        true,
        "",
    );
    c.range(
        "liquid.gas_diffusivity",
        l.gas_diffusivity.si(),
        0.0,
        1.0,
        true,
        "m^2/s",
    );
    c.range(
        "liquid.gas_saturation",
        l.gas_saturation,
        0.0,
        10.0,
        true,
        "",
    );
    c.range(
        "liquid.degassing_rate",
        l.degassing_rate.si(),
        0.0,
        1e4,
        true,
        "1/s",
    );
    let t = &s.time_step;
    c.range("time_step.cfl", t.cfl, 0.0, 1.0, false, "");
    c.range("time_step.max", t.max.si(), 0.0, 1.0, false, "s");
    c.range("time_step.min", t.min.si(), 0.0, t.max.si(), false, "s");
    if let (Some(a), Some(b)) = (s.domain.min, s.domain.max) {
        c.boxed("domain", a, b);
    } else if s.domain.min.is_some() != s.domain.max.is_some() {
        c.fail(
            "domain",
            "give both domain.min and domain.max, or neither".into(),
        );
    }
    for (k, b) in s.fluid.iter().enumerate() {
        c.boxed(&format!("fluid[{k}]"), b.min, b.max);
        c.range(&format!("fluid[{k}].gas"), b.gas, 0.0, 10.0, true, "");
    }
    let spacing = 2.0 * l.particle_radius.si();
    for (k, so) in s.solid.iter().enumerate() {
        let f = format!("solid[{k}]");
        match so.shape {
            ShapeName::Container | ShapeName::Box => match (so.min, so.max) {
                (Some(a), Some(b)) => c.boxed(&f, a, b),
                _ => c.fail(
                    &format!("{f}.min"),
                    format!("a {:?} needs min and max [m]", so.shape).to_lowercase(),
                ),
            },
            ShapeName::Glass => match &so.profile {
                None => c.fail(
                    &format!("{f}.profile"),
                    format!(
                        "a glass needs a profile: one of {} or a list of [radius, height] points",
                        crate::profiles::NAMES.join(", ")
                    ),
                ),
                Some(Profile::Named(n)) => {
                    if crate::profiles::named(n).is_none() {
                        c.fail(
                            &format!("{f}.profile"),
                            format!(
                                "'{n}' is not a shipped profile; allowed: {}",
                                crate::profiles::NAMES.join(", ")
                            ),
                        );
                    }
                }
                Some(Profile::Points(pts)) => {
                    if pts.len() < 3
                        || pts
                            .iter()
                            .any(|p| p[0] < 0.0 || !p[0].is_finite() || !p[1].is_finite())
                    {
                        c.fail(
                            &format!("{f}.profile"),
                            "a profile needs at least 3 [radius, height] points with radius >= 0"
                                .into(),
                        );
                    }
                }
            },
            ShapeName::Mesh => match &so.file {
                None => c.fail(
                    &format!("{f}.file"),
                    "a mesh needs file = \"path.obj\" or \"path.stl\" (relative to the scene file)"
                        .into(),
                ),
                Some(file) => {
                    let path = dir.join(file);
                    let ext = path
                        .extension()
                        .and_then(|e| e.to_str())
                        .unwrap_or("")
                        .to_ascii_lowercase();
                    if !path.is_file() {
                        c.fail(
                            &format!("{f}.file"),
                            format!("'{}' does not exist", path.display()),
                        );
                    } else if ext != "obj" && ext != "stl" {
                        c.fail(
                            &format!("{f}.file"),
                            format!("'{file}' is not an .obj or .stl file"),
                        );
                    }
                }
            },
        }
        if let Some(w) = so.wall {
            c.range(&format!("{f}.wall"), w.si(), 0.0, 10.0, false, "m");
        }
        c.range(&format!("{f}.scale"), so.scale, 0.0, 1e6, false, "");
        if let Some(m) = &so.motion {
            if m.keyframes.is_empty() {
                c.fail(
                    &format!("{f}.motion.keyframes"),
                    "needs at least one keyframe".into(),
                );
            }
            if m.keyframes
                .windows(2)
                .any(|w| !(w[0].time.si() < w[1].time.si()))
            {
                c.fail(
                    &format!("{f}.motion.keyframes"),
                    "keyframe times must increase".into(),
                );
            }
        }
    }
    for (k, e) in s.emitter.iter().enumerate() {
        let f = format!("emitter[{k}]");
        let d = e.direction;
        if !(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 1e-24) {
            c.fail(
                &format!("{f}.direction"),
                "must not be the zero vector".into(),
            );
        }
        c.range(&format!("{f}.speed"), e.speed.si(), 0.0, 1e3, false, "m/s");
        c.range(&format!("{f}.gas"), e.gas, 0.0, 10.0, true, "");
        let dmin = 2.0 * spacing;
        if !(e.diameter.si() >= dmin && e.diameter.si() <= 10.0) {
            c.fail(
                &format!("{f}.diameter"),
                format!(
                    "{} m is out of range; allowed [{dmin}, 10] m (at least two particle spacings)",
                    e.diameter.si()
                ),
            );
        }
        if !(e.start.si() < e.stop.si()) {
            c.fail(
                &format!("{f}.stop"),
                format!(
                    "stop ({} s) must be after start ({} s)",
                    e.stop.si(),
                    e.start.si()
                ),
            );
        }
    }
    if let Some(b) = &s.bubbles {
        check_bubbles(&mut c, b, s);
    }
    check_render(&mut c, &s.render);
    if s.output.checkpoint_every > 1_000_000 {
        c.fail(
            "output.checkpoint_every",
            format!(
                "{} is out of range; allowed 0 (every two minutes of wall time) to 1000000 frames",
                s.output.checkpoint_every
            ),
        );
    }
    if s.output.formats.is_empty() {
        c.fail("output.formats", "at least one of \"ply\", \"vtk\"".into());
    }
    c.out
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
        let v = |a: [f64; 3]| glam::DVec3::from_array(a);
        let all = [cam.position, cam.target, cam.up].concat();
        if all.iter().any(|x| !x.is_finite()) {
            c.fail(
                &f,
                "position, target and up must be finite numbers [m]".into(),
            );
            continue;
        }
        let view = v(cam.target) - v(cam.position);
        if view.length() <= 0.0 {
            c.fail(
                &format!("{f}.target"),
                format!(
                    "{:?} is the camera's position; it must look somewhere else",
                    cam.target
                ),
            );
        } else if v(cam.up).cross(view).length()
            <= 1e-9 * view.length() * v(cam.up).length().max(1e-300)
        {
            c.fail(
                &format!("{f}.up"),
                format!(
                    "{:?} is zero or along the view direction; give a direction across it",
                    cam.up
                ),
            );
        }
        c.range(&format!("{f}.fov"), cam.fov, 0.0, 170.0, false, "deg");
    }
}

fn check_bubbles(c: &mut Checker, b: &Bubbles, s: &Scene) {
    c.range(
        "bubbles.gas_density",
        b.gas_density.si(),
        0.0,
        1e4,
        false,
        "kg/m^3",
    );
    c.range(
        "bubbles.liquid_viscosity",
        b.liquid_viscosity.si(),
        0.0,
        1e4,
        false,
        "Pa s",
    );
    c.range(
        "bubbles.surface_tension",
        b.surface_tension.si(),
        0.0,
        10.0,
        false,
        "N/m",
    );
    c.range(
        "bubbles.air_density",
        b.air_density.si(),
        0.0,
        1e4,
        true,
        "kg/m^3",
    );
    c.range(
        "bubbles.air_viscosity",
        b.air_viscosity.si(),
        0.0,
        1e4,
        false,
        "Pa s",
    );
    c.range(
        "bubbles.drag.coefficient",
        b.drag.coefficient,
        0.0,
        100.0,
        false,
        "",
    );
    if let Some(r) = b.drag.switch_reynolds {
        c.range("bubbles.drag.switch_reynolds", r, 0.0, 1e9, true, "");
    }
    c.range("bubbles.added_mass", b.added_mass, 0.0, 10.0, true, "");
    c.range("bubbles.restitution", b.restitution, 0.0, 1.0, false, "");
    c.range(
        "bubbles.collision_stiffness",
        b.collision_stiffness.si(),
        0.0,
        1e6,
        false,
        "N/m",
    );
    c.range(
        "bubbles.cohesion_stiffness",
        b.cohesion_stiffness.si(),
        0.0,
        1e6,
        true,
        "N/m",
    );
    c.range(
        "bubbles.bond_strength",
        b.bond_strength.si(),
        0.0,
        1e3,
        true,
        "N",
    );
    c.range("bubbles.overlap_limit", b.overlap_limit, 0.0, 1.0, true, "");
    c.range(
        "bubbles.foam_liquid_fraction",
        b.foam_liquid_fraction,
        0.0,
        1.0,
        true,
        "",
    );
    c.range(
        "bubbles.coalescence_rate",
        b.coalescence_rate.si(),
        0.0,
        1e6,
        true,
        "1/s",
    );
    c.range(
        "bubbles.splitting_rate",
        b.splitting_rate.si(),
        0.0,
        1e6,
        true,
        "1/s",
    );
    c.range(
        "bubbles.min_split_radius",
        b.min_split_radius.si(),
        0.0,
        1.0,
        false,
        "m",
    );
    c.range(
        "bubbles.burst_half_life",
        b.burst_half_life.si(),
        0.0,
        1e9,
        true,
        "s",
    );
    c.range("bubbles.dry_below", b.dry_below, 0.0, 1.0, false, "");
    if !(b.wet_above >= b.dry_below && b.wet_above <= 1.5) {
        c.fail(
            "bubbles.wet_above",
            format!(
                "{} is out of range; allowed [dry_below ({}), 1.5]",
                b.wet_above, b.dry_below
            ),
        );
    }
    c.range(
        "bubbles.hindered_exponent",
        b.hindered_exponent,
        0.0,
        10.0,
        true,
        "",
    );
    let n = &b.nucleation;
    c.range(
        "bubbles.nucleation.site_density",
        n.site_density.si(),
        0.0,
        1e9,
        true,
        "1/m^2",
    );
    c.range(
        "bubbles.nucleation.min_radius",
        n.min_radius.si(),
        1e-6,
        0.1,
        true,
        "m",
    );
    if !(n.max_radius.si() >= n.min_radius.si() && n.max_radius.si() <= 0.1) {
        c.fail(
            "bubbles.nucleation.max_radius",
            format!(
                "{} m is out of range; allowed [min_radius ({} m), 0.1] m",
                n.max_radius.si(),
                n.min_radius.si()
            ),
        );
    }
    let names: Vec<String> = s
        .solid
        .iter()
        .enumerate()
        .map(|(k, so)| {
            if so.name.is_empty() {
                format!("solid{k}")
            } else {
                so.name.clone()
            }
        })
        .collect();
    for name in &n.solids {
        if !names.contains(name) {
            c.fail(
                "bubbles.nucleation.solids",
                format!(
                    "'{name}' is not the name of a solid; the solids are: {}",
                    names.join(", ")
                ),
            );
        }
    }
    for (k, src) in b.source.iter().enumerate() {
        let f = format!("bubbles.source[{k}]");
        c.boxed(&f, src.min, src.max);
        c.range(&format!("{f}.rate"), src.rate.si(), 0.0, 1e9, true, "1/s");
        c.range(
            &format!("{f}.min_radius"),
            src.min_radius.si(),
            1e-6,
            0.1,
            true,
            "m",
        );
        if !(src.max_radius.si() >= src.min_radius.si() && src.max_radius.si() <= 0.1) {
            c.fail(
                &format!("{f}.max_radius"),
                format!(
                    "{} m is out of range; allowed [min_radius ({} m), 0.1] m",
                    src.max_radius.si(),
                    src.min_radius.si()
                ),
            );
        }
        if !(src.start.si() < src.stop.si()) {
            c.fail(
                &format!("{f}.stop"),
                format!(
                    "stop ({} s) must be after start ({} s)",
                    src.stop.si(),
                    src.start.si()
                ),
            );
        }
    }
}
