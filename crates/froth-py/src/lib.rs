//! Python bindings of the froth engine: the private module `froth._froth`.
//! The Python package `froth` (python/froth) wraps these in its API and command line.

use froth_core::World as CoreWorld;
use froth_io::Column;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;

create_exception!(
    _froth,
    SceneError,
    PyValueError,
    "A scene file has problems; the message lists each one."
);
create_exception!(
    _froth,
    SimulationError,
    PyRuntimeError,
    "The simulation cannot go on (it diverged or was set up wrongly)."
);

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
    #[getter]
    fn name(&self) -> String {
        self.inner.scene.name.clone()
    }
    #[getter]
    fn description(&self) -> String {
        self.inner.scene.description.clone()
    }
    #[getter]
    fn end_time(&self) -> f64 {
        self.inner.scene.simulation.end_time.si()
    }
    #[getter]
    fn fps(&self) -> f64 {
        self.inner.scene.simulation.fps.si()
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.scene.simulation.seed
    }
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
            })
            .collect()
    }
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
    /// The scene's solids as the liquid sees them (distance fields), for moving points out of
    /// them; built once, posed per call.
    fn solids(&self) -> PyResult<SolidSet> {
        let params = froth_scene::build(&self.inner, 1, None)
            .map_err(|e| SceneError::new_err(e.to_string()))?;
        froth_core::solids::Solids::for_liquid(&params.solids, &params.liquid, 0.0)
            .map(|inner| SolidSet { inner })
            .map_err(SceneError::new_err)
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
        let params = froth_scene::build(&self.inner, 1, None)
            .map_err(|e| SceneError::new_err(e.to_string()))?;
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
            return Err(PyValueError::new_err(format!(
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
fn load_scene(path: &str, overrides: Vec<(String, String)>, preview: bool) -> PyResult<Scene> {
    froth_scene::load(&PathBuf::from(path), &overrides, preview)
        .map(|inner| Scene { inner })
        .map_err(|e| SceneError::new_err(e.to_string()))
}

/// A running simulation.
#[pyclass(module = "froth._froth", unsendable)]
struct World {
    inner: CoreWorld,
}

fn v3(v: &[glam::DVec3]) -> Vec<[f64; 3]> {
    v.iter().map(|p| [p.x, p.y, p.z]).collect()
}

fn array3<'py>(py: Python<'py>, v: &[glam::DVec3]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = v.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    let n = v.len();
    numpy::ndarray::Array2::from_shape_vec((n, 3), flat)
        .expect("n x 3")
        .into_pyarray(py)
}

#[pymethods]
impl World {
    /// Builds the world of a scene. `threads` = 0 uses all cores; `seed` overrides the scene's.
    #[new]
    #[pyo3(signature = (scene, threads = 0, seed = None))]
    fn new(py: Python<'_>, scene: &Scene, threads: usize, seed: Option<u64>) -> PyResult<Self> {
        let params = froth_scene::build(&scene.inner, threads, seed)
            .map_err(|e| SceneError::new_err(e.to_string()))?;
        let inner = py
            .detach(|| CoreWorld::new(params))
            .map_err(|e| SimulationError::new_err(e.to_string()))?;
        Ok(World { inner })
    }

    /// Advances one time step of at most `max_dt` seconds; returns the step taken.
    fn step(&mut self, py: Python<'_>, max_dt: f64) -> PyResult<f64> {
        let w = &mut self.inner;
        py.detach(|| w.step(max_dt))
            .map_err(|e| SimulationError::new_err(e.to_string()))
    }

    #[getter]
    fn time(&self) -> f64 {
        self.inner.time
    }
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.counters.steps
    }
    #[getter]
    fn n_liquid(&self) -> usize {
        self.inner.n_liquid()
    }
    #[getter]
    fn emitted(&self) -> u64 {
        self.inner.counters.emitted
    }
    #[getter]
    fn removed(&self) -> u64 {
        self.inner.counters.removed
    }
    #[getter]
    fn last_dt(&self) -> f64 {
        self.inner.counters.last_dt
    }
    #[getter]
    fn density_error(&self) -> f64 {
        self.inner.counters.density_error
    }
    #[getter]
    fn worst_density_error(&self) -> f64 {
        self.inner.counters.worst_density_error
    }
    /// Steps whose density solve ended above its tolerance (at max_iterations).
    #[getter]
    fn steps_over_tolerance(&self) -> u64 {
        self.inner.counters.steps_over_tolerance
    }
    #[getter]
    fn density_iterations(&self) -> usize {
        self.inner.counters.density_iterations
    }
    #[getter]
    fn divergence_iterations(&self) -> usize {
        self.inner.counters.divergence_iterations
    }
    /// Mass of one liquid particle [kg].
    #[getter]
    fn particle_mass(&self) -> f64 {
        self.inner.particle_mass()
    }
    #[getter]
    fn particle_radius(&self) -> f64 {
        self.inner.params.liquid.particle_radius
    }
    #[getter]
    fn rest_density(&self) -> f64 {
        self.inner.params.liquid.rest_density
    }

    /// Positions [m], shape (n, 3).
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array3(py, &self.inner.liquid.x)
    }
    /// Velocities [m/s], shape (n, 3).
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array3(py, &self.inner.liquid.v)
    }
    /// Dissolved gas of each particle (gas volume per liquid volume).
    fn gas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.liquid.gas.clone().into_pyarray(py)
    }
    /// Gas dissolved in the liquid [m^3 at 1 atm].
    #[getter]
    fn gas_dissolved(&self) -> f64 {
        self.inner.gas_dissolved()
    }
    /// Gas brought in by emitters so far [m^3 at 1 atm].
    #[getter]
    fn gas_emitted(&self) -> f64 {
        self.inner.counters.gas_emitted
    }
    /// Gas carried out of the domain by removed particles [m^3 at 1 atm].
    #[getter]
    fn gas_removed(&self) -> f64 {
        self.inner.counters.gas_removed
    }
    /// Stable particle ids.
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        self.inner.liquid.id.clone().into_pyarray(py)
    }
    /// Densities [kg/m^3] at the current positions.
    fn densities<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.densities().into_pyarray(py)
    }
    /// Pressures [Pa].
    fn pressures<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.pressures().into_pyarray(py)
    }
    /// Whether the scene simulates bubbles.
    #[getter]
    fn has_bubbles(&self) -> bool {
        self.inner.params.bubbles.is_some()
    }
    #[getter]
    fn n_bubbles(&self) -> usize {
        self.inner.bubbles.len()
    }
    /// Bubble centres [m], shape (n, 3).
    fn bubble_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array3(py, &self.inner.bubbles.x)
    }
    /// Bubble velocities [m/s], shape (n, 3).
    fn bubble_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array3(py, &self.inner.bubbles.v)
    }
    /// Bubble radii [m].
    fn bubble_radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner
            .bubbles
            .gas
            .iter()
            .map(|&g| froth_core::bubbles::radius_of(g))
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }
    /// Bubble gas volumes [m^3 at 1 atm].
    fn bubble_gas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.bubbles.gas.clone().into_pyarray(py)
    }
    fn bubble_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        self.inner.bubbles.id.clone().into_pyarray(py)
    }
    /// True for bubbles in dry foam.
    fn bubble_dry(&self) -> Vec<bool> {
        self.inner.bubbles.dry.clone()
    }
    /// Bubble ages [s].
    fn bubble_ages<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.bubbles.age.clone().into_pyarray(py)
    }
    /// Adds a bubble of radius `radius` [m] at `position` (for tests and scripted scenes).
    #[pyo3(signature = (position, radius, velocity = [0.0, 0.0, 0.0], dry = false))]
    fn add_bubble(
        &mut self,
        position: [f64; 3],
        radius: f64,
        velocity: [f64; 3],
        dry: bool,
    ) -> PyResult<u64> {
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "radius must be a positive number of metres, got {radius}"
            )));
        }
        Ok(self.inner.add_bubble(
            glam::DVec3::from_array(position),
            glam::DVec3::from_array(velocity),
            radius,
            dry,
        ))
    }
    #[getter]
    fn n_sites(&self) -> usize {
        self.inner.sites.len()
    }
    /// Gas in bubbles, at nucleation sites, released to the air, and all gas accounted for
    /// [m^3 at 1 atm]; `gas_total` equals `gas_initial + gas_emitted`.
    #[getter]
    fn gas_in_bubbles(&self) -> f64 {
        self.inner.gas_in_bubbles()
    }
    #[getter]
    fn gas_at_sites(&self) -> f64 {
        self.inner.gas_at_sites()
    }
    #[getter]
    fn gas_released(&self) -> f64 {
        self.inner.counters.gas_released
    }
    #[getter]
    fn gas_total(&self) -> f64 {
        self.inner.gas_total()
    }
    #[getter]
    fn gas_initial(&self) -> f64 {
        self.inner.counters.gas_initial
    }
    /// Counts of bubble events so far: nucleated (sites), sourced, burst, coalesced, split,
    /// escaped.
    fn bubble_counts(&self) -> std::collections::BTreeMap<&'static str, u64> {
        let c = &self.inner.counters;
        [
            ("nucleated", c.nucleated),
            ("sourced", c.sourced),
            ("burst", c.burst),
            ("coalesced", c.coalesced),
            ("split", c.split),
            ("escaped", c.bubbles_escaped),
        ]
        .into_iter()
        .collect()
    }
    /// Bubble sub-steps of the last step.
    #[getter]
    fn bubble_substeps(&self) -> usize {
        self.inner.counters.bubble_substeps
    }
    /// Wall-clock seconds per stage so far: liquid, gas_transfer, bubble_pairs,
    /// bubble_motion, bubble_events.
    fn timings(&self) -> std::collections::BTreeMap<&'static str, f64> {
        let t = &self.inner.counters.timings;
        [
            ("liquid", t.liquid),
            ("gas_transfer", t.gas_transfer),
            ("bubble_pairs", t.bubble_pairs),
            ("bubble_motion", t.bubble_motion),
            ("bubble_events", t.bubble_events),
            (
                "bubble_grid_builds",
                self.inner.counters.bubble_grid_builds as f64,
            ),
        ]
        .into_iter()
        .collect()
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
            .map(|p| self.inner.solids.distance(glam::DVec3::from_array(*p)))
            .collect()
    }

    /// Writes liquid frame `index` into `directory` in the given formats ("ply", "vtk"), each
    /// file atomically; returns the paths written.
    fn write_frame(
        &mut self,
        py: Python<'_>,
        directory: &str,
        index: usize,
        formats: Vec<String>,
    ) -> PyResult<Vec<String>> {
        let rho = self.inner.densities();
        let p = self.inner.pressures();
        let w = &self.inner;
        let dir = PathBuf::from(directory);
        py.detach(|| -> Result<Vec<String>, String> {
            let x = v3(&w.liquid.x);
            let v = v3(&w.liquid.v);
            let cols = [
                Column::U64("id", &w.liquid.id),
                Column::Vec3("velocity", &v),
                Column::F64("density", &rho),
                Column::F64("pressure", &p),
                Column::F64("gas", &w.liquid.gas),
            ];
            let mut written = Vec::new();
            let b = &w.bubbles;
            let bx = v3(&b.x);
            let bv = v3(&b.v);
            let br: Vec<f64> = b
                .gas
                .iter()
                .map(|&g| froth_core::bubbles::radius_of(g))
                .collect();
            let bd: Vec<u64> = b.dry.iter().map(|&d| d as u64).collect();
            let bcols = [
                Column::U64("id", &b.id),
                Column::F64("radius", &br),
                Column::Vec3("velocity", &bv),
                Column::U64("dry", &bd),
                Column::F64("age", &b.age),
                Column::F64("gas", &b.gas),
            ];
            let with_bubbles = w.params.bubbles.is_some();
            for f in &formats {
                if with_bubbles {
                    let (name, bytes) = match f.as_str() {
                        "ply" => (
                            format!("bubbles_{index:05}.ply"),
                            froth_io::ply_bytes(&bx, &bcols),
                        ),
                        "vtk" => (
                            format!("bubbles_{index:05}.vtu"),
                            froth_io::vtu_bytes(&bx, &bcols)?,
                        ),
                        other => {
                            return Err(format!(
                                "unknown frame format '{other}'; allowed: ply, vtk"
                            ))
                        }
                    };
                    let path = dir.join(name);
                    froth_io::write_atomic(&path, &bytes)
                        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
                    written.push(path.display().to_string());
                }
                let (name, bytes) = match f.as_str() {
                    "ply" => (
                        format!("liquid_{index:05}.ply"),
                        froth_io::ply_bytes(&x, &cols),
                    ),
                    "vtk" => (
                        format!("liquid_{index:05}.vtu"),
                        froth_io::vtu_bytes(&x, &cols)?,
                    ),
                    other => {
                        return Err(format!("unknown frame format '{other}'; allowed: ply, vtk"))
                    }
                };
                let path = dir.join(name);
                froth_io::write_atomic(&path, &bytes)
                    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
                written.push(path.display().to_string());
            }
            Ok(written)
        })
        .map_err(PyOSError::new_err)
    }
}

/// Writes a ParaView .pvd collection of (time, file) entries atomically.
#[pyfunction]
fn write_pvd(path: &str, entries: Vec<(f64, String)>) -> PyResult<()> {
    froth_io::write_atomic(&PathBuf::from(path), &froth_io::pvd_bytes(&entries))
        .map_err(|e| PyOSError::new_err(format!("cannot write {path}: {e}")))
}

/// Writes bytes to a file atomically (temporary file, then rename).
#[pyfunction]
fn write_atomic(path: &str, data: &[u8]) -> PyResult<()> {
    froth_io::write_atomic(&PathBuf::from(path), data)
        .map_err(|e| PyOSError::new_err(format!("cannot write {path}: {e}")))
}

#[pymodule]
fn _froth(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add_class::<Scene>()?;
    m.add_class::<SolidSet>()?;
    m.add_class::<World>()?;
    m.add_function(wrap_pyfunction!(load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(write_pvd, m)?)?;
    m.add_function(wrap_pyfunction!(write_atomic, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
