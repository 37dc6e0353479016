//! The twistor formulation (the default): the pose carried as the six
//! numbers of `Γ_{B/I}`, integrated with no constraint to restore.
//!
//! Owns the twistor plant state (the twistor `Γ_{B/I}` of the body pose and
//! the body velocity `V^B_{BI} = ω^B + ε v^B`), its time derivative (eq. 15
//! for the pose, eq. 17 with D = I for the velocity, shared with the other
//! formulations in [`super::PlantParams::body_acceleration`]) and one RK4 step
//! `[t, t+h]` with the control wrench held constant, followed by the shadow
//! switch. No clock is read here: the caller passes the time of the step's
//! start in seconds.

use nalgebra::Vector3;

use super::PlantParams;
use crate::dual::DualVector;
use crate::dual_quaternion::rotate_inverse;
use crate::measurement::Measurement;
use crate::twistor::Twistor;

/// The plant's state.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PlantState {
    /// Pose of the body w.r.t. the inertial frame, `Γ_{B/I}`, kept with
    /// `|p| <= 1` by the shadow switch after each step.
    pub pose: Twistor,
    /// Body velocity `ω^B + ε v^B` [rad/s, m/s], body axes.
    pub velocity: DualVector,
}

/// The state's rate of change.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantRate {
    /// `Γ̇` (eq. 15).
    pub pose: Twistor,
    /// `V̇ = ω̇ + ε v̇` [rad/s², m/s²].
    pub velocity: DualVector,
}

impl PlantState {
    /// At rest at the position `r^I` [m] (inertial) with the attitude of MRP `p`.
    #[must_use]
    pub fn at_rest(p: &Vector3<f64>, position_inertial: &Vector3<f64>) -> Self {
        let q = crate::twistor::quaternion_from_mrp(p);
        let r_b = rotate_inverse(&q, position_inertial);
        Self {
            pose: Twistor::from_mrp_position(p, &r_b),
            velocity: DualVector::zero(),
        }
    }

    /// `self + k·rate`.
    #[inline]
    #[must_use]
    pub fn add_scaled(&self, rate: &PlantRate, k: f64) -> Self {
        Self {
            pose: self.pose.add_scaled(&rate.pose, k),
            velocity: self.velocity + rate.velocity.scale(k),
        }
    }

    /// The noise-free measurement of this state.
    #[must_use]
    pub fn measure(&self) -> Measurement {
        super::measurement(
            self.pose.position_outer(),
            &self.pose.attitude(),
            &self.velocity.du,
            &self.velocity.re,
        )
    }

    /// True when every component is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.pose.is_finite() && self.velocity.is_finite()
    }
}

impl PlantParams {
    /// The state's rate under the control wrench `u` (body frame) at time `t` [s]:
    /// `Γ̇ = ¼(1+Γ)V(1-Γ)`, `V̇ = M⁻¹(F_u + F_g + F_d - V × (M V))`.
    #[inline]
    #[must_use]
    pub fn rate(&self, x: &PlantState, u: &DualVector, t: f64) -> PlantRate {
        PlantRate {
            pose: x.pose.rate(&x.velocity),
            velocity: self.body_acceleration(
                &x.pose.gravity_in_body(self.gravity),
                &x.velocity,
                u,
                t,
            ),
        }
    }

    /// One classical RK4 step of length `h` [s] from `t` [s], the wrench `u`
    /// held constant, then the shadow switch (never inside the stages, D4).
    #[must_use]
    pub fn step(&self, x: &PlantState, u: &DualVector, t: f64, h: f64) -> PlantState {
        let x = super::rk4(
            x,
            h,
            |x, dt| self.rate(x, u, t + dt),
            PlantState::add_scaled,
        );
        PlantState {
            pose: x.pose.canonical(),
            velocity: x.velocity,
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::disturbance::Disturbance;
    use crate::mass::MassProperties;

    pub(in crate::dynamics) fn params() -> PlantParams {
        PlantParams {
            body: MassProperties::try_diagonal(1.282, Vector3::new(4.586e-3, 4.856e-3, 8.801e-3))
                .expect("valid body"),
            gravity: 9.81,
            disturbance: Disturbance::None,
        }
    }

    #[test]
    fn hover_thrust_holds_the_vehicle_still() {
        let p = params();
        let x0 = PlantState::at_rest(&Vector3::zeros(), &Vector3::new(1.0, 2.0, 3.0));
        let u = DualVector::new(Vector3::new(0.0, 0.0, 1.282 * 9.81), Vector3::zeros());
        let mut x = x0;
        for k in 0..1000 {
            x = p.step(&x, &u, k as f64 * 1e-3, 1e-3);
        }
        assert!((x.measure().position - Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-12);
    }

    #[test]
    fn free_fall_follows_gravity_whatever_the_attitude() {
        let p = params();
        let x0 = PlantState::at_rest(&Vector3::new(0.3, -0.2, 0.5), &Vector3::zeros());
        let mut x = x0;
        for k in 0..1000 {
            x = p.step(&x, &DualVector::zero(), k as f64 * 1e-3, 1e-3);
        }
        let z = x.measure().position.z;
        assert!((z + 0.5 * 9.81).abs() < 1e-10, "z = {z}");
    }

    #[test]
    fn at_rest_puts_the_vehicle_where_asked() {
        let r = Vector3::new(-1.0, 0.5, 2.0);
        let x = PlantState::at_rest(&Vector3::new(0.1346, -0.1567, 0.0951), &r);
        assert!((x.measure().position - r).norm() < 1e-15);
    }
}
