//! Rotor-level input: normalised motor commands `u_j ∈ [0, 1]` become rotor
//! speeds, thrusts and the body wrench (eqs. 20-22 with MATH.md D21's
//! parameters and [`crate::rotors`]' geometry).
//!
//! - **Speed.** `Ω_j = u_j Ω_max` once the motor has settled. With a time
//!   constant `τ_m` the speed follows as a first-order lag,
//!   `Ω̇ = (u Ω_max − Ω) / τ_m`, integrated exactly over a step with `u`
//!   held; without one (the default) it is the command at once.
//! - **Thrust curve.** `T_j = k_f Ω_j² = k_f Ω_max² u_j²`: thrust is quadratic
//!   in the command. PX4's `THR_MDL_FAC = 1` is that curve
//!   (`rel_thrust = f u² + (1 − f) u`).
//! - **Drag torque** `s_j C_M T_j` about body z, as in the yaw row of the
//!   geometry.
//!
//! The lag is the only state. It lives here, ahead of every rigid-body
//! formulation, rather than in one formulation's RK4 state: the motor's
//! equation does not depend on the body's state, so its exact solution under
//! a held command is cheaper and more accurate than any integrator, and all
//! three formulations then see the same wrench, held over the step as every
//! other wrench in this project is.
//!
//! A command that is not finite is taken as 0 and one outside `[0, 1]` is
//! clamped: deciding whether to apply such a command at all is the cycle
//! arbiter's job, and this module must never make a NaN thrust.

use crate::dual::DualVector;
use crate::rotors::{RotorModel, ROTORS};

/// Eight normalised motor commands, in the model's rotor order.
pub type MotorCommand = [f64; ROTORS];

/// The motors: their speeds now and how they follow a command.
#[derive(Clone, Copy, Debug)]
pub struct Motors {
    rotors: RotorModel,
    /// `τ_m` [s]; `None` for motors that follow their command at once.
    time_constant_s: Option<f64>,
    speed: [f64; ROTORS],
}

/// A motor time constant that is not positive and finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BadTimeConstant(pub f64);

impl Motors {
    /// Motors at rest.
    ///
    /// # Errors
    /// [`BadTimeConstant`] when the time constant is not positive and finite.
    pub fn new(rotors: RotorModel, time_constant_s: Option<f64>) -> Result<Self, BadTimeConstant> {
        if let Some(t) = time_constant_s {
            if !(t.is_finite() && t > 0.0) {
                return Err(BadTimeConstant(t));
            }
        }
        Ok(Self {
            rotors,
            time_constant_s,
            speed: [0.0; ROTORS],
        })
    }

    /// The command as applied: finite and within `[0, 1]`.
    #[must_use]
    pub fn admitted(u: &MotorCommand) -> MotorCommand {
        u.map(|x| {
            if x.is_finite() {
                x.clamp(0.0, 1.0)
            } else {
                0.0
            }
        })
    }

    /// Follows command `u` for `h` seconds.
    pub fn follow(&mut self, u: &MotorCommand, h: f64) {
        let target = Self::admitted(u).map(|x| x * self.rotors.params().max_speed_radps);
        match self.time_constant_s {
            None => self.speed = target,
            Some(tau) => {
                let reach = 1.0 - crate::math::exp(-h / tau);
                for (s, t) in self.speed.iter_mut().zip(target) {
                    *s += (t - *s) * reach;
                }
            }
        }
    }

    /// Follows command `u` over a step of `h` seconds and returns the wrench
    /// to hold over it: the rotors' wrench at the step's midpoint (exact
    /// without a lag, second-order with one).
    pub fn step(&mut self, u: &MotorCommand, h: f64) -> DualVector {
        // Whole rotors: scaling each thrust by 1 changes no bit.
        self.step_with(u, h, &[1.0; ROTORS])
    }

    /// [`Self::step`] with rotor j making `efficiency[j]` of its thrust (a
    /// failed rotor, `crate::environment::RotorHealth`); its reaction
    /// torque follows.
    pub fn step_with(
        &mut self,
        u: &MotorCommand,
        h: f64,
        efficiency: &[f64; ROTORS],
    ) -> DualVector {
        self.follow(u, 0.5 * h);
        let thrust = self.thrusts();
        let w = self
            .rotors
            .forward(&core::array::from_fn(|j| thrust[j] * efficiency[j]));
        self.follow(u, 0.5 * h);
        w
    }

    /// Rotor speeds `Ω_j` [rad/s].
    #[must_use]
    pub fn speeds(&self) -> &[f64; ROTORS] {
        &self.speed
    }

    /// Rotor thrusts `k_f Ω_j²` [N].
    #[must_use]
    pub fn thrusts(&self) -> [f64; ROTORS] {
        let k = self.rotors.params().thrust_coefficient;
        self.speed.map(|s| k * s * s)
    }

    /// The body wrench of the rotors as they turn now.
    #[must_use]
    pub fn wrench(&self) -> DualVector {
        self.rotors.forward(&self.thrusts())
    }

    /// The command that makes rotor thrusts `thrust` once settled
    /// (`u = √(T / k_f) / Ω_max`; negative thrusts give 0).
    #[must_use]
    pub fn command_for(&self, thrust: &[f64; ROTORS]) -> MotorCommand {
        let p = self.rotors.params();
        thrust.map(|t| crate::math::sqrt(t.max(0.0) / p.thrust_coefficient) / p.max_speed_radps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotors::RotorParams;

    fn rotors() -> RotorModel {
        RotorModel::try_new(RotorParams::default()).expect("default parameters are valid")
    }

    #[test]
    fn thrust_is_quadratic_in_the_command() {
        let mut m = Motors::new(rotors(), None).expect("no lag");
        m.follow(&[0.5; ROTORS], 0.001);
        let full = RotorParams::default().max_thrust_n();
        for t in m.thrusts() {
            assert!((t - 0.25 * full).abs() < 1e-12, "{t}");
        }
        assert!((m.wrench().re.z - 2.0 * full).abs() < 1e-9);
        assert!(
            m.wrench().du.norm() < 1e-12,
            "equal commands make no torque"
        );
    }

    #[test]
    fn a_lagging_motor_reaches_63_percent_in_one_time_constant() {
        let mut m = Motors::new(rotors(), Some(0.02)).expect("valid lag");
        for _ in 0..20 {
            m.follow(&[1.0; ROTORS], 0.001);
        }
        let expected = 1100.0 * (1.0 - (-1.0f64).exp());
        assert!((m.speeds()[0] - expected).abs() < 1e-9, "{}", m.speeds()[0]);
    }

    #[test]
    fn a_step_holds_the_midpoint_wrench_and_ends_at_the_step_end() {
        let mut lagging = Motors::new(rotors(), Some(0.02)).expect("valid lag");
        let w = lagging.step(&[1.0; ROTORS], 0.002);
        let mut half = Motors::new(rotors(), Some(0.02)).expect("valid lag");
        half.follow(&[1.0; ROTORS], 0.001);
        assert_eq!(w, half.wrench());
        half.follow(&[1.0; ROTORS], 0.001);
        assert_eq!(lagging.speeds(), half.speeds());
        let mut instant = Motors::new(rotors(), None).expect("no lag");
        let w = instant.step(&[0.5; ROTORS], 0.002);
        assert_eq!(
            w,
            instant.wrench(),
            "without a lag the wrench is the command's"
        );
    }

    #[test]
    fn bad_commands_never_make_bad_thrust() {
        let mut m = Motors::new(rotors(), None).expect("no lag");
        m.follow(
            &[f64::NAN, -1.0, 2.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0],
            0.001,
        );
        assert_eq!(m.speeds()[..4], [0.0, 0.0, 1100.0, 0.0]);
        assert!(m.wrench().re.z.is_finite());
    }

    #[test]
    fn command_for_inverts_the_thrust_curve() {
        let mut m = Motors::new(rotors(), None).expect("no lag");
        let u = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8];
        m.follow(&u, 0.001);
        let back = m.command_for(&m.thrusts());
        for (a, b) in u.iter().zip(back) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn a_bad_time_constant_is_refused() {
        assert!(Motors::new(rotors(), Some(0.0)).is_err());
        assert!(Motors::new(rotors(), Some(f64::NAN)).is_err());
    }
}
