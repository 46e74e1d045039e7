//! Weakly compressible SPH: the Tait equation of state (Monaghan 1994; Becker & Teschner 2007),
//! as used for the liquid in the paper (section 2.1 and Cleary 1998):
//!   p = B ((rho/rho0)^gamma - 1),  B = rho0 c^2 / gamma,
//! clamped at zero so that the free surface does not pull particles together (tensile
//! instability). The pressure acceleration is the symmetric form of `liquid::pressure_dv`.

use rayon::prelude::*;

/// Fills `p_hat` (= rho0 p / rho^2 = p / (rho0 rho~^2)) from the normalised densities.
pub fn equation_of_state(
    density: &[f64],
    p_hat: &mut [f64],
    rest_density: f64,
    speed_of_sound: f64,
    exponent: f64,
) {
    let b = rest_density * speed_of_sound * speed_of_sound / exponent;
    p_hat
        .par_iter_mut()
        .zip(density.par_iter())
        .for_each(|(p, &rho)| {
            let pressure = (b * (rho.powf(exponent) - 1.0)).max(0.0);
            *p = pressure / (rest_density * rho * rho);
        });
}
