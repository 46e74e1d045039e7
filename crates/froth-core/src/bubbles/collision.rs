//! The normal spring-dashpot of eqs. (1)-(2) (Cleary 2004), and cohesion, eq. (7).
//!
//! F_n = k dx - C v_n along the line of centres, dx the overlap (r_i + r_j - |x_i - x_j|, or
//! r_i - phi against a wall), v_n the normal relative velocity (negative while approaching).
//! Eq. (1) is printed as -k dx + C v_n with the opposite sign convention for dx and v_n; both
//! push the bubbles apart when they overlap and resist the approach. Eq. (2) only rotates the
//! scalar into the contact frame: here the force is F_n times the unit normal, which is the
//! same thing without a matrix.
//!
//! The damping follows from Table 1's "collision coefficient", read as the coefficient of
//! restitution e of a linear spring-dashpot: a contact of effective mass m* = m_i m_j /
//! (m_i + m_j) (m_i for a wall) is a damped oscillator, and the ratio of exit to entry speed
//! over the half period it lasts is e = exp(-zeta pi / sqrt(1 - zeta^2)), so
//! zeta = -ln e / sqrt(pi^2 + ln^2 e) and C = 2 zeta sqrt(k m*). The masses are the bubbles'
//! inertia including the displaced fluid's added mass (`motion`). The force is not clipped at
//! zero on separation, so the restitution is exactly e (the analytic oscillator).
//!
//! Cohesion (eq. (7)): between bonded dry bubbles the same law holds with dx < 0 (a tension),
//! with the cohesion stiffness; a bond whose spring tension k_coh |dx| exceeds the bond strength
//! breaks. Tension is judged on the spring part only, so both bubbles of a pair decide alike.
//! A bond also carries a tangential dashpot with the same damping constant (`motion`): dry foam
//! has a yield stress, and without shear resistance a head could not cling to a vertical glass
//! wall at all. Wet contacts have no tangential force (the paper's lubricating liquid layer).

/// Damping ratio zeta of a linear spring-dashpot with restitution `e` in (0, 1].
pub fn damping_ratio(e: f64) -> f64 {
    let l = e.clamp(1e-9, 1.0).ln();
    -l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
}

/// Damping constant C [kg/s] for stiffness `k`, effective mass `m`, damping ratio `zeta`.
#[inline]
pub fn damping(k: f64, m: f64, zeta: f64) -> f64 {
    2.0 * zeta * (k * m).sqrt()
}

/// Effective mass of a pair.
#[inline]
pub fn pair_mass(mi: f64, mj: f64) -> f64 {
    mi * mj / (mi + mj)
}

/// Duration of a contact of stiffness `k` and effective mass `m` (half a damped period).
pub fn contact_time(k: f64, m: f64, zeta: f64) -> f64 {
    std::f64::consts::PI * (m / k).sqrt() / (1.0 - zeta * zeta).max(1e-12).sqrt()
}

/// What one contact does: the normal force (positive pushes apart) and whether a bond holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normal {
    pub force: f64,
    pub bond_holds: bool,
}

/// Eqs. (1) and (7). `overlap` > 0 in contact; `bonded` allows tension up to `strength`.
#[inline]
pub fn normal_force(
    overlap: f64,
    v_n: f64,
    k_coll: f64,
    k_coh: f64,
    c_coll: f64,
    c_coh: f64,
    bonded: bool,
    strength: f64,
) -> Normal {
    if overlap >= 0.0 {
        Normal {
            force: k_coll * overlap - c_coll * v_n,
            bond_holds: bonded,
        }
    } else if bonded {
        let tension = -k_coh * overlap;
        if tension > strength {
            Normal {
                force: 0.0,
                bond_holds: false,
            }
        } else {
            Normal {
                force: k_coh * overlap - c_coh * v_n,
                bond_holds: true,
            }
        }
    } else {
        Normal {
            force: 0.0,
            bond_holds: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_ratio_limits() {
        assert!(damping_ratio(1.0).abs() < 1e-12);
        // e = 0.25 (Table 1): zeta = ln 4 / sqrt(pi^2 + ln^2 4) = 0.4037.
        assert!((damping_ratio(0.25) - 0.40371).abs() < 1e-4);
        assert!(damping_ratio(1e-6) > 0.97);
    }

    #[test]
    fn bonds_break_beyond_their_strength_only_in_tension() {
        let n = normal_force(-0.001, 0.0, 0.01, 0.01, 0.0, 0.0, true, 2e-5);
        assert!(n.bond_holds && (n.force + 1e-5).abs() < 1e-15);
        let n = normal_force(-0.003, 0.0, 0.01, 0.01, 0.0, 0.0, true, 2e-5);
        assert!(!n.bond_holds && n.force == 0.0);
        let n = normal_force(-0.001, 0.0, 0.01, 0.01, 0.0, 0.0, false, 2e-5);
        assert_eq!(n.force, 0.0);
    }
}
