//! The vehicle's rigid-body dynamics in three formulations, and the RK4 step
//! that integrates each.
//!
//! Owns the physical parameters ([`PlantParams`]), the body-frame velocity
//! equation they all share (eq. 17 with D = I: the Newton-Euler equations
//! written as one dual equation, MATH.md D6), and the choice of how the pose
//! is carried and integrated:
//!
//! - [`twistor`]: `Γ_{B/I}`, six numbers, no constraint (the default, eq. 15);
//! - [`dual_quaternion`]: the unit dual quaternion `qh_{B/I}`, eight numbers
//!   bound by two constraints restored after each step (eq. 4);
//! - [`newton_euler`]: position and unit quaternion apart, seven numbers and
//!   one constraint, with the translational and rotational equations apart.
//!
//! All three integrate the same physics with the same classical RK4, so a
//! closed loop agrees between them to the integrator's truncation error
//! (MATH.md D16). [`Vehicle`] picks one at run time without allocation.
//! Nothing here reads a clock: the caller passes the step's start time.

pub mod dual_quaternion;
pub mod newton_euler;
pub mod twistor;

use core::fmt;
use core::str::FromStr;

use nalgebra::{Quaternion, Vector3};

use crate::disturbance::Disturbance;
use crate::dual::DualVector;
use crate::dual_quaternion::rotate_inverse;
use crate::ground::Ground;
use crate::mass::MassProperties;
use crate::measurement::Measurement;

pub use twistor::{PlantRate, PlantState};

/// Physical parameters of the simulated vehicle and its environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantParams {
    /// Mass and inertia of the vehicle.
    pub body: MassProperties,
    /// Gravitational acceleration along `-z` of the inertial frame [m/s²].
    pub gravity: f64,
    /// External disturbance wrench, body frame.
    pub disturbance: Disturbance,
}

impl PlantParams {
    /// `V̇ = M⁻¹(F_u + F_g + F_d - V × (M V))` for the body velocity `v` at
    /// attitude `q_{B/I}` under the wrench `u` at time `t` [s].
    #[inline]
    #[must_use]
    pub fn velocity_rate(
        &self,
        q: &Quaternion<f64>,
        v: &DualVector,
        u: &DualVector,
        t: f64,
    ) -> DualVector {
        self.body_acceleration(&gravity_in_body(q, self.gravity), v, u, t)
    }

    /// Eq. 17's `V̇ = M⁻¹(F_u + F_g + F_d - V × (M V))` written out, given
    /// gravity's acceleration `g_b` [m/s²] in body axes:
    /// `ω̇ = J⁻¹(τ_u + τ_d - ω × J ω)`, `v̇ = (f_u + f_d)/m + g_b - ω × v`
    /// (the division a product with the stored `1/m`).
    ///
    /// The dual cross product `V × (M V)` also holds `v × (m v)`, which is
    /// zero: writing the two parts apart skips it, and takes `ω × (m v)/m`
    /// as `ω × v`. Every formulation's velocity equation is this one.
    #[inline]
    #[must_use]
    pub fn body_acceleration(
        &self,
        gravity_body: &Vector3<f64>,
        v: &DualVector,
        u: &DualVector,
        t: f64,
    ) -> DualVector {
        let (w, lin) = (&v.re, &v.du);
        let d = self.disturbance.at(t);
        let torque = u.du + d.du - w.cross(&(self.body.inertia * w));
        DualVector::new(
            self.body.inertia_inverse() * torque,
            (u.re + d.re) * self.body.mass_inverse() + gravity_body - w.cross(lin),
        )
    }
}

/// Gravity's acceleration in body axes, `q* (-g ẑ) q` for the attitude
/// `q_{B/I}`: the algebra of [`rotate_inverse`] for the one direction
/// gravity has (the same polynomial in `q`, unit or not), in a third of its
/// flops.
#[inline]
#[must_use]
pub fn gravity_in_body(q: &Quaternion<f64>, g: f64) -> Vector3<f64> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    -g * Vector3::new(
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// How the plant (and the controller) carries the pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum Formulation {
    /// Twistor `Γ = p + ε b` (default).
    #[default]
    Twistor,
    /// Unit dual quaternion `q + ε ½ q r`.
    DualQuaternion,
    /// Position vector and unit quaternion, translation and rotation apart.
    NewtonEuler,
}

impl Formulation {
    /// Every formulation, the default first.
    pub const ALL: [Self; 3] = [Self::Twistor, Self::DualQuaternion, Self::NewtonEuler];

    /// The name used on the command line and in JSON:
    /// `twistor`, `dual-quaternion` or `newton-euler`.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Twistor => "twistor",
            Self::DualQuaternion => "dual-quaternion",
            Self::NewtonEuler => "newton-euler",
        }
    }
}

impl fmt::Display for Formulation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A name that is not a formulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownFormulation;

impl fmt::Display for UnknownFormulation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("expected twistor, dual-quaternion or newton-euler")
    }
}

impl FromStr for Formulation {
    type Err = UnknownFormulation;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|f| f.as_str() == s)
            .ok_or(UnknownFormulation)
    }
}

/// What every formulation's state can do: be built from a physical state,
/// take one RK4 step, and say what a perfect sensor would read.
pub trait RigidBody: Copy {
    /// The state of the vehicle whose noise-free measurement is `m`.
    fn from_measurement(m: &Measurement) -> Self;
    /// One RK4 step of length `h` [s] from `t` [s], the wrench `u` held,
    /// with the formulation's constraint (if any) restored after it.
    #[must_use]
    fn step(&self, params: &PlantParams, u: &DualVector, t: f64, h: f64) -> Self;
    /// The noise-free measurement of this state.
    fn measure(&self) -> Measurement;
    /// True when every component is finite.
    fn is_finite(&self) -> bool;
}

/// The body velocity `ω + ε v` of a measurement, for building a state.
#[inline]
fn velocity_of(m: &Measurement) -> DualVector {
    DualVector::new(m.angular_velocity, m.velocity)
}

/// What a perfect sensor reads: the attitude in the hemisphere `w >= 0`.
#[inline]
fn measurement(
    position: Vector3<f64>,
    attitude: &Quaternion<f64>,
    velocity: &Vector3<f64>,
    angular_velocity: &Vector3<f64>,
) -> Measurement {
    Measurement {
        position,
        attitude: if attitude.w < 0.0 {
            -attitude
        } else {
            *attitude
        },
        velocity: *velocity,
        angular_velocity: *angular_velocity,
    }
}

/// A plant state in the formulation chosen at run time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Vehicle {
    /// See [`twistor`].
    Twistor(PlantState),
    /// See [`dual_quaternion`].
    DualQuaternion(dual_quaternion::DualQuaternionState),
    /// See [`newton_euler`].
    NewtonEuler(newton_euler::NewtonEulerState),
}

impl Vehicle {
    /// The physical state `initial` carried in `formulation`. The twistor
    /// keeps `initial` exactly; the others start from its measurement.
    #[must_use]
    pub fn new(formulation: Formulation, initial: &PlantState) -> Self {
        match formulation {
            Formulation::Twistor => Self::Twistor(*initial),
            Formulation::DualQuaternion => Self::DualQuaternion(
                dual_quaternion::DualQuaternionState::from_measurement(&initial.measure()),
            ),
            Formulation::NewtonEuler => Self::NewtonEuler(
                newton_euler::NewtonEulerState::from_measurement(&initial.measure()),
            ),
        }
    }

    /// Which formulation this is.
    #[must_use]
    pub fn formulation(&self) -> Formulation {
        match self {
            Self::Twistor(_) => Formulation::Twistor,
            Self::DualQuaternion(_) => Formulation::DualQuaternion,
            Self::NewtonEuler(_) => Formulation::NewtonEuler,
        }
    }

    /// One RK4 step (see [`RigidBody::step`]).
    #[inline]
    pub fn step(&mut self, params: &PlantParams, u: &DualVector, t: f64, h: f64) {
        match self {
            Self::Twistor(x) => *x = RigidBody::step(x, params, u, t, h),
            Self::DualQuaternion(x) => *x = x.step(params, u, t, h),
            Self::NewtonEuler(x) => *x = x.step(params, u, t, h),
        }
    }

    /// Lets `ground` act after a step of `h` seconds from `before`
    /// ([`crate::ground`]); true when the vehicle touched it. The state is
    /// rebuilt from its measurement only then, so a flight clear of the
    /// ground is integrated exactly as without one.
    pub fn rest_on(&mut self, ground: &Ground, before: &Measurement, h: f64) -> bool {
        let Some(m) = ground.resolve(before, &self.measure(), h) else {
            return false;
        };
        *self = match self {
            Self::Twistor(_) => Self::Twistor(RigidBody::from_measurement(&m)),
            Self::DualQuaternion(_) => {
                Self::DualQuaternion(dual_quaternion::DualQuaternionState::from_measurement(&m))
            }
            Self::NewtonEuler(_) => {
                Self::NewtonEuler(newton_euler::NewtonEulerState::from_measurement(&m))
            }
        };
        true
    }

    /// The noise-free measurement.
    #[inline]
    #[must_use]
    pub fn measure(&self) -> Measurement {
        match self {
            Self::Twistor(x) => x.measure(),
            Self::DualQuaternion(x) => x.measure(),
            Self::NewtonEuler(x) => x.measure(),
        }
    }

    /// True when every component is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        match self {
            Self::Twistor(x) => x.is_finite(),
            Self::DualQuaternion(x) => x.is_finite(),
            Self::NewtonEuler(x) => x.is_finite(),
        }
    }

    /// The bytes of state the formulation carries and integrates.
    #[must_use]
    pub const fn state_bytes(formulation: Formulation) -> usize {
        match formulation {
            Formulation::Twistor => core::mem::size_of::<PlantState>(),
            Formulation::DualQuaternion => {
                core::mem::size_of::<dual_quaternion::DualQuaternionState>()
            }
            Formulation::NewtonEuler => core::mem::size_of::<newton_euler::NewtonEulerState>(),
        }
    }
}

impl RigidBody for PlantState {
    fn from_measurement(m: &Measurement) -> Self {
        let r_b = rotate_inverse(&m.attitude, &m.position);
        Self {
            pose: crate::twistor::Twistor::from_attitude_position(&m.attitude, &r_b),
            velocity: velocity_of(m),
        }
    }
    #[inline]
    fn step(&self, params: &PlantParams, u: &DualVector, t: f64, h: f64) -> Self {
        params.step(self, u, t, h)
    }
    #[inline]
    fn measure(&self) -> Measurement {
        PlantState::measure(self)
    }
    fn is_finite(&self) -> bool {
        PlantState::is_finite(self)
    }
}

/// One classical RK4 step of length `h` on any state: `rate(x, dt)` is the
/// rate at the stage time `t + dt`, `add(x, k, c)` is `x + c·k`. The result
/// is `x + h/6 (k1 + 2 k2 + 2 k3 + k4)`, summed in that order; restoring a
/// constraint is the caller's, after the step and never inside the stages.
#[inline]
fn rk4<S, R>(x: &S, h: f64, rate: impl Fn(&S, f64) -> R, add: impl Fn(&S, &R, f64) -> S) -> S {
    let k1 = rate(x, 0.0);
    let k2 = rate(&add(x, &k1, 0.5 * h), 0.5 * h);
    let k3 = rate(&add(x, &k2, 0.5 * h), 0.5 * h);
    let k4 = rate(&add(x, &k3, h), h);
    let sixth = h / 6.0;
    let x = add(x, &k1, sixth);
    let x = add(&x, &k2, 2.0 * sixth);
    let x = add(&x, &k3, 2.0 * sixth);
    add(&x, &k4, sixth)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::twistor::quaternion_from_mrp;

    fn params() -> PlantParams {
        PlantParams {
            disturbance: Disturbance::Sinusoidal {
                offset: DualVector::zero(),
                amplitude: DualVector::from_array([0.5, 0.5, 0.5, 0.01, 0.01, 0.01]),
                frequency_hz: 0.3,
                phase_rad: 0.0,
            },
            ..twistor::tests::params()
        }
    }

    /// A tumbling, drifting vehicle under a varying wrench for 2 s.
    fn fly(formulation: Formulation) -> Measurement {
        let mut initial =
            PlantState::at_rest(&Vector3::new(0.3, -0.5, 0.6), &Vector3::new(1.0, 2.0, 3.0));
        initial.velocity =
            DualVector::new(Vector3::new(2.0, -1.0, 3.0), Vector3::new(0.5, 0.2, -1.0));
        let mut x = Vehicle::new(formulation, &initial);
        let p = params();
        for k in 0..2000 {
            let t = f64::from(k) * 1e-3;
            let u = DualVector::new(
                Vector3::new(0.3 * t, -0.2, 12.0 + t),
                Vector3::new(0.01 * t, -0.02, 0.005),
            );
            x.step(&p, &u, t, 1e-3);
        }
        assert_eq!(x.formulation(), formulation);
        x.measure()
    }

    #[test]
    fn the_three_formulations_fly_the_same_open_loop() {
        // The shadow switch fires on the way: |p| = 0.84 at the start, and the
        // vehicle spins at over 3 rad/s.
        let reference = fly(Formulation::Twistor);
        for f in [Formulation::DualQuaternion, Formulation::NewtonEuler] {
            let m = fly(f);
            let dq = (m.attitude.coords - reference.attitude.coords).norm();
            let dr = (m.position - reference.position).norm();
            let dv = (m.velocity - reference.velocity).norm();
            let dw = (m.angular_velocity - reference.angular_velocity).norm();
            assert!(
                dq < 1e-10 && dr < 1e-10 && dv < 1e-10 && dw < 1e-10,
                "{f}: {dq:e} {dr:e} {dv:e} {dw:e}"
            );
        }
    }

    #[test]
    fn a_step_restores_each_formulations_constraint() {
        let m = Measurement {
            position: Vector3::new(1.0, -2.0, 0.5),
            attitude: quaternion_from_mrp(&Vector3::new(0.2, 0.1, -0.4)),
            velocity: Vector3::new(3.0, 0.0, -1.0),
            angular_velocity: Vector3::new(20.0, -15.0, 9.0),
        };
        let u = DualVector::zero();
        let dq = dual_quaternion::DualQuaternionState::from_measurement(&m).step(
            &params(),
            &u,
            0.0,
            0.01,
        );
        assert!((dq.pose.re.norm() - 1.0).abs() < 1e-15);
        assert!(dq.pose.re.coords.dot(&dq.pose.du.coords).abs() < 1e-15);
        let ne =
            newton_euler::NewtonEulerState::from_measurement(&m).step(&params(), &u, 0.0, 0.01);
        assert!((ne.attitude.norm() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn a_state_built_from_a_measurement_measures_the_same() {
        let m = Measurement {
            position: Vector3::new(1.0, -2.0, 0.5),
            attitude: quaternion_from_mrp(&Vector3::new(0.2, 0.1, -0.4)),
            velocity: Vector3::new(3.0, 0.0, -1.0),
            angular_velocity: Vector3::new(0.1, -0.2, 0.3),
        };
        let back = [
            PlantState::from_measurement(&m).measure(),
            dual_quaternion::DualQuaternionState::from_measurement(&m).measure(),
            newton_euler::NewtonEulerState::from_measurement(&m).measure(),
        ];
        for b in back {
            assert!((b.position - m.position).norm() < 1e-15);
            assert!((b.attitude.coords - m.attitude.coords).norm() < 1e-15);
            assert_eq!(
                (b.velocity, b.angular_velocity),
                (m.velocity, m.angular_velocity)
            );
        }
    }

    #[test]
    fn formulation_names_round_trip() {
        for f in Formulation::ALL {
            assert_eq!(f.as_str().parse::<Formulation>(), Ok(f));
        }
        assert_eq!("quaternion".parse::<Formulation>(), Err(UnknownFormulation));
        assert_eq!(Formulation::default(), Formulation::Twistor);
    }
}
