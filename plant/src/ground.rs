//! A flat ground at inertial `z = 0` that the vehicle can stand on, take off
//! from and land on: a normal force, Coulomb friction and no sinking.
//!
//! The ground acts as a constraint after each free integration step rather
//! than as a stiff spring inside it: a spring stiff enough to hold 1.3 kg
//! within a millimetre would need a step far shorter than the plant's. After
//! a step that ends below the ground the vehicle is put back on it:
//!
//! - height 0, and a downward inertial velocity stopped (an inelastic touch;
//!   the impulse is what the normal force delivers over the step);
//! - the horizontal velocity reduced by at most `μ` times that impulse
//!   (friction never reverses the motion);
//! - the attitude levelled about its heading and the body rates stopped: the
//!   landing gear stands on the plane. Tipping over is not modelled.
//!
//! A step that ends at or above the ground is left alone, so the vehicle
//! lifts off as soon as its thrust exceeds its weight. The forces the ground
//! applied show in the change of velocity over the step, which is what the
//! synthesized accelerometer reads ([`crate::sensors`]). Pure, any
//! formulation: it acts on the [`Measurement`] of a state.

use nalgebra::{Quaternion, Vector3};

use crate::dual_quaternion::{rotate, rotate_inverse};
use crate::measurement::Measurement;

/// The ground's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ground {
    /// Coulomb friction coefficient `μ` between the landing gear and the
    /// ground.
    pub friction: f64,
}

impl Default for Ground {
    fn default() -> Self {
        Self { friction: 0.5 }
    }
}

/// The attitude with the same heading as `q` (its body x projected on the
/// ground), level. A body x that points straight up or down keeps no heading
/// and gives heading east.
#[must_use]
pub fn levelled(q: &Quaternion<f64>) -> Quaternion<f64> {
    let nose = rotate(q, &Vector3::x());
    let heading = if nose.x.abs() + nose.y.abs() > 1e-9 {
        libm::atan2(nose.y, nose.x)
    } else {
        0.0
    };
    let (s, c) = crate::math::sin_cos(0.5 * heading);
    Quaternion::new(c, 0.0, 0.0, s)
}

impl Ground {
    /// The state after the ground has acted on `free`, the state a free step
    /// reached; `None` when that step ended clear of the ground.
    #[must_use]
    pub fn resolve(&self, free: &Measurement) -> Option<Measurement> {
        if free.position.z >= 0.0 {
            return None;
        }
        let mut v = rotate(&free.attitude, &free.velocity);
        let stopped = (-v.z).max(0.0);
        v.z = v.z.max(0.0);
        let horizontal = libm::hypot(v.x, v.y);
        if horizontal > 0.0 {
            let keep = (horizontal - self.friction * stopped).max(0.0) / horizontal;
            v.x *= keep;
            v.y *= keep;
        }
        let attitude = levelled(&free.attitude);
        Some(Measurement {
            position: Vector3::new(free.position.x, free.position.y, 0.0),
            attitude,
            velocity: rotate_inverse(&attitude, &v),
            angular_velocity: Vector3::zeros(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual_quaternion::from_rotation_vector;

    fn state(z: f64, v_inertial: Vector3<f64>, attitude: Quaternion<f64>) -> Measurement {
        Measurement {
            position: Vector3::new(1.0, 2.0, z),
            attitude,
            velocity: rotate_inverse(&attitude, &v_inertial),
            angular_velocity: Vector3::new(0.1, 0.2, 0.3),
        }
    }

    #[test]
    fn above_the_ground_nothing_happens() {
        let s = state(0.0, Vector3::new(0.0, 0.0, -1.0), Quaternion::identity());
        assert_eq!(Ground::default().resolve(&s), None);
    }

    #[test]
    fn a_landing_stops_the_fall_and_never_sinks() {
        let q = from_rotation_vector(&Vector3::new(0.05, -0.03, 1.0));
        let s = state(-0.001, Vector3::new(0.0, 0.0, -0.8), q);
        let r = Ground::default().resolve(&s).expect("touching");
        assert_eq!(r.position, Vector3::new(1.0, 2.0, 0.0));
        assert!(rotate(&r.attitude, &r.velocity).norm() < 1e-15);
        assert_eq!(r.angular_velocity, Vector3::zeros());
        // Level, with the heading it had.
        let up = rotate(&r.attitude, &Vector3::z());
        assert!((up - Vector3::z()).norm() < 1e-15);
        let (nose, was) = (
            rotate(&r.attitude, &Vector3::x()),
            rotate(&q, &Vector3::x()),
        );
        assert!((libm::atan2(nose.y, nose.x) - libm::atan2(was.y, was.x)).abs() < 1e-12);
    }

    #[test]
    fn friction_slows_a_slide_by_mu_times_the_normal_impulse() {
        let s = state(-0.001, Vector3::new(1.0, 0.0, -0.4), Quaternion::identity());
        let r = Ground { friction: 0.5 }.resolve(&s).expect("touching");
        let v = rotate(&r.attitude, &r.velocity);
        assert!((v - Vector3::new(0.8, 0.0, 0.0)).norm() < 1e-15, "{v}");
        // A small slide stops, and is never reversed.
        let s = state(
            -0.001,
            Vector3::new(0.1, -0.1, -0.4),
            Quaternion::identity(),
        );
        let r = Ground { friction: 0.5 }.resolve(&s).expect("touching");
        assert!(r.velocity.norm() < 1e-15);
    }

    #[test]
    fn rising_from_below_keeps_its_climb() {
        let s = state(-0.01, Vector3::new(0.0, 0.0, 0.3), Quaternion::identity());
        let r = Ground::default().resolve(&s).expect("below");
        assert!((rotate(&r.attitude, &r.velocity).z - 0.3).abs() < 1e-15);
    }
}
