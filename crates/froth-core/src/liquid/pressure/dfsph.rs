//! Divergence-free SPH (Bender & Koschier 2015, "Divergence-free smoothed particle hydrodynamics";
//! 2017, "Divergence-free SPH for incompressible and viscous fluids", IEEE TVCG 23(3)).
//!
//! Both solves find a pressure field p^ >= 0 such that the corrected velocities
//! v = v* + dv(p^) (see `liquid::pressure_dv`) leave no particle compressed:
//!   constant density:  e_i = rho~_i + dt Drho~_i/Dt (v) - 1
//!   divergence free:   e_i = dt Drho~_i/Dt (v)
//! with p^ >= 0, e <= 0 and p^ e = 0 (liquid may expand at a free surface, never compress).
//! The linearised map from p^ to e is -dt^2 J J^T with J the Jacobian of the densities with
//! respect to the positions: symmetric positive definite, because the pressure force is the
//! energy-consistent one. We solve it by an active-set method: the particles compressed under
//! v* form the active set; a preconditioned conjugate-gradient solve (Jacobi preconditioner,
//! the DFSPH factor alpha_i = 1 / (J J^T)_ii, and in a slow liquid's constant-density solve a
//! coarse-grid correction besides, `coarse`) makes e vanish there; particles whose pressure
//! came out negative leave the set, compressed ones outside join it, and the solve repeats
//! from its last pressure (at most a few rounds). Each CG iteration costs the same two passes
//! over the neighbours as a Jacobi iteration of Bender & Koschier's solver, but converges in
//! far fewer: Jacobi needs a relaxation below 2 / lambda_max(D^-1 A), which deep columns and
//! walls push below 0.5 (relaxed Jacobi at 0.8 diverged in a 30-layer column, at 0.5 it crept).
//! The error is the mean over all particles of |e_i| in the active set and max(e_i, 0) outside.
//! Warm start: the accumulated p^ of the previous step is the first guess (a physical pressure,
//! p^ = rho0 p / rho^2, so it carries over when dt changes); initial blocks start hydrostatic.

use crate::liquid::pressure::packed::{self, PosScalar, PosVector};
use crate::liquid::{self, Ctx};
use crate::reduce;
use glam::DVec3;
use rayon::prelude::*;

#[derive(Clone, Copy, Debug)]
pub enum Mode<'a> {
    /// Constant density: needs the current rho~.
    Density(&'a [f64]),
    /// Divergence free: particles with fewer than `min_neighbors` neighbours are left out (a
    /// splash particle has no meaningful divergence), as in Bender & Koschier.
    Divergence {
        n_neighbors: &'a [u32],
        min_neighbors: u32,
    },
}

#[derive(Clone, Copy, Debug, Default)]
pub struct SolveReport {
    pub iterations: usize,
    pub error: f64,
}

pub struct SolveSettings {
    pub tolerance: f64,
    pub min_iterations: usize,
    pub max_iterations: usize,
    /// Precondition with the coarse-grid correction (`coarse`) besides Jacobi
    /// (`pressure::coarse_pays` decides).
    pub coarse: bool,
}

/// Runs one solve. `v_star` is the velocity before pressure; on return `v` holds v* + dv(p)
/// for the final pressure `p`. `residual` and `work` are scratch of the particle count.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    ctx: &Ctx,
    mode: Mode,
    alpha: &[f64],
    v_star: &[DVec3],
    v: &mut [DVec3],
    p: &mut [f64],
    residual: &mut [f64],
    work: &mut Work,
    dt: f64,
    s: &SolveSettings,
) -> SolveReport {
    let n = v.len();
    let mut report = SolveReport::default();
    if n == 0 {
        return report;
    }
    work.resize(n);
    work.packed.pack(ctx.x, v_star);
    let dt2 = dt * dt;
    // The first active set: the particles compressed at zero pressure and, in the density
    // solve, those that carried pressure last step unless they are expanded by more than
    // WARM_BAND (free-surface particles, short of neighbours). See WARM_BAND.
    residuals(ctx, mode, v_star, residual, dt, &work.packed);
    let b: &[f64] = residual;
    let band = match mode {
        Mode::Density(_) => Some(WARM_BAND),
        Mode::Divergence { .. } => None,
    };
    let mut all_zero = true;
    for (i, pi) in p.iter_mut().enumerate() {
        let warm = band.is_some_and(|w| pi.is_finite() && *pi > 0.0 && b[i] > -w);
        work.active[i] = b[i] > 0.0 || warm;
        if !work.active[i] || !pi.is_finite() {
            *pi = 0.0;
        }
        *pi = pi.max(0.0);
        all_zero &= *pi == 0.0;
    }
    // `app` = A p and `dvp` = dv(p) for the current p, kept up to date along the CG updates
    // (both are linear in p), so a round needs no extra pass to check the whole problem and the
    // final velocities need none either.
    let mut fresh = false;
    // No pressure to start from (a first step, no warm start, nothing compressed): A 0 = 0
    // and dv(0) = 0 without the two passes.
    if all_zero {
        work.dvp.par_iter_mut().for_each(|d| *d = DVec3::ZERO);
        work.app.par_iter_mut().for_each(|a| *a = 0.0);
        fresh = true;
    }
    let coarse = s.coarse;
    if coarse {
        work.coarse
            .build(ctx, &mut work.packed.scalar, &work.active, dt);
    }
    // Jacobi: z_i = r_i alpha_i / dt^2 (the inverse diagonal of A).
    let jacobi = |i: usize, r: f64| r * alpha[i] / dt2;
    let mut total = 0.0;
    for _round in 0..8 {
        if !fresh {
            apply(ctx, p, dt, &mut work.dvp, &mut work.app, &mut work.packed);
            fresh = true;
        }
        {
            let (active, app) = (&work.active, &work.app);
            work.r
                .par_iter_mut()
                .zip(work.z.par_iter_mut())
                .enumerate()
                .for_each(|(i, (r, z))| {
                    *r = if active[i] { b[i] - app[i] } else { 0.0 };
                    if !coarse {
                        *z = jacobi(i, *r);
                    }
                });
        }
        if coarse {
            work.coarse
                .precondition(&work.r, &work.active, jacobi, &mut work.z);
        }
        work.d.copy_from_slice(&work.z);
        let mut rz = dot(&work.r, &work.z);
        loop {
            let r = &work.r;
            let err = reduce::sum(n, |i| r[i].abs()) / n as f64;
            report.error = err;
            if (report.iterations >= s.min_iterations && err <= CG_TARGET * s.tolerance)
                || report.iterations >= s.max_iterations
            {
                break;
            }
            report.iterations += 1;
            // v is scratch here: it receives dv(d).
            apply(ctx, &work.d, dt, v, &mut work.ap, &mut work.packed);
            // d is zero outside the active set (so is r, hence z), so this is d . (A d) there.
            let dad = dot(&work.d, &work.ap);
            if dad <= 0.0 || !dad.is_finite() {
                break;
            }
            let step = rz / dad;
            {
                let (d, ap, active, dv_d) = (&work.d, &work.ap, &work.active, &*v);
                p.par_iter_mut()
                    .zip(work.r.par_iter_mut())
                    .zip(work.z.par_iter_mut())
                    .zip(work.app.par_iter_mut())
                    .zip(work.dvp.par_iter_mut())
                    .enumerate()
                    .for_each(|(i, ((((pi, r), z), app), dvp))| {
                        *pi += step * d[i];
                        *app += step * ap[i];
                        *dvp += step * dv_d[i];
                        if active[i] {
                            *r -= step * ap[i];
                        }
                        // (With the coarse correction, `precondition` makes z below.)
                        if !coarse {
                            *z = jacobi(i, *r);
                        }
                    });
            }
            let beta = if coarse {
                // The flexible (Polak-Ribiere) beta, z' . (r' - r) / (z . r): the coarse
                // solve is inexact, so the preconditioner is not quite the same linear map
                // from one iteration to the next. r' - r = -step A d on the active set, where
                // z' lives.
                work.coarse
                    .precondition(&work.r, &work.active, jacobi, &mut work.z);
                let rz_new = dot(&work.r, &work.z);
                let beta = -step * dot(&work.z, &work.ap) / rz;
                rz = rz_new;
                beta
            } else {
                let rz_new = dot(&work.r, &work.z);
                let beta = rz_new / rz;
                rz = rz_new;
                beta
            };
            {
                let z = &work.z;
                work.d
                    .par_iter_mut()
                    .enumerate()
                    .for_each(|(i, d)| *d = z[i] + beta * *d);
            }
        }
        // Complementarity: negative pressures leave, compressed particles outside join. The
        // error of the whole problem (not only of the linear solve) counts both kinds of
        // violation, so once no pressure had to be clamped (A p, hence the error, is exact) and
        // it meets the tolerance, the solve is done, even if particles joined: another round
        // would cost a pass over the neighbours to fix what the tolerance already accepts.
        // Every compressed particle outside joins (until 2026-12-17 only those compressed by more
        // than the tolerance did: those below it still counted in the error, and a solve whose
        // error they kept above the tolerance spent all its rounds without a CG iteration).
        work.clamped.clear();
        total = 0.0;
        for i in 0..n {
            let e = b[i] - work.app[i];
            if work.active[i] && p[i] < 0.0 {
                work.clamped.push((i as u32, -p[i]));
                p[i] = 0.0;
                work.active[i] = false;
            } else if !work.active[i] && e > 0.0 {
                work.active[i] = true;
            }
            total += if work.active[i] { e.abs() } else { e.max(0.0) };
        }
        if !work.clamped.is_empty() {
            // What the clamp can add to the error, at most (`clamp_bound`): if the error
            // with it still meets the CG's target (what the round after a fresh application
            // of A would check), the clamped pressure is accepted without that application
            // (two passes over the neighbours); the velocities follow it exactly by a sparse
            // update. Else another round.
            let bound = clamp_bound(ctx, &work.clamped, dt);
            if (total + bound) / n as f64 <= CG_TARGET * s.tolerance {
                unclamp_dv(ctx, &work.clamped, dt, &mut work.dvp);
                total += bound;
                break;
            }
            fresh = false;
        } else if total / n as f64 <= s.tolerance {
            break;
        }
        if report.iterations >= s.max_iterations {
            break;
        }
    }
    if !fresh {
        apply(ctx, p, dt, &mut work.dvp, &mut work.app, &mut work.packed);
        total = (0..n)
            .map(|i| {
                let e = b[i] - work.app[i];
                if p[i] > 0.0 {
                    e.abs()
                } else {
                    e.max(0.0)
                }
            })
            .sum();
    }
    // Final velocities; the error is that of the linearised complementarity problem.
    {
        let dvp = &work.dvp;
        v.par_iter_mut()
            .enumerate()
            .for_each(|(i, vi)| *vi = v_star[i] + dvp[i]);
    }
    report.error = total / n as f64;
    report
}

/// An upper bound on sum_i |(A dp)_i| for the clamp dp = the negative pressures `clamped`
/// (particle, |p|) set to zero: by the triangle inequality over `apply`'s two sums, a unit
/// pressure at k changes the residuals by at most
///   c_k = dt^2 (|g_k| (|g_k| + S_k) + sum_{m in N(k)} |V0 grad W_mk| (|g_m| + S_m)),
/// g the particle's G + grad Psi and S_m = sum_i |V0 grad W_im| <= sqrt(N_m sum_i
/// |V0 grad W_im|^2) (Cauchy-Schwarz, from the neighbour stage's sums). The error of the
/// whole problem is 1-Lipschitz in the residuals, so it grows by at most this over n.
///
/// Measured on the benchmark's 25k dam break (the column's first 0.1 s and 30 steps of its flow
/// from 0.25 s): the divergence solve clamped 216-933 pressures in 48 rounds, every one
/// accepted (bounds 1.8e-5 to 2.2e-4 over n, against a target of 9.5e-4); the constant-density
/// solve 24 of its 80 clamped rounds. Each of these had cost an application of A (two passes
/// over the neighbours) to check what the tolerance accepts anyway.
fn clamp_bound(ctx: &Ctx, clamped: &[(u32, f64)], dt: f64) -> f64 {
    // (|g_m| + S_m) of particle m.
    let reach = |m: usize| {
        let g = ctx.grad_all(m).length();
        let nn = ctx.row(m).0.len() as f64;
        g + (nn * ctx.sums[m].grad_square).sqrt()
    };
    let dt2 = dt * dt;
    clamped
        .iter()
        .map(|&(k, dp)| {
            let k = k as usize;
            let g = ctx.grad_all(k).length();
            let mut c = g * reach(k);
            for (m, grad) in liquid::pairs(ctx, k) {
                c += grad.length() * reach(m);
            }
            // A margin for rounding (the f32 pair scales, the sums' order).
            1.01 * dt2 * c * dp
        })
        .sum()
}

/// dv(p) after the clamp: the clamped pressures' own velocity changes taken back,
///   dv_m += -dt V0 grad W_mk dp_k (m a neighbour of k),  dv_k += -dt g_k dp_k,
/// with dp_k = |p_k| (the pressure went from -|p_k| to zero). In the clamped particles' order,
/// so any thread count gives the same.
fn unclamp_dv(ctx: &Ctx, clamped: &[(u32, f64)], dt: f64, dvp: &mut [DVec3]) {
    for &(k, dp) in clamped {
        let k = k as usize;
        dvp[k] -= ctx.grad_all(k) * (dt * dp);
        for (m, grad) in liquid::pairs(ctx, k) {
            // V0 grad W_mk = -V0 grad W_km.
            dvp[m] += grad * (dt * dp);
        }
    }
}

/// How far below zero a particle's residual at zero pressure may lie, in the constant-density
/// solve, for its warm-start pressure to be kept in the first active set (a predicted density
/// deficit of 5 %). Inside a liquid at rest v* compresses nothing (gravity's v* = g dt has no
/// divergence) and the densities scatter within the tolerance about rest, so about half the
/// bulk has b <= 0: taking only b > 0 threw away half the hydrostatic pressure every step, and
/// the benchmark's 25k column at rest needed 13.2 CG iterations a step to rebuild it (7.1 with
/// the band; 5.5 -> 4.0 over its flow). Keeping every particle with pressure fails the other
/// way: a free-surface particle short of neighbours (b of -0.1 to -0.5) cannot reach e = 0
/// without pulling, and the first step of an initial block spent 100 iterations.
///
/// The divergence solve keeps no band: its residual is a density change over one step, a few
/// 1e-4, so any band keeps every particle that carried pressure, expanded ones included, and
/// holds their divergence at zero: an expanded region can then not close up again. In the ale
/// preview the bulk of the pour sat at 0.79-0.83 of rest density with 500-1000 Pa and the mug
/// overflowed, 174 of 3,348 particles lost (`tests/test_pour.py`; a band on the current
/// density instead of the residual still lost 2 and kept the bulk at 0.86 mid-pour).
const WARM_BAND: f64 = 0.05;

/// The linear solve aims below the tolerance so that the complementarity error, which also
/// counts particles that changed sides, still meets it.
const CG_TARGET: f64 = 0.95;

/// Scratch vectors of the conjugate-gradient solve.
#[derive(Clone, Debug, Default)]
pub struct Work {
    coarse: super::coarse::Coarse,
    active: Vec<bool>,
    /// The pressures a round set from negative to zero: (particle, |p|).
    clamped: Vec<(u32, f64)>,
    app: Vec<f64>,
    dvp: Vec<DVec3>,
    r: Vec<f64>,
    z: Vec<f64>,
    d: Vec<f64>,
    ap: Vec<f64>,
    packed: Packed,
}

impl Work {
    fn resize(&mut self, n: usize) {
        self.active.resize(n, false);
        self.app.resize(n, 0.0);
        self.dvp.resize(n, DVec3::ZERO);
        self.r.resize(n, 0.0);
        self.z.resize(n, 0.0);
        self.d.resize(n, 0.0);
        self.ap.resize(n, 0.0);
    }
}

/// out = A p = -dt Drho~/Dt(dv(p)), the linear map from pressure to the residual's decrease.
/// `dv` receives the velocity changes dv(p). The two passes over the neighbours run on the
/// packed records of `packed` (`Work::pack` put the positions there for this solve):
///   dv_i = -dt (sum_j V0 p_j grad W_ij + p_i (G_i + grad Psi_i)),
///   out_i = -dt (dv_i . (G_i + grad Psi_i) - sum_j V0 dv_j . grad W_ij).
fn apply(ctx: &Ctx, p: &[f64], dt: f64, dv: &mut [DVec3], out: &mut [f64], pk: &mut Packed) {
    pk.scalar
        .par_iter_mut()
        .zip(p.par_iter())
        .for_each(|(r, &pi)| r.0[3] = pi);
    let scalar: &[PosScalar] = &pk.scalar;
    dv.par_iter_mut()
        .zip(pk.vector.par_iter_mut())
        .enumerate()
        .for_each(|(i, (d, r))| {
            let (idx, scale) = ctx.row(i);
            let a = packed::weighted_offsets(scalar, i, idx, scale);
            *d = -dt * (a + ctx.grad_all(i) * p[i]);
            r.0[4] = d.x;
            r.0[5] = d.y;
            r.0[6] = d.z;
        });
    let vector: &[PosVector] = &pk.vector;
    let dv_ro: &[DVec3] = dv;
    out.par_iter_mut().enumerate().for_each(|(i, o)| {
        let (idx, scale) = ctx.row(i);
        let s = packed::projected_velocities(vector, i, idx, scale);
        *o = -dt * (dv_ro[i].dot(ctx.grad_all(i)) - s);
    });
}

/// The packed particle records of `apply`'s passes.
#[derive(Clone, Debug, Default)]
pub struct Packed {
    scalar: Vec<PosScalar>,
    vector: Vec<PosVector>,
}

impl Packed {
    /// Puts this solve's positions into the records, and `v` (the velocities the residuals are
    /// taken of) into the velocity lanes.
    fn pack(&mut self, x: &[DVec3], v: &[DVec3]) {
        let n = x.len();
        self.scalar.resize(n, PosScalar::default());
        self.vector.resize(n, PosVector::default());
        self.scalar
            .par_iter_mut()
            .zip(self.vector.par_iter_mut())
            .zip(x.par_iter().zip(v.par_iter()))
            .for_each(|((s, r), (xi, vi))| {
                s.0 = [xi.x, xi.y, xi.z, 0.0];
                r.0 = [xi.x, xi.y, xi.z, 0.0, vi.x, vi.y, vi.z, 0.0];
            });
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    reduce::sum(a.len(), |i| a[i] * b[i])
}

/// Residuals e_i for the velocities `v`, on the packed records (`Packed::pack` put `v` in
/// their velocity lanes): the rate of change of rho~ is
///   sum_j V0 (v_i - v_j).grad W_ij + (v_i - v_solid).grad Psi_i
///   = v_i.(G_i + grad Psi_i) - sum_j V0 v_j.grad W_ij - v_solid.grad Psi_i.
fn residuals(ctx: &Ctx, mode: Mode, v: &[DVec3], residual: &mut [f64], dt: f64, pk: &Packed) {
    debug_assert!(pk
        .vector
        .iter()
        .zip(v)
        .all(|(r, vi)| r.0[4..7] == vi.to_array()));
    let vector: &[PosVector] = &pk.vector;
    let rate = |i: usize| {
        let (idx, scale) = ctx.row(i);
        let s = packed::projected_velocities(vector, i, idx, scale);
        v[i].dot(ctx.grad_all(i)) - s - ctx.contact[i].v_dot_grad
    };
    residual.par_iter_mut().enumerate().for_each(|(i, e)| {
        *e = match mode {
            Mode::Density(rho) => rho[i] + dt * rate(i) - 1.0,
            Mode::Divergence {
                n_neighbors,
                min_neighbors,
            } => {
                if n_neighbors[i] < min_neighbors {
                    0.0
                } else {
                    dt * rate(i)
                }
            }
        };
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::KernelKind;
    use crate::liquid::{Liquid, LiquidParticle};
    use crate::random::uniform;
    use crate::resolution::Resolution;
    use crate::solids::Solids;
    use froth_nsearch::Grid;

    /// A block of side^3 particles at a spacing 2r (r = 1 cm), each jittered by up to 15 %.
    fn jittered_block(side: usize) -> (Liquid, Solids, Resolution) {
        let r = 0.01;
        let res = Resolution::new(KernelKind::CubicSpline, r, 4.0);
        let solids = Solids::new(&[], &res, 0.0).unwrap();
        let grid = Grid::new(DVec3::splat(-0.1), DVec3::splat(0.4), res.support()).unwrap();
        let mut liquid = Liquid::new(grid);
        let mut k = 0u64;
        for i in 0..side {
            for j in 0..side {
                for l in 0..side {
                    let jit = DVec3::new(
                        uniform(3, 1, k, 0, 0),
                        uniform(3, 1, k, 1, 0),
                        uniform(3, 1, k, 2, 0),
                    ) - 0.5;
                    let x = (DVec3::new(i as f64, j as f64, l as f64) + 0.3 * jit) * (2.0 * r);
                    liquid.spawn(LiquidParticle {
                        x,
                        ..Default::default()
                    });
                    k += 1;
                }
            }
        }
        liquid.update_neighbours(&res, &solids, true);
        (liquid, solids, res)
    }

    /// The coarse matrix is Galerkin's P^T A P: entry (I, J) is the sum over the active members
    /// of I of A applied to the indicator of J's active members (a block of jittered
    /// particles, a fifth of them inactive).
    #[test]
    fn the_coarse_matrix_is_p_transposed_a_p() {
        let (liquid, solids, res) = jittered_block(18);
        let n = liquid.particles().len();
        let ctx = liquid.topology.ctx(&liquid.particles().x, &solids, &res);
        let dt = 2e-3;
        let active: Vec<bool> = (0..n as u64)
            .map(|i| uniform(5, 1, i, 0, 0) > 0.2)
            .collect();
        let mut coarse = super::super::coarse::Coarse::default();
        let mut packed = Packed::default();
        packed.pack(ctx.x, &vec![DVec3::ZERO; n]);
        coarse.build(&ctx, &mut packed.scalar, &active, dt);
        let m = coarse.len();
        assert!(m >= 27, "{m} aggregates");
        let (mut dv, mut out) = (vec![DVec3::ZERO; n], vec![0.0; n]);
        let mut worst: f64 = 0.0;
        let mut scale: f64 = 0.0;
        let mut nonzero = 0;
        for j in 0..m {
            let p: Vec<f64> = (0..n)
                .map(|k| (active[k] && coarse.aggregate(k) == j) as u8 as f64)
                .collect();
            apply(&ctx, &p, dt, &mut dv, &mut out, &mut packed);
            let mut expect = vec![0.0; m];
            for k in 0..n {
                if active[k] {
                    expect[coarse.aggregate(k)] += out[k];
                }
            }
            for (i, &e) in expect.iter().enumerate() {
                let got = coarse.entry(i, j);
                scale = scale.max(e.abs());
                worst = worst.max((got - e).abs());
                nonzero += (e != 0.0) as usize;
            }
        }
        assert!(nonzero > 5 * m, "{nonzero} nonzero entries");
        assert!(worst <= 1e-10 * scale, "worst {worst:e} of {scale:e}");
    }

    /// A clamp accepted without applying A again: `unclamp_dv` gives the velocity changes a
    /// fresh application gives (to rounding), and `clamp_bound` bounds how much the residuals
    /// move (a block of jittered particles, random pressures, the negative ones clamped).
    #[test]
    fn an_accepted_clamp_keeps_the_velocities_exact_and_its_error_bounded() {
        let (liquid, solids, res) = jittered_block(12);
        let n = liquid.particles().len();
        let ctx = liquid.topology.ctx(&liquid.particles().x, &solids, &res);
        let dt = 2e-3;
        // Pressures of either sign; a third negative.
        let p0: Vec<f64> = (0..n as u64)
            .map(|i| 500.0 * (uniform(3, 2, i, 0, 0) - 0.33))
            .collect();
        let clamped: Vec<(u32, f64)> = p0
            .iter()
            .enumerate()
            .filter(|(_, &p)| p < 0.0)
            .map(|(i, &p)| (i as u32, -p))
            .collect();
        assert!(clamped.len() > n / 5);
        let p1: Vec<f64> = p0.iter().map(|&p| p.max(0.0)).collect();
        let mut packed = Packed::default();
        packed.pack(ctx.x, &vec![DVec3::ZERO; n]);
        let (mut dv0, mut a0) = (vec![DVec3::ZERO; n], vec![0.0; n]);
        apply(&ctx, &p0, dt, &mut dv0, &mut a0, &mut packed);
        let (mut dv1, mut a1) = (vec![DVec3::ZERO; n], vec![0.0; n]);
        apply(&ctx, &p1, dt, &mut dv1, &mut a1, &mut packed);
        unclamp_dv(&ctx, &clamped, dt, &mut dv0);
        let scale = dv1.iter().map(|v| v.length()).fold(0.0, f64::max);
        assert!(scale > 0.0);
        for i in 0..n {
            assert!(
                (dv0[i] - dv1[i]).length() <= 1e-12 * scale,
                "particle {i}: {} against {}",
                dv0[i],
                dv1[i]
            );
        }
        let moved: f64 = (0..n).map(|i| (a1[i] - a0[i]).abs()).sum();
        let bound = clamp_bound(&ctx, &clamped, dt);
        assert!(moved > 0.0);
        assert!(
            moved <= bound,
            "the residuals moved {moved:e}, bound {bound:e}"
        );
        // Not so loose that it would never accept (measured: 0.2-0.3 of it in the solves).
        assert!(moved >= 0.05 * bound, "moved {moved:e}, bound {bound:e}");
    }
}
