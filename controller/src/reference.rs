//! The desired pose to track, as a function of time (eqs. 49-50).
//!
//! Owns the reference trajectory and its analytic first and second
//! derivatives. The paper's target circles at radius 1 m while it climbs at
//! 1 m/s and rolls about x at π/5 rad/s; every number is a parameter.
//! Time comes in as seconds computed by the caller from its cycle counter.

use plant::math;
use plant::nalgebra::{Quaternion, Vector3};

/// The desired frame D at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesiredState {
    /// Attitude `q_{D/I}` (D components to inertial), unit.
    pub attitude: Quaternion<f64>,
    /// Position `r_D`, inertial frame [m].
    pub position: Vector3<f64>,
    /// Velocity `ṙ_D`, inertial frame [m/s].
    pub velocity: Vector3<f64>,
    /// Acceleration `r̈_D`, inertial frame [m/s²].
    pub acceleration: Vector3<f64>,
    /// Angular velocity `ω^D_{DI}`, D axes [rad/s].
    pub angular_velocity: Vector3<f64>,
    /// Angular acceleration `ω̇^D_{DI}`, D axes [rad/s²].
    pub angular_acceleration: Vector3<f64>,
}

/// The paper's moving target, with its numbers as parameters:
/// `r_D = [c_x + R cos(w t), c_y + R sin(w t), z_0 + v_z t]`,
/// `q_D = [cos(ρ t/2), sin(ρ t/2), 0, 0]` (a roll about x at rate ρ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HelixTrajectory {
    /// Centre of the circle in the inertial x-y plane [m].
    pub center_m: [f64; 2],
    /// Radius R of the circle [m].
    pub radius_m: f64,
    /// Angular rate w along the circle [rad/s].
    pub circle_rate_radps: f64,
    /// Height z_0 at t = 0 [m].
    pub start_height_m: f64,
    /// Climb rate v_z [m/s].
    pub climb_rate_mps: f64,
    /// Roll rate ρ of the desired attitude about the x axis [rad/s].
    pub roll_rate_radps: f64,
}

impl Default for HelixTrajectory {
    /// Eqs. 49-50: radius 1 m at 0.3 rad/s, from 0.1 m climbing at 1 m/s,
    /// rolling at π/5 rad/s (the quaternion angle is π t/10).
    fn default() -> Self {
        Self {
            center_m: [0.0, 0.0],
            radius_m: 1.0,
            circle_rate_radps: 0.3,
            start_height_m: 0.1,
            climb_rate_mps: 1.0,
            roll_rate_radps: core::f64::consts::PI / 5.0,
        }
    }
}

impl HelixTrajectory {
    /// The desired state at time `t` [s].
    #[must_use]
    pub fn at(&self, t: f64) -> DesiredState {
        let (r, w) = (self.radius_m, self.circle_rate_radps);
        let (s, c) = math::sin_cos(w * t);
        let (half_s, half_c) = math::sin_cos(0.5 * self.roll_rate_radps * t);
        DesiredState {
            attitude: Quaternion::new(half_c, half_s, 0.0, 0.0),
            position: Vector3::new(
                self.center_m[0] + r * c,
                self.center_m[1] + r * s,
                self.start_height_m + self.climb_rate_mps * t,
            ),
            velocity: Vector3::new(-r * w * s, r * w * c, self.climb_rate_mps),
            acceleration: Vector3::new(-r * w * w * c, -r * w * w * s, 0.0),
            angular_velocity: Vector3::new(self.roll_rate_radps, 0.0, 0.0),
            angular_acceleration: Vector3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_central_differences() {
        let traj = HelixTrajectory::default();
        let (t, h) = (3.7, 1e-5);
        let (a, b, m) = (traj.at(t - h), traj.at(t + h), traj.at(t));
        let v = (b.position - a.position) / (2.0 * h);
        let acc = (b.velocity - a.velocity) / (2.0 * h);
        assert!((v - m.velocity).norm() < 1e-9);
        assert!((acc - m.acceleration).norm() < 1e-9);
        // q̇ = ½ q ω^D
        let qdot = (b.attitude - a.attitude) / (2.0 * h);
        let w = Quaternion::new(
            0.0,
            m.angular_velocity.x,
            m.angular_velocity.y,
            m.angular_velocity.z,
        );
        assert!((qdot - m.attitude * w * 0.5).norm() < 1e-9);
    }

    #[test]
    fn eq_49_50_at_t0() {
        let d = HelixTrajectory::default().at(0.0);
        assert_eq!(d.position, Vector3::new(1.0, 0.0, 0.1));
        assert_eq!(d.attitude, Quaternion::identity());
    }
}
