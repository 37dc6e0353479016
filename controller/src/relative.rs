//! The relative state a control law acts on: the body frame B relative to the
//! desired frame D (eqs. 15-17, MATH.md D2, D6).
//!
//! Owns the step from a measured absolute state and a desired state to the
//! relative twistor `Γ_{BD}`, the relative velocity `V^B_{BD}` and the
//! feed-forward `V̇^B_{DI}`. This is the controller side's own work, so a
//! flight board receives the same message as the simulated controller does.

use plant::dual_quaternion::{rotate_inverse, transform_to_inner};
use plant::nalgebra::{Quaternion, Vector3};
use plant::{DualVector, Measurement, Twistor};

use crate::reference::DesiredState;

/// Everything a control law reads, in the body frame B.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelativeState {
    /// `Γ_{BD}`, the pose of B relative to D, `|p| <= 1`.
    pub pose: Twistor,
    /// `V^B_{BD} = ω_{BD} + ε v_{BD}` [rad/s, m/s] (eq. 16).
    pub velocity: DualVector,
    /// `V^B_{BI} = ω^B + ε v^B`, as measured [rad/s, m/s].
    pub body_velocity: DualVector,
    /// `V^B_{DI}`, the desired frame's velocity in B axes [rad/s, m/s].
    pub desired_velocity: DualVector,
    /// `V̇^B_{DI} = qh* V̇^D_{DI} qh + V^B_{DI} × V^B_{BD}`, the feed-forward
    /// [rad/s², m/s²] (D6).
    pub desired_acceleration: DualVector,
    /// Measured attitude `q_{B/I}`, for the gravity compensation.
    pub attitude: Quaternion<f64>,
    /// `r^B_{BD} = R_B^T (r_B - r_D)` [m].
    pub position_error: Vector3<f64>,
    /// `q_{BD} = q_D* q_B`, in the hemisphere `w >= 0`.
    pub attitude_error: Quaternion<f64>,
}

impl RelativeState {
    /// The relative state of a measurement against a desired state.
    #[must_use]
    pub fn new(measured: &Measurement, desired: &DesiredState) -> Self {
        let q_b = measured.attitude;
        let (q_bd, r_bd) = relative_pose(measured, desired);
        let pose = Twistor::from_attitude_position(&q_bd, &r_bd);

        let q_d = &desired.attitude;
        let v_d_in_d = rotate_inverse(q_d, &desired.velocity);
        let desired_velocity_d = DualVector::new(desired.angular_velocity, v_d_in_d);
        let desired_velocity = transform_to_inner(&q_bd, &r_bd, &desired_velocity_d);

        let body_velocity = DualVector::new(measured.angular_velocity, measured.velocity);
        let velocity = body_velocity - desired_velocity;

        let desired_rate_d = DualVector::new(
            desired.angular_acceleration,
            rotate_inverse(q_d, &desired.acceleration) - desired.angular_velocity.cross(&v_d_in_d),
        );
        let desired_acceleration =
            transform_to_inner(&q_bd, &r_bd, &desired_rate_d) + desired_velocity.cross(&velocity);

        Self {
            pose,
            velocity,
            body_velocity,
            desired_velocity,
            desired_acceleration,
            attitude: q_b,
            position_error: r_bd,
            attitude_error: q_bd,
        }
    }
}

/// The relative attitude `q_{BD} = q_D* q_B` (flipped to `w >= 0`, D4) and the
/// relative position `r^B_{BD} = R_B^T (r_B - r_D)` [m]: the pose part of
/// [`RelativeState::new`] alone, for the metrics of the true state.
#[inline]
#[must_use]
pub fn relative_pose(
    measured: &Measurement,
    desired: &DesiredState,
) -> (Quaternion<f64>, Vector3<f64>) {
    let mut q_bd = desired.attitude.conjugate() * measured.attitude;
    if q_bd.w < 0.0 {
        q_bd = -q_bd; // D4: the controller flips q_BD, never divides by 1+q0 < 0.
    }
    let r_bd = rotate_inverse(&measured.attitude, &(measured.position - desired.position));
    (q_bd, r_bd)
}
