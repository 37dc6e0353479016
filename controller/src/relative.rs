//! The relative state a control law acts on: the body frame B relative to the
//! desired frame D (eqs. 15-17, MATH.md D2, D6, D7), formed in one of the
//! three formulations of [`Formulation`].
//!
//! Owns the step from a measured absolute state and a desired state to the
//! relative pose, the relative velocity `V^B_{BD}`, the feed-forward
//! `V̇^B_{DI}`, and the error vector `e = ((1-Γ²)⁻¹Γ)_v = ½ (qh)_v` with its
//! rate `ė = ¼ (qh V_BD)_v`, which are all a sliding surface needs. Every
//! formulation starts from the same measurement (a unit quaternion and a
//! position, as sensors give them) and ends in the same six-number dual
//! vectors; what differs is what the relative pose is carried in and how `e`
//! and `ė` are computed from it:
//!
//! - twistor: `Γ_{BD}` in closed form, `e` and `ė` from `Γ` (D7);
//! - dual quaternion: `qh_{BD} = qh_D* qh_B` and frame changes `qh* X qh` by
//!   literal dual-quaternion products;
//! - Newton-Euler: `q_{BD}` and `r^B_{BD}` apart, `e` and `ė` written out in
//!   quaternion and vector terms.
//!
//! This is the controller side's own work, so a flight board receives the
//! same message as the simulated controller does.

use plant::dual_quaternion::{rotate_inverse, transform_to_inner, vector_part, DualQuaternion};
use plant::nalgebra::{Quaternion, Vector3};
use plant::{DualVector, Formulation, Measurement, Twistor};

use crate::reference::DesiredState;

/// The pose of B relative to D, in the formulation that formed it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RelativePose {
    /// `Γ_{BD}`, `|p| <= 1`.
    Twistor(Twistor),
    /// `qh_{BD}`, real part in the hemisphere `w >= 0`.
    DualQuaternion(DualQuaternion),
    /// `q_{BD}` (`w >= 0`) and `r^B_{BD}` [m] apart.
    NewtonEuler {
        /// `q_{BD} = q_D* q_B`.
        attitude: Quaternion<f64>,
        /// `r^B_{BD} = R_B^T (r_B - r_D)` [m].
        position: Vector3<f64>,
    },
}

impl RelativePose {
    /// The same pose as a twistor (converted unless it is one).
    #[must_use]
    pub fn twistor(&self) -> Twistor {
        match self {
            Self::Twistor(g) => *g,
            Self::DualQuaternion(qh) => Twistor::from_dual_quaternion(qh),
            Self::NewtonEuler { attitude, position } => {
                Twistor::from_attitude_position(attitude, position)
            }
        }
    }
}

/// Everything a control law reads, in the body frame B.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelativeState {
    /// The pose of B relative to D.
    pub pose: RelativePose,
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
    /// The error vector `e = ½ (qh_{BD})_v` (D7).
    pub error: DualVector,
    /// Its rate along `V^B_{BD}`, `ė = ¼ (qh_{BD} V^B_{BD})_v` (D7).
    pub error_rate: DualVector,
}

/// The velocities of a relative state, once the frame change `qh* X qh` of
/// the relative pose is known.
struct Velocities {
    body: DualVector,
    relative: DualVector,
    desired: DualVector,
    desired_acceleration: DualVector,
}

impl Velocities {
    /// `to_body` is the frame change from D components to B components.
    #[inline]
    fn new(
        measured: &Measurement,
        desired: &DesiredState,
        to_body: impl Fn(&DualVector) -> DualVector,
    ) -> Self {
        let q_d = &desired.attitude;
        let v_d_in_d = rotate_inverse(q_d, &desired.velocity);
        let desired_velocity = to_body(&DualVector::new(desired.angular_velocity, v_d_in_d));
        let body = DualVector::new(measured.angular_velocity, measured.velocity);
        let relative = body - desired_velocity;
        let desired_rate_d = DualVector::new(
            desired.angular_acceleration,
            rotate_inverse(q_d, &desired.acceleration) - desired.angular_velocity.cross(&v_d_in_d),
        );
        Self {
            body,
            relative,
            desired: desired_velocity,
            desired_acceleration: to_body(&desired_rate_d) + desired_velocity.cross(&relative),
        }
    }

    fn into_state(
        self,
        pose: RelativePose,
        attitude: Quaternion<f64>,
        error: DualVector,
        error_rate: DualVector,
    ) -> RelativeState {
        RelativeState {
            pose,
            velocity: self.relative,
            body_velocity: self.body,
            desired_velocity: self.desired,
            desired_acceleration: self.desired_acceleration,
            attitude,
            error,
            error_rate,
        }
    }
}

impl RelativeState {
    /// The relative state of a measurement against a desired state, in the
    /// twistor formulation.
    #[must_use]
    pub fn new(measured: &Measurement, desired: &DesiredState) -> Self {
        Self::in_formulation(Formulation::Twistor, measured, desired)
    }

    /// The relative state in the given formulation. All three give the same
    /// numbers to rounding.
    #[inline]
    #[must_use]
    pub fn in_formulation(
        formulation: Formulation,
        measured: &Measurement,
        desired: &DesiredState,
    ) -> Self {
        match formulation {
            Formulation::Twistor => twistor(measured, desired),
            Formulation::DualQuaternion => dual_quaternion(measured, desired),
            Formulation::NewtonEuler => newton_euler(measured, desired),
        }
    }
}

#[inline]
fn twistor(measured: &Measurement, desired: &DesiredState) -> RelativeState {
    let (q_bd, r_bd) = relative_pose(measured, desired);
    let pose = Twistor::from_attitude_position(&q_bd, &r_bd);
    let v = Velocities::new(measured, desired, |x| transform_to_inner(&q_bd, &r_bd, x));
    let error = pose.error_vector();
    let error_rate = pose.error_vector_rate(&v.relative);
    v.into_state(
        RelativePose::Twistor(pose),
        measured.attitude,
        error,
        error_rate,
    )
}

#[inline]
fn dual_quaternion(measured: &Measurement, desired: &DesiredState) -> RelativeState {
    let qh_b = DualQuaternion::from_pose_outer(&measured.attitude, &measured.position);
    let qh_d = DualQuaternion::from_pose_outer(&desired.attitude, &desired.position);
    let mut qh = qh_d.conjugate() * qh_b;
    if qh.re.w < 0.0 {
        qh = -qh; // D4: the same pose, in the hemisphere of the twistor's |p| <= 1.
    }
    let qh_conj = qh.conjugate();
    let v = Velocities::new(measured, desired, |x| {
        (qh_conj * DualQuaternion::from_dual_vector(x) * qh).vector()
    });
    let error = qh.vector().scale(0.5);
    let error_rate = (qh * DualQuaternion::from_dual_vector(&v.relative))
        .vector()
        .scale(0.25);
    v.into_state(
        RelativePose::DualQuaternion(qh),
        measured.attitude,
        error,
        error_rate,
    )
}

#[inline]
fn newton_euler(measured: &Measurement, desired: &DesiredState) -> RelativeState {
    let (q, r) = relative_pose(measured, desired);
    let v = Velocities::new(measured, desired, |x| transform_to_inner(&q, &r, x));
    // e = ½ (q + ε ½ q r)_v and ė = ¼ ((q + ε ½ q r)(ω + ε v))_v, written out:
    // the dual part of the pose has scalar -½ q_v·r and vector ½(q0 r + q_v×r).
    let qv = vector_part(&q);
    let d0 = -0.5 * qv.dot(&r);
    let dv = 0.5 * (q.w * r + qv.cross(&r));
    let (w, u) = (&v.relative.re, &v.relative.du);
    let error = DualVector::new(0.5 * qv, 0.5 * dv);
    let error_rate = DualVector::new(
        0.25 * (q.w * w + qv.cross(w)),
        0.25 * (q.w * u + qv.cross(u) + d0 * w + dv.cross(w)),
    );
    v.into_state(
        RelativePose::NewtonEuler {
            attitude: q,
            position: r,
        },
        measured.attitude,
        error,
        error_rate,
    )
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
