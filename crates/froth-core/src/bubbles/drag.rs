//! Drag on a bubble, eqs. (4)-(6) and the optional correlations.
//!
//! Every law is written as a drag coefficient per slip speed, beta = |F_d| / |u| [kg/s], so
//! F_d = -beta (v_bubble - v_fluid); the integrator treats beta implicitly (`motion`).
//! Term by term against the paper:
//! - eq. (4): Re = 2 rho_liq |u| r / mu_liq, the bubble Reynolds number on its diameter;
//! - eq. (5): F = -6 pi r mu u, Stokes drag on a rigid sphere (beta = 6 pi r mu);
//! - eq. (6): printed with rho_bub. The quadratic drag is the momentum flux of the fluid that
//!   flows around the bubble, so the density is the fluid's: with rho_bub (CO2, 1.84 kg/m^3)
//!   the drag would be 540 times too small and a 1 mm bubble would rise at 5 m/s. We use
//!   rho_fluid. "A_bub" is the projected area pi r^2, the area a drag coefficient is defined
//!   on (with the surface 4 pi r^2, C_d = 0.2 would mean 0.8).
//! - the switch: at Re = 1 eq. (5) gives 3 pi mu^2/rho and eq. (6) 0.025 pi mu^2/rho (C_d
//!   0.2): switching there drops the drag 120-fold, and a bubble just above Re = 1 would
//!   shoot up. The two laws meet at Re = 24 / C_d, which is the default switch (`params`).

use crate::params::DragLaw;
use std::f64::consts::PI;

/// The fluid around a bubble, for the drag.
#[derive(Clone, Copy, Debug)]
pub struct Fluid {
    pub density: f64,
    pub viscosity: f64,
    /// Density difference to the gas and surface tension, for Tomiyama's Eotvos number.
    pub density_difference: f64,
    pub surface_tension: f64,
    pub gravity: f64,
}

/// Reynolds number of eq. (4).
#[inline]
pub fn reynolds(fluid: &Fluid, radius: f64, slip: f64) -> f64 {
    2.0 * fluid.density * slip * radius / fluid.viscosity
}

/// beta = |F_d| / |u| [kg/s] for a bubble of `radius` at slip speed `slip`.
pub fn beta(law: &DragLaw, fluid: &Fluid, radius: f64, slip: f64) -> f64 {
    let stokes = 6.0 * PI * radius * fluid.viscosity;
    let re = reynolds(fluid, radius, slip);
    // 0.5 C_d rho pi r^2 |u|: the quadratic law's beta for a coefficient C_d.
    let quadratic = |cd: f64| 0.5 * cd * fluid.density * PI * radius * radius * slip;
    match *law {
        DragLaw::Cleary2008 {
            coefficient,
            switch_reynolds,
        } => {
            if re < switch_reynolds {
                stokes
            } else {
                quadratic(coefficient)
            }
        }
        DragLaw::SchillerNaumann => {
            if re < 1000.0 {
                // 24/Re (1 + 0.15 Re^0.687) in the quadratic form is Stokes times the factor.
                stokes * (1.0 + 0.15 * re.powf(0.687))
            } else {
                quadratic(0.44)
            }
        }
        DragLaw::TomiyamaContaminated => {
            let eo = fluid.gravity * fluid.density_difference * 4.0 * radius * radius
                / fluid.surface_tension;
            let viscous = stokes * (1.0 + 0.15 * re.powf(0.687));
            viscous.max(quadratic(8.0 / 3.0 * eo / (eo + 4.0)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn water() -> Fluid {
        Fluid {
            density: 1000.0,
            viscosity: 1e-3,
            density_difference: 998.0,
            surface_tension: 0.072,
            gravity: 9.81,
        }
    }

    #[test]
    fn paper_law_is_stokes_below_one_and_quadratic_above_the_meeting_point() {
        let law = DragLaw::Cleary2008 {
            coefficient: 0.2,
            switch_reynolds: 120.0,
        };
        let f = water();
        let r = 0.5e-3;
        let stokes = 6.0 * PI * r * 1e-3;
        // Re = 0.5: eq. (5).
        let u = 0.5 * 1e-3 / (2.0 * 1000.0 * r);
        assert!((beta(&law, &f, r, u) / stokes - 1.0).abs() < 1e-12);
        // Re = 400: eq. (6) with the liquid's density and the projected area.
        let u = 400.0 * 1e-3 / (2.0 * 1000.0 * r);
        let quad = 0.5 * 0.2 * 1000.0 * PI * r * r * u;
        assert!((beta(&law, &f, r, u) / quad - 1.0).abs() < 1e-12);
        // Continuous at the default switch: both sides within 1 % of each other.
        let u_sw = 120.0 * 1e-3 / (2.0 * 1000.0 * r);
        let below = beta(&law, &f, r, u_sw * 0.999);
        let above = beta(&law, &f, r, u_sw * 1.001);
        assert!((above / below - 1.0).abs() < 0.01, "{below} {above}");
        // The printed switch at Re = 1 drops the drag by 24 / C_d = 120.
        let printed = DragLaw::Cleary2008 {
            coefficient: 0.2,
            switch_reynolds: 1.0,
        };
        let u1 = 1e-3 / (2.0 * 1000.0 * r);
        let ratio = beta(&printed, &f, r, u1 * 0.999) / beta(&printed, &f, r, u1 * 1.001);
        assert!((ratio - 120.0).abs() < 0.5, "{ratio}");
    }

    #[test]
    fn schiller_naumann_and_tomiyama_limits() {
        let f = water();
        let r = 0.1e-3;
        let stokes = 6.0 * PI * r * 1e-3;
        let tiny = 1e-6;
        assert!((beta(&DragLaw::SchillerNaumann, &f, r, tiny) / stokes - 1.0).abs() < 1e-3);
        // Tomiyama, large contaminated bubble: C_d -> 8/3 Eo/(Eo + 4).
        let r = 3e-3;
        let u = 0.2;
        let eo = 9.81 * 998.0 * 4.0 * r * r / 0.072;
        let cd = 8.0 / 3.0 * eo / (eo + 4.0);
        let want = 0.5 * cd * 1000.0 * PI * r * r * u;
        assert!((beta(&DragLaw::TomiyamaContaminated, &f, r, u) / want - 1.0).abs() < 1e-12);
    }
}
