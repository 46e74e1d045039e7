//! Guarded numerics: after the stages that write them, the liquid's and the bubbles' state is
//! checked for values that are not finite or speeds far beyond the scene's physical scale, and
//! after the pressure solve for a compression no liquid survives. A failed check stops the run
//! with a `Divergence`: when, in which stage, which particle or bubble and where, the state of
//! its nearest neighbours, the likely cause and what to change. Nothing is removed before it is
//! checked (a NaN position is outside every domain), so a blow-up is never silent.
//!
//! The speed limit is 50 times the scene's own speed scale: the largest of sqrt(2 |g| H) (the
//! speed of a fall through the domain's height H along gravity), the emitters' speeds, the
//! initial velocities of the liquid blocks, the speeds of the scripted bodies, and the speeds
//! given to bubbles added by hand. A free fall across the domain reaches 1/50 of it.

use crate::counters::Stage;
pub use crate::error::{Divergence, Kind, Neighbour};
use crate::params::{PressureSolver, Viscosity, WorldParams};
use glam::DVec3;
use rayon::prelude::*;

/// How many times the scene's speed scale a particle may reach.
pub const SPEED_FACTOR: f64 = 50.0;

/// A mean compression of the liquid (rho~ - 1 averaged over the particles) above this is not
/// a liquid any more: the run has failed even if every value is finite.
pub const MAX_MEAN_COMPRESSION: f64 = 0.2;

/// The speed scale of a scene [m/s] and what sets it.
pub fn speed_scale(p: &WorldParams) -> (f64, String) {
    let g = p.gravity.length();
    let height = if g > 0.0 {
        let down = p.gravity / g;
        let ext = p.domain_max - p.domain_min;
        (ext * down).abs().element_sum()
    } else {
        0.0
    };
    let mut best = (
        (2.0 * g * height).sqrt(),
        format!("sqrt(2 |g| H) with H = {height:.4} m, the domain's height"),
    );
    let mut consider = |v: f64, what: String| {
        if v.is_finite() && v > best.0 {
            best = (v, what);
        }
    };
    for (k, e) in p.pours.iter().enumerate() {
        consider(e.speed, format!("emitter[{k}].speed"));
    }
    for (k, b) in p.fluid_blocks.iter().enumerate() {
        consider(b.velocity.length(), format!("fluid[{k}].velocity"));
    }
    for s in &p.solids {
        if let Some(m) = &s.motion {
            let (lo, hi) = s.shape.local_bounds();
            let reach = lo.abs().max(hi.abs()).length();
            for w in m.keyframes.windows(2) {
                let dt = w[1].time - w[0].time;
                if dt > 0.0 {
                    let angle = w[0].rotation.angle_between(w[1].rotation);
                    let v = (w[1].position - w[0].position).length() / dt + angle / dt * reach;
                    consider(v, format!("the motion of solid '{}'", s.name));
                }
            }
        }
    }
    if best.0 <= 0.0 {
        // No gravity, no flow: a floor of 1 m/s (50 m/s allowed).
        best = (1.0, "a floor of 1 m/s (the scene sets no speed)".into());
    }
    best
}

/// The first (lowest index) particle whose position or velocity is not finite or whose speed
/// exceeds `limit`, with what is wrong. Deterministic: the lowest failing index is reported
/// whatever the thread count.
pub fn first_bad(
    x: &[DVec3],
    v: &[DVec3],
    extra: Option<&[f64]>,
    limit: f64,
    scale: &str,
) -> Option<(usize, String)> {
    let i = (0..x.len())
        .into_par_iter()
        .filter(|&i| {
            !x[i].is_finite()
                || !v[i].is_finite()
                || v[i].length() > limit
                || extra.is_some_and(|e| !e[i].is_finite())
        })
        .min()?;
    let problem = if !x[i].is_finite() {
        "its position is not finite".to_string()
    } else if !v[i].is_finite() {
        "its velocity is not finite".to_string()
    } else if v[i].length() > limit {
        format!(
            "it moves at {:.4e} m/s, above the limit of {:.4e} m/s ({SPEED_FACTOR} times the scene's speed scale, {scale})",
            v[i].length(),
            limit
        )
    } else {
        "its dissolved gas or gas volume is not finite".to_string()
    };
    Some((i, problem))
}

/// The up to five nearest particles of `x` (finite positions only) other than `i`.
pub fn nearest(x: &[DVec3], v: &[DVec3], id: &[u64], i: usize) -> Vec<Neighbour> {
    let at = x[i];
    if !at.is_finite() {
        return Vec::new();
    }
    let mut all: Vec<(f64, usize)> = (0..x.len())
        .filter(|&j| j != i && x[j].is_finite())
        .map(|j| ((x[j] - at).length(), j))
        .collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    all.into_iter()
        .take(5)
        .map(|(d, j)| Neighbour {
            id: id[j],
            distance: d,
            velocity: v[j],
        })
        .collect()
}

/// The likely cause of a failure in `stage` of a scene `p` at time step `dt`, and what to
/// change.
pub fn diagnose(
    p: &WorldParams,
    stage: Stage,
    kind: Option<Kind>,
    dt: f64,
    speed_scale: f64,
) -> (String, String) {
    let lp = &p.liquid;
    let h = lp.support();
    let ts = "lower time_step.cfl (now {cfl}) or time_step.max (now {max} s)"
        .replace("{cfl}", &p.time_step.cfl.to_string())
        .replace("{max}", &p.time_step.max_dt.to_string());
    match (stage, kind) {
        (Stage::Motion, _) | (Stage::Pairs, _) | (Stage::Events, _) | (Stage::Commit, _) => (
            "the bubble contacts are too stiff for their sub-steps, or a bubble was placed far inside a solid or another bubble".into(),
            "lower bubbles.collision_stiffness or bubbles.overlap_limit, or add bubbles away from solids".into(),
        ),
        (Stage::Transfer, _) | (Stage::Nucleate, _) | (Stage::Sample, _) => (
            "the gas transfer received a value that is not finite".into(),
            "check liquid.gas_diffusivity, bubbles.nucleation and the gas of fluid blocks and emitters".into(),
        ),
        (Stage::NonPressure, _) => {
            let nu = match lp.viscosity {
                Viscosity::Laminar { kinematic } => kinematic,
                _ => 0.0,
            };
            let limit = 0.125 * h * h / nu.max(1e-300);
            if nu > 0.0 && dt > limit {
                (
                    format!("the explicit viscosity is unstable: dt = {dt:.3e} s is above 0.125 h^2 / nu = {limit:.3e} s"),
                    format!("lower liquid.viscosity.kinematic (now {nu} m^2/s) or time_step.max below {limit:.3e} s"),
                )
            } else {
                ("the non-pressure forces (viscosity, surface tension, wall friction) are too strong for the time step".into(), ts)
            }
        }
        _ => match lp.pressure {
            PressureSolver::Wcsph { speed_of_sound, .. } if speed_of_sound < 10.0 * speed_scale => (
                format!(
                    "liquid.pressure.speed_of_sound = {speed_of_sound} m/s is below 10 times the scene's speed scale ({speed_scale:.3} m/s): the weakly compressible liquid is too soft and collapses"
                ),
                format!("set liquid.pressure.speed_of_sound to at least {:.3} m/s", 10.0 * speed_scale),
            ),
            PressureSolver::Wcsph { speed_of_sound, .. } => (
                format!("the equation of state (speed_of_sound = {speed_of_sound} m/s) is too stiff for the time step"),
                ts,
            ),
            PressureSolver::Dfsph { max_iterations, .. } => (
                "the pressure solve could not hold the liquid at this time step".into(),
                format!("{ts}, or raise liquid.pressure.max_iterations (now {max_iterations})"),
            ),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_scale_is_the_fall_through_the_domain() {
        let p = WorldParams::default();
        let (v, what) = speed_scale(&p);
        // Domain [-1, 1]^3, gravity 9.81 along -z: sqrt(2 * 9.81 * 2).
        assert!(
            (v - (2.0f64 * 9.81 * 2.0).sqrt()).abs() < 1e-12,
            "{v} {what}"
        );
    }

    #[test]
    fn first_bad_reports_the_lowest_index() {
        let x = vec![DVec3::ZERO; 5];
        let mut v = vec![DVec3::ZERO; 5];
        v[3] = DVec3::splat(f64::NAN);
        v[4] = DVec3::new(1e9, 0.0, 0.0);
        let (i, why) = first_bad(&x, &v, None, 10.0, "test").unwrap();
        assert_eq!(i, 3);
        assert!(why.contains("velocity is not finite"), "{why}");
        v[3] = DVec3::ZERO;
        let (i, why) = first_bad(&x, &v, None, 10.0, "test").unwrap();
        assert_eq!(i, 4);
        assert!(why.contains("above the limit"), "{why}");
        assert!(first_bad(&x, &vec![DVec3::ZERO; 5], None, 10.0, "test").is_none());
    }
}
