//! What one cycle leaves in the log: a fixed-size, `Copy` record the cycle
//! thread hands to the logger without allocating.

use serde::{Deserialize, Serialize};

/// The record of one cycle. Frames and units as in `octohil sim --trace`:
/// errors are the true relative pose at `t_k` in the body frame, the wrench
/// is the one applied over `[t_k, t_k + T]`, body frame.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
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
    /// The sliding variable s [rad/s, m/s].
    pub surface: [f64; 6],
    /// Applied wrench `[f [N], τ [N·m]]`.
    pub wrench: [f64; 6],
    /// The controller's wrench before saturation `[f, τ]`.
    pub unsaturated: [f64; 6],
    /// Measured position, inertial [m].
    pub position: [f64; 3],
    /// Measured attitude `q_{B/I}` `[w, x, y, z]`.
    pub attitude: [f64; 4],
    /// Measured body velocity [m/s].
    pub velocity: [f64; 3],
    /// Measured body angular velocity [rad/s].
    pub angular_velocity: [f64; 3],
    /// Per-axis rotor thrusts F1..F4 [N].
    pub axis_thrust: [f64; 4],
    /// Rotor speeds Ω1..Ω8 [rad/s].
    pub rotor_speed: [f64; 8],
    /// The applied wrench was the executive's fallback.
    pub fallback: bool,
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
}
