//! The stand-in's flight: a mission (arm, take off to 2 m, fly 3 m east,
//! hover 5 s, land, disarm) and a cascaded controller on the ground-truth
//! state, in MAVLink's frames (NED, FRD), as an autopilot would see them.
//!
//! The cascade: position and velocity errors to a desired acceleration
//! (PD, limited to 3 m/s² each way, so at most 17° of tilt); that and
//! gravity to a thrust vector, whose direction is the desired body z and
//! whose projection on the current body z is the thrust; the desired
//! attitude (that z, heading north) to body torques by the geometric
//! attitude law `τ = −K_R e_R − K_ω ω` (Lee, Leok and McClamroch); the
//! thrust and torques to eight rotor thrusts through the airframe's
//! geometry (`plant::rotors`, which PX4 would know from its `CA_ROTORn_*`
//! parameters), and those to commands `u = √(T / k_f) / Ω_max`, PX4's
//! quadratic thrust curve. The vehicle must tilt to move east: the
//! sideways leg exercises the attitude, the frames and the allocation.
//!
//! Pure: time comes in as the sensor time of each sample.

use plant::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use plant::rotors::RotorModel;
use plant::DualVector;

/// The ground truth of one sample, NED and FRD.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truth {
    /// Position from home, NED [m].
    pub position: Vector3<f64>,
    /// Velocity, NED [m/s].
    pub velocity: Vector3<f64>,
    /// `q_{FRD→NED}`.
    pub attitude: Quaternion<f64>,
    /// Body rates, FRD [rad/s].
    pub rates: Vector3<f64>,
}

/// Where the mission is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// On the ground, disarmed, waiting for the estimator to settle.
    Waiting,
    /// Armed, motors at idle.
    Armed,
    /// Climbing to 2 m.
    TakingOff,
    /// Flying 3 m east at 2 m.
    Moving,
    /// Holding the point for 5 s.
    Hovering,
    /// Descending until the ground holds the vehicle.
    Landing,
    /// Back on the ground, disarmed.
    Done,
}

impl Phase {
    /// The name printed when the phase begins.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Waiting => "waiting",
            Self::Armed => "armed",
            Self::TakingOff => "taking off",
            Self::Moving => "moving",
            Self::Hovering => "hovering",
            Self::Landing => "landing",
            Self::Done => "landed and disarmed",
        }
    }
}

/// The mission's geometry and timing.
const ARM_AT_S: f64 = 1.0;
const IDLE_S: f64 = 0.5;
const IDLE_COMMAND: f64 = 0.1;
const ALTITUDE_M: f64 = 2.0;
const EAST_M: f64 = 3.0;
const CLIMB_MPS: f64 = 1.0;
const TRAVEL_MPS: f64 = 1.0;
const DESCENT_MPS: f64 = 0.5;
const HOVER_S: f64 = 5.0;
const ARRIVED_M: f64 = 0.05;
const ACCEL_LIMIT: f64 = 3.0;
/// How fast the setpoint slows down before a target [m/s²].
const SETPOINT_DECELERATION: f64 = 0.5;
/// Below this speed at a target, the vehicle has settled there [m/s].
const SETTLED_MPS: f64 = 0.05;

/// The stand-in's controller and mission state.
#[derive(Clone, Debug)]
pub struct Flight {
    rotors: RotorModel,
    mass: f64,
    inertia: Vector3<f64>,
    gravity: f64,
    phase: Phase,
    phase_start_s: f64,
    /// The setpoint, NED [m], and its rate [m/s].
    setpoint: Vector3<f64>,
    setpoint_rate: Vector3<f64>,
    setpoint_acceleration: Vector3<f64>,
}

/// What the flight commands for one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// The armed bit.
    pub armed: bool,
    /// Motor commands in the model's rotor order, `[0, 1]`.
    pub motors: [f64; 8],
}

impl Flight {
    /// The mission for an airframe of `rotors`, `mass` and principal
    /// `inertia` under `gravity`.
    #[must_use]
    pub fn new(rotors: RotorModel, mass: f64, inertia: Vector3<f64>, gravity: f64) -> Self {
        Self {
            rotors,
            mass,
            inertia,
            gravity,
            phase: Phase::Waiting,
            phase_start_s: 0.0,
            setpoint: Vector3::zeros(),
            setpoint_rate: Vector3::zeros(),
            setpoint_acceleration: Vector3::zeros(),
        }
    }

    /// Where the mission is.
    #[must_use]
    pub fn phase(&self) -> Phase {
        self.phase
    }

    fn enter(&mut self, phase: Phase, t: f64) {
        self.phase = phase;
        self.phase_start_s = t;
    }

    /// Moves the setpoint towards `target` at `speed`, slowing down to stop
    /// on it at [`SETPOINT_DECELERATION`], and says when it is there.
    fn ramp(&mut self, target: Vector3<f64>, speed: f64, dt: f64) -> bool {
        let to_go = target - self.setpoint;
        let speed = speed.min((2.0 * SETPOINT_DECELERATION * to_go.norm()).sqrt());
        let step = speed * dt;
        let rate_before = self.setpoint_rate;
        let there = to_go.norm() <= step;
        if there {
            self.setpoint = target;
            self.setpoint_rate = Vector3::zeros();
        } else {
            self.setpoint_rate = to_go.normalize() * speed;
            self.setpoint += self.setpoint_rate * dt;
        }
        self.setpoint_acceleration = if dt > 0.0 {
            (self.setpoint_rate - rate_before) / dt
        } else {
            Vector3::zeros()
        };
        there
    }

    /// The mission's next step at time `t` [s] (step `dt`) from `truth`.
    fn advance(&mut self, t: f64, dt: f64, truth: &Truth) {
        // Only a moving setpoint has an acceleration to feed forward.
        self.setpoint_acceleration = Vector3::zeros();
        let since = t - self.phase_start_s;
        let near = |p: Vector3<f64>| {
            (truth.position - p).norm() < ARRIVED_M && truth.velocity.norm() < SETTLED_MPS
        };
        let climbed = Vector3::new(0.0, 0.0, -ALTITUDE_M);
        let east = Vector3::new(0.0, EAST_M, -ALTITUDE_M);
        match self.phase {
            Phase::Waiting if t >= ARM_AT_S => self.enter(Phase::Armed, t),
            Phase::Armed if since >= IDLE_S => {
                self.setpoint = truth.position;
                self.enter(Phase::TakingOff, t);
            }
            Phase::TakingOff => {
                let there = self.ramp(climbed, CLIMB_MPS, dt);
                if there && near(climbed) {
                    self.enter(Phase::Moving, t);
                }
            }
            Phase::Moving => {
                let there = self.ramp(east, TRAVEL_MPS, dt);
                if there && near(east) {
                    self.enter(Phase::Hovering, t);
                }
            }
            Phase::Hovering if since >= HOVER_S => self.enter(Phase::Landing, t),
            Phase::Landing => {
                // Aim below the ground, so the descent goes on until the
                // ground stops it.
                let below = Vector3::new(east.x, east.y, 0.5);
                self.ramp(below, DESCENT_MPS, dt);
                let on_ground = truth.position.z > -0.02 && truth.velocity.norm() < 0.05;
                if on_ground && since > 1.0 {
                    self.enter(Phase::Done, t);
                }
            }
            _ => {}
        }
    }

    /// The command for the sample at `t` [s], `dt` after the last.
    pub fn step(&mut self, t: f64, dt: f64, truth: &Truth) -> Output {
        self.advance(t, dt, truth);
        match self.phase {
            Phase::Waiting | Phase::Done => Output {
                armed: false,
                motors: [0.0; 8],
            },
            Phase::Armed => Output {
                armed: true,
                motors: [IDLE_COMMAND; 8],
            },
            _ => Output {
                armed: true,
                motors: self.fly(truth),
            },
        }
    }

    /// The cascade from the setpoint to the motors.
    fn fly(&self, truth: &Truth) -> [f64; 8] {
        // Natural frequency 1.7 rad/s, critically damped, with the
        // setpoint's acceleration fed forward.
        let (kp, kd) = (3.0, 3.5);
        let mut a = self.setpoint_acceleration
            + kp * (self.setpoint - truth.position)
            + kd * (self.setpoint_rate - truth.velocity);
        a = a.map(|x| x.clamp(-ACCEL_LIMIT, ACCEL_LIMIT));
        let force = self.mass * (a - Vector3::new(0.0, 0.0, self.gravity));
        let r = UnitQuaternion::from_quaternion(truth.attitude).to_rotation_matrix();
        let r = r.matrix();
        let b3 = -force.normalize();
        let heading = Vector3::x();
        let b2 = b3.cross(&heading).normalize();
        let b1 = b2.cross(&b3);
        let rd = Matrix3::from_columns(&[b1, b2, b3]);
        let thrust = (-force.dot(&r.column(2))).max(0.0);
        let e = 0.5 * (rd.transpose() * r - r.transpose() * rd);
        let e_r = Vector3::new(e[(2, 1)], e[(0, 2)], e[(1, 0)]);
        // Natural frequency 12 rad/s, damping 0.8, per axis.
        let (wn, zeta) = (12.0, 0.8);
        let torque = self
            .inertia
            .component_mul(&(-wn * wn * e_r - 2.0 * zeta * wn * truth.rates));
        self.mix(thrust, &torque)
    }

    /// Thrust along body up and FRD torques to motor commands.
    fn mix(&self, thrust: f64, torque_frd: &Vector3<f64>) -> [f64; 8] {
        let w = DualVector::new(
            Vector3::new(0.0, 0.0, thrust),
            Vector3::new(torque_frd.x, -torque_frd.y, -torque_frd.z),
        );
        let p = self.rotors.params();
        self.rotors.inverse(&w).map(|t| {
            let u = (t.max(0.0) / p.thrust_coefficient).sqrt() / p.max_speed_radps;
            u.clamp(0.0, 1.0)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant::rotors::RotorParams;

    fn flight() -> Flight {
        let rotors = RotorModel::try_new(RotorParams::default()).expect("valid");
        Flight::new(
            rotors,
            1.282,
            Vector3::new(4.586e-3, 4.856e-3, 8.801e-3),
            9.81,
        )
    }

    fn level_at(position: Vector3<f64>) -> Truth {
        Truth {
            position,
            velocity: Vector3::zeros(),
            attitude: Quaternion::identity(),
            rates: Vector3::zeros(),
        }
    }

    #[test]
    fn it_waits_disarmed_then_arms_at_idle() {
        let mut f = flight();
        let ground = level_at(Vector3::zeros());
        assert_eq!(
            f.step(0.5, 0.004, &ground),
            Output {
                armed: false,
                motors: [0.0; 8]
            }
        );
        let o = f.step(1.0, 0.004, &ground);
        assert!(o.armed && o.motors == [IDLE_COMMAND; 8]);
        assert_eq!(f.phase(), Phase::Armed);
    }

    #[test]
    fn hovering_on_the_setpoint_holds_the_weight_with_equal_rotors() {
        let f = flight();
        let u = f.fly(&level_at(Vector3::zeros()));
        let p = RotorParams::default();
        let total: f64 = u
            .iter()
            .map(|u| p.thrust_coefficient * (u * p.max_speed_radps).powi(2))
            .sum();
        assert!((total - 1.282 * 9.81).abs() < 1e-9, "{total}");
        assert!(u.iter().all(|x| (x - u[0]).abs() < 1e-12));
    }

    #[test]
    fn to_go_east_it_rolls_right() {
        // Setpoint 1 m east of a level vehicle: the desired body z tilts so
        // the thrust points east; the torque that rolls the right side down
        // is a positive FRD roll torque, which the mix turns into more
        // thrust on the left rotors (axes 1 and 2, y > 0 in the model).
        let mut f = flight();
        f.setpoint = Vector3::new(0.0, 1.0, 0.0);
        let u = f.fly(&level_at(Vector3::zeros()));
        let left: f64 = u[..4].iter().sum();
        let right: f64 = u[4..].iter().sum();
        assert!(left > right, "left {left} right {right}");
    }
}
