//! The Newton-Euler formulation: position `r^I` and unit quaternion
//! `q_{B/I}` apart (seven numbers), the translational and rotational
//! equations apart:
//!
//! `ṙ = R(q) v`, `q̇ = ½ q ω`,
//! `v̇ = (f_u + f_d + f_g)/m - ω × v`, `ω̇ = J⁻¹(τ_u + τ_d - ω × J ω)`.
//!
//! Owns that state, its rate and its RK4 step, after which the quaternion is
//! renormalised (the one constraint of this formulation). These are the same
//! equations as eq. 17's dual form, written without dual numbers.

use nalgebra::{Quaternion, Vector3};

use super::{gravity_in_body, measurement, rk4, PlantParams, RigidBody};
use crate::dual::DualVector;
use crate::dual_quaternion::{pure, rotate};
use crate::measurement::Measurement;

/// The Newton-Euler plant state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonEulerState {
    /// Position of the body origin, inertial frame [m].
    pub position: Vector3<f64>,
    /// Attitude `q_{B/I}`, unit after each step.
    pub attitude: Quaternion<f64>,
    /// Linear velocity `v^B`, body axes [m/s].
    pub velocity: Vector3<f64>,
    /// Angular velocity `ω^B`, body axes [rad/s].
    pub angular_velocity: Vector3<f64>,
}

/// The Newton-Euler state's rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonEulerRate {
    /// `ṙ` [m/s].
    pub position: Vector3<f64>,
    /// `q̇`.
    pub attitude: Quaternion<f64>,
    /// `v̇` [m/s²].
    pub velocity: Vector3<f64>,
    /// `ω̇` [rad/s²].
    pub angular_velocity: Vector3<f64>,
}

impl NewtonEulerState {
    /// The rate under the wrench `u` (force `u.re`, torque `u.du`) at `t` [s].
    #[inline]
    #[must_use]
    pub fn rate(&self, params: &PlantParams, u: &DualVector, t: f64) -> NewtonEulerRate {
        let (q, w) = (&self.attitude, &self.angular_velocity);
        let velocity = DualVector::new(*w, self.velocity);
        let a = params.body_acceleration(&gravity_in_body(q, params.gravity), &velocity, u, t);
        NewtonEulerRate {
            position: rotate(q, &self.velocity),
            attitude: (q * pure(w)) * 0.5,
            velocity: a.du,
            angular_velocity: a.re,
        }
    }

    /// `self + k·rate`.
    #[inline]
    #[must_use]
    pub fn add_scaled(&self, rate: &NewtonEulerRate, k: f64) -> Self {
        Self {
            position: self.position + rate.position * k,
            attitude: self.attitude + rate.attitude * k,
            velocity: self.velocity + rate.velocity * k,
            angular_velocity: self.angular_velocity + rate.angular_velocity * k,
        }
    }
}

impl RigidBody for NewtonEulerState {
    fn from_measurement(m: &Measurement) -> Self {
        Self {
            position: m.position,
            attitude: m.attitude,
            velocity: m.velocity,
            angular_velocity: m.angular_velocity,
        }
    }

    #[inline]
    fn step(&self, params: &PlantParams, u: &DualVector, t: f64, h: f64) -> Self {
        let mut x = rk4(self, h, |x, dt| x.rate(params, u, t + dt), Self::add_scaled);
        x.attitude /= x.attitude.norm();
        x
    }

    #[inline]
    fn measure(&self) -> Measurement {
        measurement(
            self.position,
            &self.attitude,
            &self.velocity,
            &self.angular_velocity,
        )
    }

    fn is_finite(&self) -> bool {
        // The measurement holds the same numbers (the sign flip keeps finiteness).
        self.measure().is_finite()
    }
}
