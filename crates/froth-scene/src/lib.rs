//! froth-scene: scene files (TOML, SI units) to engine parameters.
//!
//! `load` reads a file, applies the `[preview]` overrides and `--set KEY=VALUE` overrides,
//! checks every field and reports every problem it finds with the file, the field, the value
//! and what is allowed; `build` turns a checked scene into `froth_core::params::WorldParams`.

pub mod presets;
pub mod profiles;
pub mod schema;
pub mod units;
mod validate;

use froth_core::params::*;
use froth_core::solids::motion::{Keyframe as CoreKeyframe, Motion as CoreMotion, Repeat};
use froth_core::solids::{Shape, SolidParams};
use froth_core::{DQuat, DVec3};
pub use schema::Scene;
use std::path::{Path, PathBuf};

/// One problem in a scene file.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Dotted field path, e.g. `liquid.particle_radius` or `solid[1].shape`.
    pub field: String,
    pub message: String,
    pub line: Option<usize>,
}

/// Every problem found in one scene file.
#[derive(Clone, Debug)]
pub struct SceneError {
    pub file: String,
    pub problems: Vec<Problem>,
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.problems.len();
        writeln!(
            f,
            "{}: {} problem{} found",
            self.file,
            n,
            if n == 1 { "" } else { "s" }
        )?;
        for p in &self.problems {
            let at = p.line.map(|l| format!(" (line {l})")).unwrap_or_default();
            if p.field.is_empty() {
                writeln!(f, "  - {}{at}", p.message)?;
            } else {
                writeln!(f, "  - {}: {}{at}", p.field, p.message)?;
            }
        }
        Ok(())
    }
}
impl std::error::Error for SceneError {}

/// A checked scene and where it came from.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub scene: Scene,
    pub path: PathBuf,
}

impl LoadedScene {
    /// The resolved scene (defaults filled in, overrides applied) as TOML, in SI units.
    pub fn to_toml(&self) -> String {
        let mut s = self.scene.clone();
        s.preview = toml::Table::new();
        // Mesh files by absolute path: the resolved scene is read again from the run directory
        // (by `froth render`), where a path relative to the original scene file would not hold.
        for so in &mut s.solid {
            if let Some(f) = &so.file {
                let p = self.dir().join(f);
                so.file = Some(p.canonicalize().unwrap_or(p).display().to_string());
            }
        }
        toml::to_string_pretty(&s).unwrap_or_else(|e| format!("# could not write the scene: {e}\n"))
    }
    pub fn dir(&self) -> PathBuf {
        self.path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }
}

fn err(file: &str, field: &str, message: String) -> SceneError {
    SceneError {
        file: file.into(),
        problems: vec![Problem {
            field: field.into(),
            message,
            line: None,
        }],
    }
}

/// Reads and checks a scene file. `overrides` are `(dotted.key, value)` pairs whose values are
/// TOML literals (a bare word is taken as a string).
pub fn load(
    path: &Path,
    overrides: &[(String, String)],
    preview: bool,
) -> Result<LoadedScene, SceneError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| err(&file, "", format!("cannot read the scene file: {e}")))?;
    load_str(&text, path, overrides, preview)
}

/// As `load`, from text (`path` names the file in messages and anchors relative paths).
pub fn load_str(
    text: &str,
    path: &Path,
    overrides: &[(String, String)],
    preview: bool,
) -> Result<LoadedScene, SceneError> {
    let file = path.display().to_string();
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
        SceneError {
            file: file.clone(),
            problems: vec![Problem {
                field: String::new(),
                message: format!("not valid TOML: {}", e.message()),
                line,
            }],
        }
    })?;
    let mut problems = Vec::new();
    if let Some(v) = table.get("preset").cloned() {
        match v.as_str().and_then(presets::named) {
            Some(preset) => merge_under(&mut table, &preset),
            None => problems.push(Problem {
                field: "preset".into(),
                message: format!(
                    "{v} is not a shipped parameter set; allowed: {}",
                    presets::NAMES.join(", ")
                ),
                line: validate::locate(text, "preset"),
            }),
        }
    }
    if preview {
        if let Some(toml::Value::Table(p)) = table.get("preview").cloned() {
            for (k, v) in p {
                if let Err(m) = set_path(&mut table, &k, v) {
                    problems.push(Problem {
                        field: format!("preview.{k}"),
                        message: m,
                        line: None,
                    });
                }
            }
        }
    }
    for (k, v) in overrides {
        let value = parse_value(v);
        if let Err(m) = set_path(&mut table, k, value) {
            problems.push(Problem {
                field: k.clone(),
                message: format!("--set {k}={v}: {m}"),
                line: None,
            });
        }
    }
    let (type_problems, repaired) = validate::deserialize_sections(&table, text);
    problems.extend(type_problems);
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    // Range checks run on the scene with the ill-typed fields removed, so one run reports both.
    let scene: Scene =
        match Scene::deserialize_table(if problems.is_empty() { table } else { repaired }) {
            Ok(s) => s,
            Err(p) => {
                problems.push(p);
                return Err(SceneError { file, problems });
            }
        };
    problems.extend(validate::check(&scene, &dir, text));
    if !problems.is_empty() {
        return Err(SceneError { file, problems });
    }
    Ok(LoadedScene {
        scene,
        path: path.to_path_buf(),
    })
}

impl Scene {
    fn deserialize_table(table: toml::Table) -> Result<Scene, Problem> {
        serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| Problem {
            field: e.path().to_string(),
            message: e.inner().to_string(),
            line: None,
        })
    }
}

/// Adds to `table` every key of `under` it does not have (recursively into tables).
fn merge_under(table: &mut toml::Table, under: &toml::Table) {
    for (k, v) in under {
        match (table.get_mut(k), v) {
            (None, _) => {
                table.insert(k.clone(), v.clone());
            }
            (Some(toml::Value::Table(t)), toml::Value::Table(u)) => merge_under(t, u),
            _ => {}
        }
    }
}

/// A `--set` value: a TOML literal, or else a string.
pub fn parse_value(v: &str) -> toml::Value {
    match format!("v = {v}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(v.into())),
        Err(_) => toml::Value::String(v.into()),
    }
}

/// Sets a dotted path (`emitter.0.speed` or `emitter[0].speed`) in a TOML table, creating
/// tables on the way. Array elements must exist.
pub fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let norm = path.replace('[', ".").replace(']', "");
    let parts: Vec<&str> = norm.split('.').filter(|s| !s.is_empty()).collect();
    if parts.is_empty() {
        return Err("empty key".into());
    }
    let mut root = toml::Value::Table(std::mem::take(table));
    let r = set_in(&mut root, &parts, 0, value);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    r
}

fn set_in(
    cur: &mut toml::Value,
    parts: &[&str],
    k: usize,
    value: toml::Value,
) -> Result<(), String> {
    let part = parts[k];
    let last = k + 1 == parts.len();
    let here = || parts[..k].join(".");
    match cur {
        toml::Value::Table(t) => {
            if last {
                t.insert(part.to_string(), value);
                return Ok(());
            }
            let next = t
                .entry(part.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            set_in(next, parts, k + 1, value)
        }
        toml::Value::Array(a) => {
            let i: usize = part
                .parse()
                .map_err(|_| format!("'{part}' is not an index into the list '{}'", here()))?;
            let len = a.len();
            let slot = a.get_mut(i).ok_or_else(|| {
                format!("index {i} is past the end of '{}' ({len} entries)", here())
            })?;
            if last {
                *slot = value;
                return Ok(());
            }
            set_in(slot, parts, k + 1, value)
        }
        _ => Err(format!("'{}' is not a table", here())),
    }
}

/// Engine parameters for a checked scene. `threads` = 0 uses all cores.
pub fn build(
    loaded: &LoadedScene,
    threads: usize,
    seed: Option<u64>,
) -> Result<WorldParams, SceneError> {
    let s = &loaded.scene;
    let file = loaded.path.display().to_string();
    let v3 = |a: [f64; 3]| DVec3::new(a[0], a[1], a[2]);
    let l = &s.liquid;
    let pressure = match l.pressure.solver {
        schema::SolverName::Dfsph => PressureSolver::Dfsph {
            max_density_error: l.pressure.max_density_error,
            max_divergence_error: l.pressure.max_divergence_error,
            min_iterations: l.pressure.min_iterations,
            max_iterations: l.pressure.max_iterations,
            divergence_solve: l.pressure.divergence_solve,
            warm_start: l.pressure.warm_start,
        },
        schema::SolverName::Wcsph => PressureSolver::Wcsph {
            speed_of_sound: l.pressure.speed_of_sound.si(),
            exponent: l.pressure.exponent,
        },
    };
    let viscosity = match l.viscosity.model {
        schema::ViscosityModel::None => Viscosity::None,
        schema::ViscosityModel::Laminar => Viscosity::Laminar {
            kinematic: l.viscosity.kinematic.si(),
        },
        schema::ViscosityModel::Artificial => Viscosity::Artificial {
            alpha: l.viscosity.alpha,
            speed_of_sound: l.viscosity.speed_of_sound.si(),
        },
    };
    let surface_tension = match l.surface_tension.model {
        schema::SurfaceTensionModel::None => SurfaceTension::None,
        schema::SurfaceTensionModel::Akinci2013 => SurfaceTension::Akinci2013 {
            coefficient: l.surface_tension.coefficient,
        },
    };
    let liquid = LiquidParams {
        particle_radius: l.particle_radius.si(),
        rest_density: l.rest_density.si(),
        support_factor: l.support_factor,
        kernel: match l.kernel {
            schema::KernelName::CubicSpline => froth_core::kernel::KernelKind::CubicSpline,
            schema::KernelName::Wendland => froth_core::kernel::KernelKind::Wendland,
        },
        pressure,
        viscosity,
        wall_viscosity: l.wall_viscosity.si(),
        surface_tension,
        gas_diffusivity: l.gas_diffusivity.si(),
        gas_saturation: l.gas_saturation,
        degassing_rate: l.degassing_rate.si(),
    };
    let spacing = liquid.spacing();
    let support = liquid.support();
    let mut solids = Vec::new();
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for (k, so) in s.solid.iter().enumerate() {
        let field = format!("solid[{k}]");
        let shape = match so.shape {
            schema::ShapeName::Container => Shape::Container {
                min: v3(so.min.unwrap_or_default()),
                max: v3(so.max.unwrap_or_default()),
                wall: so.wall.map(|w| w.si()).unwrap_or(support),
                open_top: so.open_top,
            },
            schema::ShapeName::Box => Shape::Box {
                min: v3(so.min.unwrap_or_default()),
                max: v3(so.max.unwrap_or_default()),
            },
            schema::ShapeName::Glass => {
                let pts = match so.profile.as_ref() {
                    Some(schema::Profile::Named(n)) => profiles::named(n).unwrap_or_default(),
                    Some(schema::Profile::Points(p)) => p.clone(),
                    None => Vec::new(),
                };
                Shape::Revolved {
                    profile: pts
                        .iter()
                        .map(|p| [p[0] * so.scale, p[1] * so.scale])
                        .collect(),
                }
            }
            schema::ShapeName::Mesh => {
                let rel = so.file.clone().unwrap_or_default();
                let path = loaded.dir().join(&rel);
                let (vertices, triangles) = profiles::load_mesh(&path)
                    .map_err(|m| err(&file, &format!("{field}.file"), m))?;
                Shape::Mesh {
                    vertices: vertices.into_iter().map(|v| v * so.scale).collect(),
                    triangles,
                }
            }
        };
        let rot = euler_deg(so.rotation);
        let motion = so.motion.as_ref().map(|m| CoreMotion {
            keyframes: m
                .keyframes
                .iter()
                .map(|f| CoreKeyframe {
                    time: f.time.si(),
                    position: v3(f.position),
                    rotation: euler_deg(f.rotation),
                })
                .collect(),
            repeat: match m.repeat {
                schema::RepeatName::Hold => Repeat::Hold,
                schema::RepeatName::Loop => Repeat::Loop,
                schema::RepeatName::Pingpong => Repeat::PingPong,
            },
        });
        let (blo, bhi) = shape.local_bounds();
        let poses: Vec<(DVec3, DQuat)> = match &motion {
            Some(m) => m
                .keyframes
                .iter()
                .map(|f| (f.position, f.rotation))
                .collect(),
            None => vec![(v3(so.position), rot)],
        };
        for (p, q) in poses {
            for corner in froth_core::solids::box_corners(blo, bhi) {
                let w = p + q * corner;
                lo = lo.min(w);
                hi = hi.max(w);
            }
        }
        solids.push(SolidParams {
            name: if so.name.is_empty() {
                format!("solid{k}")
            } else {
                so.name.clone()
            },
            shape,
            position: v3(so.position),
            rotation: rot,
            motion,
            no_slip: so.no_slip,
        });
    }
    for b in &s.fluid {
        lo = lo.min(v3(b.min));
        hi = hi.max(v3(b.max));
    }
    for e in &s.emitter {
        lo = lo.min(v3(e.position));
        hi = hi.max(v3(e.position));
    }
    let margin = DVec3::splat(10.0 * spacing);
    let (domain_min, domain_max) = match (s.domain.min, s.domain.max) {
        (Some(a), Some(b)) => (v3(a), v3(b)),
        _ => {
            if !lo.is_finite() {
                return Err(err(&file, "domain", "the scene has no solid, liquid or emitter: nothing bounds its domain; give domain.min and domain.max".into()));
            }
            (lo - margin, hi + margin)
        }
    };
    Ok(WorldParams {
        liquid,
        time_step: TimeStepParams {
            cfl: s.time_step.cfl,
            max_dt: s.time_step.max.si(),
            min_dt: s.time_step.min.si(),
        },
        gravity: v3(s.simulation.gravity),
        domain_min,
        domain_max,
        fluid_blocks: s
            .fluid
            .iter()
            .map(|b| FluidBlock {
                min: v3(b.min),
                max: v3(b.max),
                velocity: v3(b.velocity),
                gas: b.gas,
            })
            .collect(),
        solids,
        pours: s
            .emitter
            .iter()
            .map(|e| PourParams {
                position: v3(e.position),
                direction: v3(e.direction),
                diameter: e.diameter.si(),
                speed: e.speed.si(),
                start: e.start.si(),
                stop: e.stop.si(),
                gas: e.gas,
            })
            .collect(),
        sort_interval: s.simulation.sort_interval,
        threads,
        seed: seed.unwrap_or(s.simulation.seed),
        bubbles: s.bubbles.as_ref().filter(|b| b.enabled).map(bubble_params),
        end_time: s.simulation.end_time.si(),
        memory_limit: 0,
    })
}

fn bubble_params(b: &schema::Bubbles) -> BubbleParams {
    let v3 = |a: [f64; 3]| DVec3::new(a[0], a[1], a[2]);
    let drag = match b.drag.law {
        schema::DragName::Cleary2008 => DragLaw::Cleary2008 {
            coefficient: b.drag.coefficient,
            switch_reynolds: b.drag.switch_reynolds.unwrap_or(24.0 / b.drag.coefficient),
        },
        schema::DragName::SchillerNaumann => DragLaw::SchillerNaumann,
        schema::DragName::TomiyamaContaminated => DragLaw::TomiyamaContaminated,
    };
    BubbleParams {
        gas_density: b.gas_density.si(),
        liquid_viscosity: b.liquid_viscosity.si(),
        surface_tension: b.surface_tension.si(),
        air_density: b.air_density.si(),
        air_viscosity: b.air_viscosity.si(),
        drag,
        added_mass: b.added_mass,
        restitution: b.restitution,
        collision_stiffness: b.collision_stiffness.si(),
        cohesion_stiffness: b.cohesion_stiffness.si(),
        overlap_limit: b.overlap_limit,
        bond_strength: b.bond_strength.si(),
        foam_liquid_fraction: b.foam_liquid_fraction,
        wall_cohesion: b.wall_cohesion,
        coalescence_rate: b.coalescence_rate.si(),
        splitting_rate: b.splitting_rate.si(),
        min_split_radius: b.min_split_radius.si(),
        burst_half_life: b.burst_half_life.si(),
        growth: b.growth,
        dry_below: b.dry_below,
        wet_above: b.wet_above,
        two_way_coupling: b.two_way_coupling,
        hindered_exponent: b.hindered_exponent,
        nucleation: NucleationParams {
            site_density: b.nucleation.site_density.si(),
            min_radius: b.nucleation.min_radius.si(),
            max_radius: b.nucleation.max_radius.si(),
            solids: b.nucleation.solids.clone(),
        },
        sources: b
            .source
            .iter()
            .map(|src| BubbleSource {
                min: v3(src.min),
                max: v3(src.max),
                rate: src.rate.si(),
                min_radius: src.min_radius.si(),
                max_radius: src.max_radius.si(),
                start: src.start.si(),
                stop: src.stop.si(),
            })
            .collect(),
    }
}

fn euler_deg(r: [f64; 3]) -> DQuat {
    DQuat::from_euler(
        glam::EulerRot::XYZ,
        r[0].to_radians(),
        r[1].to_radians(),
        r[2].to_radians(),
    )
}
