//! Scripted (kinematic) motion of solid bodies: keyframed translation and rotation.
//!
//! Positions are interpolated linearly and rotations by spherical linear interpolation between
//! keyframes. A body's boundary-particle velocity over a step is the exact difference of the two
//! poses divided by the step, so the liquid sees the same motion the body actually makes.

use glam::{DQuat, DVec3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Repeat {
    /// Hold the last keyframe after the end.
    Hold,
    /// Start again from the first keyframe.
    Loop,
    /// Play forwards, then backwards, and so on.
    PingPong,
}

#[derive(Clone, Debug)]
pub struct Keyframe {
    pub time: f64,
    pub position: DVec3,
    pub rotation: DQuat,
}

#[derive(Clone, Debug)]
pub struct Motion {
    /// At least one keyframe, in increasing time.
    pub keyframes: Vec<Keyframe>,
    pub repeat: Repeat,
}

impl Motion {
    /// The pose (translation, rotation) at time `t`.
    pub fn pose(&self, t: f64) -> (DVec3, DQuat) {
        let k = &self.keyframes;
        if k.len() == 1 {
            return (k[0].position, k[0].rotation);
        }
        let t0 = k[0].time;
        let t1 = k[k.len() - 1].time;
        let span = t1 - t0;
        let local = if t <= t0 || span <= 0.0 {
            t0
        } else {
            match self.repeat {
                Repeat::Hold => t.min(t1),
                Repeat::Loop => t0 + (t - t0).rem_euclid(span),
                Repeat::PingPong => {
                    let u = (t - t0).rem_euclid(2.0 * span);
                    t0 + if u <= span { u } else { 2.0 * span - u }
                }
            }
        };
        // Find the segment [k[s], k[s+1]] containing `local`.
        let s = match k.iter().position(|f| f.time > local) {
            Some(0) => 0,
            Some(i) => i - 1,
            None => k.len() - 2,
        };
        let (a, b) = (&k[s], &k[s + 1]);
        let w = if b.time > a.time {
            ((local - a.time) / (b.time - a.time)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        (
            a.position.lerp(b.position, w),
            a.rotation.slerp(b.rotation, w).normalize(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn back_and_forth() -> Motion {
        Motion {
            keyframes: vec![
                Keyframe {
                    time: 0.0,
                    position: DVec3::new(-0.1, 0.0, 0.0),
                    rotation: DQuat::IDENTITY,
                },
                Keyframe {
                    time: 0.5,
                    position: DVec3::new(0.1, 0.0, 0.0),
                    rotation: DQuat::from_rotation_z(1.0),
                },
            ],
            repeat: Repeat::PingPong,
        }
    }

    #[test]
    fn interpolates_and_repeats() {
        let m = back_and_forth();
        let (p, q) = m.pose(0.25);
        assert!((p.x - 0.0).abs() < 1e-12);
        assert!((q.to_axis_angle().1 - 0.5).abs() < 1e-9);
        // Ping-pong: at t = 0.75 it is half-way back.
        assert!((m.pose(0.75).0.x - 0.0).abs() < 1e-12);
        assert!((m.pose(1.0).0.x + 0.1).abs() < 1e-12);
        let mut l = back_and_forth();
        l.repeat = Repeat::Loop;
        assert!((l.pose(0.6).0.x - (-0.1 + 0.2 * 0.2)).abs() < 1e-12);
        l.repeat = Repeat::Hold;
        assert!((l.pose(9.0).0.x - 0.1).abs() < 1e-12);
    }
}
