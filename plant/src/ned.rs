//! The one place where the model's frames meet MAVLink's.
//!
//! The model's inertial frame is z-up and its body frame z-up; MAVLink (and
//! PX4) use north-east-down and forward-right-down. The project reads them
//! as:
//!
//! - inertial: model `x, y, z` = **east, north, up** (ENU), so
//!   `(n, e, d) = (y, x, −z)`;
//! - body: model `x, y, z` = **forward, left, up** (FLU), so
//!   `(f, r, d) = (x, −y, −z)`;
//! - attitude: the model's `q_{B/I}` (body to inertial components, MATH.md
//!   D1) becomes `q_{FRD→NED}`, MAVLink's `attitude_quaternion` (w, x, y, z;
//!   body FRD to NED), by `q_ned = A ⊗ q ⊗ B`, with `A` the half turn about
//!   `(1, 1, 0)/√2` that takes ENU to NED and `B` the half turn about x that
//!   takes FRD to FLU.
//!
//! With the model level and its nose east (`q = 1`), MAVLink reads yaw 90°;
//! with the nose north, yaw 0. Pure functions, no state.

use nalgebra::{Quaternion, Vector3};

use crate::dual_quaternion::rotate_inverse;

/// `A`: ENU components to NED components (a half turn about `(1,1,0)/√2`).
fn enu_to_ned() -> Quaternion<f64> {
    let h = core::f64::consts::FRAC_1_SQRT_2;
    Quaternion::new(0.0, h, h, 0.0)
}

/// `B`: FRD components to FLU components (a half turn about x).
fn frd_to_flu() -> Quaternion<f64> {
    Quaternion::new(0.0, 1.0, 0.0, 0.0)
}

/// A model inertial vector (ENU) in NED components.
#[must_use]
pub fn inertial_to_ned(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.y, v.x, -v.z)
}

/// A NED vector in the model's inertial components (ENU).
#[must_use]
pub fn ned_to_inertial(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.y, v.x, -v.z)
}

/// A model body vector (FLU) in FRD components; the map is its own inverse.
#[must_use]
pub fn body_to_frd(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, -v.z)
}

/// The model's attitude `q_{B/I}` as MAVLink's `q_{FRD→NED}`, `w >= 0`.
#[must_use]
pub fn attitude_to_ned(q: &Quaternion<f64>) -> Quaternion<f64> {
    hemisphere(enu_to_ned() * q * frd_to_flu())
}

/// MAVLink's `q_{FRD→NED}` as the model's `q_{B/I}`, `w >= 0`.
#[must_use]
pub fn attitude_from_ned(q: &Quaternion<f64>) -> Quaternion<f64> {
    hemisphere(enu_to_ned().conjugate() * q * frd_to_flu().conjugate())
}

/// A NED vector in FRD body components, for attitude `q_{FRD→NED}`.
#[must_use]
pub fn ned_to_frd(q_ned: &Quaternion<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    rotate_inverse(q_ned, v)
}

/// Roll, pitch, yaw (Z-Y-X Tait-Bryan, as PX4 reports) of `q_{FRD→NED}` [rad].
#[must_use]
pub fn euler_ned(q: &Quaternion<f64>) -> (f64, f64, f64) {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let roll = libm::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    let pitch = libm::asin((2.0 * (w * y - z * x)).clamp(-1.0, 1.0));
    let yaw = libm::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
    (roll, pitch, yaw)
}

fn hemisphere(q: Quaternion<f64>) -> Quaternion<f64> {
    if q.w < 0.0 {
        -q
    } else {
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual_quaternion::{from_rotation_vector, rotate};
    use core::f64::consts::{FRAC_PI_2, PI};

    /// The model's attitude for a NED roll, pitch, yaw: yaw about down is yaw
    /// about up reversed, from north rather than east.
    fn model_attitude(roll: f64, pitch: f64, yaw: f64) -> Quaternion<f64> {
        let heading = from_rotation_vector(&Vector3::new(0.0, 0.0, FRAC_PI_2 - yaw));
        let pitch_q = from_rotation_vector(&Vector3::new(0.0, -pitch, 0.0));
        let roll_q = from_rotation_vector(&Vector3::new(roll, 0.0, 0.0));
        heading * pitch_q * roll_q
    }

    fn assert_euler(q: &Quaternion<f64>, expected: (f64, f64, f64)) {
        let (r, p, y) = euler_ned(&attitude_to_ned(q));
        let wrap = |a: f64| (a + PI).rem_euclid(2.0 * PI) - PI;
        for (got, want) in [(r, expected.0), (p, expected.1), (y, expected.2)] {
            assert!(
                wrap(got - want).abs() < 1e-12,
                "{:?} vs {expected:?}",
                (r, p, y)
            );
        }
    }

    #[test]
    fn level_nose_north_is_the_null_rotation() {
        let q = model_attitude(0.0, 0.0, 0.0);
        let n = attitude_to_ned(&q);
        assert!(
            (n.w - 1.0).abs() < 1e-15 && n.imag().norm() < 1e-15,
            "{n:?}"
        );
    }

    #[test]
    fn level_nose_east_is_yaw_90() {
        assert_euler(&Quaternion::identity(), (0.0, 0.0, FRAC_PI_2));
    }

    #[test]
    fn known_attitudes_read_as_px4_reads_them() {
        assert_euler(&model_attitude(0.0, 0.0, FRAC_PI_2), (0.0, 0.0, FRAC_PI_2));
        assert_euler(&model_attitude(FRAC_PI_2, 0.0, 0.0), (FRAC_PI_2, 0.0, 0.0));
        assert_euler(&model_attitude(0.0, 0.3, 0.0), (0.0, 0.3, 0.0));
        assert_euler(&model_attitude(PI, 0.0, 0.0), (PI, 0.0, 0.0));
    }

    #[test]
    fn rolled_90_right_puts_the_right_wing_down() {
        // Right wing (FRD +y) must point down (NED +z).
        let q = attitude_to_ned(&model_attitude(FRAC_PI_2, 0.0, 0.0));
        let right_wing = rotate(&q, &Vector3::new(0.0, 1.0, 0.0));
        assert!((right_wing - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn inverted_sees_gravity_up() {
        let q = attitude_to_ned(&model_attitude(PI, 0.0, 0.0));
        let g = ned_to_frd(&q, &Vector3::new(0.0, 0.0, 9.81));
        assert!((g - Vector3::new(0.0, 0.0, -9.81)).norm() < 1e-12, "{g}");
    }

    #[test]
    fn the_two_attitude_maps_are_inverse() {
        let q = from_rotation_vector(&Vector3::new(0.3, -1.1, 2.0));
        let back = attitude_from_ned(&attitude_to_ned(&q));
        let q = if q.w < 0.0 { -q } else { q };
        assert!((back - q).norm() < 1e-14);
    }

    #[test]
    fn the_attitude_map_agrees_with_the_vector_maps() {
        // A body vector taken to NED either way gives the same answer.
        let q = from_rotation_vector(&Vector3::new(0.7, 0.2, -0.4));
        let v_body = Vector3::new(0.3, -0.5, 0.9);
        let via_model = inertial_to_ned(&rotate(&q, &v_body));
        let via_ned = rotate(&attitude_to_ned(&q), &body_to_frd(&v_body));
        assert!((via_model - via_ned).norm() < 1e-14);
        let p = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(ned_to_inertial(&inertial_to_ned(&p)), p);
        assert_eq!(inertial_to_ned(&p), Vector3::new(2.0, 1.0, -3.0));
    }
}
