//! Python bindings of the froth engine: the private module `froth._froth`.
//! The Python package `froth` (python/froth) wraps these in its API and command line.

use froth_core::columns::ColumnValues;
use froth_core::{FrothError, World as CoreWorld};
use froth_io::checkpoint;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use std::path::PathBuf;

// The exceptions are Python's own (froth.errors), one tree under FrothError, so that an
// engine error and a package error are caught alike.
pyo3::import_exception!(froth.errors, SceneError);
pyo3::import_exception!(froth.errors, SimulationError);
pyo3::import_exception!(froth.errors, CheckpointError);
pyo3::import_exception!(froth.errors, ArgumentError);

/// SceneError for a scene's problems: the message, the file and each problem as (field,
/// message, line).
fn scene_err(e: froth_scene::SceneError) -> PyErr {
    let problems: Vec<(String, String, Option<usize>)> = e
        .problems
        .iter()
        .map(|p| (p.field.clone(), p.message.clone(), p.line))
        .collect();
    SceneError::new_err((e.to_string(), e.file.clone(), problems))
}

/// The Python exception for an engine error: bad parameters and runs too large for the
/// machine are the scene's fault (SceneError), bad arguments ValueError, the rest
/// SimulationError.
fn py_err(e: FrothError) -> PyErr {
    match e {
        FrothError::InvalidParameter { .. }
        | FrothError::TooLarge { .. }
        | FrothError::Geometry { .. } => SceneError::new_err(e.to_string()),
        FrothError::InvalidArgument { .. } => ArgumentError::new_err(e.to_string()),
        FrothError::State(_) => CheckpointError::new_err(e.to_string()),
        _ => SimulationError::new_err(e.to_string()),
    }
}

/// Memory a run may use on this machine [bytes]: 90 % of its physical memory (0: unknown, no
/// limit).
fn machine_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|m| {
            m.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024 / 10 * 9)
}

/// The engine parameters of a checked scene, with this machine's memory as the limit.
fn world_params(
    scene: &froth_scene::LoadedScene,
    threads: usize,
    seed: Option<u64>,
) -> PyResult<froth_core::params::WorldParams> {
    let mut params = froth_scene::build(scene, threads, seed).map_err(scene_err)?;
    params.memory_limit = machine_memory();
    Ok(params)
}

/// A checked scene.
#[pyclass(module = "froth._froth")]
#[derive(Clone)]
struct Scene {
    inner: froth_scene::LoadedScene,
}

#[pymethods]
impl Scene {
    /// The resolved scene as TOML (defaults filled in, overrides applied, SI units).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }
    /// The scene's name (its `name` field; empty if it has none).
    #[getter]
    fn name(&self) -> String {
        self.inner.scene.name.clone()
    }
    /// The scene's one-line description.
    #[getter]
    fn description(&self) -> String {
        self.inner.scene.description.clone()
    }
    /// Simulated time at which the run ends [s].
    #[getter]
    fn end_time(&self) -> f64 {
        self.inner.scene.simulation.end_time.si()
    }
    /// Frames written per second of simulated time [1/s].
    #[getter]
    fn fps(&self) -> f64 {
        self.inner.scene.simulation.fps.si()
    }
    /// Seed of every random generator of the run (0 to 2^64-1).
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.scene.simulation.seed
    }
    /// What the run writes: "ply" and/or "vtk" (VTU) frames, and "usd" (a stage made from the
    /// PLY frames at the end).
    #[getter]
    fn formats(&self) -> Vec<String> {
        self.inner
            .scene
            .output
            .formats
            .iter()
            .map(|f| match f {
                froth_scene::schema::FormatName::Ply => "ply".to_string(),
                froth_scene::schema::FormatName::Vtk => "vtk".to_string(),
                froth_scene::schema::FormatName::Usd => "usd".to_string(),
            })
            .collect()
    }
    /// Frames between checkpoints (0: every two minutes of wall time).
    #[getter]
    fn checkpoint_every(&self) -> u32 {
        self.inner.scene.output.checkpoint_every
    }
    /// The scene file this scene was read from.
    #[getter]
    fn path(&self) -> String {
        self.inner.path.display().to_string()
    }
    /// The render look: "ale", "stout", "champagne" or "water".
    #[getter]
    fn look(&self) -> String {
        use froth_scene::schema::LookName::*;
        match self.inner.scene.render.look {
            Ale => "ale",
            Stout => "stout",
            Champagne => "champagne",
            Water => "water",
        }
        .to_string()
    }
    /// The scene's cameras as (name, position, target, up, fov [deg]); the first is the default.
    #[allow(clippy::type_complexity)]
    fn cameras(&self) -> Vec<(String, [f64; 3], [f64; 3], [f64; 3], f64)> {
        self.inner
            .scene
            .render
            .camera
            .iter()
            .map(|c| (c.name.clone(), c.position, c.target, c.up, c.fov))
            .collect()
    }
    /// What a run of the scene will hold and need, estimated before anything is allocated: a
    /// dict of `parts` (per part: what, count, bytes, the parameter that sets it), the total
    /// `bytes`, the `limit` this machine gives a run [bytes] and, when the run would not fit,
    /// `refused`: the message `froth run` would stop with.
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let params = world_params(&self.inner, 1, None)?;
        let e = froth_core::estimate::Estimate::of(&params);
        let d = pyo3::types::PyDict::new(py);
        let parts: Vec<(String, f64, f64, String)> = e
            .parts
            .iter()
            .map(|p| (p.what.to_string(), p.count, p.bytes, p.parameter.clone()))
            .collect();
        d.set_item("parts", parts)?;
        d.set_item("bytes", e.bytes())?;
        d.set_item("limit", params.memory_limit)?;
        d.set_item(
            "refused",
            e.check(params.memory_limit).err().map(|e| e.to_string()),
        )?;
        Ok(d)
    }
    /// The scene's solids as the liquid sees them (distance fields), for moving points out of
    /// them; built once, posed per call.
    fn solids(&self) -> PyResult<SolidSet> {
        let params = froth_scene::build(&self.inner, 1, None).map_err(scene_err)?;
        froth_core::solids::Solids::new(&params.solids, &params.liquid.resolution(), 0.0)
            .map(|inner| SolidSet { inner })
            .map_err(py_err)
    }
    /// Every solid's closed surface at time `time` [s], in world coordinates, as
    /// (name, shape, vertices (N, 3) [m], triangles (M, 3)); shape is "glass", "container",
    /// "box" or "mesh". `segments`: facets around a glass's axis.
    #[pyo3(signature = (time = 0.0, segments = 128))]
    #[allow(clippy::type_complexity)]
    fn solid_meshes<'py>(
        &self,
        py: Python<'py>,
        time: f64,
        segments: usize,
    ) -> PyResult<
        Vec<(
            String,
            String,
            Bound<'py, PyArray2<f64>>,
            Bound<'py, PyArray2<u32>>,
        )>,
    > {
        use froth_core::solids::{surface_mesh::surface_mesh, Shape};
        let params = froth_scene::build(&self.inner, 1, None).map_err(scene_err)?;
        let mut out = Vec::new();
        for sp in &params.solids {
            let m = surface_mesh(&sp.shape, segments);
            let (p, q) = sp.pose_at(time);
            let world: Vec<glam::DVec3> = m.vertices.iter().map(|v| p + q * *v).collect();
            let kind = match sp.shape {
                Shape::Revolved { .. } => "glass",
                Shape::Container { .. } => "container",
                Shape::Box { .. } => "box",
                Shape::Mesh { .. } => "mesh",
            };
            let tris: Vec<u32> = m.triangles.iter().flatten().copied().collect();
            let tris = numpy::ndarray::Array2::from_shape_vec((m.triangles.len(), 3), tris)
                .expect("three indices per triangle")
                .into_pyarray(py);
            out.push((sp.name.clone(), kind.to_string(), array3(py, &world), tris));
        }
        Ok(out)
    }
}

/// A scene's solids (signed distance fields), posed by time.
#[pyclass(module = "froth._froth")]
struct SolidSet {
    inner: froth_core::solids::Solids,
}

#[pymethods]
impl SolidSet {
    /// `points` (N, 3) [m] moved out of the solids posed at time `time` [s]: each point inside
    /// a solid, or closer to it than `gap` [m], goes to `gap` outside its surface along the
    /// distance field's normal.
    #[pyo3(signature = (points, time = 0.0, gap = 0.0))]
    fn push_out<'py>(
        &mut self,
        py: Python<'py>,
        points: numpy::PyReadonlyArray2<'py, f64>,
        time: f64,
        gap: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = points.as_array();
        if a.ncols() != 3 {
            return Err(ArgumentError::new_err(format!(
                "points must be (N, 3), got (N, {})",
                a.ncols()
            )));
        }
        let mut out: Vec<glam::DVec3> = a
            .rows()
            .into_iter()
            .map(|r| glam::DVec3::new(r[0], r[1], r[2]))
            .collect();
        let solids = &mut self.inner;
        solids.move_to(time);
        py.detach(|| {
            for x in &mut out {
                solids.push_out_by(x, gap);
            }
        });
        Ok(array3(py, &out))
    }
}

/// Reads and checks a scene file; raises SceneError listing every problem.
#[pyfunction]
#[pyo3(signature = (path, overrides = Vec::new(), preview = false))]
fn load_scene(path: PathBuf, overrides: Vec<(String, String)>, preview: bool) -> PyResult<Scene> {
    froth_scene::load(&path, &overrides, preview)
        .map(|inner| Scene { inner })
        .map_err(scene_err)
}

/// Checks a scene given as TOML text, read as if from the file `path` (which need not exist:
/// it names the scene in messages and places relative mesh files); raises SceneError.
#[pyfunction]
#[pyo3(signature = (text, path, overrides = Vec::new(), preview = false))]
fn load_scene_text(
    text: &str,
    path: PathBuf,
    overrides: Vec<(String, String)>,
    preview: bool,
) -> PyResult<Scene> {
    froth_scene::load_str(text, &path, &overrides, preview)
        .map(|inner| Scene { inner })
        .map_err(scene_err)
}

/// A running simulation.
#[pyclass(module = "froth._froth")]
struct World {
    inner: CoreWorld,
    /// The resolved scene the world was built from (checkpoints carry it).
    scene: String,
}

fn array3<'py>(py: Python<'py>, v: &[glam::DVec3]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = v.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    let n = v.len();
    numpy::ndarray::Array2::from_shape_vec((n, 3), flat)
        .expect("n x 3")
        .into_pyarray(py)
}

/// Column values as a numpy array: (n, 3) float64 for vectors, float64, uint64 or bool.
fn column_array<'py>(py: Python<'py>, v: ColumnValues) -> Bound<'py, PyAny> {
    match v {
        ColumnValues::F64(v) => v.into_pyarray(py).into_any(),
        ColumnValues::U64(v) => v.into_pyarray(py).into_any(),
        ColumnValues::Bool(v) => v.into_pyarray(py).into_any(),
        ColumnValues::Vec3(v) => array3(py, &v).into_any(),
    }
}

fn f64_column(v: ColumnValues) -> Vec<f64> {
    match v {
        ColumnValues::F64(v) => v,
        other => panic!("not a float column: {other:?}"),
    }
}

/// The rows of an (n, 3) float64 array as vectors; ValueError for another shape.
fn vec3_rows(a: &numpy::PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<glam::DVec3>> {
    let a = a.as_array();
    if a.ncols() != 3 {
        return Err(ArgumentError::new_err(format!(
            "{what}: an array of shape ({}, {}); give one row (x, y, z) per particle, shape (n, 3)",
            a.nrows(),
            a.ncols()
        )));
    }
    Ok(a.rows()
        .into_iter()
        .map(|r| glam::DVec3::new(r[0], r[1], r[2]))
        .collect())
}

/// OSError(errno, message) for a file froth could not write or read: the message names the
/// file, the errno tells a full disk (ENOSPC) from a size limit (EFBIG).
fn os_err(e: froth_io::IoError) -> PyErr {
    match e.source.as_ref().and_then(|s| s.raw_os_error()) {
        Some(code) => PyOSError::new_err((code, e.message)),
        None => PyOSError::new_err(e.message),
    }
}

fn checkpoint_err(e: froth_io::IoError) -> PyErr {
    CheckpointError::new_err(e.to_string())
}

#[pymethods]
impl World {
    /// Builds the world of a scene. `threads` = 0 uses all cores (more than the machine's
    /// cores are not used); `seed` overrides the scene's. A run estimated to need more memory
    /// than this machine has is refused (SceneError) before anything is allocated.
    #[new]
    #[pyo3(signature = (scene, threads = 0, seed = None))]
    fn new(py: Python<'_>, scene: &Scene, threads: usize, seed: Option<u64>) -> PyResult<Self> {
        let params = world_params(&scene.inner, threads, seed)?;
        let inner = py.detach(|| CoreWorld::new(params)).map_err(py_err)?;
        Ok(World {
            inner,
            scene: scene.inner.to_toml(),
        })
    }

    /// A world restored from the checkpoint file `path`, with the scene it holds (or `scene`,
    /// which must be the same resolved scene). Raises CheckpointError for a damaged file, or
    /// one written by another engine version or for another scene.
    #[staticmethod]
    #[pyo3(signature = (path, threads = 0, scene = None))]
    fn load(
        py: Python<'_>,
        path: PathBuf,
        threads: usize,
        scene: Option<&Scene>,
    ) -> PyResult<Self> {
        let file = path;
        let (header, state) = checkpoint::read(&file).map_err(checkpoint_err)?;
        World::restored(py, &file, &header, state, threads, scene)
    }

    /// The run in `run_dir` restored from its newest checkpoint that reads back whole:
    /// (world, that checkpoint's header as a dict with its `path`, the problems of newer
    /// damaged ones); (None, None, problems) when there is none. The checkpoint is read once.
    #[staticmethod]
    #[pyo3(signature = (run_dir, threads = 0, scene = None))]
    #[allow(clippy::type_complexity)]
    fn resume(
        py: Python<'_>,
        run_dir: PathBuf,
        threads: usize,
        scene: Option<&Scene>,
    ) -> PyResult<(Option<Self>, Option<Py<PyAny>>, Vec<String>)> {
        let (found, damaged) = py.detach(|| checkpoint::latest(&run_dir));
        let damaged: Vec<String> = damaged.into_iter().map(|e| e.to_string()).collect();
        let Some((path, header, state)) = found else {
            return Ok((None, None, damaged));
        };
        let world = World::restored(py, &path, &header, state, threads, scene)?;
        let d = header_dict(py, header)?;
        d.set_item("path", path.display().to_string())?;
        Ok((Some(world), Some(d.into_any().unbind()), damaged))
    }

    /// Saves the whole persistent state into the checkpoint file `path` (atomically).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let state = self.inner.state();
        let times = vec![self.inner.time()];
        let header = checkpoint::header(&state, &self.scene, 0, times);
        let bytes = py.detach(|| checkpoint::encode(&header, &state));
        froth_io::write_atomic(&path, &bytes).map_err(os_err)
    }

    /// Writes a checkpoint of this world after frame `frame` into the run directory
    /// `run_dir` (`checkpoints/frame_NNNNN.ckpt`), with the times of frames 0..=frame; reads
    /// it back, then keeps the newest two. Returns its path.
    fn save_checkpoint(
        &self,
        py: Python<'_>,
        run_dir: PathBuf,
        frame: u64,
        frame_times: Vec<f64>,
    ) -> PyResult<String> {
        let state = self.inner.state();
        let header = checkpoint::header(&state, &self.scene, frame, frame_times);
        py.detach(|| checkpoint::save(&run_dir, &header, &state))
            .map(|p| p.display().to_string())
            .map_err(os_err)
    }

    /// Advances one time step of at most `max_dt` seconds (a positive number; inf: no limit);
    /// returns the step taken.
    fn step(&mut self, py: Python<'_>, max_dt: f64) -> PyResult<f64> {
        let w = &mut self.inner;
        py.detach(|| w.step(max_dt)).map_err(py_err)
    }

    /// The resolved scene the world runs (TOML).
    #[getter]
    fn scene_toml(&self) -> String {
        self.scene.clone()
    }
    /// Threads the world runs on (the request, at most the machine's cores).
    #[getter]
    fn threads(&self) -> usize {
        self.inner.threads()
    }
    /// Simulated time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    /// Time steps taken so far.
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.counters().steps
    }
    /// Liquid particles now.
    #[getter]
    fn n_liquid(&self) -> usize {
        self.inner.n_liquid()
    }
    /// Liquid particles emitters have added so far.
    #[getter]
    fn emitted(&self) -> u64 {
        self.inner.counters().emitted
    }
    /// Liquid particles removed so far (left the domain).
    #[getter]
    fn removed(&self) -> u64 {
        self.inner.counters().removed
    }
    /// The last time step taken [s].
    #[getter]
    fn last_dt(&self) -> f64 {
        self.inner.counters().last_dt
    }
    /// The last step's mean density error after its pressure solve (fraction of the rest density).
    #[getter]
    fn density_error(&self) -> f64 {
        self.inner.counters().density_error
    }
    /// The largest mean density error of any step so far (fraction of the rest density).
    #[getter]
    fn worst_density_error(&self) -> f64 {
        self.inner.counters().worst_density_error
    }
    /// Steps whose density solve ended above its tolerance (at max_iterations).
    #[getter]
    fn steps_over_tolerance(&self) -> u64 {
        self.inner.counters().steps_over_tolerance
    }
    /// Pressure-solve iterations of the last step.
    #[getter]
    fn density_iterations(&self) -> usize {
        self.inner.counters().density_iterations
    }
    /// Divergence-solve iterations of the last step.
    #[getter]
    fn divergence_iterations(&self) -> usize {
        self.inner.counters().divergence_iterations
    }
    /// Mass of one liquid particle [kg].
    #[getter]
    fn particle_mass(&self) -> f64 {
        self.inner.particle_mass()
    }
    /// Radius of a liquid particle [m] (half the particle spacing).
    #[getter]
    fn particle_radius(&self) -> f64 {
        self.inner.params().liquid.particle_radius
    }
    /// The liquid's rest density [kg/m^3].
    #[getter]
    fn rest_density(&self) -> f64 {
        self.inner.params().liquid.rest_density
    }

    /// The column table of store `store` ("liquid", "bubbles" or "sites"): per column its
    /// name, kind, unit, whether it is stored or derived, its name in frame files (None: not
    /// exported) and its documentation.
    fn columns(
        &self,
        store: &str,
    ) -> PyResult<Vec<std::collections::BTreeMap<&'static str, Option<String>>>> {
        let table = froth_core::output::table(store).ok_or_else(|| {
            ArgumentError::new_err(format!(
                "store = {store}: one of {}",
                froth_core::output::STORES.join(", ")
            ))
        })?;
        Ok(table
            .iter()
            .map(|c| {
                [
                    ("name", Some(c.name.to_string())),
                    ("kind", Some(c.kind.name().to_string())),
                    ("unit", Some(c.unit.to_string())),
                    ("stored", Some(c.stored.to_string())),
                    ("export", c.export.map(str::to_string)),
                    ("doc", Some(c.doc.trim().to_string())),
                ]
                .into_iter()
                .collect()
            })
            .collect())
    }

    /// Column `name` of store `store` as a numpy array (SI units: `columns(store)` gives
    /// them): (n, 3) float64 for vectors, float64, uint64 or bool otherwise.
    fn column<'py>(
        &mut self,
        py: Python<'py>,
        store: &str,
        name: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let v = self.inner.column(store, name).map_err(py_err)?;
        Ok(column_array(py, v))
    }

    /// Positions [m], shape (n, 3).
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array3(py, &self.inner.liquid().x)
    }
    /// Velocities [m/s], shape (n, 3).
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array3(py, &self.inner.liquid().v)
    }
    /// Dissolved gas of each particle (gas volume per liquid volume).
    fn gas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.liquid().gas.clone().into_pyarray(py)
    }
    /// Gas dissolved in the liquid [m^3 at 1 atm].
    #[getter]
    fn gas_dissolved(&self) -> f64 {
        self.inner.gas_dissolved()
    }
    /// Gas brought in by emitters so far [m^3 at 1 atm].
    #[getter]
    fn gas_emitted(&self) -> f64 {
        self.inner.counters().gas_emitted
    }
    /// Gas carried out of the domain by removed particles [m^3 at 1 atm].
    #[getter]
    fn gas_removed(&self) -> f64 {
        self.inner.counters().gas_removed
    }
    /// Stable particle ids.
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        self.inner.liquid().id.clone().into_pyarray(py)
    }
    /// Densities [kg/m^3] at the current positions.
    fn densities<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(f64_column(self.inner.column("liquid", "density").map_err(py_err)?).into_pyarray(py))
    }
    /// Pressures [Pa].
    fn pressures<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(f64_column(self.inner.column("liquid", "pressure").map_err(py_err)?).into_pyarray(py))
    }
    /// Whether the scene simulates bubbles.
    #[getter]
    fn has_bubbles(&self) -> bool {
        self.inner.params().bubbles.is_some()
    }
    /// Bubbles now (wet and dry).
    #[getter]
    fn n_bubbles(&self) -> usize {
        self.inner.bubbles().len()
    }
    /// Bubble centres [m], shape (n, 3).
    fn bubble_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array3(py, &self.inner.bubbles().x)
    }
    /// Bubble velocities [m/s], shape (n, 3).
    fn bubble_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array3(py, &self.inner.bubbles().v)
    }
    /// Bubble radii [m].
    fn bubble_radii<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(f64_column(self.inner.column("bubbles", "radius").map_err(py_err)?).into_pyarray(py))
    }
    /// Bubble gas volumes [m^3 at 1 atm].
    fn bubble_gas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.bubbles().gas.clone().into_pyarray(py)
    }
    /// Film liquid each bubble holds [m^3] (dry foam; 0 in the liquid).
    fn bubble_films<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.bubbles().film.clone().into_pyarray(py)
    }
    /// Stable bubble ids (uint64).
    fn bubble_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        self.inner.bubbles().id.clone().into_pyarray(py)
    }
    /// True for bubbles in dry foam.
    fn bubble_dry(&self) -> Vec<bool> {
        self.inner.bubbles().dry.clone()
    }
    /// Sets the liquid's velocities [m/s] from an (n_liquid, 3) array in the order of
    /// `velocities()`, from the next step on; each must be finite and within the guard's speed
    /// limit (ValueError names the first that is not).
    fn set_velocities(&mut self, v: numpy::PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let v = vec3_rows(&v, "velocities")?;
        self.inner.set_liquid_velocities(&v).map_err(py_err)
    }
    /// Sets the bubbles' velocities [m/s] from an (n_bubbles, 3) array in the order of
    /// `bubble_velocities()`, from the next step on, with the liquid's checks.
    fn set_bubble_velocities(&mut self, v: numpy::PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let v = vec3_rows(&v, "bubble velocities")?;
        self.inner.set_bubble_velocities(&v).map_err(py_err)
    }
    /// Sets the liquid's dissolved gas (gas volume at 1 atm per liquid volume) from an
    /// (n_liquid,) array in the order of `gas()`, from the next step on; each must be finite
    /// and at least 0. The change counts as gas brought in from outside (`gas_emitted`).
    fn set_gas(&mut self, gas: numpy::PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        let g = gas
            .as_slice()
            .map_err(|_| ArgumentError::new_err("gas: give a contiguous float64 array"))?;
        self.inner.set_liquid_gas(g).map_err(py_err)
    }
    /// Nucleation sites' positions [m], shape (n_sites, 3), on their solids as posed now.
    fn site_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let w = &self.inner;
        let solids = &w.params().solids;
        let sites = w.sites();
        let x: Vec<glam::DVec3> = (0..sites.len())
            .map(|i| {
                let (p, q) = solids[sites.body[i] as usize].pose_at(w.time());
                p + q * sites.local_x[i]
            })
            .collect();
        array3(py, &x)
    }
    /// Each solid's pose now: (name, position [m], rotation as a unit quaternion (x, y, z, w)),
    /// the body frame in which `Scene.solid_meshes` poses its surface.
    fn solid_poses(&self) -> Vec<(String, [f64; 3], [f64; 4])> {
        let t = self.inner.time();
        self.inner
            .params()
            .solids
            .iter()
            .map(|s| {
                let (p, q) = s.pose_at(t);
                (s.name.clone(), p.to_array(), q.to_array())
            })
            .collect()
    }
    /// Bubble ages [s].
    fn bubble_ages<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.bubbles().age.clone().into_pyarray(py)
    }
    /// Adds a bubble of radius `radius` [m] at `position` [m] inside the domain (for tests and
    /// scripted scenes), moving at `velocity` [m/s] (None: at rest), wet or `dry`; returns its
    /// id.
    #[pyo3(signature = (position, radius, velocity = None, dry = false))]
    fn add_bubble(
        &mut self,
        position: [f64; 3],
        radius: f64,
        velocity: Option<[f64; 3]>,
        dry: bool,
    ) -> PyResult<u64> {
        self.inner
            .add_bubble(
                glam::DVec3::from_array(position),
                glam::DVec3::from_array(velocity.unwrap_or([0.0; 3])),
                radius,
                dry,
            )
            .map_err(py_err)
    }
    /// Nucleation sites on the solids.
    #[getter]
    fn n_sites(&self) -> usize {
        self.inner.sites().len()
    }
    /// Gas in bubbles [m^3 at 1 atm].
    #[getter]
    fn gas_in_bubbles(&self) -> f64 {
        self.inner.gas_in_bubbles()
    }
    /// Gas collected at nucleation sites, not yet released as bubbles [m^3 at 1 atm].
    #[getter]
    fn gas_at_sites(&self) -> f64 {
        self.inner.gas_at_sites()
    }
    /// Gas released to the air so far by bursting and escaping bubbles [m^3 at 1 atm].
    #[getter]
    fn gas_released(&self) -> f64 {
        self.inner.counters().gas_released
    }
    /// All gas accounted for: dissolved, in bubbles, at sites, released and removed [m^3 at
    /// 1 atm]; it equals `gas_initial + gas_emitted` (conservation, to rounding).
    #[getter]
    fn gas_total(&self) -> f64 {
        self.inner.gas_total()
    }
    /// The head's film liquid [m^3]: taken as bubbles turned dry (`to_foam`), given back to
    /// the liquid (`drained`: drained, burst, turned wet, carried out), held now (`held`, the
    /// bubbles' `film` summed; `to_foam - drained` to rounding).
    fn foam_liquid(&self) -> std::collections::BTreeMap<&'static str, f64> {
        let c = self.inner.counters();
        [
            ("to_foam", c.liquid_to_foam),
            ("drained", c.liquid_drained),
            ("held", self.inner.bubbles().film.iter().sum()),
        ]
        .into_iter()
        .collect()
    }
    /// Gas the scene started with, dissolved and in bubbles [m^3 at 1 atm].
    #[getter]
    fn gas_initial(&self) -> f64 {
        self.inner.counters().gas_initial
    }
    /// Counts of bubble events so far: nucleated (sites), sourced, entrained (air the pours
    /// folded in), burst, coalesced, split,
    /// escaped, ripened (dry bubbles taken up by a larger neighbour).
    fn bubble_counts(&self) -> std::collections::BTreeMap<&'static str, u64> {
        let c = self.inner.counters();
        [
            ("nucleated", c.nucleated),
            ("sourced", c.sourced),
            ("entrained", c.entrained),
            ("burst", c.burst),
            ("coalesced", c.coalesced),
            ("split", c.split),
            ("escaped", c.bubbles_escaped),
            ("ripened", c.ripened),
        ]
        .into_iter()
        .collect()
    }
    /// Bubble sub-steps of the last step.
    #[getter]
    fn bubble_substeps(&self) -> usize {
        self.inner.counters().bubble_substeps
    }
    /// The bubble law of this scene for a bubble of `radius` [m] at `immersion` (1: in the
    /// liquid, 0: in the air): its inertia [kg] and buoyancy less weight [N, upward], and for
    /// a pair of two such bubbles the collision stiffness [N/m], damping [kg/s] and contact
    /// time [s] (what the DEM peer of `froth bench --bubbles` is given).
    fn bubble_law(
        &self,
        radius: f64,
        immersion: f64,
    ) -> PyResult<std::collections::BTreeMap<&'static str, f64>> {
        use froth_core::bubbles::{collision, motion::Model, volume_of};
        let p = self.inner.params();
        let bp = p
            .bubbles
            .as_ref()
            .ok_or_else(|| ArgumentError::new_err("bubble_law: this scene has no [bubbles]"))?;
        if !(radius > 0.0 && radius.is_finite()) || !(0.0..=1.0).contains(&immersion) {
            return Err(ArgumentError::new_err(format!(
                "bubble_law: radius {radius} m and immersion {immersion}; allowed a radius > 0 and an immersion in [0, 1]"
            )));
        }
        let model = Model::new(bp, p.gravity, p.liquid.rest_density);
        let v = volume_of(radius);
        // Out of the liquid it carries the films of foam as it forms (`foam_liquid_fraction`).
        let carried = bp.foam_liquid_fraction;
        let m = model.inertia(v, immersion, carried);
        let pair = collision::pair_mass(m, m);
        let [k, _, c, _] = model.springs(radius, pair);
        let up = -p.gravity.normalize_or_zero();
        Ok([
            ("inertia", m),
            ("buoyancy", model.buoyancy(v, immersion, carried).dot(up)),
            ("stiffness", k),
            ("damping", c),
            ("contact_time", model.contact_time(m, radius)),
        ]
        .into_iter()
        .collect())
    }
    /// The rates of this scene's bubble laws for a bubble of `radius` [m] moving at `slip`
    /// [m/s] through the liquid: the drag per slip speed beta = |F_d| / |u| [kg/s] (in the
    /// liquid and in the air) and the gas it absorbs per unit time per unit excess
    /// concentration [m^3/s] (`bubbles.growth_law`), as the engine uses them.
    fn bubble_rates(
        &self,
        radius: f64,
        slip: f64,
    ) -> PyResult<std::collections::BTreeMap<&'static str, f64>> {
        use froth_core::bubbles::{growth, motion::Model};
        let p = self.inner.params();
        let bp = p
            .bubbles
            .as_ref()
            .ok_or_else(|| ArgumentError::new_err("bubble_rates: this scene has no [bubbles]"))?;
        if !(radius > 0.0 && radius.is_finite() && slip >= 0.0 && slip.is_finite()) {
            return Err(ArgumentError::new_err(format!(
                "bubble_rates: radius {radius} m and slip {slip} m/s; allowed a radius > 0 and a slip >= 0"
            )));
        }
        let model = Model::new(bp, p.gravity, p.liquid.rest_density);
        let (liquid, air) = model.betas(radius, slip, slip);
        let growth = growth::rate_per_excess(
            bp.growth_law,
            &model.liquid(),
            radius,
            slip,
            p.liquid.gas_diffusivity,
            bp.gas_molecular_diffusivity,
        );
        Ok([("drag", liquid), ("drag_air", air), ("growth", growth)]
            .into_iter()
            .collect())
    }
    /// Bubble sub-steps summed over bubbles and steps since the start.
    #[getter]
    fn bubble_substeps_total(&self) -> u64 {
        self.inner.counters().bubble_substeps_total
    }
    /// The same for bubbles in contact (with partners or a wall near): the DEM part.
    #[getter]
    fn contact_substeps_total(&self) -> u64 {
        self.inner.counters().contact_substeps_total
    }
    /// Wall-clock seconds so far per stage of the step (`stage.NAME`, in the order of
    /// docs/design/step.md) and per profile group: liquid, gas_transfer, bubble_pairs,
    /// bubble_motion, bubble_events; and the number of bubble grid builds.
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        use froth_core::counters::Stage;
        let c = self.inner.counters();
        let t = &c.timings;
        let mut out: Vec<(String, f64)> = [
            "liquid",
            "gas_transfer",
            "bubble_pairs",
            "bubble_motion",
            "bubble_events",
        ]
        .iter()
        .map(|g| (g.to_string(), t.group(g)))
        .collect();
        out.push(("bubble_grid_builds".into(), c.bubble_grid_builds as f64));
        out.extend(
            Stage::ALL
                .iter()
                .map(|s| (format!("stage.{}", s.name()), t.of(*s))),
        );
        let d = pyo3::types::PyDict::new(py);
        for (k, v) in out {
            d.set_item(k, v)?;
        }
        Ok(d)
    }
    /// wet, dry, head_top, head_bottom, mean_diameter, max_diameter (NaN when undefined).
    fn foam_summary(&self) -> std::collections::BTreeMap<&'static str, f64> {
        let f = self.inner.foam_summary();
        [
            ("wet", f.wet as f64),
            ("dry", f.dry as f64),
            ("head_top", f.head_top),
            ("head_bottom", f.head_bottom),
            ("mean_diameter", f.mean_diameter),
            ("max_diameter", f.max_diameter),
        ]
        .into_iter()
        .collect()
    }

    /// Signed distance [m] from the nearest solid surface at each given point (n, 3).
    fn solid_distance(&self, points: Vec<[f64; 3]>) -> Vec<f64> {
        points
            .iter()
            .map(|p| self.inner.solids().distance(glam::DVec3::from_array(*p)))
            .collect()
    }

    /// Writes frame `index` into `directory` in the given formats ("ply", "vtk"), each file
    /// atomically; returns the paths written.
    fn write_frame(
        &mut self,
        py: Python<'_>,
        directory: PathBuf,
        index: usize,
        formats: Vec<String>,
    ) -> PyResult<Vec<String>> {
        let fmts = formats
            .iter()
            .map(|f| {
                froth_io::frames::Format::parse(f).ok_or_else(|| {
                    ArgumentError::new_err(format!("unknown frame format '{f}'; allowed: ply, vtk"))
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        let w = &mut self.inner;
        let dir = directory;
        py.detach(|| froth_io::frames::write_frame(w, &dir, index, &fmts))
            .map(|v| v.into_iter().map(|p| p.display().to_string()).collect())
            .map_err(os_err)
    }
}

impl World {
    /// A world from a checkpoint's `state`, with the scene it holds (or `scene`, which must be
    /// the same resolved scene).
    fn restored(
        py: Python<'_>,
        file: &std::path::Path,
        header: &checkpoint::Header,
        state: froth_core::State<'static>,
        threads: usize,
        scene: Option<&Scene>,
    ) -> PyResult<Self> {
        let path = file.display();
        let loaded = match scene {
            Some(s) => s.inner.clone(),
            None => froth_scene::load_str(&header.scene, file, &[], false).map_err(|e| {
                CheckpointError::new_err(format!("{path}: the scene it holds: {e}"))
            })?,
        };
        let text = loaded.to_toml();
        checkpoint::compatible(header, &text)
            .map_err(|m| CheckpointError::new_err(format!("{path}: {m}")))?;
        let params = world_params(&loaded, threads, None)?;
        let inner = py
            .detach(|| CoreWorld::restore(params, state))
            .map_err(|e| CheckpointError::new_err(format!("{path}: {e}")))?;
        Ok(World { inner, scene: text })
    }
}

/// The header of the checkpoint file `path` (frame, frame_times, time, steps, n_liquid,
/// n_bubbles, engine, scene), its checksum and state checked; raises CheckpointError naming
/// what is wrong.
#[pyfunction]
fn checkpoint_header(py: Python<'_>, path: PathBuf) -> PyResult<Py<PyAny>> {
    let (h, _) = py
        .detach(|| checkpoint::read(&path))
        .map_err(checkpoint_err)?;
    Ok(header_dict(py, h)?.into_any().unbind())
}

/// A checkpoint's header as a dict.
fn header_dict(py: Python<'_>, h: checkpoint::Header) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    let d = pyo3::types::PyDict::new(py);
    d.set_item("frame", h.frame)?;
    d.set_item("frame_times", h.frame_times)?;
    d.set_item("time", h.time)?;
    d.set_item("steps", h.steps)?;
    d.set_item("n_liquid", h.n_liquid)?;
    d.set_item("n_bubbles", h.n_bubbles)?;
    d.set_item("engine", h.engine)?;
    d.set_item("scene", h.scene)?;
    Ok(d)
}

/// The engine's identity as checkpoints record it.
#[pyfunction]
fn engine_id() -> String {
    checkpoint::engine_id()
}

/// Writes a ParaView .pvd collection of (time, file) entries atomically.
#[pyfunction]
fn write_pvd(path: PathBuf, entries: Vec<(f64, String)>) -> PyResult<()> {
    froth_io::write_atomic(&path, &froth_io::pvd_bytes(&entries)).map_err(os_err)
}

/// Writes bytes to a file atomically (temporary file, then rename).
#[pyfunction]
fn write_atomic(path: PathBuf, data: &[u8]) -> PyResult<()> {
    froth_io::write_atomic(&path, data).map_err(os_err)
}

#[pymodule]
fn _froth(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("CheckpointError", m.py().get_type::<CheckpointError>())?;
    m.add("ArgumentError", m.py().get_type::<ArgumentError>())?;
    m.add_class::<Scene>()?;
    m.add_class::<SolidSet>()?;
    m.add_class::<World>()?;
    m.add_function(wrap_pyfunction!(load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(load_scene_text, m)?)?;
    m.add_function(wrap_pyfunction!(write_pvd, m)?)?;
    m.add_function(wrap_pyfunction!(write_atomic, m)?)?;
    m.add_function(wrap_pyfunction!(engine_id, m)?)?;
    m.add_function(wrap_pyfunction!(checkpoint_header, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
