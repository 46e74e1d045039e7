//! The scene file schema: every table declared once (`section!`), each field with its type and
//! unit, default, allowed range, doc line (the docs' "meaning" column) and place in the engine's
//! parameters. Defaults are the engine's own (`froth_core::params::*::default()`) wherever the
//! scene's default is the same value. `docs/scene-format.md`'s field tables are these
//! declarations, and a test keeps them equal. Unknown fields are errors (a typo must not be
//! silently ignored).

use crate::declare::{core_field, section};
use crate::units::*;
use crate::value::*;
use froth_core::kernel::KernelKind;
use froth_core::params::*;
use froth_core::solids::motion::Repeat;

names! {
    /// The SPH kernel.
    pub enum KernelName => KernelKind {
        CubicSpline = "cubic_spline" => CubicSpline,
        Wendland = "wendland" => Wendland,
    }
}

names! {
    /// The pressure solver: the tag of `[liquid.pressure]`.
    pub enum SolverName {
        Dfsph = "dfsph",
        Wcsph = "wcsph",
    }
}

names! {
    pub enum ViscosityModel {
        Laminar = "laminar",
        None = "none",
        Artificial = "artificial",
    }
}

names! {
    pub enum SurfaceTensionModel {
        None = "none",
        Akinci2013 = "akinci2013",
    }
}

names! {
    pub enum ShapeName {
        /// A tank: the inside is [min, max], walls of `wall` thickness outside.
        Container = "container",
        /// A solid block [min, max].
        Box = "box",
        /// A glass revolved from a profile.
        Glass = "glass",
        /// A triangle mesh from an OBJ or STL file.
        Mesh = "mesh",
    }
}

names! {
    pub enum RepeatName => Repeat {
        Hold = "hold" => Hold,
        Loop = "loop" => Loop,
        Pingpong = "pingpong" => PingPong,
    }
}

names! {
    pub enum EmitterKind {
        Pour = "pour",
    }
}

names! {
    pub enum FormatName {
        Ply = "ply",
        Vtk = "vtk",
        Usd = "usd",
    }
}

names! {
    /// Materials of the liquid and its bubbles in a render.
    pub enum LookName {
        /// Clear water, white foam.
        Water = "water",
        /// Clear amber beer, white head.
        Ale = "ale",
        /// Near-black opaque beer, cream head.
        Stout = "stout",
        /// Pale straw wine, fine white bubbles.
        Champagne = "champagne",
    }
}

names! {
    /// How a wet bubble absorbs dissolved gas.
    pub enum GrowthName => GrowthLaw {
        /// 2 π r D_m Sh (G - G_sat), a rigid sphere's Sherwood number (Clift, Grace & Weber 1978).
        RigidSphere = "rigid_sphere" => RigidSphere,
        /// 4 π r D (G - G_sat) with eq. (8)'s `liquid.gas_diffusivity`.
        Paper = "paper" => Paper,
    }
}

names! {
    /// How a nucleation site gathers its gas.
    pub enum CollectionName => SiteCollection {
        /// What reaches the site's share of the wall through the wall's boundary layer.
        WallLayer = "wall_layer" => WallLayer,
        /// 2 π R D (G - G_sat) with eq. (8)'s `liquid.gas_diffusivity`.
        Paper = "paper" => Paper,
    }
}

names! {
    /// Which dry bubbles may burst.
    pub enum BurstingName => Bursting {
        /// Those exposed to the air (none above them), as their films drain (`rupture_below`).
        Exposed = "exposed" => Exposed,
        /// Any dry bubble (the paper's rule).
        Anywhere = "anywhere" => Anywhere,
    }
}

names! {
    pub enum DragName {
        /// Eqs. (4)-(6) of the paper.
        Cleary2008 = "cleary2008",
        SchillerNaumann = "schiller_naumann",
        TomiyamaContaminated = "tomiyama_contaminated",
    }
}

/// A block's or emitter's own `gas`, 0 where it gives none (`build` then puts `liquid.gas`).
fn given_or_zero(x: &Option<f64>) -> f64 {
    x.unwrap_or(0.0)
}

/// The largest coordinate of a position [m]: beyond it a scene is a typo, and sums of
/// coordinates stay far from overflow.
const FAR: f64 = 1e6;

section! {
    /// The whole scene file.
    pub struct Scene [""] {
        /// Scene format version.
        version: u32 = 1, ints(0, u32::MAX as i64),
        /// Scene name. `froth run` writes to `out/NAME` (`out/NAME-preview` with `--preview`) and falls back to the file's stem when the name is empty.
        name: String = (String::new()), Limits::FileName,
        /// One line of text. `froth scenes` lists it.
        description: String = (String::new()), text(2000),
        /// A shipped parameter set merged under the file: every field it sets that the file does not. `"paper"` is Table 1 of the paper and its laws; `"beer"` and `"stout"` are measured beers with physical laws (`crates/froth-scene/presets/`; sources and readings in `docs/design/carbonation.md`). `--set` and `[preview]` still win.
        #[show = "none"]
        preset: Option<String> = None, Limits::OneOf(crate::presets::NAMES, "a shipped parameter set"),
        /// [`[simulation]`](#simulation)
        simulation: Simulation = (Simulation::default()), ANY,
        /// [`[liquid]`](#liquid)
        liquid: Liquid = (Liquid::default()), ANY,
        /// [`[time_step]`](#time_step)
        time_step: TimeStep = (TimeStep::default()), ANY,
        /// [`[domain]`](#domain)
        domain: Domain = (Domain::default()), ANY,
        /// [`[[fluid]]`](#fluid)
        fluid: Vec<FluidBlock> = (Vec::new()), count(0, 10_000),
        /// [`[[solid]]`](#solid)
        solid: Vec<Solid> = (Vec::new()), count(0, 10_000),
        /// [`[[emitter]]`](#emitter)
        emitter: Vec<Emitter> = (Vec::new()), count(0, 10_000),
        /// [`[output]`](#output)
        output: Output = (Output::default()), ANY,
        /// [`[bubbles]`](#bubbles); absent: liquid only.
        bubbles: Option<Bubbles> = None, ANY,
        /// [`[render]`](#render)
        render: Render = (Render::default()), ANY,
        /// [`[preview]`](#preview)
        preview: toml::Table = (toml::Table::new()), ANY,
    }
}

section! {
    pub struct Simulation ["simulation"], defaults(c = WorldParams::default()) {
        /// Simulated time.
        end_time: Time = 1.0, above(0.0, 1e6),
        /// Output frames per second. Frames are written at t = k / fps for k = 0 … floor(end_time · fps).
        fps: Frequency = 30.0, above(0.0, 1e4),
        /// Gravity, z up.
        gravity: [f64; 3] ["m/s²"] = (c.gravity), length(1000.0),
        /// Seed of every random generator. `froth run --seed N` overrides it.
        seed: u64 = (c.seed), ints(0, i64::MAX),
        /// Re-sort the liquid particles in Z-order every this many steps.
        sort_interval: usize = (c.sort_interval), ints(1, 1_000_000),
    }
}

section! {
    pub struct Liquid ["liquid"] => LiquidParams, defaults(c = LiquidParams::default()) {
        /// Particle radius r. The spacing is d = 2 r.
        particle_radius: Length = (c.particle_radius), within(1e-5, 1.0) => particle_radius,
        /// Rest density ρ₀.
        rest_density: Density = (c.rest_density), within(1.0, 1e5) => rest_density,
        /// SPH kernel.
        kernel: KernelName = (c.kernel), ANY => kernel,
        /// Kernel support radius over the particle radius: support = `support_factor` · r.
        support_factor: f64 = (c.support_factor), within(3.0, 6.0) => support_factor,
        /// Friction between the liquid and solids that have `no_slip = true`. 0 means free slip.
        wall_viscosity: KinViscosity = (c.wall_viscosity), within(0.0, 10.0) => wall_viscosity,
        /// Diffusivity D of the dissolved gas, eq. (8) in conservative form (`docs/design/dissolved-gas.md`). 0: gas is only carried, and no site nucleates by the paper's law. Table 1's 0.05 is read in SI as eq. (8) prints it, 0.05 kg/(m s) / ρ = 5e-5 m²/s (`preset = "paper"`).
        gas_diffusivity: Diffusivity = (c.gas_diffusivity), within(0.0, 1.0) => gas_diffusivity,
        /// Dissolved gas of the liquid (gas volume at 1 atm per liquid volume) in every `[[fluid]]` block and `[[emitter]]` that gives no `gas` of its own. Table 1's initial gas fraction is 0.15 (`preset = "paper"`); beer holds about 2.5 brewers' volumes (`preset = "beer"`: 2.66 at 20 °C).
        gas: f64 = 0.0, within(0.0, 10.0),
        /// Gas the liquid holds in equilibrium with the air (gas volume per liquid volume). Only the excess above it feeds nucleation, growth and degassing.
        gas_saturation: f64 = (c.gas_saturation), within(0.0, 10.0) => gas_saturation,
        /// Rate at which the free surface gives its excess gas to the air. 0: none, as in the paper.
        degassing_rate: Frequency = (c.degassing_rate), within(0.0, 1e4) => degassing_rate,
        /// [`[liquid.pressure]`](#liquidpressure)
        pressure: Pressure = (Pressure::default()), ANY => pressure,
        /// [`[liquid.viscosity]`](#liquidviscosity)
        viscosity: ViscositySpec = (ViscositySpec::default()), ANY => viscosity,
        /// [`[liquid.surface_tension]`](#liquidsurface_tension)
        surface_tension: SurfaceTensionSpec = (SurfaceTensionSpec::default()), ANY => surface_tension,
    }
}

section! {
    /// `solver = "dfsph"`: divergence-free SPH (Bender & Koschier 2015, 2017), the engine's
    /// default solver; its defaults are the engine's.
    pub struct Dfsph ["liquid.pressure"] => PressureSolver::Dfsph as PressureSolver, defaults(c = PressureSolver::default()) {
        /// The mean relative density error allowed (0.0005 = 0.05 %).
        max_density_error: f64 = (core_field!(c.clone(), PressureSolver::Dfsph, max_density_error)), above(0.0, 0.1) => max_density_error,
        /// The mean relative density change per step allowed by the divergence solve.
        max_divergence_error: f64 = (core_field!(c.clone(), PressureSolver::Dfsph, max_divergence_error)), above(0.0, 0.1) => max_divergence_error,
        /// Fewest solver iterations; at most `max_iterations`.
        min_iterations: usize = (core_field!(c.clone(), PressureSolver::Dfsph, min_iterations)), ints(1, 100_000) => min_iterations,
        /// Most solver iterations.
        max_iterations: usize = (core_field!(c.clone(), PressureSolver::Dfsph, max_iterations)), ints(1, 100_000) => max_iterations,
        /// Whether to run the divergence-free solve.
        divergence_solve: bool = (core_field!(c.clone(), PressureSolver::Dfsph, divergence_solve)), ANY => divergence_solve,
        /// Whether to warm-start the solves.
        warm_start: bool = (core_field!(c.clone(), PressureSolver::Dfsph, warm_start)), ANY => warm_start,
        /// The step's Courant number v_max dt / h up to which the constant-density solve adds a coarse-grid correction to its preconditioner (0: never).
        coarse_courant: f64 = (core_field!(c.clone(), PressureSolver::Dfsph, coarse_courant)), within(0.0, 1e3) => coarse_courant,
    }
}

section! {
    /// `solver = "wcsph"`: weakly compressible SPH with the Tait equation of state.
    pub struct Wcsph ["liquid.pressure"] => PressureSolver::Wcsph as PressureSolver {
        /// Numerical speed of sound.
        speed_of_sound: Speed = 25.0, above(0.0, 1e4) => speed_of_sound,
        /// Tait exponent.
        exponent: f64 = 7.0, within(1.0, 10.0) => exponent,
    }
}

/// `[liquid.pressure]`: a table tagged by `solver`, holding that solver's fields only.
#[derive(Clone, Debug, PartialEq)]
pub enum Pressure {
    Dfsph(Dfsph),
    Wcsph(Wcsph),
}

impl Default for Pressure {
    fn default() -> Self {
        Pressure::Dfsph(Dfsph::default())
    }
}

impl Pressure {
    pub fn solver(&self) -> SolverName {
        match self {
            Pressure::Dfsph(_) => SolverName::Dfsph,
            Pressure::Wcsph(_) => SolverName::Wcsph,
        }
    }
}

impl crate::declare::ToCore for Pressure {
    type Core = PressureSolver;
    fn to_core(&self) -> PressureSolver {
        match self {
            Pressure::Dfsph(p) => p.to_core(),
            Pressure::Wcsph(p) => p.to_core(),
        }
    }
}

impl Value for Pressure {
    fn kind(_: &str) -> String {
        "table".into()
    }
    fn read(v: &toml::Value, at: &str, _: &str, r: &mut Reader) -> Option<Self> {
        let Some(t) = v.as_table() else {
            r.fail(at, format!("{} is not a table", shown(v)));
            return None;
        };
        let solver = match t.get("solver") {
            None => SolverName::Dfsph,
            Some(s) => SolverName::read(s, &join(at, "solver"), "", r)?,
        };
        // The other solver's fields are reported as belonging to it, not as unknown.
        let mut own = t.clone();
        own.remove("solver");
        let (mine, other, other_keys): (SolverName, SolverName, &[&str]) = match solver {
            SolverName::Dfsph => (solver, SolverName::Wcsph, Wcsph::KEYS),
            SolverName::Wcsph => (solver, SolverName::Dfsph, Dfsph::KEYS),
        };
        for k in t.keys() {
            if other_keys.contains(&k.as_str()) {
                r.fail(
                    &join(at, k),
                    format!(
                        "`{k}` belongs to solver = \"{}\"; this table has solver = \"{}\", whose fields are {}",
                        other.name(),
                        mine.name(),
                        match mine {
                            SolverName::Dfsph => Dfsph::KEYS,
                            SolverName::Wcsph => Wcsph::KEYS,
                        }
                        .join(", ")
                    ),
                );
                own.remove(k);
            }
        }
        let own = toml::Value::Table(own);
        match solver {
            SolverName::Dfsph => Dfsph::read(&own, at, "", r).map(Pressure::Dfsph),
            SolverName::Wcsph => Wcsph::read(&own, at, "", r).map(Pressure::Wcsph),
        }
    }
    fn write(&self) -> Option<toml::Value> {
        let (solver, fields) = match self {
            Pressure::Dfsph(p) => (SolverName::Dfsph, p.write()),
            Pressure::Wcsph(p) => (SolverName::Wcsph, p.write()),
        };
        let mut t = toml::Table::new();
        t.insert("solver".into(), toml::Value::String(solver.name().into()));
        if let Some(toml::Value::Table(f)) = fields {
            t.extend(f);
        }
        Some(toml::Value::Table(t))
    }
    fn show(&self, _: &str) -> String {
        "see below".into()
    }
}

section! {
    pub struct ViscositySpec ["liquid.viscosity"], defaults(c = Viscosity::default()) {
        /// Viscosity model.
        model: ViscosityModel = (ViscosityModel::Laminar), ANY,
        /// Laminar: kinematic viscosity ν.
        kinematic: KinViscosity = (core_field!(c.clone(), Viscosity::Laminar, kinematic)), within(0.0, 10.0),
        /// Artificial: Monaghan's α.
        alpha: f64 = 0.05, within(0.0, 10.0),
        /// Artificial: numerical speed of sound.
        speed_of_sound: Speed = 20.0, above(0.0, 1e4),
    }
}

impl crate::declare::ToCore for ViscositySpec {
    type Core = Viscosity;
    fn to_core(&self) -> Viscosity {
        match self.model {
            ViscosityModel::None => Viscosity::None,
            ViscosityModel::Laminar => Viscosity::Laminar {
                kinematic: self.kinematic.si(),
            },
            ViscosityModel::Artificial => Viscosity::Artificial {
                alpha: self.alpha,
                speed_of_sound: self.speed_of_sound.si(),
            },
        }
    }
}

section! {
    pub struct SurfaceTensionSpec ["liquid.surface_tension"] {
        /// Surface tension model (Akinci, Akinci & Teschner 2013).
        model: SurfaceTensionModel = (SurfaceTensionModel::None), ANY,
        /// Akinci2013: the γ coefficient.
        coefficient: f64 = 0.0, within(0.0, 1e3),
    }
}

impl crate::declare::ToCore for SurfaceTensionSpec {
    type Core = SurfaceTension;
    fn to_core(&self) -> SurfaceTension {
        match self.model {
            SurfaceTensionModel::None => SurfaceTension::None,
            SurfaceTensionModel::Akinci2013 => SurfaceTension::Akinci2013 {
                coefficient: self.coefficient,
            },
        }
    }
}

section! {
    pub struct TimeStep ["time_step"] => TimeStepParams, defaults(c = TimeStepParams::default()) {
        /// Courant number: dt = cfl · 0.4 · d / v_max.
        cfl: f64 = (c.cfl), above(0.0, 1.0) => cfl,
        /// Largest time step.
        max: Time = (c.max_dt), above(0.0, 1.0) => max_dt,
        /// Smallest time step; at most `max`.
        min: Time = (c.min_dt), above(0.0, 1.0) => min_dt,
        /// From this time on, once no stream pours and no body moves, the liquid is frozen at rest (its solve skipped) and every step is `frozen_dt`: the cheap mode of a long run of a settled glass, in which the head drains, ripens and collapses. The default: never.
        freeze_after: Time = (c.freeze_after), within(0.0, 1e30) => freeze_after,
        /// The step of the frozen liquid (the bubbles sub-step within it as ever).
        frozen_dt: Time = (c.frozen_dt), above(0.0, 1.0) => frozen_dt,
        /// While frozen, the bubbles' inertia is multiplied by this (mass scaling: weights, drag and springs, so the head's statics and terminal speeds, are unchanged; it responds √scale slower, in tens of milliseconds, and costs √scale fewer contact sub-steps); 1: none.
        frozen_mass_scale: f64 = (c.frozen_mass_scale), within(1.0, 1e6) => frozen_mass_scale,
    }
}

section! {
    pub struct Domain ["domain"] {
        /// Lower corner; give both corners or neither; min < max on every axis.
        #[show = "computed"]
        min: Option<[f64; 3]> ["m"] = None, each(FAR),
        /// Upper corner.
        #[show = "computed"]
        max: Option<[f64; 3]> ["m"] = None, each(FAR),
    }
}

section! {
    pub struct FluidBlock ["fluid"] => froth_core::params::FluidBlock, defaults(c = ()) {
        /// Lower corner of the block; min < max on every axis.
        min: [f64; 3] ["m"] = required, each(FAR) => min,
        /// Upper corner of the block.
        max: [f64; 3] ["m"] = required, each(FAR) => max,
        /// Initial velocity.
        velocity: [f64; 3] ["m/s"] = ([0.0; 3]), length(1e3) => velocity,
        /// Dissolved gas of the block's liquid (gas volume at 1 atm per liquid volume).
        #[show = "`liquid.gas`"]
        gas: Option<f64> = None, within(0.0, 10.0) => gas (given_or_zero),
    }
}

/// A glass's outline: a shipped profile's name or (radius, height) points [m].
#[derive(Clone, Debug, PartialEq)]
pub enum Profile {
    Named(String),
    Points(Vec<[f64; 2]>),
}

impl Default for Profile {
    fn default() -> Self {
        Profile::Points(Vec::new())
    }
}

impl Value for Profile {
    fn kind(_: &str) -> String {
        "string or list of [radius, height], m".into()
    }
    fn read(v: &toml::Value, at: &str, _: &str, r: &mut Reader) -> Option<Self> {
        match v {
            toml::Value::String(s) => Some(Profile::Named(s.clone())),
            toml::Value::Array(_) => {
                let pts: Vec<[f64; 2]> = Value::read(v, at, "m", r)?;
                Some(Profile::Points(pts))
            }
            other => {
                r.fail(
                    at,
                    format!(
                        "{} is not a profile: a shipped profile's name ({}) or a list of [radius, height] points",
                        shown(other),
                        crate::profiles::NAMES.join(", ")
                    ),
                );
                None
            }
        }
    }
    fn check(&self, _: &Limits, _: &str) -> Result<(), String> {
        match self {
            Profile::Named(n) if crate::profiles::named(n).is_none() => Err(format!(
                "'{n}' is not a shipped profile; allowed: {}",
                crate::profiles::NAMES.join(", ")
            )),
            Profile::Points(p)
                if p.len() < 3
                    || p.len() > 100_000
                    || p.iter().any(|q| {
                        !(q[0] >= 0.0 && q[0] <= FAR && q[1].abs() <= FAR)
                    }) =>
            {
                Err(format!(
                    "{} points: a profile needs 3 to 100000 finite [radius, height] points with 0 <= radius <= 1e6 m and |height| <= 1e6 m",
                    p.len()
                ))
            }
            _ => Ok(()),
        }
    }
    fn write(&self) -> Option<toml::Value> {
        match self {
            Profile::Named(n) => Some(toml::Value::String(n.clone())),
            Profile::Points(p) => p.write(),
        }
    }
    fn show(&self, _: &str) -> String {
        "none".into()
    }
    fn allowed(_: &Limits, _: &str) -> String {
        format!(
            "{}, or 3 to 100000 points with radius ≥ 0",
            crate::profiles::NAMES
                .iter()
                .map(|n| format!("`\"{n}\"`"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

section! {
    pub struct Solid ["solid"] {
        /// Name, used in messages and by `bubbles.nucleation.solids`; names must differ.
        #[show = "`\"solid<index>\"`"]
        name: String = (String::new()), text(100),
        /// See the per-shape requirements below.
        shape: ShapeName = required, ANY,
        /// Container and box: lower corner; min < max on every axis.
        min: Option<[f64; 3]> ["m"] = None, each(FAR),
        /// Container and box: upper corner.
        max: Option<[f64; 3]> ["m"] = None, each(FAR),
        /// Container: wall thickness.
        #[show = "kernel support = `support_factor` · r (4 r by default)"]
        wall: Option<Length> = None, above(0.0, 10.0),
        /// Container: `false` adds a lid of the same thickness.
        open_top: bool = true, ANY,
        /// Glass: the outline to revolve.
        profile: Option<Profile> = None, ANY,
        /// Mesh: the triangle mesh, an `.obj` or `.stl` file relative to the scene file's directory; closed, with its triangles facing outward.
        file: Option<String> = None, text(4096),
        /// Glass and mesh: multiplies the profile points or the mesh vertices.
        scale: f64 = 1.0, above(0.0, 1e6),
        /// Pose: translation. Ignored when `motion` is given.
        position: [f64; 3] ["m"] = ([0.0; 3]), each(FAR),
        /// Pose: XYZ Euler angles. Ignored when `motion` is given.
        rotation: [f64; 3] ["deg"] = ([0.0; 3]), each(FAR),
        /// `true`: the wall applies `liquid.wall_viscosity`. `false`: free slip.
        no_slip: bool = false, ANY,
        /// Scripted motion, see [`[solid.motion]`](#solidmotion).
        motion: Option<Motion> = None, ANY,
    }
}

section! {
    pub struct Motion ["solid.motion"] => froth_core::solids::motion::Motion, defaults(c = ()) {
        /// Absolute poses over time, see [`keyframes`](#keyframes); times strictly increasing.
        keyframes: Vec<Keyframe> = required, count(1, 100_000) => keyframes,
        /// What happens after the last keyframe.
        repeat: RepeatName = (Repeat::Hold), ANY => repeat,
    }
}

/// XYZ Euler angles [deg] as the rotation R = Rx · Ry · Rz (glam's intrinsic XYZ).
pub fn euler_deg(r: &[f64; 3]) -> froth_core::DQuat {
    froth_core::DQuat::from_euler(
        glam::EulerRot::XYZ,
        r[0].to_radians(),
        r[1].to_radians(),
        r[2].to_radians(),
    )
}

section! {
    pub struct Keyframe ["solid.motion.keyframes"] => froth_core::solids::motion::Keyframe, defaults(c = ()) {
        /// Time of the keyframe.
        time: Time = required, within(0.0, 1e6) => time,
        /// Translation at that time.
        position: [f64; 3] ["m"] = ([0.0; 3]), each(FAR) => position,
        /// XYZ Euler angles at that time (same convention as `solid.rotation`).
        rotation: [f64; 3] ["deg"] = ([0.0; 3]), each(FAR) => rotation (euler_deg),
    }
}

section! {
    pub struct Emitter ["emitter"] => PourParams, defaults(c = ()) {
        /// Emitter kind.
        #[key = "type"]
        kind: EmitterKind = required, ANY,
        /// Centre of the nozzle disk.
        position: [f64; 3] ["m"] = required, each(FAR) => position,
        /// Direction of the stream (normalised by froth).
        direction: [f64; 3] = required, direction(FAR) => direction,
        /// Nozzle diameter D; at least two particle spacings (4 r).
        diameter: Length = required, above(0.0, 10.0) => diameter,
        /// Speed of the stream.
        speed: Speed = required, above(0.0, 1e3) => speed,
        /// Time the stream starts.
        start: Time = 0.0, within(0.0, 1e6) => start,
        /// Time the stream stops (the default: never). It pours while start ≤ t < stop; stop > start.
        stop: Time = 1e30, within(0.0, 1e30) => stop,
        /// Dissolved gas of the poured liquid (gas volume at 1 atm per liquid volume).
        #[show = "`liquid.gas`"]
        gas: Option<f64> = None, within(0.0, 10.0) => gas (given_or_zero),
    }
}

section! {
    pub struct Output ["output"] {
        /// Frame files. `ply` writes `liquid_NNNNN.ply`. `vtk` writes `liquid_NNNNN.vtu`, indexed by `liquid.pvd`. With `[bubbles]`, also `bubbles_NNNNN.ply` / `.vtu` (indexed by `bubbles.pvd`). The solids' meshes go beside them: `solid_NAME.ply` / `.vtu` once for a solid at rest, `solid_NAME_NNNNN.ply` / `.vtu` per frame for a moving one (indexed by `solid_NAME.pvd`). `usd` (with `ply`) also writes `stage.usdc` at the end of the run: the whole run as one USD stage, as `froth export --usd` makes it (`docs/pipelines.md`).
        formats: Vec<FormatName> = (vec![FormatName::Ply, FormatName::Vtk]), count(1, 3),
        /// A checkpoint (`checkpoints/frame_NNNNN.ckpt`, the whole state of the simulation) after every this many frames; `0`: whenever two minutes of wall time have passed since the last one. Always one after frame 0 and one at the end (or when Ctrl-C stops the run); the newest two are kept. `froth run --resume RUN_DIR` continues from the newest.
        checkpoint_every: u32 ["frames"] = 0, ints(0, 1_000_000),
    }
}

section! {
    pub struct Render ["render"] {
        /// Materials of the liquid, its bubbles and its foam. `froth render --look` overrides it.
        look: LookName = (LookName::Water), ANY,
        /// Named cameras, see [`[[render.camera]]`](#rendercamera); the first is the default. None: a side view framing the solids.
        camera: Vec<Camera> = (Vec::new()), count(0, 100),
    }
}

section! {
    /// A pinhole camera.
    pub struct Camera ["render.camera"] {
        /// The name for `--camera`; names must differ. `froth render --camera NAME` writes to `render-NAME/`; without `--camera` (the first camera) to `render/`.
        name: String = required, Limits::FileName,
        /// Where the camera is.
        position: [f64; 3] ["m"] = required, each(FAR),
        /// The point it looks at (the image centre); not `position`.
        target: [f64; 3] ["m"] = required, each(FAR),
        /// Which way is up in the image; not zero, not along the view.
        up: [f64; 3] = ([0.0, 0.0, 1.0]), each(FAR),
        /// Horizontal field of view.
        fov: f64 ["deg"] = 30.0, above(0.0, 170.0),
    }
}

section! {
    pub struct Drag ["bubbles.drag"], defaults(c = ()) {
        /// `tomiyama_contaminated`: a bubble whose surface surfactants make rigid (beer's), a rigid sphere's drag until it deforms (docs/validation.md). `cleary2008`: the paper's eqs. (4)-(6), with the fluid's density in eq. (6) and the projected area (`preset = "paper"`). `schiller_naumann`: a rigid sphere at any size.
        law: DragName = (DragName::TomiyamaContaminated), ANY,
        /// C_d of eq. (6) (`cleary2008` only).
        coefficient: f64 = 0.2, above(0.0, 100.0),
        /// Where eq. (5) gives way to eq. (6). The default makes the drag continuous; the paper prints 1, where the drag drops 24 / C_d-fold.
        #[show = "24 / `coefficient`"]
        switch_reynolds: Option<f64> = None, within(0.0, 1e9),
    }
}

impl crate::declare::ToCore for Drag {
    type Core = DragLaw;
    fn to_core(&self) -> DragLaw {
        match self.law {
            DragName::Cleary2008 => DragLaw::Cleary2008 {
                coefficient: self.coefficient,
                switch_reynolds: self.switch_reynolds.unwrap_or(24.0 / self.coefficient),
            },
            DragName::SchillerNaumann => DragLaw::SchillerNaumann,
            DragName::TomiyamaContaminated => DragLaw::TomiyamaContaminated,
        }
    }
}

section! {
    pub struct Nucleation ["bubbles.nucleation"] => NucleationParams, defaults(c = BubbleParams::default().nucleation) {
        /// Nucleation sites per area of solid surface, placed at random (seeded). Table 1's "5 per cm³" read per area.
        site_density: AreaDensity = (c.site_density), within(0.0, 1e9) => site_density,
        /// `wall_layer`: each site gathers what reaches its share of the wall (1 / `site_density`) through the wall's concentration boundary layer, the penetration flux (G - G_sat) √(D_m / (π a)) of a layer of age a; flowing liquid holds the layer at a developed boundary layer's flux, still liquid lets it age and the supply fall. `paper`: 2 π R D (G - G_sat) with eq. (8)'s `liquid.gas_diffusivity`.
        collection: CollectionName = (CollectionName::WallLayer), ANY => collection,
        /// `wall_layer`: how far along the wall the flow past it has run, the x of the flat plate's Sh = 0.332 Re_x^½ Sc^⅓ (a layer passed at speed u is renewed at the rate u / x).
        flow_length: Length = (c.flow_length), above(0.0, 100.0) => flow_length,
        /// Smallest radius of a released bubble; radii are drawn uniformly in [min_radius, max_radius].
        min_radius: Length = (c.min_radius), within(1e-6, 0.1) => min_radius,
        /// Largest radius of a released bubble; at least `min_radius`.
        max_radius: Length = (c.max_radius), within(1e-6, 0.1) => max_radius,
        /// The solids (by name) that carry sites; empty: all.
        solids: Vec<String> = (c.solids), count(0, 10_000) => solids,
    }
}

section! {
    pub struct Head ["bubbles.head"] => HeadParams, defaults(c = HeadParams::default()) {
        /// The films' liquid drains down through the head and back into the liquid (the channel-dominated foam drainage equation, per bubble); `false`: a dry bubble keeps `foam_liquid_fraction` of its gas volume in liquid (the paper).
        drainage: bool = (c.drainage), ANY => drainage,
        /// Viscous resistance δ_μ of the flow along a Plateau border: about 50 for rigid (protein-coated) walls.
        channel_resistance: f64 = (c.channel_resistance), above(0.0, 1e6) => channel_resistance,
        /// Gas diffuses through the films from smaller dry bubbles into larger ones (Ostwald ripening).
        ripening: bool = (c.ripening), ANY => ripening,
        /// Ostwald solubility of the bubbles' gas (dissolved over gas-phase concentration): CO₂ at 20 °C 0.92, N₂ 0.016.
        gas_solubility: f64 = (c.gas_solubility), within(0.0, 100.0) => gas_solubility,
        /// Thickness of the films the gas crosses.
        film_thickness: Length = (c.film_thickness), above(0.0, 1e-3) => film_thickness,
        /// `exposed`: only dry bubbles open to the air burst, as their films drain; `anywhere`: any dry bubble (the paper).
        bursting: BurstingName = (BurstingName::Exposed), ANY => bursting,
        /// `exposed`: an exposed bubble bursts at the full rate once the foam's liquid fraction around it (its own cell and the dry bubbles it touches) is below this, at none at the wet limit 0.36, linearly between.
        rupture_below: f64 = (c.rupture_below), within(0.0, 1.0) => rupture_below,
    }
}

section! {
    pub struct Dispersion ["bubbles.dispersion"] => DispersionParams, defaults(c = DispersionParams::default()) {
        /// Wet bubbles see the eddies the SPH resolution cannot carry: a random velocity from Smagorinsky's sub-grid closure at the particle spacing (eddy viscosity (C_s Δ)² |S|, |S| the liquid's strain rate at the bubble), an Ornstein-Uhlenbeck process that spreads a tracer at ν_t / Sc_t. Still liquid has none.
        enabled: bool = (c.enabled), ANY => enabled,
        /// Smagorinsky's constant C_s: 0.12 (Dalrymple & Rogers 2006, for SPH).
        smagorinsky: f64 = (c.smagorinsky), within(0.0, 1.0) => smagorinsky,
        /// Turbulent Schmidt number Sc_t: the eddy viscosity over the bubbles' eddy diffusivity.
        schmidt: f64 = (c.schmidt), above(0.0, 100.0) => schmidt,
    }
}

section! {
    pub struct Entrainment ["bubbles.entrainment"] => EntrainmentParams, defaults(c = EntrainmentParams::default()) {
        /// Pouring streams entrain air where they plunge into the liquid: each stream particle that is stopped by the liquid brings Q_a / Q_j = `coefficient` Fr^0.28 (L / d)^0.4 of its volume in air (Bin 1993; Fr = v² / (g d) at the nozzle, L the height it fell), released as bubbles where it stopped. A pour's head comes mostly from this air.
        enabled: bool = (c.enabled), ANY => enabled,
        /// Bin's coefficient k: 0.04 for circular plunging jets.
        coefficient: f64 = (c.coefficient), within(0.0, 10.0) => coefficient,
        /// A stream that meets the liquid slower than this entrains nothing (water jets: about 1 m/s).
        onset_speed: Speed = (c.onset_speed), within(0.0, 100.0) => onset_speed,
        /// Smallest radius of an entrained bubble; radii are drawn uniformly in [min_radius, max_radius].
        min_radius: Length = (c.min_radius), within(1e-6, 0.1) => min_radius,
        /// Largest radius of an entrained bubble; at least `min_radius`.
        max_radius: Length = (c.max_radius), within(1e-6, 0.1) => max_radius,
    }
}

section! {
    /// Releases bubbles at random in a box (the tank bottom of Fig. 3).
    pub struct BubbleSourceSpec ["bubbles.source"] => BubbleSource, defaults(c = ()) {
        /// Lower corner of the box; min < max on every axis, inside the domain.
        min: [f64; 3] ["m"] = required, each(FAR) => min,
        /// Upper corner of the box.
        max: [f64; 3] ["m"] = required, each(FAR) => max,
        /// Bubbles per second.
        rate: Frequency = required, within(0.0, 1e9) => rate,
        /// Smallest radius (uniform in [min_radius, max_radius]).
        min_radius: Length = required, within(1e-6, 0.1) => min_radius,
        /// Largest radius; at least `min_radius`.
        max_radius: Length = required, within(1e-6, 0.1) => max_radius,
        /// When it starts releasing.
        start: Time = 0.0, within(0.0, 1e6) => start,
        /// When it stops (the default: never); stop > start.
        stop: Time = 1e30, within(0.0, 1e30) => stop,
    }
}

section! {
    pub struct Bubbles ["bubbles"] => BubbleParams, defaults(c = BubbleParams::default()) {
        /// `false` keeps the table but simulates no bubbles.
        enabled: bool = true, ANY,
        /// Table 1 "bubble growth": wet bubbles absorb dissolved gas (`growth_law`).
        growth: bool = (c.growth), ANY => growth,
        /// `rigid_sphere`: a rising bubble's convective mass transfer, 2 π r D_m Sh (G - G_sat), with the molecular `gas_molecular_diffusivity` and a rigid sphere's Sherwood number. `paper`: 4 π r D (G - G_sat) with eq. (8)'s `liquid.gas_diffusivity`.
        growth_law: GrowthName = (GrowthName::RigidSphere), ANY => growth_law,
        /// The gas's molecular diffusivity in the liquid (`rigid_sphere` growth); CO₂ in beer or champagne at 20 °C: about 1.4e-9 m²/s. Not eq. (8)'s `liquid.gas_diffusivity`.
        gas_molecular_diffusivity: Diffusivity = (c.gas_molecular_diffusivity), above(0.0, 1e-3) => gas_molecular_diffusivity,
        /// Gas in a bubble (CO₂ at 1 atm, 20 °C).
        gas_density: Density = (c.gas_density), above(0.0, 1e4) => gas_density,
        /// The liquid's physical viscosity, seen by the drag (beer: about 1.5 mPa s). Not the SPH `liquid.viscosity`.
        liquid_viscosity: DynViscosity = (c.liquid_viscosity), above(0.0, 1e4) => liquid_viscosity,
        /// The liquid's surface tension (Tomiyama drag).
        surface_tension: Stiffness = (c.surface_tension), above(0.0, 10.0) => surface_tension,
        /// Air around bubbles out of the liquid.
        air_density: Density = (c.air_density), within(0.0, 1e4) => air_density,
        /// The air's viscosity.
        air_viscosity: DynViscosity = (c.air_viscosity), above(0.0, 1e4) => air_viscosity,
        /// [`[bubbles.drag]`](#bubblesdrag)
        drag: Drag = (Drag::default()), ANY => drag,
        /// Added-mass coefficient: the displaced fluid's share of a bubble's inertia.
        added_mass: f64 = (c.added_mass), within(0.0, 10.0) => added_mass,
        /// Table 1 "collision coefficient": restitution of a normal collision; sets the dashpot.
        restitution: f64 = (c.restitution), above(0.0, 1.0) => restitution,
        /// Spring of eq. (1) in compression (a floor, see `overlap_limit`).
        collision_stiffness: Stiffness = (c.collision_stiffness), above(0.0, 1e6) => collision_stiffness,
        /// Spring of eq. (7) in tension between bonded dry bubbles.
        cohesion_stiffness: Stiffness = (c.cohesion_stiffness), within(0.0, 1e6) => cohesion_stiffness,
        /// Contacts are stiff enough that a bubble pressed by its own buoyancy overlaps at most this fraction of its radius; 0: the stiffnesses as set.
        overlap_limit: f64 = (c.overlap_limit), within(0.0, 1.0) => overlap_limit,
        /// Spring tension at which a dry-foam bond breaks. High: rigid head; low: free-flowing foam.
        bond_strength: Force = (c.bond_strength), within(0.0, 1e3) => bond_strength,
        /// Liquid in a bubble's films per gas volume as it turns dry (then it drains, `head.drainage`): the foam's weight and inertia. Foam touching its liquid holds about 0.56 (a liquid fraction of 0.36).
        foam_liquid_fraction: f64 = (c.foam_liquid_fraction), within(0.0, 1.0) => foam_liquid_fraction,
        /// Dry bubbles bond to walls too (the head sticks to the glass).
        wall_cohesion: bool = (c.wall_cohesion), ANY => wall_cohesion,
        /// Per touching pair: probability 1 - exp(-rate dt) per step of merging.
        coalescence_rate: Frequency = (c.coalescence_rate), within(0.0, 1e6) => coalescence_rate,
        /// Per touching pair: the larger bubble splits in two.
        splitting_rate: Frequency = (c.splitting_rate), within(0.0, 1e6) => splitting_rate,
        /// No split makes daughters smaller than this.
        min_split_radius: Length = (c.min_split_radius), above(0.0, 1.0) => min_split_radius,
        /// Dry bubbles that may burst (`head.bursting`) burst with this half-life; 0: never (Table 1's 0.0).
        burst_half_life: Time = (c.burst_half_life), within(0.0, 1e9) => burst_half_life,
        /// [`[bubbles.head]`](#bubbleshead)
        head: Head = (Head::default()), ANY => head,
        /// [`[bubbles.dispersion]`](#bubblesdispersion)
        dispersion: Dispersion = (Dispersion::default()), ANY => dispersion,
        /// [`[bubbles.entrainment]`](#bubblesentrainment)
        entrainment: Entrainment = (Entrainment::default()), ANY => entrainment,
        /// A wet bubble turns dry where the liquid fraction at its centre falls below this.
        dry_below: f64 = (c.dry_below), above(0.0, 1.0) => dry_below,
        /// A dry bubble turns wet above this (hysteresis); at least `dry_below`.
        wet_above: f64 = (c.wet_above), within(0.0, 1.5) => wet_above,
        /// The drag's reaction acts on the liquid (momentum conserving).
        two_way_coupling: bool = (c.two_way_coupling), ANY => two_way_coupling,
        /// Richardson-Zaki exponent n of hindered drag in swarms, drag × (1 - α)^(1 - n); 0: off.
        hindered_exponent: f64 = (c.hindered_exponent), within(0.0, 10.0) => hindered_exponent,
        /// [`[bubbles.nucleation]`](#bubblesnucleation)
        nucleation: Nucleation = (Nucleation::default()), ANY => nucleation,
        /// [`[[bubbles.source]]`](#bubblessource)
        source: Vec<BubbleSourceSpec> = (Vec::new()), count(0, 10_000) => sources,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::declare::ToCore;

    /// Where the scene's default is the engine's, building the default gives the engine's
    /// default (the enum variants included).
    #[test]
    fn defaults_build_to_the_engines_defaults() {
        let l = Liquid::default().to_core();
        let c = LiquidParams::default();
        assert_eq!(format!("{l:?}"), format!("{c:?}"));
        assert_eq!(Pressure::default().to_core(), PressureSolver::default());
        assert_eq!(ViscositySpec::default().to_core(), Viscosity::default());
        assert_eq!(Drag::default().to_core(), BubbleParams::default().drag);
        let b = Bubbles::default().to_core();
        assert_eq!(format!("{b:?}"), format!("{:?}", BubbleParams::default()));
        let t = TimeStep::default().to_core();
        assert_eq!(format!("{t:?}"), format!("{:?}", TimeStepParams::default()));
        let w = WorldParams::default();
        let s = Simulation::default();
        assert_eq!(
            (s.gravity, s.seed, s.sort_interval),
            (w.gravity.to_array(), w.seed, w.sort_interval)
        );
    }
}
