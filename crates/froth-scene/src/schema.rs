//! The scene file schema. Every field has a unit, a default and a range; `docs/scene-format.md`
//! documents each one. Unknown fields are errors (a typo must not be silently ignored).

use crate::units::*;
use serde::{Deserialize, Serialize};

fn default_version() -> u32 {
    1
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    #[serde(default = "default_version")]
    pub version: u32,
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub simulation: Simulation,
    #[serde(default)]
    pub liquid: Liquid,
    #[serde(default)]
    pub time_step: TimeStep,
    #[serde(default)]
    pub domain: Domain,
    #[serde(default)]
    pub fluid: Vec<FluidBlock>,
    #[serde(default)]
    pub solid: Vec<Solid>,
    #[serde(default)]
    pub emitter: Vec<Emitter>,
    #[serde(default)]
    pub output: Output,
    /// Discrete bubbles and foam; absent = liquid only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bubbles: Option<Bubbles>,
    /// How `froth render` draws the run: look and cameras.
    #[serde(default)]
    pub render: Render,
    /// A shipped parameter set merged under the file ("paper": Table 1's beer values).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// Dotted overrides applied by `--preview` (same syntax as `--set`).
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub preview: toml::Table,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Simulation {
    /// Simulated time [s].
    pub end_time: Time,
    /// Output frames per second [1/s].
    pub fps: Frequency,
    /// Gravity [m/s^2], z up.
    pub gravity: [f64; 3],
    /// Seed of every random generator.
    pub seed: u64,
    /// Re-sort the liquid in Z-order every this many steps.
    pub sort_interval: usize,
}

impl Default for Simulation {
    fn default() -> Self {
        Simulation {
            end_time: Q::new(1.0),
            fps: Q::new(30.0),
            gravity: [0.0, 0.0, -9.81],
            seed: 0,
            sort_interval: 1,
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum KernelName {
    CubicSpline,
    Wendland,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Liquid {
    /// Particle radius [m]; the particle spacing is twice this.
    pub particle_radius: Length,
    /// Rest density [kg/m^3].
    pub rest_density: Density,
    pub kernel: KernelName,
    /// Kernel support over particle radius.
    pub support_factor: f64,
    /// Friction with no-slip solids, a kinematic viscosity [m^2/s].
    pub wall_viscosity: KinViscosity,
    pub pressure: Pressure,
    pub viscosity: ViscositySpec,
    pub surface_tension: SurfaceTensionSpec,
    /// Diffusivity of the dissolved gas [m^2/s] (eq. (8)); 0 = none.
    pub gas_diffusivity: Diffusivity,
    /// Dissolved gas in equilibrium with the air (gas volume per liquid volume); only the
    /// excess above it comes out of solution.
    pub gas_saturation: f64,
    /// Rate at which the free surface loses its excess gas to the air [1/s]; 0 = none.
    pub degassing_rate: Frequency,
}

impl Default for Liquid {
    fn default() -> Self {
        Liquid {
            particle_radius: Q::new(0.005),
            rest_density: Q::new(1000.0),
            kernel: KernelName::CubicSpline,
            support_factor: 4.0,
            wall_viscosity: Q::new(0.0),
            pressure: Pressure::default(),
            viscosity: ViscositySpec::default(),
            surface_tension: SurfaceTensionSpec::default(),
            gas_diffusivity: Q::new(0.0),
            gas_saturation: 0.0,
            degassing_rate: Q::new(0.0),
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SolverName {
    Dfsph,
    Wcsph,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Pressure {
    pub solver: SolverName,
    /// DFSPH: mean relative density error allowed (0.0005 = 0.05 %).
    pub max_density_error: f64,
    /// DFSPH: mean relative density change per step allowed by the divergence solve.
    pub max_divergence_error: f64,
    pub min_iterations: usize,
    pub max_iterations: usize,
    pub divergence_solve: bool,
    pub warm_start: bool,
    /// WCSPH: numerical speed of sound [m/s].
    pub speed_of_sound: Speed,
    /// WCSPH: Tait exponent.
    pub exponent: f64,
}

impl Default for Pressure {
    fn default() -> Self {
        Pressure {
            solver: SolverName::Dfsph,
            max_density_error: 5e-4,
            max_divergence_error: 1e-3,
            min_iterations: 2,
            max_iterations: 200,
            divergence_solve: true,
            warm_start: true,
            speed_of_sound: Q::new(25.0),
            exponent: 7.0,
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ViscosityModel {
    None,
    Laminar,
    Artificial,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct ViscositySpec {
    pub model: ViscosityModel,
    /// Laminar: kinematic viscosity [m^2/s].
    pub kinematic: KinViscosity,
    /// Artificial: Monaghan's alpha.
    pub alpha: f64,
    /// Artificial: numerical speed of sound [m/s].
    pub speed_of_sound: Speed,
}

impl Default for ViscositySpec {
    fn default() -> Self {
        ViscositySpec {
            model: ViscosityModel::Laminar,
            kinematic: Q::new(1e-6),
            alpha: 0.05,
            speed_of_sound: Q::new(20.0),
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceTensionModel {
    None,
    Akinci2013,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurfaceTensionSpec {
    pub model: SurfaceTensionModel,
    /// Akinci et al. 2013's gamma.
    pub coefficient: f64,
}

impl Default for SurfaceTensionSpec {
    fn default() -> Self {
        SurfaceTensionSpec {
            model: SurfaceTensionModel::None,
            coefficient: 0.0,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeStep {
    /// Courant number.
    pub cfl: f64,
    /// Largest step [s].
    pub max: Time,
    /// Smallest step [s].
    pub min: Time,
}

impl Default for TimeStep {
    fn default() -> Self {
        TimeStep {
            cfl: 0.5,
            max: Q::new(1e-3),
            min: Q::new(1e-6),
        }
    }
}

#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Domain {
    /// Particles outside [min, max] are removed [m]; default: the solids' bounds plus a margin.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max: Option<[f64; 3]>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FluidBlock {
    pub min: [f64; 3],
    pub max: [f64; 3],
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Dissolved gas: gas volume (at 1 atm) per liquid volume.
    #[serde(default)]
    pub gas: f64,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ShapeName {
    /// A tank: the inside is [min, max], walls of `wall` thickness outside.
    Container,
    /// A solid block [min, max].
    Box,
    /// A glass revolved from a profile.
    Glass,
    /// A triangle mesh from an OBJ or STL file.
    Mesh,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(untagged)]
pub enum Profile {
    Named(String),
    Points(Vec<[f64; 2]>),
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RepeatName {
    Hold,
    Loop,
    Pingpong,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    pub time: Time,
    #[serde(default)]
    pub position: [f64; 3],
    /// Rotation as XYZ Euler angles [deg].
    #[serde(default)]
    pub rotation: [f64; 3],
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    pub keyframes: Vec<Keyframe>,
    #[serde(default = "default_repeat")]
    pub repeat: RepeatName,
}

fn default_repeat() -> RepeatName {
    RepeatName::Hold
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Solid {
    #[serde(default)]
    pub name: String,
    pub shape: ShapeName,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<[f64; 3]>,
    /// Container wall thickness [m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall: Option<Length>,
    #[serde(default = "default_true")]
    pub open_top: bool,
    /// Glass: a shipped profile name ("mug", "pint") or (radius, height) points [m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<Profile>,
    /// Mesh: file path, relative to the scene file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    #[serde(default = "default_one")]
    pub scale: f64,
    #[serde(default)]
    pub position: [f64; 3],
    /// XYZ Euler angles [deg].
    #[serde(default)]
    pub rotation: [f64; 3],
    #[serde(default)]
    pub no_slip: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<Motion>,
}

fn default_true() -> bool {
    true
}
fn default_one() -> f64 {
    1.0
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum EmitterKind {
    Pour,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Emitter {
    #[serde(rename = "type")]
    pub kind: EmitterKind,
    pub position: [f64; 3],
    pub direction: [f64; 3],
    pub diameter: Length,
    pub speed: Speed,
    #[serde(default = "zero_time")]
    pub start: Time,
    #[serde(default = "inf_time")]
    pub stop: Time,
    /// Dissolved gas of the poured liquid: gas volume (at 1 atm) per liquid volume.
    #[serde(default)]
    pub gas: f64,
}

fn zero_time() -> Time {
    Q::new(0.0)
}
fn inf_time() -> Time {
    Q::new(1e30)
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FormatName {
    Ply,
    Vtk,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    pub formats: Vec<FormatName>,
    /// A checkpoint every this many frames; 0: whenever two minutes of wall time have passed
    /// since the last one (and always after frame 0 and at the end).
    pub checkpoint_every: u32,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            formats: vec![FormatName::Ply, FormatName::Vtk],
            checkpoint_every: 0,
        }
    }
}

/// Materials of the liquid and its bubbles in a render.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LookName {
    /// Clear amber beer, white head.
    Ale,
    /// Near-black opaque beer, cream head.
    Stout,
    /// Pale straw wine, fine white bubbles.
    Champagne,
    /// Clear water, white foam.
    Water,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Render {
    pub look: LookName,
    /// Named cameras; the first is the default. None: a side view framing the solids.
    pub camera: Vec<Camera>,
}

impl Default for Render {
    fn default() -> Self {
        Render {
            look: LookName::Water,
            camera: Vec::new(),
        }
    }
}

/// A pinhole camera [m]; `fov` is the horizontal field of view [deg].
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    pub name: String,
    pub position: [f64; 3],
    pub target: [f64; 3],
    #[serde(default = "default_up")]
    pub up: [f64; 3],
    #[serde(default = "default_fov")]
    pub fov: f64,
}

fn default_up() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

fn default_fov() -> f64 {
    30.0
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum DragName {
    /// Eqs. (4)-(6) of the paper.
    Cleary2008,
    SchillerNaumann,
    TomiyamaContaminated,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Drag {
    pub law: DragName,
    /// cleary2008: the constant drag coefficient C_d of eq. (6).
    pub coefficient: f64,
    /// cleary2008: Reynolds number where eq. (5) gives way to eq. (6); default 24 / C_d, where
    /// both give the same force (the paper prints 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub switch_reynolds: Option<f64>,
}

impl Default for Drag {
    fn default() -> Self {
        Drag {
            law: DragName::Cleary2008,
            coefficient: 0.2,
            switch_reynolds: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Nucleation {
    /// Sites per area of solid surface [1/m^2]; 0 = none.
    pub site_density: AreaDensity,
    /// Radius of nucleated bubbles, drawn uniformly in [min_radius, max_radius] [m].
    pub min_radius: Length,
    pub max_radius: Length,
    /// Solids (by name) that carry sites; empty = all.
    pub solids: Vec<String>,
}

impl Default for Nucleation {
    fn default() -> Self {
        let c = froth_core::params::BubbleParams::default().nucleation;
        Nucleation {
            site_density: Q::new(c.site_density),
            min_radius: Q::new(c.min_radius),
            max_radius: Q::new(c.max_radius),
            solids: c.solids,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BubbleSourceSpec {
    pub min: [f64; 3],
    pub max: [f64; 3],
    /// Bubbles per second.
    pub rate: Frequency,
    pub min_radius: Length,
    pub max_radius: Length,
    #[serde(default = "zero_time")]
    pub start: Time,
    #[serde(default = "inf_time")]
    pub stop: Time,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Bubbles {
    pub enabled: bool,
    /// Table 1 "bubble growth": bubbles absorb dissolved gas.
    pub growth: bool,
    /// Gas density in a bubble [kg/m^3].
    pub gas_density: Density,
    /// The liquid's physical viscosity, seen by the drag [Pa s].
    pub liquid_viscosity: DynViscosity,
    /// The liquid's surface tension [N/m] (Tomiyama drag).
    pub surface_tension: Stiffness,
    pub air_density: Density,
    pub air_viscosity: DynViscosity,
    pub drag: Drag,
    /// Added-mass coefficient (0.5 for a sphere).
    pub added_mass: f64,
    /// Table 1 "collision coefficient": the coefficient of restitution.
    pub restitution: f64,
    pub collision_stiffness: Stiffness,
    pub cohesion_stiffness: Stiffness,
    /// Contacts stiff enough that a bubble pressed by its own buoyancy overlaps at most this
    /// fraction of its radius; 0 = the stiffnesses as set.
    pub overlap_limit: f64,
    /// Tension at which a dry-foam bond breaks [N].
    pub bond_strength: Force,
    /// Liquid in a dry bubble's films per bubble volume (weight and inertia of the foam).
    pub foam_liquid_fraction: f64,
    pub wall_cohesion: bool,
    /// Per-contact rates [1/s].
    pub coalescence_rate: Frequency,
    pub splitting_rate: Frequency,
    pub min_split_radius: Length,
    /// Half-life of dry bubbles [s]; 0 = never burst.
    pub burst_half_life: Time,
    /// Liquid fraction below which a bubble turns dry, and above which it turns wet again.
    pub dry_below: f64,
    pub wet_above: f64,
    pub two_way_coupling: bool,
    /// Richardson-Zaki exponent of hindered drag; 0 = off.
    pub hindered_exponent: f64,
    pub nucleation: Nucleation,
    pub source: Vec<BubbleSourceSpec>,
}

impl Default for Bubbles {
    fn default() -> Self {
        let c = froth_core::params::BubbleParams::default();
        Bubbles {
            enabled: true,
            growth: c.growth,
            gas_density: Q::new(c.gas_density),
            liquid_viscosity: Q::new(c.liquid_viscosity),
            surface_tension: Q::new(c.surface_tension),
            air_density: Q::new(c.air_density),
            air_viscosity: Q::new(c.air_viscosity),
            drag: Drag::default(),
            added_mass: c.added_mass,
            restitution: c.restitution,
            collision_stiffness: Q::new(c.collision_stiffness),
            cohesion_stiffness: Q::new(c.cohesion_stiffness),
            overlap_limit: c.overlap_limit,
            bond_strength: Q::new(c.bond_strength),
            foam_liquid_fraction: c.foam_liquid_fraction,
            wall_cohesion: c.wall_cohesion,
            coalescence_rate: Q::new(c.coalescence_rate),
            splitting_rate: Q::new(c.splitting_rate),
            min_split_radius: Q::new(c.min_split_radius),
            burst_half_life: Q::new(c.burst_half_life),
            dry_below: c.dry_below,
            wet_above: c.wet_above,
            two_way_coupling: c.two_way_coupling,
            hindered_exponent: c.hindered_exponent,
            nucleation: Nucleation::default(),
            source: Vec::new(),
        }
    }
}
