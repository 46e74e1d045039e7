//! The world and its time step.
//!
//! `World::step` reads as the algorithm; each stage is one call, in this order:
//!  1. neighbourhood: re-sort the liquid in Z-order, rebuild the cell grid and neighbour lists;
//!  2. density rho~ and DFSPH factor alpha;
//!  3. time step from the CFL condition (and the frame limit the caller gives);
//!  4. body velocities over the step (from their scripted poses);
//!  5. divergence-free solve (DFSPH) on the current velocities;
//!  6. non-pressure accelerations (gravity, viscosity, surface tension) -> predicted v*;
//!  7. pressure: DFSPH constant-density solve, or the WCSPH equation of state and force;
//!  8. guided stream particles keep their nozzle velocity; dissolved gas diffuses (eq. (8)) and
//!     the free surface degasses;
//!  9. bubbles (`bubble_stage`): liquid fraction and velocity at each bubble, wet/dry; gas to
//!     nucleation sites and growing bubbles (sinks N_a, E_a); sites and sources release
//!     bubbles; pairs and bonds; sub-stepped motion (eqs. (1)-(10)); coalescence, splitting,
//!     bursting; then the commit point where bubbles are added and removed;
//! 10. advect positions; move bodies; emit; remove particles that left the domain.
//! Nothing in a stage depends on the thread count: per-particle kernels only gather from their
//! neighbours, and every sum is a fixed-chunk reduction (`reduce`).

use crate::bubbles::contacts::{self, Pairs};
use crate::bubbles::motion::{self, Model, Surroundings};
use crate::bubbles::{foam, radius_of, volume_of, BubbleParticles};
use crate::emitters::Pour;
use crate::kernel::Kernel;
use crate::liquid::dfsph::{self, Mode, SolveSettings};
use crate::liquid::{self, forces, wcsph, Ctx, LiquidParticles, Scratch};
use crate::nucleation::{self, Sites};
use crate::params::{PressureSolver, WorldParams};
use crate::random::{self, stream};
use crate::reduce;
use crate::solids::Solids;
use crate::transfer;
use crate::FrothError;
use froth_nsearch::{Grid, NeighborList};
use glam::DVec3;
use rayon::prelude::*;

/// The read-only view of the liquid the per-particle kernels take, borrowing only the
/// world's fields it names (so other fields can be borrowed mutably beside it).
macro_rules! liquid_ctx {
    ($w:expr) => {
        Ctx {
            kernel: &$w.kernel,
            x: &$w.liquid.x,
            fluid_nb: &$w.fluid_nb,
            grad: &$w.pair_grad,
            solids: &$w.solids,
            contact: &$w.contact,
            volume: $w.particle_volume,
            full_neighbors: $w.full_neighbors,
        }
    };
}

/// Minimum neighbour count for the divergence solve to act on a particle (Bender & Koschier).
const DIVERGENCE_MIN_NEIGHBORS: u32 = 20;

/// Running counts and the last step's solver figures.
#[derive(Clone, Debug, Default)]
pub struct Counters {
    pub steps: u64,
    pub emitted: u64,
    pub removed: u64,
    pub last_dt: f64,
    pub density_iterations: usize,
    pub density_error: f64,
    pub divergence_iterations: usize,
    pub divergence_error: f64,
    /// Largest constant-density solve error of any step so far (fraction).
    pub worst_density_error: f64,
    /// Steps whose constant-density solve stopped at `max_iterations` above the tolerance.
    pub steps_over_tolerance: u64,
    /// Gas brought in by emitters (liquid and bubble sources), and carried out by removed
    /// liquid particles [m^3 at 1 atm].
    pub gas_emitted: f64,
    pub gas_removed: f64,
    /// Dissolved gas at the start [m^3 at 1 atm].
    pub gas_initial: f64,
    /// Gas given to the air: burst bubbles, degassing, bubbles that left the domain.
    pub gas_released: f64,
    pub gas_burst: f64,
    pub gas_degassed: f64,
    /// Bubbles released by nucleation sites and by sources.
    pub nucleated: u64,
    pub sourced: u64,
    pub burst: u64,
    pub coalesced: u64,
    pub split: u64,
    pub bubbles_escaped: u64,
    /// Bubble sub-steps of the last step.
    pub bubble_substeps: usize,
    /// Times the bubble grid was made anew (it follows the bubbles' bounding box).
    pub bubble_grid_builds: u64,
    /// Wall-clock seconds spent per stage so far.
    pub timings: Timings,
}

/// Wall-clock seconds per stage, summed over the run (for `froth bench` and profiling).
#[derive(Clone, Debug, Default)]
pub struct Timings {
    /// Stages 1-8 and 10: the liquid.
    pub liquid: f64,
    /// Stage 9: liquid sampled at bubbles and sites, gas transfer, nucleation.
    pub gas_transfer: f64,
    /// Bubble pairs and bonds.
    pub bubble_pairs: f64,
    /// Bubble motion (sub-steps).
    pub bubble_motion: f64,
    /// Coalescence, splitting, bursting, commit.
    pub bubble_events: f64,
}

pub struct World {
    pub params: WorldParams,
    pub kernel: Kernel,
    pub liquid: LiquidParticles,
    pub scratch: Scratch,
    pub solids: Solids,
    pub pours: Vec<Pour>,
    pub time: f64,
    pub counters: Counters,
    /// Rest volume of a liquid particle [m^3]; its mass is rest_density times this.
    pub particle_volume: f64,
    grid: Grid,
    fluid_nb: NeighborList,
    /// V0 grad W_ij of every pair of `fluid_nb`.
    pair_grad: Vec<[f32; 3]>,
    /// What the solids contribute at each liquid particle this step.
    contact: Vec<crate::solids::Contact>,
    full_neighbors: f64,
    solver_work: dfsph::Work,
    next_id: u64,
    pool: std::sync::Arc<rayon::ThreadPool>,
    /// Whether density/alpha/pressure in `scratch` belong to the current positions.
    fresh: bool,
    pub bubbles: BubbleParticles,
    pub sites: Sites,
    /// Dry-foam bonds that held at the end of the last step (sorted id pairs).
    pub bonds: Vec<(u64, u64)>,
    /// The bubbles' grid and the box it covers.
    bubble_grid: Option<(Grid, DVec3, DVec3)>,
    bubble_pairs: Pairs,
    /// Liquid neighbours of the gas consumers (sites, bubbles) this step.
    consumer_nb: NeighborList,
    next_bubble_id: u64,
}

impl World {
    pub fn new(params: WorldParams) -> Result<World, FrothError> {
        let lp = &params.liquid;
        let kernel = Kernel::new(lp.kernel, lp.support());
        let spacing = lp.spacing();
        let particle_volume = liquid::lattice_volume(&kernel, spacing);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(params.threads)
            .build()
            .map_err(|e| {
                FrothError::Setup(format!("cannot start {} threads: {e}", params.threads))
            })?;
        let pool = std::sync::Arc::new(pool);
        let (solids, grid) = pool.install(|| -> Result<_, FrothError> {
            let solids = Solids::for_liquid(&params.solids, &params.liquid, 0.0)
                .map_err(FrothError::Setup)?;
            let grid = Grid::new(params.domain_min, params.domain_max, kernel.support())
                .map_err(|e| FrothError::Setup(e.0))?;
            Ok((solids, grid))
        })?;
        let pours = params
            .pours
            .iter()
            .map(|p| Pour::new(p.clone(), spacing, particle_volume))
            .collect();
        let mut world = World {
            kernel,
            liquid: LiquidParticles::default(),
            scratch: Scratch::default(),
            solids,
            pours,
            time: 0.0,
            counters: Counters::default(),
            particle_volume,
            grid,
            fluid_nb: NeighborList::default(),
            pair_grad: Vec::new(),
            contact: Vec::new(),
            solver_work: dfsph::Work::default(),
            full_neighbors: liquid::lattice_neighbors(&kernel, spacing),
            next_id: 0,
            pool,
            fresh: false,
            bubbles: BubbleParticles::default(),
            sites: Sites::default(),
            bonds: Vec::new(),
            bubble_grid: None,
            bubble_pairs: Pairs::default(),
            consumer_nb: NeighborList::default(),
            next_bubble_id: 0,
            params,
        };
        world.fill_blocks();
        world.counters.gas_initial = world.gas_dissolved();
        if let Some(bp) = &world.params.bubbles {
            let shapes: Vec<_> = world
                .params
                .solids
                .iter()
                .map(|s| (s.name.clone(), s.shape.clone()))
                .collect();
            let domain = (world.params.domain_min, world.params.domain_max);
            world.sites = nucleation::place(
                &bp.nucleation,
                &world.solids,
                &shapes,
                world.params.seed,
                domain,
                world.kernel.support(),
            );
        }
        Ok(world)
    }

    /// Fills the initial liquid blocks on a cubic lattice, skipping points outside the domain and
    /// points closer than 0.99 particle radii to a solid (or inside one). The boundary volumes are
    /// calibrated so that a particle one radius from a wall is at rest density.
    fn fill_blocks(&mut self) {
        let d = self.params.liquid.spacing();
        let r = self.params.liquid.particle_radius;
        let blocks = self.params.fluid_blocks.clone();
        for b in &blocks {
            let n = |lo: f64, hi: f64| (((hi - lo) / d) + 1e-9).floor().max(0.0) as usize;
            let (nx, ny, nz) = (
                n(b.min.x, b.max.x),
                n(b.min.y, b.max.y),
                n(b.min.z, b.max.z),
            );
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        let x = b.min
                            + DVec3::new(r + i as f64 * d, r + j as f64 * d, r + k as f64 * d);
                        if !self.inside_domain(x) {
                            continue;
                        }
                        if self.solids.distance(x) >= 0.99 * r {
                            self.spawn(x, b.velocity, 0, b.gas);
                            // Start from the hydrostatic pressure of the block (p^ = p / rho0 =
                            // |g| depth, depth measured along gravity from the block's highest
                            // corner): a deep column then needs no long first solve.
                            let g = self.params.gravity;
                            let down = g.normalize_or_zero();
                            let depth = crate::solids::box_corners(b.min, b.max)
                                .iter()
                                .map(|&corner| (x - corner).dot(down))
                                .fold(0.0, f64::max);
                            let last = self.liquid.len() - 1;
                            self.liquid.p_density[last] = g.length() * depth;
                        }
                    }
                }
            }
        }
    }

    fn spawn(&mut self, x: DVec3, v: DVec3, guide: u8, gas: f64) {
        self.liquid.push(self.next_id, x, v, 0.0, 0.0, guide, gas);
        self.next_id += 1;
    }

    #[inline]
    fn inside_domain(&self, x: DVec3) -> bool {
        let (lo, hi) = (self.params.domain_min, self.params.domain_max);
        x.x >= lo.x && x.y >= lo.y && x.z >= lo.z && x.x <= hi.x && x.y <= hi.y && x.z <= hi.z
    }

    pub fn n_liquid(&self) -> usize {
        self.liquid.len()
    }
    /// Dissolved gas held by the liquid [m^3 at 1 atm]: sum of gas * V0.
    pub fn gas_dissolved(&self) -> f64 {
        self.liquid.gas.iter().sum::<f64>() * self.particle_volume
    }

    pub fn particle_mass(&self) -> f64 {
        self.particle_volume * self.params.liquid.rest_density
    }

    /// Physical density [kg/m^3] of each liquid particle at its current position.
    pub fn densities(&mut self) -> Vec<f64> {
        self.refresh();
        let rho0 = self.params.liquid.rest_density;
        self.scratch.density.iter().map(|&r| r * rho0).collect()
    }

    /// Physical pressure [Pa] of each liquid particle (the last solve's accumulated pressure).
    pub fn pressures(&mut self) -> Vec<f64> {
        self.refresh();
        let rho0 = self.params.liquid.rest_density;
        (0..self.liquid.len())
            .map(|i| {
                let p_hat = self.liquid.p_density[i] + self.liquid.p_divergence[i];
                liquid::physical_pressure(p_hat, self.scratch.density[i], rho0)
            })
            .collect()
    }

    /// Recomputes neighbours and densities for the current positions if a step moved them.
    fn refresh(&mut self) {
        if !self.fresh {
            let pool = std::sync::Arc::clone(&self.pool);
            pool.install(|| {
                self.update_neighbors(false);
                self.compute_density();
            });
        }
    }

    /// Advances by one time step of at most `max_dt` (the caller's frame limit) and returns it.
    pub fn step(&mut self, max_dt: f64) -> Result<f64, FrothError> {
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| self.step_inner(max_dt))
    }

    fn step_inner(&mut self, max_dt: f64) -> Result<f64, FrothError> {
        let mut clock = std::time::Instant::now();
        let sort = self.counters.steps % self.params.sort_interval.max(1) as u64 == 0;
        // 1-2. neighbourhood, density, factor
        self.update_neighbors(sort);
        self.compute_density();
        // 3. time step
        let dt = self.time_step(max_dt);
        // 4. bodies: velocities over this step enter the solid contacts
        if self.solids.any_moving {
            self.solids.set_velocities(self.time, dt);
            liquid::compute_contacts(&self.liquid.x, &self.solids, &mut self.contact);
        }
        let n = self.liquid.len();
        // 5. divergence-free solve
        if let PressureSolver::Dfsph {
            divergence_solve: true,
            max_divergence_error,
            min_iterations,
            max_iterations,
            warm_start,
            ..
        } = self.params.liquid.pressure.clone()
        {
            if !warm_start {
                self.liquid.p_divergence.iter_mut().for_each(|p| *p = 0.0);
            }
            self.scratch.v_star.copy_from_slice(&self.liquid.v);
            let settings = SolveSettings {
                tolerance: max_divergence_error,
                min_iterations,
                max_iterations,
            };
            let ctx = liquid_ctx!(self);
            let rep = dfsph::solve(
                &ctx,
                Mode::Divergence {
                    n_neighbors: &self.scratch.n_neighbors,
                    min_neighbors: DIVERGENCE_MIN_NEIGHBORS,
                },
                &self.scratch.alpha,
                &self.scratch.v_star,
                &mut self.liquid.v,
                &mut self.liquid.p_divergence,
                &mut self.scratch.residual,
                &mut self.solver_work,
                dt,
                &settings,
            );
            self.counters.divergence_iterations = rep.iterations;
            self.counters.divergence_error = rep.error;
        }
        // 6. non-pressure accelerations, predicted velocity
        {
            let lp = &self.params.liquid;
            let ctx = liquid_ctx!(self);
            forces::non_pressure(
                &ctx,
                &self.liquid.v,
                &mut self.scratch,
                self.params.gravity,
                &lp.viscosity,
                lp.wall_viscosity,
                &lp.surface_tension,
                lp.rest_density,
            );
        }
        {
            let (v, a, vs) = (
                &mut self.liquid.v,
                &self.scratch.accel,
                &mut self.scratch.v_star,
            );
            vs.par_iter_mut()
                .zip(v.par_iter())
                .zip(a.par_iter())
                .for_each(|((s, &vi), &ai)| *s = vi + dt * ai);
        }
        // 7. pressure
        match self.params.liquid.pressure.clone() {
            PressureSolver::Dfsph {
                max_density_error,
                min_iterations,
                max_iterations,
                warm_start,
                ..
            } => {
                if !warm_start {
                    self.liquid.p_density.iter_mut().for_each(|p| *p = 0.0);
                }
                let settings = SolveSettings {
                    tolerance: max_density_error,
                    min_iterations,
                    max_iterations,
                };
                let ctx = liquid_ctx!(self);
                let rep = dfsph::solve(
                    &ctx,
                    Mode::Density(&self.scratch.density),
                    &self.scratch.alpha,
                    &self.scratch.v_star,
                    &mut self.liquid.v,
                    &mut self.liquid.p_density,
                    &mut self.scratch.residual,
                    &mut self.solver_work,
                    dt,
                    &settings,
                );
                self.counters.density_iterations = rep.iterations;
                self.counters.density_error = rep.error;
                self.counters.worst_density_error =
                    self.counters.worst_density_error.max(rep.error);
                if rep.error > max_density_error {
                    self.counters.steps_over_tolerance += 1;
                }
            }
            PressureSolver::Wcsph {
                speed_of_sound,
                exponent,
            } => {
                wcsph::equation_of_state(
                    &self.scratch.density,
                    &mut self.liquid.p_density,
                    self.params.liquid.rest_density,
                    speed_of_sound,
                    exponent,
                );
                let ctx = liquid_ctx!(self);
                let p = &self.liquid.p_density;
                let vs = &self.scratch.v_star;
                self.liquid
                    .v
                    .par_iter_mut()
                    .enumerate()
                    .for_each(|(i, vi)| *vi = vs[i] + liquid::pressure_dv(&ctx, p, dt, i));
                let rho = &self.scratch.density;
                self.counters.density_error =
                    reduce::sum(n, |i| (rho[i] - 1.0).max(0.0)) / n.max(1) as f64;
                self.counters.density_iterations = 1;
                self.counters.worst_density_error = self
                    .counters
                    .worst_density_error
                    .max(self.counters.density_error);
            }
        }
        // 8. guided stream particles; dissolved gas diffuses (eq. (8))
        self.guide_streams();
        if self.params.liquid.gas_diffusivity > 0.0 {
            let ctx = liquid_ctx!(self);
            liquid::gas::diffuse(
                &ctx,
                &mut self.liquid.gas,
                &mut self.scratch.residual,
                self.params.liquid.gas_diffusivity,
                dt,
                self.params.liquid.spacing(),
            );
        }
        if self.params.liquid.degassing_rate > 0.0 {
            self.degas(dt);
        }
        // 9. bubbles
        if self.params.bubbles.is_some() {
            self.counters.timings.liquid += clock.elapsed().as_secs_f64();
            self.bubble_stage(dt)?;
            clock = std::time::Instant::now();
        }
        // 10. advect, move bodies, emit, remove
        {
            let (x, v) = (&mut self.liquid.x, &self.liquid.v);
            x.par_iter_mut()
                .zip(v.par_iter())
                .for_each(|(xi, &vi)| *xi += dt * vi);
        }
        // Safety net: nothing ends a step inside a solid (the pressure solve normally sees to it).
        {
            let solids = &self.solids;
            let (x, v) = (&mut self.liquid.x, &mut self.liquid.v);
            x.par_iter_mut().zip(v.par_iter_mut()).for_each(|(xi, vi)| {
                solids.push_out(xi, vi);
            });
        }
        let t_end = self.time + dt;
        self.solids.move_to(t_end);
        self.emit(self.time, dt);
        self.remove_escaped();
        self.check_finite()?;
        self.time = t_end;
        self.counters.timings.liquid += clock.elapsed().as_secs_f64();
        self.counters.steps += 1;
        self.counters.last_dt = dt;
        self.fresh = false;
        Ok(dt)
    }

    /// Free-surface degassing: a particle loses its excess gas at `degassing_rate` times its
    /// surface weight, clamp((0.99 - rho~) / 0.04, 0, 1): 0 inside the liquid and at walls,
    /// where the normalised density (walls included) is 1 to within the solver tolerance; 1 in
    /// spray and on a moving surface; about 1/3 for the top layer of a surface at rest, which the
    /// pressure solve packs to rho~ = 0.95-1. (The neighbour count was tried as the indicator and
    /// marks liquid in tank corners as surface: a wall's boundary volume is a kernel-weighted
    /// share, not a count.) The gas goes to the air.
    fn degas(&mut self, dt: f64) {
        let rate = self.params.liquid.degassing_rate;
        let sat = self.params.liquid.gas_saturation;
        let rho = &self.scratch.density;
        let lost: Vec<f64> = self
            .liquid
            .gas
            .par_iter_mut()
            .enumerate()
            .map(|(i, g)| {
                let w = ((0.99 - rho[i]) / 0.04).clamp(0.0, 1.0);
                if w <= 0.0 || *g <= sat {
                    return 0.0;
                }
                let d = (*g - sat) * random::chance(rate * w, dt);
                *g -= d;
                d
            })
            .collect();
        let total = reduce::sum(lost.len(), |i| lost[i]) * self.particle_volume;
        self.counters.gas_degassed += total;
        self.counters.gas_released += total;
    }

    /// Stage 9: everything the bubbles do in one step (see the module comment for the order).
    fn bubble_stage(&mut self, dt: f64) -> Result<(), FrothError> {
        let Some(bp) = self.params.bubbles.as_ref() else {
            return Ok(());
        };
        let mut clock = std::time::Instant::now();
        let mut lap = |slot: &mut f64| {
            let now = std::time::Instant::now();
            *slot += (now - clock).as_secs_f64();
            clock = now;
        };
        let seed = self.params.seed;
        let step = self.counters.steps;
        let h = self.kernel.support();
        let d_gas = self.params.liquid.gas_diffusivity;
        let v0 = self.particle_volume;
        // Bubble grid: cells of at least the largest contact reach; re-sort bubbles in Z-order.
        let r_max = reduce::max(self.bubbles.len(), 0.0, |i| radius_of(self.bubbles.gas[i]));
        let v_max = reduce::max(self.bubbles.len(), 0.0, |i| self.bubbles.v[i].length());
        // The longest a bond stretches before it breaks: strength over the softest cohesion
        // stiffness (that of the smallest bubble).
        let r_min = -reduce::max(self.bubbles.len(), f64::NEG_INFINITY, |i| {
            -radius_of(self.bubbles.gas[i])
        });
        let model = Model::new(bp, self.params.gravity, self.params.liquid.rest_density);
        let k_soft = model.stiffness(r_min.max(0.0)).1;
        let bond_reach = if k_soft > 0.0 {
            bp.bond_strength / k_soft
        } else {
            0.0
        };
        let skin = 2.0 * (v_max + self.params.gravity.length() * dt) * dt + 0.1 * r_max;
        let bond_reach = bond_reach.min(2.0 * r_max);
        let (lo, hi) = (self.params.domain_min, self.params.domain_max);
        // The bubble grid covers the bubbles' bounding box with a margin (not the whole
        // domain), with at most about 2^18 cells: building it touches every cell. It is made
        // again when a bubble leaves it or its cells are too small or needlessly large.
        let (mut b_lo, mut b_hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for x in &self.bubbles.x {
            b_lo = b_lo.min(*x);
            b_hi = b_hi.max(*x);
        }
        let need = 2.0 * r_max + skin.max(bond_reach);
        let rebuild = match &self.bubble_grid {
            None => true,
            Some(_) if self.bubbles.is_empty() => false,
            Some((g, g_lo, g_hi)) => {
                g.cell_size() < need
                    || (g.cell_size() > 3.0 * need && g.n_cells() >= 200_000)
                    || b_lo.cmplt(*g_lo).any()
                    || b_hi.cmpgt(*g_hi).any()
            }
        };
        if rebuild {
            let (g_lo, g_hi) = if self.bubbles.is_empty() {
                (lo, hi)
            } else {
                let pad = ((b_hi - b_lo) * 0.25).max(DVec3::splat(4.0 * need));
                ((b_lo - pad).max(lo), (b_hi + pad).min(hi))
            };
            let e = (g_hi - g_lo).max(DVec3::splat(1e-6));
            let coarsest = (e.x * e.y * e.z / 262_144.0).cbrt();
            let cell = (1.5 * need).max(coarsest).max(1e-5);
            self.counters.bubble_grid_builds += 1;
            let g = Grid::new(g_lo, g_hi, cell)
                .map_err(|e| FrothError::Setup(format!("bubble grid: {}", e.0)))?;
            self.bubble_grid = Some((g, g_lo, g_hi));
        }
        let Some((bgrid, _, _)) = self.bubble_grid.as_mut() else {
            return Ok(());
        };
        if !self.bubbles.is_empty() {
            bgrid.build(&self.bubbles.x);
            let perm = bgrid.sorted_permutation().to_vec();
            self.bubbles.permute(&perm);
            bgrid.assume_sorted();
        }
        let n = self.bubbles.len();
        // The consumers of dissolved gas: nucleation sites (on their side of the wall), then
        // bubbles; one neighbour search against the liquid serves sampling and the sinks.
        let solids = &self.solids;
        let n_sites = if d_gas > 0.0 { self.sites.len() } else { 0 };
        let site_world: Vec<(DVec3, DVec3)> = (0..n_sites)
            .map(|k| {
                solids.to_world(
                    self.sites.body[k] as usize,
                    self.sites.local_x[k],
                    self.sites.local_normal[k],
                )
            })
            .collect();
        let at: Vec<DVec3> = site_world
            .iter()
            .map(|s| s.0)
            .chain(self.bubbles.x.iter().copied())
            .collect();
        let side: Vec<DVec3> = site_world
            .iter()
            .map(|s| s.1)
            .chain(std::iter::repeat_n(DVec3::ZERO, n))
            .collect();
        transfer::neighbours(&mut self.consumer_nb, &self.grid, &self.liquid.x, &at, h);
        let lq = transfer::Liquid {
            kernel: &self.kernel,
            x: &self.liquid.x,
            volume: v0,
            saturation: self.params.liquid.gas_saturation,
            nb: &self.consumer_nb,
            at: &at,
            side: &side,
        };
        let all = transfer::sample(&lq, &self.liquid.gas, &self.liquid.v);
        let (site_samples, samples) = all.split_at(n_sites);
        // Liquid fraction of the part of the kernel not inside a solid (psi: the solids' share),
        // so a bubble at the glass is judged by the liquid beside it, not by the glass.
        let phi: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|i| {
                let s = samples[i].shepard;
                if s <= 0.0 {
                    0.0
                } else {
                    s / (1.0 - solids.contact(self.bubbles.x[i]).psi).max(0.25)
                }
            })
            .collect();
        foam::update_state(&mut self.bubbles.dry, &phi, bp);
        let mut env = Surroundings {
            immersion: phi.iter().map(|&f| foam::immersion(f)).collect(),
            fluid_velocity: samples.iter().map(|s| s.velocity).collect(),
            drag_factor: vec![1.0; n],
        };
        if bp.hindered_exponent > 0.0 && n > 0 {
            if let Ok(mut g) = Grid::new(lo, hi, h) {
                g.build(&self.bubbles.x);
                let (x, gas) = (&self.bubbles.x, &self.bubbles.gas);
                let k = &self.kernel;
                let e = bp.hindered_exponent;
                env.drag_factor = (0..n)
                    .into_par_iter()
                    .map(|i| {
                        let mut alpha = 0.0;
                        g.for_each_neighbor(x[i], x, h, None, |j, d| {
                            alpha += gas[j] * k.w(d.length())
                        });
                        (1.0 - alpha.min(0.9)).powf(1.0 - e)
                    })
                    .collect();
            }
        }
        // Gas to sites and growing bubbles: one draw from the liquid for all consumers.
        let mut spawn: Vec<(DVec3, DVec3, f64)> = Vec::new();
        if d_gas > 0.0 {
            let mut want: Vec<f64> = Vec::with_capacity(n_sites + n);
            for (k, s) in site_samples.iter().enumerate() {
                // A site under liquid: the liquid on its side of the wall fills at least a fifth
                // of its kernel.
                let wet = s.shepard > 0.2;
                want.push(if wet {
                    nucleation::collection_rate(self.sites.critical_radius[k], d_gas, s.excess) * dt
                } else {
                    0.0
                });
            }
            for i in 0..n {
                let r = radius_of(self.bubbles.gas[i]);
                // Growth: the diffusive flux to a sphere, 4 pi r D (G - G_sat), on the part of
                // the bubble in the liquid.
                let grow = bp.growth && !self.bubbles.dry[i];
                want.push(if grow {
                    4.0 * std::f64::consts::PI
                        * r
                        * d_gas
                        * samples[i].excess
                        * env.immersion[i]
                        * dt
                } else {
                    0.0
                });
            }
            let got = transfer::take(&lq, &mut self.liquid.gas, &want);
            for k in 0..n_sites {
                self.sites.collected[k] += got[k];
                let r = self.sites.critical_radius[k];
                let v = volume_of(r);
                if self.sites.collected[k] >= v {
                    self.sites.collected[k] -= v;
                    let (x, nrm) = solids.to_world_at_step_end(
                        self.sites.body[k] as usize,
                        self.sites.local_x[k],
                        self.sites.local_normal[k],
                    );
                    spawn.push((x + nrm * (1.001 * r), site_samples[k].velocity, v));
                    self.sites.released[k] += 1;
                    self.sites.critical_radius[k] = nucleation::critical_radius(
                        &bp.nucleation,
                        seed,
                        k as u64,
                        self.sites.released[k],
                    );
                    self.counters.nucleated += 1;
                }
            }
            for i in 0..n {
                self.bubbles.gas[i] += got[n_sites + i];
            }
        }
        // Sources: a Poisson-like count per step (the expected count rounded at random).
        let t = self.time;
        for (k, src) in bp.sources.iter().enumerate() {
            if t + dt <= src.start || t >= src.stop {
                continue;
            }
            let span = (t + dt).min(src.stop) - t.max(src.start);
            let count = (src.rate * span + random::uniform(seed, stream::SOURCE, k as u64, step, 0))
                .floor() as u64;
            for m in 0..count {
                let u =
                    |c: u64| random::uniform(seed, stream::SOURCE, k as u64, step, 1 + 4 * m + c);
                let x = src.min + (src.max - src.min) * DVec3::new(u(0), u(1), u(2));
                let r = src.min_radius + (src.max_radius - src.min_radius) * u(3);
                let v = volume_of(r);
                spawn.push((x, DVec3::ZERO, v));
                self.counters.gas_emitted += v;
                self.counters.sourced += 1;
            }
        }
        lap(&mut self.counters.timings.gas_transfer);
        // Pairs, bonds, wall bonds.
        let radius: Vec<f64> = self.bubbles.gas.par_iter().map(|&g| radius_of(g)).collect();
        if n > 0 {
            let (bgrid, _, _) = self.bubble_grid.as_ref().expect("built above");
            contacts::build(
                &mut self.bubble_pairs,
                bgrid,
                &self.bubbles.x,
                &radius,
                &self.bubbles.dry,
                &self.bubbles.id,
                &self.bonds,
                skin,
                bond_reach,
            );
            let (x, dry) = (&self.bubbles.x, &self.bubbles.dry);
            let cohere = bp.wall_cohesion;
            self.bubbles
                .wall_bond
                .par_iter_mut()
                .enumerate()
                .for_each(|(i, wb)| {
                    if !dry[i] || !cohere {
                        *wb = false;
                    } else if !*wb {
                        let mut touching = false;
                        solids.surfaces_near(x[i], radius[i], |_, _, _, _| touching = true);
                        *wb = touching;
                    }
                });
            lap(&mut self.counters.timings.bubble_pairs);
            let rep = motion::advance(
                &mut self.bubbles,
                &radius,
                &mut self.bubble_pairs,
                Some(solids),
                &env,
                &model,
                dt,
                None,
                10_000,
            );
            self.counters.bubble_substeps = rep.substeps;
            lap(&mut self.counters.timings.bubble_motion);
            if bp.two_way_coupling {
                // The drag's reaction, spread by kernel weight over the liquid the bubble
                // sampled at the step's start (its consumer neighbours): sum_b m_p dv_b = -J.
                let m_p = v0 * self.params.liquid.rest_density;
                let vl = &mut self.liquid.v;
                for i in 0..n {
                    let j = rep.liquid_impulse[i];
                    let wsum = samples[i].shepard;
                    if j == DVec3::ZERO || wsum <= 0.0 {
                        continue;
                    }
                    lq.each(n_sites + i, |b, w| vl[b] -= j * (w / (wsum * m_p)));
                }
            }
            self.bonds =
                contacts::surviving_bonds(&self.bubble_pairs, &self.bubbles.id, &self.bubbles.dry);
            // Coalescence, splitting, bursting: the commit point.
            let events = foam::events(
                &self.bubbles,
                &radius,
                &self.bubble_pairs,
                bp,
                seed,
                step,
                dt,
            );
            let applied = foam::apply(&mut self.bubbles, &events, &mut self.next_bubble_id);
            self.counters.burst += applied.burst;
            self.counters.coalesced += applied.merged;
            self.counters.split += applied.split;
            self.counters.gas_burst += applied.gas_burst;
            self.counters.gas_released += applied.gas_burst;
            // Bubbles that left the domain give their gas to the air.
            let keep: Vec<bool> = self
                .bubbles
                .x
                .iter()
                .map(|&x| self.inside_domain(x))
                .collect();
            if keep.iter().any(|k| !k) {
                for (i, k) in keep.iter().enumerate() {
                    if !k {
                        self.counters.gas_released += self.bubbles.gas[i];
                        self.counters.bubbles_escaped += 1;
                    }
                }
                self.bubbles.retain(&keep);
            }
        }
        for (x, v, gas) in spawn {
            self.bubbles
                .push(self.next_bubble_id, x, v, gas, 0.0, false, false);
            self.next_bubble_id += 1;
        }
        lap(&mut self.counters.timings.bubble_events);
        Ok(())
    }

    /// Adds a bubble (scripted scenes and tests); its gas counts as brought in by an emitter.
    /// Returns its id.
    pub fn add_bubble(&mut self, x: DVec3, v: DVec3, radius: f64, dry: bool) -> u64 {
        let id = self.next_bubble_id;
        let gas = volume_of(radius);
        self.bubbles.push(id, x, v, gas, 0.0, dry, false);
        self.counters.gas_emitted += gas;
        self.next_bubble_id += 1;
        id
    }

    /// Gas in bubbles [m^3 at 1 atm].
    pub fn gas_in_bubbles(&self) -> f64 {
        self.bubbles.gas.iter().sum()
    }
    /// Gas collected at nucleation sites towards their next bubble [m^3 at 1 atm].
    pub fn gas_at_sites(&self) -> f64 {
        self.sites.collected.iter().sum()
    }
    /// All gas the run accounts for: dissolved, at sites, in bubbles, released to the air and
    /// carried out of the domain. Equals `gas_initial + gas_emitted` (to rounding).
    pub fn gas_total(&self) -> f64 {
        self.gas_dissolved()
            + self.gas_at_sites()
            + self.gas_in_bubbles()
            + self.counters.gas_released
            + self.counters.gas_removed
    }

    /// Summary of the foam for stats: wet and dry counts, the head (1st percentile of the
    /// dry bubbles' bottoms and 99th of their tops, along -gravity), mean and largest diameter.
    pub fn foam_summary(&self) -> FoamSummary {
        let up = {
            let g = self.params.gravity;
            if g.length() > 0.0 {
                -g.normalize()
            } else {
                DVec3::Z
            }
        };
        let b = &self.bubbles;
        let n = b.len();
        let dry = b.dry.iter().filter(|d| **d).count();
        let r: Vec<f64> = b.gas.iter().map(|&g| radius_of(g)).collect();
        let mut tops: Vec<f64> = (0..n)
            .filter(|&i| b.dry[i])
            .map(|i| b.x[i].dot(up) + r[i])
            .collect();
        let mut bottoms: Vec<f64> = (0..n)
            .filter(|&i| b.dry[i])
            .map(|i| b.x[i].dot(up) - r[i])
            .collect();
        let pct = |v: &mut Vec<f64>, q: f64| -> f64 {
            if v.is_empty() {
                return f64::NAN;
            }
            v.sort_by(|a, b| a.total_cmp(b));
            v[((v.len() - 1) as f64 * q).round() as usize]
        };
        FoamSummary {
            wet: n - dry,
            dry,
            head_top: pct(&mut tops, 0.99),
            head_bottom: pct(&mut bottoms, 0.01),
            mean_diameter: if n > 0 {
                2.0 * r.iter().sum::<f64>() / n as f64
            } else {
                f64::NAN
            },
            max_diameter: if n > 0 {
                2.0 * r.iter().cloned().fold(0.0, f64::max)
            } else {
                f64::NAN
            },
        }
    }

    fn update_neighbors(&mut self, sort: bool) {
        self.grid.build(&self.liquid.x);
        if sort {
            let perm = self.grid.sorted_permutation().to_vec();
            self.liquid.permute(&perm);
            self.grid.assume_sorted();
        }
        let h = self.kernel.support();
        self.fluid_nb
            .build(&self.liquid.x, &self.grid, &self.liquid.x, h, true);
        liquid::pair_gradients(
            &self.kernel,
            &self.liquid.x,
            &self.fluid_nb,
            self.particle_volume,
            &mut self.pair_grad,
        );
        self.scratch.resize(self.liquid.len());
        self.contact.resize(self.liquid.len(), Default::default());
        liquid::compute_contacts(&self.liquid.x, &self.solids, &mut self.contact);
    }

    fn compute_density(&mut self) {
        let ctx = liquid_ctx!(self);
        liquid::density_and_factor(
            &ctx,
            &mut self.scratch.density,
            &mut self.scratch.alpha,
            &mut self.scratch.n_neighbors,
        );
        self.fresh = true;
    }

    /// CFL: dt = cfl * 0.4 * d / v_max (Bender & Koschier's form), v_max including what gravity
    /// adds over one step and the moving bodies; WCSPH also obeys the sound-speed limit. The
    /// frame limit is met in at most two equal steps, so no tiny step is left before a frame.
    fn time_step(&self, limit: f64) -> f64 {
        let ts = &self.params.time_step;
        let d = self.params.liquid.spacing();
        let v = &self.liquid.v;
        let mut vmax = reduce::max(v.len(), 0.0, |i| v[i].length());
        if self.solids.any_moving {
            vmax = vmax.max(self.solids.max_speed());
        }
        for p in &self.pours {
            if p.active(self.time) {
                vmax = vmax.max(p.params.speed);
            }
        }
        vmax += self.params.gravity.length() * self.counters.last_dt.max(ts.min_dt);
        let mut dt = if vmax > 0.0 {
            ts.cfl * 0.4 * d / vmax
        } else {
            ts.max_dt
        };
        if let PressureSolver::Wcsph { speed_of_sound, .. } = self.params.liquid.pressure {
            dt = dt.min(ts.cfl * 0.4 * d / (speed_of_sound + vmax));
        }
        dt = dt.clamp(ts.min_dt, ts.max_dt);
        if dt >= limit {
            limit
        } else if 2.0 * dt > limit {
            0.5 * limit
        } else {
            dt
        }
    }

    fn guide_streams(&mut self) {
        let t = self.time;
        let pours = &self.pours;
        let (x, v, g) = (&self.liquid.x, &mut self.liquid.v, &mut self.liquid.guide);
        v.par_iter_mut()
            .zip(g.par_iter_mut())
            .enumerate()
            .for_each(|(i, (vi, gi))| {
                if *gi == 0 {
                    return;
                }
                let p = &pours[*gi as usize - 1];
                let along = (x[i] - p.params.position).dot(p.direction);
                if p.active(t) && along < p.guide_length {
                    *vi = p.velocity();
                } else {
                    *gi = 0;
                }
            });
    }

    fn emit(&mut self, t: f64, dt: f64) {
        let mut new: Vec<(DVec3, DVec3, u8, f64)> = Vec::new();
        for (k, p) in self.pours.iter_mut().enumerate() {
            let gas = p.params.gas;
            p.emit(t, dt, |x, v| new.push((x, v, (k + 1) as u8, gas)));
        }
        self.counters.emitted += new.len() as u64;
        for (x, v, g, gas) in new {
            self.counters.gas_emitted += gas * self.particle_volume;
            self.spawn(x, v, g, gas);
        }
    }

    fn remove_escaped(&mut self) {
        let keep: Vec<bool> = self
            .liquid
            .x
            .iter()
            .map(|&x| self.inside_domain(x))
            .collect();
        let removed = keep.iter().filter(|k| !**k).count();
        if removed > 0 {
            let lost: f64 = keep
                .iter()
                .zip(&self.liquid.gas)
                .filter(|(k, _)| !**k)
                .map(|(_, g)| *g)
                .sum();
            self.counters.gas_removed += lost * self.particle_volume;
            self.liquid.retain(&keep);
            self.counters.removed += removed as u64;
        }
    }

    fn check_finite(&self) -> Result<(), FrothError> {
        let bad = self
            .liquid
            .x
            .iter()
            .zip(&self.liquid.v)
            .position(|(x, v)| !x.is_finite() || !v.is_finite());
        match bad {
            None => Ok(()),
            Some(i) => Err(FrothError::Diverged {
                step: self.counters.steps,
                time: self.time,
                particle: self.liquid.id[i],
                detail: format!(
                    "position {:?} velocity {:?}; try a smaller time step (time_step.cfl or time_step.max) or more viscosity",
                    self.liquid.x[i], self.liquid.v[i]
                ),
            }),
        }
    }
}

/// What `World::foam_summary` reports.
#[derive(Clone, Debug)]
pub struct FoamSummary {
    pub wet: usize,
    pub dry: usize,
    pub head_top: f64,
    pub head_bottom: f64,
    pub mean_diameter: f64,
    pub max_diameter: f64,
}
