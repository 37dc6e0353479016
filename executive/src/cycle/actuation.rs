//! What a controller commands, at either level: the paper's body wrench, or
//! normalised motor commands from a motor-level board (PX4 over MAVLink),
//! and the executive's actuator stage that turns either into the wrench the
//! plant holds over the cycle.
//!
//! The arbiter decides on an [`Actuation`] through [`ActuationRules`] as on
//! any command: finite, admitted, and what a fallback of it is. A motor
//! command is admitted when every `u_j` is in `[0, 1]`; its fallback is
//! itself clamped there. The safe fallback of a motor-level run is the
//! hover command: every rotor at the thrust that holds the vehicle's weight,
//! the motor-level twin of gravity compensation.
//!
//! [`Actuator`] holds the motors' state (their speeds under the optional
//! first-order lag, `plant::motors`), so the plant receives a wrench as it
//! always does and all three formulations see the same one. It is pure: no
//! clock, no I/O, no allocation.

use controller::{Command, Limits};
use plant::environment::RotorHealth;
use plant::motors::{MotorCommand, Motors};
use plant::rotors::RotorModel;
use plant::DualVector;

use super::arbiter::CommandRules;

/// One cycle's command, at the level the controller works at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Actuation {
    /// The body wrench and the law's internals.
    Wrench(Command),
    /// Normalised motor commands, model rotor order.
    Motors(MotorCommand),
}

impl Actuation {
    /// The motor commands, if this is motor-level.
    #[must_use]
    pub fn motors(&self) -> Option<&MotorCommand> {
        match self {
            Self::Motors(u) => Some(u),
            Self::Wrench(_) => None,
        }
    }
}

/// The arbiter's view of an [`Actuation`].
#[derive(Clone, Copy, Debug)]
pub struct ActuationRules {
    /// The wrench limits.
    pub limits: Limits,
}

impl CommandRules for ActuationRules {
    type Command = Actuation;

    fn is_finite(&self, a: &Actuation) -> bool {
        match a {
            Actuation::Wrench(c) => c.wrench.is_finite(),
            Actuation::Motors(u) => u.iter().all(|x| x.is_finite()),
        }
    }

    fn admits(&self, a: &Actuation) -> bool {
        match a {
            Actuation::Wrench(c) => self.limits.admits(&c.wrench),
            Actuation::Motors(u) => u.iter().all(|x| (0.0..=1.0).contains(x)),
        }
    }

    fn as_fallback(&self, held: &Actuation) -> Actuation {
        match held {
            Actuation::Wrench(c) => {
                let w = self.limits.saturate(&c.wrench);
                Actuation::Wrench(Command {
                    wrench: w,
                    unsaturated: w,
                    surface: DualVector::zero(),
                })
            }
            Actuation::Motors(u) => Actuation::Motors(Motors::admitted(u)),
        }
    }
}

/// The executive's actuator stage: the wrench each decided actuation makes
/// over its cycle.
#[derive(Clone, Copy, Debug)]
pub struct Actuator {
    motors: Motors,
    step_s: f64,
}

impl Actuator {
    /// Motors at rest, cycles of `step_s`.
    #[must_use]
    pub fn new(motors: Motors, step_s: f64) -> Self {
        Self { motors, step_s }
    }

    /// The command whose wrench is held over the cycle: a wrench-level
    /// command as it is (a rotor fault acts on it in the plant,
    /// `faults.rs`); a motor-level one through the motors (which then
    /// have followed it for the cycle), each rotor making `health`'s share
    /// of its thrust.
    pub fn apply(&mut self, a: &Actuation, health: &RotorHealth) -> Command {
        match a {
            Actuation::Wrench(c) => *c,
            Actuation::Motors(u) => {
                let w = self.motors.step_with(u, self.step_s, &health.efficiency);
                Command {
                    wrench: w,
                    unsaturated: w,
                    surface: DualVector::zero(),
                }
            }
        }
    }

    /// The rotor speeds at the end of the last cycle applied [rad/s].
    #[must_use]
    pub fn rotor_speeds(&self) -> &[f64; 8] {
        self.motors.speeds()
    }
}

/// The motor command that hovers: equal rotor thrusts summing to the weight
/// `mass · gravity`, no torque.
#[must_use]
pub fn hover(rotors: &RotorModel, mass: f64, gravity: f64) -> MotorCommand {
    let p = rotors.params();
    let thrust = mass * gravity / 8.0;
    let u = plant::math::sqrt(thrust / p.thrust_coefficient) / p.max_speed_radps;
    [u; 8]
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant::rotors::RotorParams;

    fn rules() -> ActuationRules {
        ActuationRules {
            limits: Limits {
                force_n: 100.0,
                torque_nm: 1.0,
            },
        }
    }

    #[test]
    fn motor_commands_are_judged_as_motor_commands() {
        let r = rules();
        let ok = Actuation::Motors([0.0, 0.5, 1.0, 0.2, 0.2, 0.2, 0.2, 0.2]);
        assert!(r.is_finite(&ok) && r.admits(&ok));
        let over = Actuation::Motors([1.2; 8]);
        assert!(r.is_finite(&over) && !r.admits(&over));
        assert_eq!(r.as_fallback(&over), Actuation::Motors([1.0; 8]));
        let nan = Actuation::Motors([f64::NAN; 8]);
        assert!(!r.is_finite(&nan));
    }

    #[test]
    fn hover_holds_the_weight_through_the_actuator() {
        let model = RotorModel::try_new(RotorParams::default()).expect("valid");
        let u = hover(&model, 1.282, 9.81);
        let mut a = Actuator::new(Motors::new(model, None).expect("no lag"), 0.001);
        let c = a.apply(&Actuation::Motors(u), &RotorHealth::default());
        assert!(
            (c.wrench.re.z - 1.282 * 9.81).abs() < 1e-9,
            "{:?}",
            c.wrench
        );
        assert!(c.wrench.du.norm() < 1e-12);
        assert!((a.rotor_speeds()[0] - 396.5).abs() < 0.5);
        // Rotor 1 stopped: an eighth of the lift gone, and its torque.
        let mut one_off = RotorHealth::default();
        one_off.efficiency[0] = 0.0;
        let f = a.apply(&Actuation::Motors(u), &one_off);
        assert!((f.wrench.re.z - 1.282 * 9.81 * 7.0 / 8.0).abs() < 1e-9);
        assert!(f.wrench.du.norm() > 0.01);
    }

    #[test]
    fn a_wrench_passes_unchanged() {
        let model = RotorModel::try_new(RotorParams::default()).expect("valid");
        let mut a = Actuator::new(Motors::new(model, None).expect("no lag"), 0.001);
        let c = Command {
            wrench: DualVector::from_array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3]),
            unsaturated: DualVector::from_array([1.0, 2.0, 3.0, 0.1, 0.2, 0.4]),
            surface: DualVector::zero(),
        };
        assert_eq!(a.apply(&Actuation::Wrench(c), &RotorHealth::default()), c);
    }
}
