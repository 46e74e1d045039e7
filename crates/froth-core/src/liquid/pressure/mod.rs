//! Pressure: the solvers that keep the liquid incompressible, chosen by `PressureSolver`.
//!
//! - `dfsph`: divergence-free SPH (Bender & Koschier 2015, 2017), solved by an active-set
//!   conjugate gradient (docs/design/pressure-solver.md): a divergence-free solve on the
//!   step's velocities (stage 5) and a constant-density solve on the predicted ones (stage 7);
//! - `wcsph`: weakly compressible SPH with the Tait equation of state (stage 7 only).
//!
//! `solve` is the one place that dispatches on the solver.

pub mod coarse;
pub mod dfsph;
pub mod packed;
pub mod wcsph;

use super::{pressure_dv, Ctx, Scratch};
use crate::params::PressureSolver;
use crate::reduce;
use dfsph::{Mode, SolveSettings};
use glam::DVec3;
use rayon::prelude::*;

/// Minimum neighbour count for the divergence solve to act on a particle (Bender & Koschier).
const DIVERGENCE_MIN_NEIGHBORS: u32 = 20;

/// Below this many particles the coarse-grid correction is not made: a small liquid is a few
/// layers deep and Jacobi converges about as fast. The ale preview (3,348 particles) with it
/// from 2,048 on: 3.84 iterations a step at its frames after the pour against 3.74 without,
/// and 1.018x (1.013-1.023) the simulation time, two runs of each alternating.
const COARSE_MIN_PARTICLES: usize = 10_000;

/// Whether the coarse-grid correction pays: the liquid has at least
/// `COARSE_MIN_PARTICLES` (a small liquid is a few layers deep) and its fastest
/// predicted velocity moves by at most `courant` kernel supports in the step `dt`. Then the
/// constant-density solve's error is the smooth kind the correction takes out: a liquid
/// nearly at rest carries its weight from step to step, the pressure changes little and
/// smoothly, and Jacobi takes it one particle layer an iteration (the benchmark's 100k dam
/// break from rest: 12.9 iterations a step over 0.1 s, 8.5 with the correction while it is
/// slow). In a flow the step is the CFL's, a Courant number of 0.2 cfl in supports (0.4 cfl
/// in particle spacings; the benchmark's cfl is 1), its solves converge in a few iterations
/// whatever the preconditioner, and the correction's making (about four passes over the
/// neighbours) would be a loss: from the benchmark's 100k dam break at 0.25 s, made whenever
/// two Jacobi iterations had not converged, 41 times in 60 steps for 3.85 iterations a step
/// against 3.93 without.
fn coarse_pays(v: &[DVec3], dt: f64, support: f64, courant: f64) -> bool {
    if courant <= 0.0 || v.len() < COARSE_MIN_PARTICLES {
        return false;
    }
    let vmax = reduce::max(v.len(), 0.0, |i| v[i].length());
    vmax * dt <= courant * support
}

/// Which of a step's two pressure solves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Stage 5: make the current velocities divergence free (DFSPH only).
    Divergence,
    /// Stage 7: keep the density at rest under the predicted velocities.
    Density,
}

/// What a solve did.
#[derive(Clone, Copy, Debug, Default)]
pub struct Report {
    pub iterations: usize,
    /// Mean relative density error (density phase) or density change (divergence phase).
    pub error: f64,
    /// The solve stopped at its iteration limit above its tolerance.
    pub over_tolerance: bool,
}

/// The pressure fields a solve warm-starts from and accumulates into (p^ form).
pub struct Pressures<'a> {
    pub density: &'a mut [f64],
    pub divergence: &'a mut [f64],
}

/// Runs one phase of the chosen solver. On entry `v` holds the velocities the phase corrects
/// (stage 5: the step's velocities; stage 7: anything, `scratch.v_star` holds the predicted
/// ones); on return the corrected velocities. `None`: the solver has no such phase.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    solver: &PressureSolver,
    phase: Phase,
    ctx: &Ctx,
    scratch: &mut Scratch,
    v: &mut [DVec3],
    p: Pressures,
    work: &mut dfsph::Work,
    rest_density: f64,
    dt: f64,
) -> Option<Report> {
    match (solver, phase) {
        (
            PressureSolver::Dfsph {
                divergence_solve,
                max_density_error,
                max_divergence_error,
                min_iterations,
                max_iterations,
                warm_start,
                coarse_courant,
            },
            phase,
        ) => {
            let (tolerance, field, mode) = match phase {
                Phase::Divergence => {
                    if !divergence_solve {
                        return None;
                    }
                    scratch.v_star.copy_from_slice(v);
                    let mode = Mode::Divergence {
                        n_neighbors: &scratch.n_neighbors,
                        min_neighbors: DIVERGENCE_MIN_NEIGHBORS,
                    };
                    (*max_divergence_error, p.divergence, mode)
                }
                Phase::Density => (
                    *max_density_error,
                    p.density,
                    Mode::Density(&scratch.density),
                ),
            };
            if !warm_start {
                field.iter_mut().for_each(|p| *p = 0.0);
            }
            let settings = SolveSettings {
                tolerance,
                min_iterations: *min_iterations,
                max_iterations: *max_iterations,
                // The divergence solve meets its tolerance in one iteration or two.
                coarse: phase == Phase::Density
                    && coarse_pays(&scratch.v_star, dt, ctx.kernel.support(), *coarse_courant),
            };
            let rep = dfsph::solve(
                ctx,
                mode,
                &scratch.alpha,
                &scratch.v_star,
                v,
                field,
                &mut scratch.residual,
                work,
                dt,
                &settings,
            );
            Some(Report {
                iterations: rep.iterations,
                error: rep.error,
                over_tolerance: rep.error > tolerance,
            })
        }
        (PressureSolver::Wcsph { .. }, Phase::Divergence) => None,
        (
            PressureSolver::Wcsph {
                speed_of_sound,
                exponent,
            },
            Phase::Density,
        ) => {
            wcsph::equation_of_state(
                &scratch.density,
                p.density,
                rest_density,
                *speed_of_sound,
                *exponent,
            );
            let p_hat: &[f64] = p.density;
            let vs = &scratch.v_star;
            v.par_iter_mut()
                .enumerate()
                .for_each(|(i, vi)| *vi = vs[i] + pressure_dv(ctx, p_hat, dt, i));
            let rho = &scratch.density;
            let n = rho.len();
            Some(Report {
                iterations: 1,
                error: reduce::sum(n, |i| (rho[i] - 1.0).max(0.0)) / n.max(1) as f64,
                over_tolerance: false,
            })
        }
    }
}
