//! What a run leaves in the log: fixed-size, `Copy` records the cycle thread
//! hands to the logger without allocating, and the description of the run.

use serde::{Deserialize, Serialize};

use crate::timing::{CycleStatus, CycleTiming};

/// A pose in the inertial (world) frame, z up.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position [m].
    pub position: [f64; 3],
    /// Attitude `q_{B/I}` `[w, x, y, z]`.
    pub attitude: [f64; 4],
}

impl Default for Pose {
    fn default() -> Self {
        Self {
            position: [0.0; 3],
            attitude: [1.0, 0.0, 0.0, 0.0],
        }
    }
}

/// The record of one cycle. Frames and units as in `octohil sim --trace`:
/// errors are the true relative pose at `t_k` in the body frame, the wrench
/// is the one applied over `[t_k, t_k + T]`, body frame.
///
/// Its message is `/octohil/cycle` (`octohil.Cycle`, see `schema`); the
/// parts marked "own channel" travel in messages of their own (see
/// `writer`) and the reader puts them back. The serde form is the JSON of
/// the logs written before protobuf, which the reader still reads.
#[derive(Clone, Copy, Debug, PartialEq, Default, Deserialize)]
pub struct CycleLog {
    /// Cycle number k.
    pub cycle: u64,
    /// Scheduled release time (start epoch + k T) [ns since the Unix epoch].
    pub log_time_ns: u64,
    /// When the cycle was recorded [ns since the Unix epoch].
    pub publish_time_ns: u64,
    /// r^B_BD [m].
    pub position_error: [f64; 3],
    /// p_BD (relative MRP, |p| <= 1).
    pub attitude_error: [f64; 3],
    /// The sliding variable s [rad/s, m/s], when the log carries it: a
    /// board's, as it sent it. The project's own laws are pure functions of
    /// the measured state, so for them it is left out and `replay`
    /// recomputes it.
    #[serde(default)]
    pub surface: Option<[f64; 6]>,
    /// Applied wrench `[f [N], τ [N·m]]`.
    pub wrench: [f64; 6],
    /// The controller's wrench before saturation `[f, τ]`, only when
    /// saturation changed it (see [`CycleLog::unsaturated_or_applied`]).
    #[serde(default)]
    pub unsaturated: Option<[f64; 6]>,
    /// The state the controller was given: kept by default (`[logs]
    /// measured`), always when the plant was a board. A simulated plant's is
    /// the true state with seeded noise, which `replay` can draw again.
    #[serde(default)]
    pub measured: Option<MeasuredState>,
    /// Per-axis rotor thrusts F1..F4 [N] (the rotor speeds follow from the
    /// wrench and the airframe; a motor-level board's are in `actuators`).
    pub axis_thrust: [f64; 4],
    /// The applied wrench was the executive's fallback.
    pub fallback: bool,
    /// The vehicle's true pose at `t_k` (own channel: `/tf/body`).
    #[serde(skip)]
    pub vehicle: Pose,
    /// The desired pose at `t_k` (own channel: `/tf/desired`).
    #[serde(skip)]
    pub desired: Pose,
    /// The executive's measurements (own channel: `/octohil/timing`).
    #[serde(skip)]
    pub timing: CycleTiming,
    /// What went wrong (own channel: `/octohil/timing`).
    #[serde(skip)]
    pub status: CycleStatus,
    /// Under a motor-level board (PX4 over MAVLink): the motor commands and
    /// the sensor sample it was sent (own channel: `/octohil/actuators`).
    #[serde(skip)]
    pub actuators: Option<Actuators>,
    /// With a fault schedule: the wind and the rotors' health (own
    /// channel: `/octohil/environment`).
    #[serde(skip)]
    pub environment: Option<Environment>,
}

impl CycleLog {
    /// The controller's wrench before saturation: the logged one, or the
    /// applied one when the log left it out as equal.
    #[must_use]
    pub fn unsaturated_or_applied(&self) -> [f64; 6] {
        self.unsaturated.unwrap_or(self.wrench)
    }
}

/// A measured state as the controller read it.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct MeasuredState {
    /// Position, inertial [m].
    pub position: [f64; 3],
    /// Attitude `q_{B/I}` `[w, x, y, z]`.
    pub attitude: [f64; 4],
    /// Body velocity [m/s].
    pub velocity: [f64; 3],
    /// Body angular velocity [rad/s].
    pub angular_velocity: [f64; 3],
}

/// What the vehicle met in one cycle besides its commands (a run with a
/// fault schedule).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Environment {
    /// The air's velocity, inertial [m/s].
    pub wind: [f64; 3],
    /// Each model rotor's share of its thrust.
    pub rotor_efficiency: [f64; 8],
}

/// A motor-level board's side of one cycle: what it commanded, how the
/// rotors turned, and the synthesized sensor sample it read.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Actuators {
    /// Motor commands applied, `u ∈ [0, 1]`, model rotor order.
    pub motors: [f64; 8],
    /// Rotor speeds after the cycle [rad/s].
    pub rotor_speed: [f64; 8],
    /// The sample sent for the state the command answers.
    pub sensors: SensorSample,
}

/// One synthesized sensor sample, in MAVLink's frames (FRD). The shape of
/// `plant::sensors::ImuSample`, declared again because `logs` depends on no
/// crate of the project's: the log's format is its own.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct SensorSample {
    /// Specific force [m/s²].
    pub accel: [f64; 3],
    /// Body rates [rad/s].
    pub gyro: [f64; 3],
    /// Magnetic field [gauss].
    pub mag: [f64; 3],
    /// Static pressure [hPa].
    pub abs_pressure_hpa: f64,
    /// Pressure altitude [m].
    pub pressure_alt_m: f64,
    /// Temperature [°C].
    pub temperature_c: f64,
}

impl SensorSample {
    /// From the twelve numbers a wrench message carries, in this order.
    #[must_use]
    pub fn from_array(a: [f64; 12]) -> Self {
        Self {
            accel: [a[0], a[1], a[2]],
            gyro: [a[3], a[4], a[5]],
            mag: [a[6], a[7], a[8]],
            abs_pressure_hpa: a[9],
            pressure_alt_m: a[10],
            temperature_c: a[11],
        }
    }
}

/// How serious an event is (the levels of `foxglove.Log`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    /// Normal operation.
    Info,
    /// Degraded: a fallback, a refused privilege.
    Warning,
    /// A process lost, a run stopped early.
    Error,
}

impl Level {
    /// The `foxglove.Log` level number.
    #[must_use]
    pub fn foxglove(self) -> u8 {
        match self {
            Self::Info => 2,
            Self::Warning => 3,
            Self::Error => 4,
        }
    }

    /// The level of a `foxglove.Log` number (unknown numbers read as errors,
    /// so nothing serious is understated).
    #[must_use]
    pub fn from_foxglove(n: u8) -> Self {
        match n {
            0..=2 => Self::Info,
            3 => Self::Warning,
            _ => Self::Error,
        }
    }
}

/// An event as the cycle thread hands it over: static texts, so it is `Copy`
/// and costs no allocation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventLog {
    /// The cycle it was noticed in.
    pub cycle: u64,
    /// When [ns since the Unix epoch]: the cycle's scheduled release.
    pub log_time_ns: u64,
    /// How serious.
    pub level: Level,
    /// What (`fallback_applied`, `controller_exited`, ...).
    pub kind: &'static str,
    /// A short explanation.
    pub detail: &'static str,
}

/// An event read back from a log.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct EventRecord {
    /// The cycle.
    pub cycle: u64,
    /// How serious.
    pub level: Level,
    /// What.
    pub kind: String,
    /// The explanation.
    pub detail: String,
}

/// What a run is, written once at the start of the log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// Control law.
    pub controller: String,
    /// Noise preset.
    pub noise: String,
    /// Noise seed.
    pub seed: u64,
    /// Plant formulation.
    pub formulation: String,
    /// Rate [Hz].
    pub rate_hz: f64,
    /// Cycles planned.
    pub planned_cycles: u64,
    /// `sim`, `realtime`, `afap`, or `board` (a board's own view of a run,
    /// streamed live, never a file): only `realtime` and `afap` measure
    /// timing.
    #[serde(default = "RunInfo::default_mode")]
    pub mode: String,
    /// Centre to each coaxial pair [m] (MATH.md D21), for the 3D drawing.
    #[serde(default = "RunInfo::default_arm_length")]
    pub arm_length_m: f64,
    /// A motor-level board commanded the rotors: the log has
    /// `/octohil/actuators`.
    #[serde(default)]
    pub motor_level: bool,
    /// The run had a fault schedule: the log has `/octohil/environment`.
    #[serde(default)]
    pub faults: bool,
    /// `paper` or `free` (free flight: no desired pose).
    #[serde(default = "RunInfo::default_scenario")]
    pub scenario: String,
}

impl RunInfo {
    fn default_arm_length() -> f64 {
        0.225
    }

    fn default_scenario() -> String {
        "paper".to_string()
    }

    fn default_mode() -> String {
        "sim".to_string()
    }

    /// True when the run measured per-cycle timing (`octohil run`; not
    /// `sim`, nor a board's own view of a run, `board`).
    #[must_use]
    pub fn has_timing(&self) -> bool {
        self.mode != "sim" && self.mode != "board"
    }
}
