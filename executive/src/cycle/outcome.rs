//! What a cycle and a run come to, whoever ran them (`sim`, `run`, a
//! board): the record of one cycle, the true errors it compares, why a run
//! stopped and what it measured. Plain data, no behaviour beyond naming.

use controller::Command;
use logs::Metrics;
use plant::nalgebra::{Quaternion, Vector3};
use plant::rotors::RotorReport;
use plant::Measurement;

/// |r_BD| beyond which a run is declared diverged [m].
pub const DIVERGENCE_DISTANCE_M: f64 = 1000.0;

/// What the observer sees of one cycle.
#[derive(Clone, Copy, Debug)]
pub struct CycleRecord {
    /// Cycle number, from 0.
    pub k: u64,
    /// `t_k = k / rate` [s].
    pub t: f64,
    /// True relative position r^B_BD at t_k, body frame [m].
    pub position_error: Vector3<f64>,
    /// True relative MRP p_BD at t_k, |p| <= 1.
    pub attitude_error: Vector3<f64>,
    /// The vehicle's true pose at t_k.
    pub vehicle: Pose,
    /// The desired pose at t_k.
    pub desired: Pose,
    /// What the controller measured.
    pub measured: Measurement,
    /// The controller's output; `command.wrench` is applied over `[t_k, t_k+T]`.
    pub command: Command,
    /// What the rotors would do to make the applied wrench; under a
    /// motor-level board, what they did.
    pub rotors: RotorReport,
    /// Under a motor-level board: the motor commands applied.
    pub motors: Option<[f64; 8]>,
    /// Under a MAVLink board: the sensor sample it was sent (see
    /// `io::wire::WrenchMessage::sample`).
    pub sensors: Option<[f64; 12]>,
    /// With a fault schedule: the air's velocity [m/s] and each rotor's
    /// share of its thrust, for `/octohil/environment`.
    pub environment: Option<([f64; 3], [f64; 8])>,
}

/// Why a run stopped early.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Divergence {
    /// The plant state has a NaN or an infinity.
    NonFiniteState,
    /// |r_BD| exceeded [`DIVERGENCE_DISTANCE_M`]; the distance [m].
    TooFar(f64),
    /// The controller produced a NaN or an infinity.
    NonFiniteWrench,
}

impl Divergence {
    /// A short reason for reports.
    #[must_use]
    pub fn reason(&self) -> String {
        match self {
            Self::NonFiniteState => "non-finite plant state".to_string(),
            Self::TooFar(d) => format!("|r_BD| = {d:.6e} m exceeds {DIVERGENCE_DISTANCE_M} m"),
            Self::NonFiniteWrench => "non-finite control wrench".to_string(),
        }
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// Every planned cycle ran.
    Completed,
    /// Stopped at `cycle` for `why`; cycles before it were recorded.
    Diverged {
        /// The first cycle that could not run.
        cycle: u64,
        /// Why.
        why: Divergence,
    },
    /// Stopped on request or by supervision before the last cycle (the
    /// multi-process run only); cycles before `cycle` were recorded.
    Stopped {
        /// The first cycle that did not run.
        cycle: u64,
    },
}

/// Rotor figures over a run (the `rotors` object of the JSON).
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize)]
pub struct RotorSummary {
    /// Cycles whose wrench the rotors could not make (negative thrust or over
    /// the speed limit).
    pub infeasible_cycles: u64,
    /// Highest rotor speed asked for [rad/s].
    pub max_rotor_speed_radps: f64,
}

/// The result of a run.
#[derive(Clone, Copy, Debug)]
pub struct RunResult {
    /// How it ended.
    pub outcome: Outcome,
    /// Cycles recorded.
    pub cycles_run: u64,
    /// Tracking metrics over the recorded cycles.
    pub metrics: Metrics,
    /// Rotor figures.
    pub rotors: RotorSummary,
}

/// The true tracking errors of one cycle, and the two poses they compare.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrueErrors {
    /// r^B_BD [m].
    pub position: Vector3<f64>,
    /// p_BD, |p| <= 1.
    pub attitude: Vector3<f64>,
    /// The vehicle's true pose.
    pub vehicle: Pose,
    /// The desired pose.
    pub desired: Pose,
}

/// A pose in the inertial frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position [m].
    pub position: Vector3<f64>,
    /// Attitude `q_{B/I}` (or `q_{D/I}`), unit.
    pub attitude: Quaternion<f64>,
}
