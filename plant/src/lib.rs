//! The octorotor plant: twistor algebra and the vehicle model.
//!
//! Pure and `no_std`-capable: no clock, no I/O, no allocation. Time enters as
//! seconds computed by the caller; randomness only from a seeded generator.
//!
//! - [`dual`]: dual numbers and dual vectors (velocities `ω + ε v`, wrenches
//!   `f + ε τ`);
//! - [`dual_quaternion`]: quaternions and dual quaternions (conventions of
//!   MATH.md D1, D2);
//! - [`twistor`]: the pose twistor, its conversions, the shadow switch and the
//!   kinematics of eq. 15;
//! - [`mass`]: the dual mass operator of eqs. 18-20;
//! - [`dynamics`]: eq. 17 and the RK4 step, with the pose carried in one of
//!   three formulations (twistor, dual quaternion, Newton-Euler);
//! - [`disturbance`], [`measurement`]: the disturbance wrench, what a sensor
//!   reports and its seeded noise;
//! - [`rotors`]: the rotor geometry, the wrench of eight thrusts and the
//!   allocation of a wrench to them;
//! - [`motors`]: motor commands to rotor speeds, thrusts and the wrench;
//! - [`ned`]: the model's frames (ENU, FLU) against MAVLink's (NED, FRD);
//! - [`sensors`]: IMU, barometer, GPS and ground truth from the true state;
//! - [`ground`]: a ground plane to stand on, take off from and land on.
//!
//! The `std` feature (default) only selects the platform's float functions
//! instead of libm's ([`math`]).
#![cfg_attr(not(feature = "std"), no_std)]

pub mod disturbance;
pub mod dryden;
pub mod dual;
pub mod dual_quaternion;
pub mod dynamics;
pub mod environment;
pub mod ground;
pub mod mass;
pub mod math;
pub mod measurement;
pub mod motors;
pub mod ned;
pub mod rotors;
pub mod sensors;
pub mod twistor;

pub use dual::{Dual, DualVector};
pub use dual_quaternion::DualQuaternion;
pub use dynamics::{Formulation, PlantParams, PlantRate, PlantState, RigidBody, Vehicle};
pub use mass::MassProperties;
pub use measurement::{Measurement, MeasurementNoise, NoiseLevels};
pub use nalgebra;
pub use twistor::Twistor;
