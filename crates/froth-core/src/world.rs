//! The world and its time step.
//!
//! A world is its parameters, the subsystems that own their state, and the thread pool:
//! - the liquid (`liquid::Liquid`): its particles, and as workspace its grid, neighbour lists,
//!   pair gradients, solid contacts, scratch and the pressure solver's vectors;
//! - the solids (`solids::Solids`): distance fields made from the parameters, and the bodies'
//!   poses;
//! - the emitters (`emitters::Emitters`): the pouring streams and how far each has advanced;
//!   the initial fill and the bubble sources are emitters too;
//! - the carbonation (`carbonation::Carbonation`): bubbles, nucleation sites, dry-foam bonds,
//!   the bubble grid's box, and as workspace everything one step of it needs;
//! - the counters (`counters::Counters`): event counts, the gas budget, solver figures, timers.
//! What is persistent (saved in a checkpoint) is gathered by `World::state`; everything else
//! is workspace, rebuilt by the next step, or made again from the parameters.
//!
//! `World::step` runs the stages of docs/design/step.md in order, each a named call with its
//! own timer (`counters::Stage`):
//!  1. neighbours: re-sort the liquid in Z-order, rebuild the cell grid and neighbour lists;
//!  2. density rho~ and the DFSPH factor alpha;
//!  3. time step from the CFL condition (and the frame limit the caller gives);
//!  4. body velocities over the step (from their scripted poses);
//!  5. divergence-free solve (DFSPH) on the current velocities;
//!  6. non-pressure accelerations (gravity, viscosity, surface tension) -> predicted v*;
//!  7. pressure: DFSPH constant-density solve, or the WCSPH equation of state and force;
//!  8. guided stream particles keep their nozzle velocity; dissolved gas diffuses (eq. (8));
//!     the free surface degasses;
//!  9. carbonation (`carbonation`): bubble grid, sample, transfer, nucleate, pairs, motion,
//!     coupling, events, commit;
//! 10. advect positions; move bodies; emit; remove particles that left the domain.
//! The guard (`guard`) checks what a stage wrote before the next one reads it.
//! Nothing in a stage depends on the thread count: per-particle kernels only gather from their
//! neighbours, and every sum is a fixed-chunk reduction (`reduce`).

use crate::bubbles::{radius_of, volume_of, Bubble, BubbleParticles};
use crate::carbonation::{self, Carbonation, CarbonationState};
use crate::counters::{Counters, Stage};
use crate::emitters::{self, EmitterState, Emitters};
use crate::entrainment;
use crate::guard::{self, Divergence, Kind};
use crate::liquid::pressure::Phase;
use crate::liquid::{Liquid, LiquidParticles, LiquidState};
use crate::nucleation::Sites;
use crate::params::{PressureSolver, WorldParams};
use crate::reduce;
use crate::resolution::Resolution;
use crate::solids::Solids;
use crate::FrothError;
use froth_nsearch::Grid;
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// Everything a checkpoint holds: the persistent state of every subsystem. Borrowed from a
/// running world by `World::state`, owned when read back (`World::restore`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State<'a> {
    pub time: f64,
    pub counters: Cow<'a, Counters>,
    pub liquid: Cow<'a, LiquidState>,
    pub emitters: Cow<'a, EmitterState>,
    /// Every body's pose (translation, rotation).
    pub bodies: Vec<(DVec3, DQuat)>,
    pub carbonation: Cow<'a, CarbonationState>,
}

impl State<'_> {
    /// The state with everything it borrows copied (to keep it past the world).
    pub fn into_owned(self) -> State<'static> {
        State {
            time: self.time,
            counters: Cow::Owned(self.counters.into_owned()),
            liquid: Cow::Owned(self.liquid.into_owned()),
            emitters: Cow::Owned(self.emitters.into_owned()),
            bodies: self.bodies,
            carbonation: Cow::Owned(self.carbonation.into_owned()),
        }
    }
}

/// DFSPH's step limit from its pressure: dt <= PRESSURE_COURANT d / sqrt(p^), with p^ = |g| H
/// the hydrostatic pressure (p^ = p / rho [m^2/s^2]) at the foot of the liquid's height H along
/// gravity, from its lowest particle to its highest (sqrt(p / rho) is the speed that pressure
/// can give the liquid).
///
/// The constant-density solve is linear in the velocities, and the walls' share of the density
/// bends sharply within a particle radius of a wall (`liquid::pressure`, `solids::volume`). In a
/// deep, disordered liquid the pressure's impulses over a step, proportional to dt p^, do not
/// cancel exactly at the wall layer, and the displacements they leave grow as dt^2 p^. Past a
/// threshold the squeeze they cause at a floor or a corner feeds on itself: the physical stout
/// (r = 0.8 mm, 0.126 m of beer, p^ = 1.24 m^2/s^2 at the floor) was stable with steps of
/// 0.7 ms and jittered with 1 ms, its corner's particles squeezed to +58 %. The threshold
/// goes as dt sqrt(p^): from the same settled state, half gravity was stable at 1 ms and double
/// gravity unstable at 0.7 ms (docs/reproduction.md, "Long steps squeezed the floor and the
/// corner"). Measured stable up to dt sqrt(p^) = 0.49 d and unstable from 0.69 d; 0.4 leaves a
/// margin. Independent of the CFL number: it is a stability limit, not an accuracy one, and
/// a run at cfl 1 would otherwise step past it. It binds only deep liquid at fine resolution.
///
/// The hydrostatic pressure rather than the solve's own: in a column at rest (r = 5 mm, 0.15 m)
/// the solve's accumulated pressure swung from step to step, its maximum between 0.3 and 8.9
/// m^2/s^2 over 60 steps against a hydrostatic 1.5, and the step would have jumped with it.
const PRESSURE_COURANT: f64 = 0.4;

pub struct World {
    params: WorldParams,
    res: Resolution,
    liquid: Liquid,
    solids: Solids,
    emitters: Emitters,
    carbonation: Carbonation,
    time: f64,
    counters: Counters,
    /// Largest speed the guard lets a particle reach [m/s], and what sets the scale (for its
    /// messages).
    speed_limit: f64,
    speed_scale: String,
    /// Set when a step failed: the state is then that of a half-done step.
    failed: Option<String>,
    /// The liquid's neighbour lists match its positions (a frozen step then skips them).
    topology_fresh: bool,
    threads: usize,
    pool: std::sync::Arc<rayon::ThreadPool>,
}

/// Threads a world uses for a request of `requested` (0: all cores): never more than the
/// machine's cores, which is where more threads stop helping.
pub fn effective_threads(requested: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if requested == 0 {
        cores
    } else {
        requested.min(cores)
    }
}

impl World {
    /// A world at t = 0: liquid blocks filled, nucleation sites placed.
    pub fn new(params: WorldParams) -> Result<World, FrothError> {
        let mut w = World::build(params)?;
        let pool = std::sync::Arc::clone(&w.pool);
        pool.install(|| -> Result<(), FrothError> {
            let domain = (w.params.domain_min, w.params.domain_max);
            let liquid = &mut w.liquid;
            emitters::fill(
                &w.params.fluid_blocks,
                &w.res,
                &w.solids,
                domain,
                w.params.gravity,
                |p| liquid.spawn(p),
            );
            w.counters.gas_initial = w.gas_dissolved();
            if let Some(bp) = &w.params.bubbles {
                w.carbonation = Carbonation::new(&w.params, bp, &w.solids);
            }
            w.check_initial()
        })?;
        Ok(w)
    }

    /// A world in the saved `state` of a run of the same `params`.
    pub fn restore(params: WorldParams, state: State<'_>) -> Result<World, FrothError> {
        let mut w = World::build(params)?;
        let liquid = state.liquid.into_owned();
        liquid
            .particles
            .consistent_len()
            .map_err(|e| FrothError::State(format!("the liquid's {e}")))?;
        if let Some(&max) = liquid.particles.id.iter().max() {
            if max >= liquid.next_id {
                return Err(FrothError::State(format!(
                    "a liquid particle has id {max}, not below the next id {}",
                    liquid.next_id
                )));
            }
        }
        if let Some(&g) = liquid
            .particles
            .guide
            .iter()
            .chain(&liquid.particles.jet)
            .find(|&&g| g as usize > w.emitters.pours.len())
        {
            return Err(FrothError::State(format!(
                "a liquid particle is guided or marked by pour {g}, the scene has {}",
                w.emitters.pours.len()
            )));
        }
        let carb = state.carbonation.into_owned();
        carb.bubbles
            .consistent_len()
            .map_err(|e| FrothError::State(format!("the bubbles' {e}")))?;
        carb.sites
            .consistent_len()
            .map_err(|e| FrothError::State(format!("the sites' {e}")))?;
        if carb
            .sites
            .body
            .iter()
            .any(|&b| b as usize >= w.solids.bodies.len())
        {
            return Err(FrothError::State(
                "a nucleation site is on a solid the scene does not have".into(),
            ));
        }
        if w.params.bubbles.is_none() && !(carb.bubbles.is_empty() && carb.sites.is_empty()) {
            return Err(FrothError::State("it has bubbles, the scene none".into()));
        }
        w.emitters.restore(state.emitters.into_owned())?;
        w.solids.set_poses(&state.bodies)?;
        w.liquid.restore(liquid);
        w.carbonation.restore(carb);
        w.counters = state.counters.into_owned();
        w.time = state.time;
        let pool = std::sync::Arc::clone(&w.pool);
        pool.install(|| w.check_initial())?;
        Ok(w)
    }

    /// The world's parameters made into its subsystems, with no particles yet.
    fn build(params: WorldParams) -> Result<World, FrothError> {
        params.check()?;
        crate::estimate::Estimate::of(&params).check(params.memory_limit)?;
        let threads = effective_threads(params.threads);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| FrothError::Threads {
                threads,
                message: e.to_string(),
            })?;
        let pool = std::sync::Arc::new(pool);
        let lp = &params.liquid;
        let res = lp.resolution();
        let (solids, grid) = pool.install(|| -> Result<_, FrothError> {
            let solids = Solids::new(&params.solids, &res, 0.0)?;
            let grid =
                Grid::new(params.domain_min, params.domain_max, res.support()).map_err(|e| {
                    FrothError::InvalidParameter {
                        parameter: "liquid.particle_radius".into(),
                        value: format!("{} m", lp.particle_radius),
                        allowed: e.0,
                    }
                })?;
            Ok((solids, grid))
        })?;
        let (speed_scale, why) = guard::speed_scale(&params);
        Ok(World {
            res,
            liquid: Liquid::new(grid),
            solids,
            emitters: Emitters::new(&params.pours, &res),
            carbonation: Carbonation::empty(),
            time: 0.0,
            counters: Counters::default(),
            speed_limit: guard::SPEED_FACTOR * speed_scale,
            speed_scale: why,
            failed: None,
            topology_fresh: false,
            threads,
            pool,
            params,
        })
    }

    /// The persistent state, borrowed: what a checkpoint holds.
    pub fn state(&self) -> State<'_> {
        State {
            time: self.time,
            counters: Cow::Borrowed(&self.counters),
            liquid: Cow::Borrowed(&self.liquid.state),
            emitters: Cow::Borrowed(&self.emitters.state),
            bodies: self.solids.poses(),
            carbonation: Cow::Borrowed(&self.carbonation.state),
        }
    }

    pub fn params(&self) -> &WorldParams {
        &self.params
    }
    pub fn resolution(&self) -> &Resolution {
        &self.res
    }
    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.time
    }
    pub fn counters(&self) -> &Counters {
        &self.counters
    }
    /// Threads the world runs on (the request capped at the machine's cores).
    pub fn threads(&self) -> usize {
        self.threads
    }
    pub fn liquid(&self) -> &LiquidParticles {
        &self.liquid.state.particles
    }
    /// The liquid's particles, to change (tests and scripted set-ups; neighbours and densities
    /// are recomputed before they are next read).
    pub fn liquid_mut(&mut self) -> &mut LiquidParticles {
        self.liquid.moved();
        &mut self.liquid.state.particles
    }
    pub fn bubbles(&self) -> &BubbleParticles {
        &self.carbonation.state.bubbles
    }
    pub fn sites(&self) -> &Sites {
        &self.carbonation.state.sites
    }
    pub fn solids(&self) -> &Solids {
        &self.solids
    }
    pub fn n_liquid(&self) -> usize {
        self.liquid().len()
    }
    /// Dissolved gas held by the liquid [m^3 at 1 atm]: sum of gas * V0.
    pub fn gas_dissolved(&self) -> f64 {
        self.liquid().gas.iter().sum::<f64>() * self.res.volume
    }
    /// Rest volume of a liquid particle [m^3].
    pub fn particle_volume(&self) -> f64 {
        self.res.volume
    }
    pub fn particle_mass(&self) -> f64 {
        self.res.volume * self.params.liquid.rest_density
    }

    /// Physical density [kg/m^3] of each liquid particle at its current position.
    pub fn densities(&mut self) -> Vec<f64> {
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| {
            self.liquid
                .densities(&self.params.liquid, &self.res, &self.solids)
        })
    }

    /// Physical pressure [Pa] of each liquid particle (the last solve's accumulated pressure).
    pub fn pressures(&mut self) -> Vec<f64> {
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| {
            self.liquid
                .pressures(&self.params.liquid, &self.res, &self.solids)
        })
    }

    /// Runs `f` as stage `stage`, adding its wall time to the stage's timer.
    fn stage<R>(&mut self, stage: Stage, f: impl FnOnce(&mut Self) -> R) -> R {
        let clock = std::time::Instant::now();
        let r = f(self);
        self.counters
            .timings
            .add(stage, clock.elapsed().as_secs_f64());
        r
    }

    /// Advances by one time step of at most `max_dt` (the caller's frame limit; infinity for
    /// none) and returns it. `max_dt` must be at least `time_step.min`: a shorter step makes
    /// the pressure solve's dt^2 vanish against its factors and blow up.
    pub fn step(&mut self, max_dt: f64) -> Result<f64, FrothError> {
        let min_dt = self.params.time_step.min_dt;
        if !(max_dt >= min_dt) {
            return Err(FrothError::invalid_argument(
                "max_dt",
                max_dt,
                &format!("the longest step to take [s] must be at least time_step.min ({min_dt} s); inf: no limit"),
            ));
        }
        if let Some(why) = &self.failed {
            return Err(FrothError::State(format!(
                "an earlier step failed ({why}); restore a checkpoint or build the world again"
            )));
        }
        let pool = std::sync::Arc::clone(&self.pool);
        let r = pool.install(|| self.step_stages(max_dt));
        if let Err(e) = &r {
            self.failed = Some(e.to_string().lines().next().unwrap_or("").to_string());
        }
        r
    }

    /// Whether this step is one of the frozen liquid (`time_step.freeze_after`).
    pub fn frozen(&self) -> bool {
        self.time >= self.params.time_step.freeze_after
            && !self.solids.any_moving
            && self.emitters.active_speed(self.time) == 0.0
    }

    /// A step of the frozen liquid: at rest where it lies, only its gas (diffusion,
    /// degassing) and the bubbles move, in steps of `time_step.frozen_dt`.
    fn frozen_step(&mut self, limit: f64) -> Result<f64, FrothError> {
        if !self.topology_fresh {
            self.stage(Stage::Neighbours, |w| {
                w.liquid.update_neighbours(&w.res, &w.solids, false)
            });
            self.stage(Stage::Density, |w| w.liquid.compute_density(&w.res));
            self.topology_fresh = true;
        }
        let dt = self.params.time_step.frozen_dt.min(limit);
        for v in self.liquid.state.particles.v.iter_mut() {
            *v = DVec3::ZERO;
        }
        self.gas_and_bubbles(dt, true)?;
        self.time += dt;
        self.counters.steps += 1;
        self.counters.last_dt = dt;
        Ok(dt)
    }

    /// Stages 8-9 after the streams: gas diffusion (eq. (8)), degassing, the carbonation
    /// (`frozen`: a step of the frozen liquid).
    fn gas_and_bubbles(&mut self, dt: f64, frozen: bool) -> Result<(), FrothError> {
        self.stage(Stage::GasDiffusion, |w| {
            w.liquid
                .diffuse_gas(&w.params.liquid, &w.res, &w.solids, dt)
        });
        self.stage(Stage::Degassing, |w| w.degas(dt));
        if self.params.bubbles.is_some() {
            self.carbonation_stages(dt, frozen)?;
        }
        Ok(())
    }

    /// The stages of one step, in order (docs/design/step.md).
    fn step_stages(&mut self, limit: f64) -> Result<f64, FrothError> {
        if self.frozen() {
            return self.frozen_step(limit);
        }
        self.topology_fresh = false;
        let sort = self.counters.steps % self.params.sort_interval.max(1) as u64 == 0;
        // 1-2. neighbourhood, density and factor
        self.stage(Stage::Neighbours, |w| {
            w.liquid.update_neighbours(&w.res, &w.solids, sort)
        });
        self.stage(Stage::Density, |w| w.liquid.compute_density(&w.res));
        // 3-4. time step; the bodies' velocities over it enter the solid contacts
        let dt = self.stage(Stage::TimeStep, |w| w.time_step(limit));
        self.stage(Stage::Bodies, |w| w.bodies_over(dt));
        // 5. divergence-free solve
        self.stage(Stage::DivergenceSolve, |w| {
            w.pressure_solve(Phase::Divergence, dt)
        });
        self.guard_liquid(Stage::DivergenceSolve, dt)?;
        // 6-7. non-pressure accelerations, predicted velocities; pressure
        self.stage(Stage::NonPressure, |w| w.predict(dt));
        self.stage(Stage::PressureSolve, |w| {
            w.pressure_solve(Phase::Density, dt)
        });
        self.guard_liquid(Stage::PressureSolve, dt)?;
        self.guard_compression(dt)?;
        // 8. guided streams, gas diffusion (eq. (8)), degassing
        self.stage(Stage::Streams, |w| w.guide_streams());
        // 9. carbonation
        self.gas_and_bubbles(dt, false)?;
        // 10. advect, move bodies and emit, remove what left the domain
        self.stage(Stage::Advect, |w| w.liquid.advect(&w.solids, dt));
        self.guard_liquid(Stage::Advect, dt)?;
        self.stage(Stage::Emit, |w| w.move_bodies_and_emit(dt));
        self.stage(Stage::Remove, |w| w.remove_escaped());
        self.time += dt;
        self.counters.steps += 1;
        self.counters.last_dt = dt;
        Ok(dt)
    }

    /// Stage 4: the bodies' velocities over [t, t + dt] (from their scripted poses) enter the
    /// solid contacts.
    fn bodies_over(&mut self, dt: f64) {
        if self.solids.any_moving {
            self.solids.set_velocities(self.time, dt);
            self.liquid.update_contacts(&self.solids);
        }
    }

    /// Stages 5 and 7: one phase of the pressure solve, its figures into the counters.
    fn pressure_solve(&mut self, phase: Phase, dt: f64) {
        let rep =
            self.liquid
                .pressure_solve(&self.params.liquid, phase, &self.res, &self.solids, dt);
        let (Some(rep), c) = (rep, &mut self.counters) else {
            return;
        };
        match phase {
            Phase::Divergence => {
                c.divergence_iterations = rep.iterations;
                c.divergence_error = rep.error;
            }
            Phase::Density => {
                c.density_iterations = rep.iterations;
                c.density_error = rep.error;
                c.worst_density_error = c.worst_density_error.max(rep.error);
                if rep.over_tolerance {
                    c.steps_over_tolerance += 1;
                }
            }
        }
    }

    /// Stage 6: gravity, viscosity, wall friction, surface tension -> predicted velocities.
    fn predict(&mut self, dt: f64) {
        let g = self.params.gravity;
        self.liquid
            .predict(&self.params.liquid, g, &self.res, &self.solids, dt);
    }

    /// Stage 8: stream particles near their nozzle keep its velocity.
    fn guide_streams(&mut self) {
        let p = &mut self.liquid.state.particles;
        self.emitters.guide(self.time, &p.x, &mut p.v, &mut p.guide);
    }

    /// Stage 8: the free surface gives its excess gas to the air.
    fn degas(&mut self, dt: f64) {
        if self.params.liquid.degassing_rate > 0.0 {
            let lost = self.liquid.degas(&self.params.liquid, &self.res, dt);
            self.counters.gas_degassed += lost;
            self.counters.gas_released += lost;
        }
    }

    /// Stage 10: bodies to their poses at t + dt; the streams lay their new layers.
    fn move_bodies_and_emit(&mut self, dt: f64) {
        self.solids.move_to(self.time + dt);
        let (liquid, counters, v0) = (&mut self.liquid, &mut self.counters, self.res.volume);
        self.emitters.emit(self.time, dt, |p| {
            counters.emitted += 1;
            counters.gas_emitted += p.gas * v0;
            liquid.spawn(p);
        });
    }

    /// Stage 10: particles outside the domain are removed, with the gas they carry.
    fn remove_escaped(&mut self) {
        let (lo, hi) = (self.params.domain_min, self.params.domain_max);
        let (removed, gas) = self.liquid.remove_outside(lo, hi, self.res.volume);
        if removed > 0 {
            self.counters.gas_removed += gas;
            self.counters.removed += removed;
        }
    }

    /// Stage 9 (with nucleation): the air the streams entrain where the liquid stops them
    /// (`entrainment`) becomes bubbles, added at the commit point.
    fn entrain(&mut self) {
        let Some(bp) = self.params.bubbles.as_ref() else {
            return;
        };
        if !bp.entrainment.enabled || self.emitters.pours.is_empty() {
            return;
        }
        let set = entrainment::Setting {
            params: &bp.entrainment,
            pours: &self.emitters.pours,
            gravity: self.params.gravity,
            volume: self.res.volume,
            spacing: self.res.spacing,
            seed: self.params.seed,
            solids: &self.solids,
        };
        let p = &mut self.liquid.state.particles;
        let stream = entrainment::Stream {
            x: &p.x,
            v: &p.v,
            jet: &mut p.jet,
        };
        let (carb, counters) = (&mut self.carbonation, &mut self.counters);
        entrainment::entrain(&set, &mut self.emitters.state.entrained, stream, |e| {
            counters.entrained += 1;
            counters.gas_emitted += e.gas;
            carb.spawn_entrained(e);
        });
    }

    /// Stage 9: the carbonation's stages, in order (`carbonation`'s module comment).
    fn carbonation_stages(&mut self, dt: f64, frozen: bool) -> Result<(), FrothError> {
        // The stages' view of the world (a macro: each closure borrows its own fields).
        macro_rules! env {
            ($w:expr) => {
                carbonation::Env {
                    params: &$w.params,
                    bubbles: $w.params.bubbles.as_ref().expect("the scene has bubbles"),
                    res: &$w.res,
                    solids: &$w.solids,
                    step: $w.counters.steps,
                    time: $w.time,
                    dt,
                    frozen,
                }
            };
        }
        self.stage(Stage::BubbleGrid, |w| {
            let env = env!(w);
            w.carbonation.grid(&env, &mut w.counters)
        })?;
        self.stage(Stage::Sample, |w| {
            let env = env!(w);
            w.carbonation.sample(&w.liquid, &env)
        });
        self.stage(Stage::Transfer, |w| {
            let env = env!(w);
            w.carbonation.transfer(&mut w.liquid, &env)
        });
        self.guard_bubbles(Stage::Transfer, dt)?;
        self.stage(Stage::Nucleate, |w| {
            let env = env!(w);
            w.carbonation.nucleate(&env, &mut w.counters);
            w.entrain();
        });
        self.stage(Stage::Pairs, |w| {
            let env = env!(w);
            w.carbonation.pairs(&env)
        });
        self.stage(Stage::Motion, |w| {
            let env = env!(w);
            w.carbonation.motion(&env, &mut w.counters)
        });
        self.guard_bubbles(Stage::Motion, dt)?;
        self.stage(Stage::Coupling, |w| {
            let env = env!(w);
            w.carbonation.coupling(&mut w.liquid, &env)
        });
        if self
            .params
            .bubbles
            .as_ref()
            .is_some_and(|b| b.two_way_coupling)
        {
            self.guard_liquid(Stage::Coupling, dt)?;
        }
        self.stage(Stage::Events, |w| {
            let env = env!(w);
            w.carbonation.events(&env, &mut w.counters)
        });
        self.stage(Stage::Commit, |w| {
            let env = env!(w);
            w.carbonation.commit(&env, &mut w.counters)
        });
        Ok(())
    }

    /// CFL: dt = cfl * 0.4 * d / v_max (Bender & Koschier's form), v_max including what gravity
    /// adds over one step and the moving bodies; WCSPH also obeys the sound-speed limit, DFSPH
    /// the pressure limit (PRESSURE_COURANT). The frame limit is met in equal steps, so the
    /// step does not change at a frame.
    fn time_step(&self, limit: f64) -> f64 {
        let ts = &self.params.time_step;
        let d = self.res.spacing;
        let v = &self.liquid().v;
        let mut vmax = reduce::max(v.len(), 0.0, |i| v[i].length());
        if self.solids.any_moving {
            // Over the longest step this one can be: the bodies have no velocities for it yet.
            vmax = vmax.max(self.solids.speed_over(self.time, ts.max_dt.min(limit)));
        }
        vmax = vmax.max(self.emitters.active_speed(self.time));
        vmax += self.params.gravity.length() * self.counters.last_dt.max(ts.min_dt);
        let mut dt = if vmax > 0.0 {
            ts.cfl * 0.4 * d / vmax
        } else {
            ts.max_dt
        };
        match self.params.liquid.pressure {
            PressureSolver::Wcsph { speed_of_sound, .. } => {
                dt = dt.min(ts.cfl * 0.4 * d / (speed_of_sound + vmax));
            }
            PressureSolver::Dfsph { .. } => {
                let g = self.params.gravity.length();
                let x = &self.liquid().x;
                if g > 0.0 && !x.is_empty() {
                    let up = -self.params.gravity / g;
                    let (bottom, top) = reduce::range(x.len(), |i| x[i].dot(up));
                    let p_hat = g * (top - bottom);
                    if p_hat > 0.0 {
                        dt = dt.min(PRESSURE_COURANT * d / p_hat.sqrt());
                    }
                }
            }
        }
        dt = dt.clamp(ts.min_dt, ts.max_dt);
        if dt >= limit {
            return limit;
        }
        if limit > 1e9 * dt {
            // No limit (inf), or one so far that equal steps would differ from dt by less
            // than 1e-9 (and limit / dt could overflow).
            return dt;
        }
        // The rest of the way to the limit in equal steps. Splitting only the last two steps
        // (as before) made the step jump at every frame: the constant-density solve corrects
        // the density error left within its tolerance by a velocity of about error * h / dt,
        // so a halved step doubled it, and every frame a still column was written at twice
        // its speed (tests/hydrostatic.rs). The relative margin keeps rounding (a limit of
        // 33.000000001 steps) from adding a step.
        let n = (limit / dt * (1.0 - 1e-9)).ceil().max(1.0);
        limit / n
    }

    /// The guard on the liquid after `stage`: positions, velocities and gas finite, speeds
    /// below the limit.
    fn guard_liquid(&self, stage: Stage, dt: f64) -> Result<(), FrothError> {
        let p = self.liquid();
        match guard::first_bad(
            &p.x,
            &p.v,
            Some(&p.gas),
            self.speed_limit,
            &self.speed_scale,
        ) {
            None => Ok(()),
            Some((i, problem)) => Err(self.diverged(stage, Some(Kind::Liquid), i, problem, dt)),
        }
    }

    /// The guard on the bubbles after `stage`.
    fn guard_bubbles(&self, stage: Stage, dt: f64) -> Result<(), FrothError> {
        let b = self.bubbles();
        match guard::first_bad(
            &b.x,
            &b.v,
            Some(&b.gas),
            self.speed_limit,
            &self.speed_scale,
        ) {
            None => Ok(()),
            Some((i, problem)) => Err(self.diverged(stage, Some(Kind::Bubble), i, problem, dt)),
        }
    }

    /// The guard on the liquid as a whole after the pressure solve: a mean compression above
    /// `guard::MAX_MEAN_COMPRESSION` is a failed run.
    fn guard_compression(&self, dt: f64) -> Result<(), FrothError> {
        let e = self.counters.density_error;
        if e.is_finite() && e <= guard::MAX_MEAN_COMPRESSION {
            return Ok(());
        }
        let problem = format!(
            "the liquid is compressed by {:.1} % on average (a liquid stays within a few per cent; the limit is {:.0} %)",
            100.0 * e,
            100.0 * guard::MAX_MEAN_COMPRESSION
        );
        Err(self.diverged(Stage::PressureSolve, None, 0, problem, dt))
    }

    fn diverged(
        &self,
        stage: Stage,
        kind: Option<Kind>,
        i: usize,
        problem: String,
        dt: f64,
    ) -> FrothError {
        let (cause, suggestion) = guard::diagnose(
            &self.params,
            stage,
            kind,
            dt,
            self.speed_limit / guard::SPEED_FACTOR,
        );
        let (id, position, velocity, neighbours) = match kind {
            Some(Kind::Liquid) => {
                let p = self.liquid();
                (
                    p.id[i],
                    p.x[i],
                    p.v[i],
                    guard::nearest(&p.x, &p.v, &p.id, i),
                )
            }
            Some(Kind::Bubble) => {
                let b = self.bubbles();
                (
                    b.id[i],
                    b.x[i],
                    b.v[i],
                    guard::nearest(&b.x, &b.v, &b.id, i),
                )
            }
            None => (0, DVec3::ZERO, DVec3::ZERO, Vec::new()),
        };
        FrothError::Diverged(Box::new(Divergence {
            step: self.counters.steps,
            time: self.time,
            stage,
            kind,
            id,
            position,
            velocity,
            problem,
            neighbours,
            cause,
            suggestion,
        }))
    }

    /// The guard on a world before its first step (or after a restore): nothing a frame would
    /// show may already be broken.
    fn check_initial(&self) -> Result<(), FrothError> {
        self.guard_liquid(Stage::Neighbours, 0.0)?;
        self.guard_bubbles(Stage::Commit, 0.0)?;
        let p = self.liquid();
        if let Some(i) =
            (0..p.len()).find(|&i| !(p.p_density[i].is_finite() && p.p_divergence[i].is_finite()))
        {
            return Err(self.diverged(
                Stage::Neighbours,
                Some(Kind::Liquid),
                i,
                "its pressure is not finite".into(),
                0.0,
            ));
        }
        Ok(())
    }

    /// Adds a bubble (scripted scenes and tests); its gas counts as brought in by an emitter.
    /// Returns its id.
    pub fn add_bubble(
        &mut self,
        x: DVec3,
        v: DVec3,
        radius: f64,
        dry: bool,
    ) -> Result<u64, FrothError> {
        let (lo, hi) = (self.params.domain_min, self.params.domain_max);
        if self.params.bubbles.is_none() {
            return Err(FrothError::invalid_argument(
                "add_bubble",
                "a bubble",
                "the scene has no [bubbles] section",
            ));
        }
        if !x.is_finite() || !crate::liquid::inside(x, lo, hi) {
            return Err(FrothError::invalid_argument(
                "position",
                format!("{x} m"),
                &format!("a bubble must start inside the domain {lo} .. {hi} m"),
            ));
        }
        let largest = 0.1f64.min(0.25 * (hi - lo).min_element());
        if !(radius > 0.0 && radius <= largest) {
            return Err(FrothError::invalid_argument(
                "radius",
                format!("{radius} m"),
                &format!("a bubble's radius must be in (0, {largest}] m (0.1 m or a quarter of the domain)"),
            ));
        }
        if !v.is_finite() || v.length() > self.speed_limit {
            return Err(FrothError::invalid_argument(
                "velocity",
                format!("{v} m/s"),
                &format!(
                    "must be finite and at most the guard's limit of {} m/s",
                    self.speed_limit
                ),
            ));
        }
        let gas = volume_of(radius);
        // A dry bubble comes with the films of foam as it forms.
        let film = if dry {
            self.params
                .bubbles
                .as_ref()
                .map_or(0.0, |b| b.foam_liquid_fraction * gas)
        } else {
            0.0
        };
        let id = self.carbonation.add(Bubble {
            x,
            v,
            gas,
            film,
            dry,
            ..Default::default()
        });
        self.counters.gas_emitted += gas;
        self.counters.liquid_to_foam += film;
        Ok(id)
    }

    /// Sets the liquid particles' velocities [m/s], in the store's order (that of
    /// `liquid().v`), from the next step on. Each must be finite and within the guard's speed
    /// limit, as the engine's own are.
    pub fn set_liquid_velocities(&mut self, v: &[DVec3]) -> Result<(), FrothError> {
        same_length("velocities", v.len(), self.n_liquid(), "liquid particle")?;
        self.check_speeds("velocities", v)?;
        self.liquid.state.particles.v.copy_from_slice(v);
        Ok(())
    }
    /// Sets the bubbles' velocities [m/s], in the store's order (that of `bubbles().v`), from
    /// the next step on, with the same checks as the liquid's.
    pub fn set_bubble_velocities(&mut self, v: &[DVec3]) -> Result<(), FrothError> {
        same_length(
            "bubble velocities",
            v.len(),
            self.bubbles().len(),
            "bubbles",
        )?;
        self.check_speeds("bubble velocities", v)?;
        self.carbonation.state.bubbles.v.copy_from_slice(v);
        Ok(())
    }
    /// Sets the liquid particles' dissolved gas (gas volume at 1 atm per liquid volume, like
    /// `liquid().gas`), from the next step on. Each value must be finite and at least 0. The
    /// change is gas brought in (or taken out) from outside: it goes into `gas_emitted`, so
    /// the gas budget (`gas_total = gas_initial + gas_emitted`) still holds.
    pub fn set_liquid_gas(&mut self, gas: &[f64]) -> Result<(), FrothError> {
        same_length("gas", gas.len(), self.n_liquid(), "liquid particle")?;
        if let Some((i, g)) = gas
            .iter()
            .enumerate()
            .find(|(_, g)| !(g.is_finite() && **g >= 0.0))
        {
            return Err(FrothError::invalid_argument(
                "gas",
                format!("{g} at index {i}"),
                "dissolved gas is a finite volume fraction, at least 0",
            ));
        }
        let before: f64 = self.liquid().gas.iter().sum();
        let after: f64 = gas.iter().sum();
        self.counters.gas_emitted += (after - before) * self.res.volume;
        self.liquid.state.particles.gas.copy_from_slice(gas);
        Ok(())
    }
    fn check_speeds(&self, what: &'static str, v: &[DVec3]) -> Result<(), FrothError> {
        match v
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && v.length() <= self.speed_limit))
        {
            Some((i, v)) => Err(FrothError::invalid_argument(
                what,
                format!("{v} m/s at index {i}"),
                &format!(
                    "each must be finite and at most the guard's limit of {} m/s",
                    self.speed_limit
                ),
            )),
            None => Ok(()),
        }
    }

    /// Gas in bubbles [m^3 at 1 atm].
    pub fn gas_in_bubbles(&self) -> f64 {
        self.bubbles().gas.iter().sum()
    }
    /// Gas collected at nucleation sites towards their next bubble [m^3 at 1 atm].
    pub fn gas_at_sites(&self) -> f64 {
        self.sites().collected.iter().sum()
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
        let b = self.bubbles();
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

/// An array given for a store's column must have one value per row.
fn same_length(what: &'static str, got: usize, want: usize, rows: &str) -> Result<(), FrothError> {
    if got == want {
        Ok(())
    } else {
        Err(FrothError::invalid_argument(
            what,
            format!("{got} values"),
            &format!("one per {rows} ({want})"),
        ))
    }
}
