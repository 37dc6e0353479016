//! The dual-quaternion formulation: the pose carried as the unit dual
//! quaternion `qh_{B/I} = q + ε ½ q r^B` (eight numbers) and integrated by
//! eq. 4, `q̇h = ½ qh V^B`, with the literal dual-quaternion product.
//!
//! Owns that state, its rate and its RK4 step. A dual quaternion is a pose
//! only on the manifold `|q| = 1`, `q·d = 0`, which an integrator leaves; the
//! step restores both constraints afterwards (the normalisation the twistor
//! does without). The velocity equation is the shared
//! [`super::PlantParams::velocity_rate`].

use super::{measurement, rk4, velocity_of, PlantParams, RigidBody};
use crate::dual::DualVector;
use crate::dual_quaternion::DualQuaternion;
use crate::measurement::Measurement;

/// The dual-quaternion plant state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualQuaternionState {
    /// `qh_{B/I} = q + ε ½ q r^B`, unit after each step.
    pub pose: DualQuaternion,
    /// Body velocity `ω^B + ε v^B` [rad/s, m/s], body axes.
    pub velocity: DualVector,
}

/// The dual-quaternion state's rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualQuaternionRate {
    /// `q̇h = ½ qh V^B` (eq. 4).
    pub pose: DualQuaternion,
    /// `V̇` [rad/s², m/s²].
    pub velocity: DualVector,
}

impl DualQuaternionState {
    /// The rate under the wrench `u` at time `t` [s].
    #[inline]
    #[must_use]
    pub fn rate(&self, params: &PlantParams, u: &DualVector, t: f64) -> DualQuaternionRate {
        let v = DualQuaternion::from_dual_vector(&self.velocity);
        DualQuaternionRate {
            pose: (self.pose * v).scale(0.5),
            // Between steps the real part drifts off unit length only by the
            // stage increments; the rotation uses it as it is, as eq. 4 does.
            velocity: params.velocity_rate(&self.pose.re, &self.velocity, u, t),
        }
    }

    /// `self + k·rate`.
    #[inline]
    #[must_use]
    pub fn add_scaled(&self, rate: &DualQuaternionRate, k: f64) -> Self {
        Self {
            pose: self.pose + rate.pose.scale(k),
            velocity: self.velocity + rate.velocity.scale(k),
        }
    }

    /// The nearest unit dual quaternion: `q/|q|`, and the dual part divided by
    /// `|q|` with its component along `q` removed (`q·d = 0`).
    #[inline]
    #[must_use]
    pub fn normalised(&self) -> Self {
        let n = self.pose.re.norm();
        let re = self.pose.re / n;
        let du = self.pose.du / n;
        let along = re.coords.dot(&du.coords);
        Self {
            pose: DualQuaternion::new(re, du - re * along),
            velocity: self.velocity,
        }
    }
}

impl RigidBody for DualQuaternionState {
    fn from_measurement(m: &Measurement) -> Self {
        Self {
            pose: DualQuaternion::from_pose_outer(&m.attitude, &m.position),
            velocity: velocity_of(m),
        }
    }

    #[inline]
    fn step(&self, params: &PlantParams, u: &DualVector, t: f64, h: f64) -> Self {
        rk4(self, h, |x, dt| x.rate(params, u, t + dt), Self::add_scaled).normalised()
    }

    #[inline]
    fn measure(&self) -> Measurement {
        measurement(
            self.pose.position_outer(),
            &self.pose.re,
            &self.velocity.du,
            &self.velocity.re,
        )
    }

    fn is_finite(&self) -> bool {
        self.pose.to_array().iter().all(|x| x.is_finite()) && self.velocity.is_finite()
    }
}
