//! The run configuration: a typed, defaulted schema checked at load.
//!
//! Owns the TOML file format, its embedded defaults (the paper's scenario:
//! Table 3, eqs. 49-50, MATH.md D9-D21), the commented default file that
//! `octohil config --print-default` prints, validation with errors that name
//! the file, the key and the reason, and the conversion into the pure cores'
//! parameter types. It must not run anything.

use std::path::{Path, PathBuf};

use controller::{
    ControlModel, Controller, CoshTerm, Fdsm, Fsm, HelixTrajectory, Law, Limits, Lsm, Pd, PdError,
    PowMode,
};
use plant::disturbance::Disturbance;
use plant::nalgebra::Vector3;
use plant::rotors::{RotorModel, RotorParams};
use plant::{DualVector, Formulation, MassProperties, NoiseLevels, PlantParams, PlantState};
use serde::{Deserialize, Serialize};

/// A configuration that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {file}: {source}")]
    Read {
        /// The file.
        file: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid TOML for this schema (unknown key, wrong type).
    #[error("config file {file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message, with the line, the key and the reason.
        message: String,
    },
    /// A value is out of range.
    #[error("config {file}: key `{key}`: {reason}")]
    Invalid {
        /// The file (or `<defaults>` / `<command line>`).
        file: String,
        /// The dotted key.
        key: String,
        /// Why the value is refused.
        reason: String,
    },
}

/// Which control law runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum LawName {
    /// Finite-time double-hyperbolic sliding mode (the paper's).
    Fdsm,
    /// Linear sliding mode.
    Lsm,
    /// Fuzzy sliding mode.
    Fsm,
    /// PD with model compensation.
    Pd,
}

impl LawName {
    /// Every law, in the paper's order of Tables 5-6.
    pub const ALL: [Self; 4] = [Self::Fdsm, Self::Fsm, Self::Lsm, Self::Pd];

    /// The short name used in the CLI, the JSON and the paper's tables.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Fdsm => "fdsm",
            Self::Lsm => "lsm",
            Self::Fsm => "fsm",
            Self::Pd => "pd",
        }
    }
}

/// Measurement noise preset: a multiple of the `[noise]` levels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum NoisePreset {
    /// No noise.
    Off,
    /// The `[noise]` levels (MATH.md D17 by default).
    Default,
    /// Ten times the `[noise]` levels.
    X10,
}

impl NoisePreset {
    /// The name used in the CLI and the JSON.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Off => "off",
            Self::Default => "default",
            Self::X10 => "x10",
        }
    }

    fn scale(self) -> f64 {
        match self {
            Self::Off => 0.0,
            Self::Default => 1.0,
            Self::X10 => 10.0,
        }
    }
}

/// How the pose is carried in the plant and the controller (the `plant`
/// crate's [`Formulation`]), as the configuration and the CLI spell it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum FormulationName {
    /// Twistor `Γ = p + ε b`: six numbers, no constraint.
    #[default]
    Twistor,
    /// Unit dual quaternion: eight numbers, normalised after each step.
    DualQuaternion,
    /// Position vector and unit quaternion, translation and rotation apart.
    NewtonEuler,
}

impl FormulationName {
    /// The formulation itself.
    #[must_use]
    pub fn formulation(self) -> Formulation {
        match self {
            Self::Twistor => Formulation::Twistor,
            Self::DualQuaternion => Formulation::DualQuaternion,
            Self::NewtonEuler => Formulation::NewtonEuler,
        }
    }
}

/// Disturbance kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DisturbanceKind {
    /// No disturbance.
    None,
    /// `force_n`, `torque_nm` held constant.
    Constant,
    /// `force_n + amplitude_force_n sin(2π f t + φ)` and likewise for torque.
    Sinusoidal,
}

/// `[scenario]`: timing, seed and noise preset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioSection {
    /// Control and integration rate [Hz].
    pub rate_hz: f64,
    /// Length of the run [s].
    pub duration_s: f64,
    /// Seed of the measurement noise.
    pub seed: u64,
    /// Noise preset.
    pub noise: NoisePreset,
    /// RK4 steps of the plant per control cycle.
    pub plant_substeps: u32,
    /// How the plant and the controller carry the pose.
    pub formulation: FormulationName,
}

/// `[noise]`: the 1σ levels the `default` preset uses (D17).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseSection {
    /// Position [m].
    pub position_m: f64,
    /// Attitude, rotation vector on the body side [rad].
    pub attitude_rad: f64,
    /// Linear velocity [m/s].
    pub velocity_mps: f64,
    /// Angular velocity [rad/s].
    pub angular_velocity_radps: f64,
}

/// `[vehicle]`: the simulated vehicle (the plant's truth).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleSection {
    /// Mass [kg].
    pub mass_kg: f64,
    /// Diagonal of the inertia, body frame [kg·m²].
    pub inertia_kg_m2: [f64; 3],
    /// Gravity along -z inertial [m/s²].
    pub gravity_mps2: f64,
}

/// `[initial]`: the vehicle's state at t = 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialSection {
    /// Position, inertial frame [m].
    pub position_m: [f64; 3],
    /// Attitude as MRP, |p| <= 1.
    pub attitude_mrp: [f64; 3],
    /// Linear velocity v^B, body axes [m/s].
    pub velocity_mps: [f64; 3],
    /// Angular velocity ω^B, body axes [rad/s].
    pub angular_velocity_radps: [f64; 3],
}

/// `[trajectory]`: the desired pose (eqs. 49-50).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrajectorySection {
    /// Circle centre, inertial x-y [m].
    pub center_m: [f64; 2],
    /// Circle radius [m].
    pub radius_m: f64,
    /// Rate along the circle [rad/s].
    pub circle_rate_radps: f64,
    /// Height at t = 0 [m].
    pub start_height_m: f64,
    /// Climb rate [m/s].
    pub climb_rate_mps: f64,
    /// Roll rate of the desired attitude about x [rad/s].
    pub roll_rate_radps: f64,
}

/// `[disturbance]`: external wrench on the vehicle, body frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DisturbanceSection {
    /// Kind.
    pub kind: DisturbanceKind,
    /// Constant force [N].
    pub force_n: [f64; 3],
    /// Constant torque [N·m].
    pub torque_nm: [f64; 3],
    /// Sinusoidal force amplitude [N].
    pub amplitude_force_n: [f64; 3],
    /// Sinusoidal torque amplitude [N·m].
    pub amplitude_torque_nm: [f64; 3],
    /// Frequency of the sinusoid [Hz].
    pub frequency_hz: f64,
    /// Phase of the sinusoid at t = 0 [rad].
    pub phase_rad: f64,
}

/// `[controller.model]`: the controller's own model; unset keys take the
/// vehicle's values.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelSection {
    /// Mass the controller assumes [kg].
    pub mass_kg: Option<f64>,
    /// Inertia diagonal the controller assumes [kg·m²].
    pub inertia_kg_m2: Option<[f64; 3]>,
    /// Gravity the controller assumes [m/s²].
    pub gravity_mps2: Option<f64>,
}

/// `[controller.fdsm]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FdsmSection {
    /// Surface slope [1/s].
    pub k1: f64,
    /// tanh gain.
    pub k2: f64,
    /// cosh gain.
    pub k3: f64,
    /// tanh slope.
    pub a: f64,
    /// cosh scale.
    pub b: f64,
    /// Exponent of |s|^α, in (0, 1).
    pub alpha: f64,
    /// c in s = V + c k1 e.
    pub surface_gain: f64,
    /// `odd` or `literal`.
    pub cosh: CoshReading,
    /// `elementwise` or `norm`.
    pub pow_mode: PowReading,
}

/// `[controller.lsm]` and the sliding part of `[controller.fsm]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LsmSection {
    /// Surface slope [1/s].
    pub k1: f64,
    /// Reaching gain.
    pub k2: f64,
    /// Boundary layer width.
    pub sigma: f64,
    /// c in s = V + c k1 e.
    pub surface_gain: f64,
}

/// `[controller.fsm]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FsmSection {
    /// Surface slope [1/s].
    pub k1: f64,
    /// Reaching gain, scaled by the fuzzy κ.
    pub k2: f64,
    /// Boundary layer width.
    pub sigma: f64,
    /// c in s = V + c k1 e.
    pub surface_gain: f64,
    /// Error that maps to the fuzzy input 1.
    pub error_scale: f64,
    /// Velocity that maps to the fuzzy input 1.
    pub velocity_scale: f64,
}

/// `[controller.pd]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PdSection {
    /// Proportional gain [1/s²].
    pub kp: f64,
    /// Derivative gain [1/s].
    pub kd: f64,
    /// c multiplying the error vector.
    pub surface_gain: f64,
    /// `vector` (c·e) or `twistor` (Γ).
    pub pd_error: PdErrorReading,
}

/// Reading of eq. 31's cosh term (MATH.md D10).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CoshReading {
    /// `-k3 |s|^α cosh(b s) sgn(s)`.
    Odd,
    /// `-k3 |s|^α cosh(b s)` as printed.
    Literal,
}

/// Reading of `|s|^α` (MATH.md D11).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PowReading {
    /// Per component.
    Elementwise,
    /// One norm per part.
    Norm,
}

/// The PD error (MATH.md D14).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PdErrorReading {
    /// c·e.
    Vector,
    /// Γ.
    Twistor,
}

/// `[controller]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSection {
    /// Which law runs.
    pub law: LawName,
    /// Per-axis force limit [N].
    pub force_limit_n: f64,
    /// Per-axis torque limit [N·m].
    pub torque_limit_nm: f64,
    /// The controller's model.
    pub model: ModelSection,
    /// FDSM gains.
    pub fdsm: FdsmSection,
    /// LSM gains.
    pub lsm: LsmSection,
    /// FSM gains.
    pub fsm: FsmSection,
    /// PD gains.
    pub pd: PdSection,
}

/// `[rotors]`: the output-only rotor model (D21).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RotorsSection {
    /// Centre to each coaxial pair [m].
    pub arm_length_m: f64,
    /// k_f in T = k_f Ω² [N·s²].
    pub thrust_coefficient: f64,
    /// C_M, yaw moment per newton of thrust [m].
    pub moment_coefficient_m: f64,
    /// Rotor speed limit [rad/s].
    pub max_speed_radps: f64,
}

/// What the executive does when the controller's wrench for a cycle is
/// late, missing, non-finite or out of limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    /// Apply the last good wrench (the safe one before any).
    Hold,
    /// Apply the safe wrench: gravity compensation from the last measured
    /// attitude, or `executive.safe_wrench`.
    Safe,
    /// Wait for the wrench (strict lockstep; simulated time slips) up to the
    /// supervision timeout, then hold.
    Wait,
}

impl Policy {
    /// The name used in the CLI and the JSON.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Hold => "hold",
            Self::Safe => "safe",
            Self::Wait => "wait",
        }
    }
}

/// `[executive]`: the real-time loop of `octohil run`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExecutiveSection {
    /// Fallback policy.
    pub policy: Policy,
    /// Stop after this many consecutive misses; 0 never stops.
    pub stop_after: u64,
    /// Restart a controller process that exits.
    pub respawn: bool,
    /// The controller's deadline, as a fraction of the period, from the
    /// actual release.
    pub deadline_fraction: f64,
    /// Longest wait for any role before it is declared hung [s].
    pub supervision_timeout_s: f64,
    /// Longest a role may take to start [s].
    pub startup_timeout_s: f64,
    /// SCHED_FIFO priority of the cycle threads (1-99); 0 keeps the normal
    /// scheduler.
    pub priority: u8,
    /// CPU for the cycle threads; unset: the last CPU.
    pub cpu: Option<usize>,
    /// Lock memory (mlockall) in every process.
    pub lock_memory: bool,
    /// Hold /dev/cpu_dma_latency at 0 while running.
    pub dma_latency: bool,
    /// The safe wrench `[f [N], τ [N·m]]`; unset: gravity compensation.
    pub safe_wrench: Option<[f64; 6]>,
    /// The controller is a flight board on this link (`serial:PATH[@BAUD]`,
    /// the grammar of `--controller-link`); unset: the controller process.
    pub controller_link: Option<String>,
    /// Numbers on the board link: `f64` or `f32`.
    pub link_precision: String,
    /// Hold the board link to its nominal baud.
    pub link_pace: bool,
}

impl Default for ExecutiveSection {
    fn default() -> Self {
        Self {
            policy: Policy::Hold,
            stop_after: 0,
            respawn: false,
            deadline_fraction: 0.8,
            supervision_timeout_s: 1.0,
            startup_timeout_s: 10.0,
            priority: 80,
            cpu: None,
            lock_memory: true,
            dma_latency: true,
            safe_wrench: None,
            controller_link: None,
            link_precision: "f64".to_string(),
            link_pace: false,
        }
    }
}

/// The whole configuration file.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Timing, seed, noise preset.
    pub scenario: ScenarioSection,
    /// Noise levels.
    pub noise: NoiseSection,
    /// The simulated vehicle.
    pub vehicle: VehicleSection,
    /// Initial state.
    pub initial: InitialSection,
    /// Desired trajectory.
    pub trajectory: TrajectorySection,
    /// Disturbance.
    pub disturbance: DisturbanceSection,
    /// Controller.
    pub controller: ControllerSection,
    /// Rotor model.
    pub rotors: RotorsSection,
    /// The real-time executive.
    pub executive: ExecutiveSection,
}

impl Default for ScenarioSection {
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            duration_s: 20.0,
            seed: 2025,
            noise: NoisePreset::Default,
            plant_substeps: 1,
            formulation: FormulationName::Twistor,
        }
    }
}

impl Default for NoiseSection {
    fn default() -> Self {
        let d = NoiseLevels::DEFAULT;
        Self {
            position_m: d.position_m,
            attitude_rad: d.attitude_rad,
            velocity_mps: d.velocity_mps,
            angular_velocity_radps: d.angular_velocity_radps,
        }
    }
}

impl Default for VehicleSection {
    fn default() -> Self {
        Self {
            mass_kg: 1.282,
            inertia_kg_m2: [4.586e-3, 4.856e-3, 8.801e-3],
            gravity_mps2: 9.81,
        }
    }
}

impl Default for InitialSection {
    fn default() -> Self {
        Self {
            position_m: [0.0; 3],
            attitude_mrp: [0.1346, -0.1567, 0.0951],
            velocity_mps: [0.0; 3],
            angular_velocity_radps: [0.0; 3],
        }
    }
}

impl Default for TrajectorySection {
    fn default() -> Self {
        let h = HelixTrajectory::default();
        Self {
            center_m: h.center_m,
            radius_m: h.radius_m,
            circle_rate_radps: h.circle_rate_radps,
            start_height_m: h.start_height_m,
            climb_rate_mps: h.climb_rate_mps,
            roll_rate_radps: h.roll_rate_radps,
        }
    }
}

impl Default for DisturbanceSection {
    fn default() -> Self {
        Self {
            kind: DisturbanceKind::None,
            force_n: [0.0; 3],
            torque_nm: [0.0; 3],
            amplitude_force_n: [0.0; 3],
            amplitude_torque_nm: [0.0; 3],
            frequency_hz: 0.0,
            phase_rad: 0.0,
        }
    }
}

impl Default for FdsmSection {
    fn default() -> Self {
        let f = Fdsm::default();
        Self {
            k1: f.k1,
            k2: f.k2,
            k3: f.k3,
            a: f.a,
            b: f.b,
            alpha: f.alpha,
            surface_gain: f.surface_gain,
            cosh: CoshReading::Odd,
            pow_mode: PowReading::Elementwise,
        }
    }
}

impl Default for LsmSection {
    fn default() -> Self {
        let l = Lsm::default();
        Self {
            k1: l.k1,
            k2: l.k2,
            sigma: l.sigma,
            surface_gain: l.surface_gain,
        }
    }
}

impl Default for FsmSection {
    fn default() -> Self {
        let f = Fsm::default();
        Self {
            k1: f.lsm.k1,
            k2: f.lsm.k2,
            sigma: f.lsm.sigma,
            surface_gain: f.lsm.surface_gain,
            error_scale: f.error_scale,
            velocity_scale: f.velocity_scale,
        }
    }
}

impl Default for PdSection {
    fn default() -> Self {
        let p = Pd::default();
        Self {
            kp: p.kp,
            kd: p.kd,
            surface_gain: p.surface_gain,
            pd_error: PdErrorReading::Vector,
        }
    }
}

impl Default for ControllerSection {
    fn default() -> Self {
        let l = Limits::default();
        Self {
            law: LawName::Fdsm,
            force_limit_n: l.force_n,
            torque_limit_nm: l.torque_nm,
            model: ModelSection::default(),
            fdsm: FdsmSection::default(),
            lsm: LsmSection::default(),
            fsm: FsmSection::default(),
            pd: PdSection::default(),
        }
    }
}

impl Default for RotorsSection {
    fn default() -> Self {
        let r = RotorParams::default();
        Self {
            arm_length_m: r.arm_length_m,
            thrust_coefficient: r.thrust_coefficient,
            moment_coefficient_m: r.moment_coefficient_m,
            max_speed_radps: r.max_speed_radps,
        }
    }
}

/// Everything a run needs, in the pure cores' types, checked.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Control and integration rate [Hz].
    pub rate_hz: f64,
    /// Number of cycles.
    pub cycles: u64,
    /// Noise seed.
    pub seed: u64,
    /// RK4 steps of the plant per cycle.
    pub plant_substeps: u32,
    /// How the plant and the controller carry the pose.
    pub formulation: Formulation,
    /// Noise preset in use.
    pub noise_preset: NoisePreset,
    /// Noise levels in use.
    pub noise: NoiseLevels,
    /// The simulated vehicle.
    pub plant: PlantParams,
    /// State at t = 0.
    pub initial: PlantState,
    /// Desired trajectory.
    pub trajectory: HelixTrajectory,
    /// The controller.
    pub controller: Controller,
    /// Which law (for the reports).
    pub law: LawName,
    /// The rotor model.
    pub rotors: RotorModel,
}

impl Scenario {
    /// The step length [s].
    #[must_use]
    pub fn step_s(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// The nominal duration, cycles / rate [s].
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.cycles as f64 / self.rate_hz
    }
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// Collects range errors against one file name.
struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn fail(&self, key: &str, reason: String) -> ConfigError {
        ConfigError::Invalid {
            file: self.file.to_string(),
            key: key.to_string(),
            reason,
        }
    }

    fn finite(&self, key: &str, x: f64) -> Result<f64, ConfigError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.fail(key, format!("must be a finite number, got {x}")))
        }
    }

    fn positive(&self, key: &str, x: f64) -> Result<f64, ConfigError> {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(self.fail(key, format!("must be a finite number > 0, got {x}")))
        }
    }

    fn non_negative(&self, key: &str, x: f64) -> Result<f64, ConfigError> {
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            Err(self.fail(key, format!("must be a finite number >= 0, got {x}")))
        }
    }

    fn all_finite(&self, key: &str, a: &[f64]) -> Result<(), ConfigError> {
        for (i, x) in a.iter().enumerate() {
            if !x.is_finite() {
                return Err(self.fail(key, format!("element {i} must be finite, got {x}")));
            }
        }
        Ok(())
    }

    fn all_positive(&self, key: &str, a: &[f64]) -> Result<(), ConfigError> {
        for (i, x) in a.iter().enumerate() {
            if !(x.is_finite() && *x > 0.0) {
                return Err(self.fail(key, format!("element {i} must be finite and > 0, got {x}")));
            }
        }
        Ok(())
    }
}

/// Largest run accepted, in cycles: one hour at 100 kHz.
const MAX_CYCLES: f64 = 3.6e8;

impl Config {
    /// Reads and parses a TOML file; errors name the file and the key.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            file: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses TOML text, naming `file` in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, ConfigError> {
        let config: Self = toml::from_str(text).map_err(|e| ConfigError::Parse {
            file: file.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        config.scenario(file)?;
        Ok(config)
    }

    /// Checks every value and builds the run's [`Scenario`].
    pub fn scenario(&self, file: &str) -> Result<Scenario, ConfigError> {
        let c = Checker { file };
        let s = &self.scenario;
        let rate_hz = c.positive("scenario.rate_hz", s.rate_hz)?;
        if rate_hz > 1e6 {
            return Err(c.fail(
                "scenario.rate_hz",
                format!("must be at most 1e6 Hz, got {rate_hz}"),
            ));
        }
        let duration = c.positive("scenario.duration_s", s.duration_s)?;
        let cycles_f = (duration * rate_hz).round();
        if !(1.0..=MAX_CYCLES).contains(&cycles_f) {
            return Err(c.fail(
                "scenario.duration_s",
                format!("gives {cycles_f} cycles at {rate_hz} Hz; must be 1 to {MAX_CYCLES}"),
            ));
        }

        if !(1..=1000).contains(&s.plant_substeps) {
            return Err(c.fail(
                "scenario.plant_substeps",
                format!("must be 1 to 1000, got {}", s.plant_substeps),
            ));
        }
        let n = &self.noise;
        let levels = NoiseLevels {
            position_m: c.non_negative("noise.position_m", n.position_m)?,
            attitude_rad: c.non_negative("noise.attitude_rad", n.attitude_rad)?,
            velocity_mps: c.non_negative("noise.velocity_mps", n.velocity_mps)?,
            angular_velocity_radps: c
                .non_negative("noise.angular_velocity_radps", n.angular_velocity_radps)?,
        }
        .scaled(s.noise.scale());

        let v = &self.vehicle;
        c.positive("vehicle.mass_kg", v.mass_kg)?;
        c.all_positive("vehicle.inertia_kg_m2", &v.inertia_kg_m2)?;
        let gravity = c.non_negative("vehicle.gravity_mps2", v.gravity_mps2)?;
        let body =
            MassProperties::try_diagonal(v.mass_kg, v3(v.inertia_kg_m2)).ok_or_else(|| {
                c.fail(
                    "vehicle",
                    "mass and inertia do not form a rigid body".into(),
                )
            })?;

        let d = &self.disturbance;
        c.all_finite("disturbance.force_n", &d.force_n)?;
        c.all_finite("disturbance.torque_nm", &d.torque_nm)?;
        c.all_finite("disturbance.amplitude_force_n", &d.amplitude_force_n)?;
        c.all_finite("disturbance.amplitude_torque_nm", &d.amplitude_torque_nm)?;
        c.non_negative("disturbance.frequency_hz", d.frequency_hz)?;
        c.finite("disturbance.phase_rad", d.phase_rad)?;
        let offset = DualVector::new(v3(d.force_n), v3(d.torque_nm));
        let disturbance = match d.kind {
            DisturbanceKind::None => Disturbance::None,
            DisturbanceKind::Constant => Disturbance::Constant(offset),
            DisturbanceKind::Sinusoidal => Disturbance::Sinusoidal {
                offset,
                amplitude: DualVector::new(v3(d.amplitude_force_n), v3(d.amplitude_torque_nm)),
                frequency_hz: d.frequency_hz,
                phase_rad: d.phase_rad,
            },
        };

        let i = &self.initial;
        c.all_finite("initial.position_m", &i.position_m)?;
        c.all_finite("initial.attitude_mrp", &i.attitude_mrp)?;
        c.all_finite("initial.velocity_mps", &i.velocity_mps)?;
        c.all_finite("initial.angular_velocity_radps", &i.angular_velocity_radps)?;
        let p0 = v3(i.attitude_mrp);
        if p0.norm() > 1.0 {
            return Err(c.fail(
                "initial.attitude_mrp",
                format!(
                    "|p| must be at most 1 (use the shadow set), got {}",
                    p0.norm()
                ),
            ));
        }
        let mut initial = PlantState::at_rest(&p0, &v3(i.position_m));
        initial.velocity = DualVector::new(v3(i.angular_velocity_radps), v3(i.velocity_mps));

        let t = &self.trajectory;
        c.all_finite("trajectory.center_m", &t.center_m)?;
        let trajectory = HelixTrajectory {
            center_m: t.center_m,
            radius_m: c.non_negative("trajectory.radius_m", t.radius_m)?,
            circle_rate_radps: c.finite("trajectory.circle_rate_radps", t.circle_rate_radps)?,
            start_height_m: c.finite("trajectory.start_height_m", t.start_height_m)?,
            climb_rate_mps: c.finite("trajectory.climb_rate_mps", t.climb_rate_mps)?,
            roll_rate_radps: c.finite("trajectory.roll_rate_radps", t.roll_rate_radps)?,
        };

        let ctl = &self.controller;
        let limits = Limits {
            force_n: c.positive("controller.force_limit_n", ctl.force_limit_n)?,
            torque_nm: c.positive("controller.torque_limit_nm", ctl.torque_limit_nm)?,
        };
        let m = &ctl.model;
        let model_mass = c.positive("controller.model.mass_kg", m.mass_kg.unwrap_or(v.mass_kg))?;
        let model_inertia = m.inertia_kg_m2.unwrap_or(v.inertia_kg_m2);
        c.all_positive("controller.model.inertia_kg_m2", &model_inertia)?;
        let model = ControlModel {
            body: MassProperties::try_diagonal(model_mass, v3(model_inertia)).ok_or_else(|| {
                c.fail(
                    "controller.model",
                    "mass and inertia do not form a rigid body".into(),
                )
            })?,
            gravity: c.non_negative(
                "controller.model.gravity_mps2",
                m.gravity_mps2.unwrap_or(v.gravity_mps2),
            )?,
        };
        // Every law's section is checked, not only the one in use, so a typo
        // in a gain never waits for the day that law is selected.
        let fdsm = self.fdsm(&c)?;
        let lsm_gains = lsm(&c, "controller.lsm", &ctl.lsm)?;
        let f = &ctl.fsm;
        let sliding = LsmSection {
            k1: f.k1,
            k2: f.k2,
            sigma: f.sigma,
            surface_gain: f.surface_gain,
        };
        let fsm = Fsm {
            lsm: lsm(&c, "controller.fsm", &sliding)?,
            error_scale: c.positive("controller.fsm.error_scale", f.error_scale)?,
            velocity_scale: c.positive("controller.fsm.velocity_scale", f.velocity_scale)?,
        };
        let p = &ctl.pd;
        let pd = Pd {
            kp: c.non_negative("controller.pd.kp", p.kp)?,
            kd: c.non_negative("controller.pd.kd", p.kd)?,
            surface_gain: c.positive("controller.pd.surface_gain", p.surface_gain)?,
            error: match p.pd_error {
                PdErrorReading::Vector => PdError::Vector,
                PdErrorReading::Twistor => PdError::Twistor,
            },
        };
        let law = match ctl.law {
            LawName::Fdsm => Law::Fdsm(fdsm),
            LawName::Lsm => Law::Lsm(lsm_gains),
            LawName::Fsm => Law::Fsm(fsm),
            LawName::Pd => Law::Pd(pd),
        };

        let r = &self.rotors;
        let rotor_params = RotorParams {
            arm_length_m: c.positive("rotors.arm_length_m", r.arm_length_m)?,
            thrust_coefficient: c.positive("rotors.thrust_coefficient", r.thrust_coefficient)?,
            moment_coefficient_m: c
                .positive("rotors.moment_coefficient_m", r.moment_coefficient_m)?,
            max_speed_radps: c.positive("rotors.max_speed_radps", r.max_speed_radps)?,
        };
        let rotors = RotorModel::try_new(rotor_params)
            .ok_or_else(|| c.fail("rotors", "the allocation matrix is singular".into()))?;

        let e = &self.executive;
        let fraction = c.positive("executive.deadline_fraction", e.deadline_fraction)?;
        if fraction > 1.0 {
            return Err(c.fail(
                "executive.deadline_fraction",
                format!("must be in (0, 1], got {fraction}"),
            ));
        }
        c.positive("executive.supervision_timeout_s", e.supervision_timeout_s)?;
        c.positive("executive.startup_timeout_s", e.startup_timeout_s)?;
        if e.priority > 99 {
            return Err(c.fail(
                "executive.priority",
                format!("must be 0 to 99, got {}", e.priority),
            ));
        }
        if let Some(w) = &e.safe_wrench {
            c.all_finite("executive.safe_wrench", w)?;
        }
        if let Some(link) = &e.controller_link {
            link.parse::<io::spec::LinkSpec>()
                .map_err(|why| c.fail("executive.controller_link", why))?;
        }
        if !matches!(e.link_precision.as_str(), "f64" | "f32") {
            return Err(c.fail(
                "executive.link_precision",
                format!("must be \"f64\" or \"f32\", got {:?}", e.link_precision),
            ));
        }

        Ok(Scenario {
            rate_hz,
            cycles: cycles_f as u64,
            seed: s.seed,
            plant_substeps: s.plant_substeps,
            formulation: s.formulation.formulation(),
            noise_preset: s.noise,
            noise: levels,
            plant: PlantParams {
                body,
                gravity,
                disturbance,
            },
            initial,
            trajectory,
            controller: Controller { law, model, limits },
            law: ctl.law,
            rotors,
        })
    }

    fn fdsm(&self, c: &Checker<'_>) -> Result<Fdsm, ConfigError> {
        let f = &self.controller.fdsm;
        let alpha = c.finite("controller.fdsm.alpha", f.alpha)?;
        if !(alpha > 0.0 && alpha < 1.0) {
            return Err(c.fail(
                "controller.fdsm.alpha",
                format!("must be in (0, 1), got {alpha}"),
            ));
        }
        Ok(Fdsm {
            k1: c.positive("controller.fdsm.k1", f.k1)?,
            k2: c.positive("controller.fdsm.k2", f.k2)?,
            k3: c.non_negative("controller.fdsm.k3", f.k3)?,
            a: c.positive("controller.fdsm.a", f.a)?,
            b: c.non_negative("controller.fdsm.b", f.b)?,
            alpha,
            surface_gain: c.positive("controller.fdsm.surface_gain", f.surface_gain)?,
            cosh: match f.cosh {
                CoshReading::Odd => CoshTerm::Odd,
                CoshReading::Literal => CoshTerm::Literal,
            },
            pow_mode: match f.pow_mode {
                PowReading::Elementwise => PowMode::Elementwise,
                PowReading::Norm => PowMode::Norm,
            },
        })
    }
}

fn lsm(c: &Checker<'_>, section: &str, l: &LsmSection) -> Result<Lsm, ConfigError> {
    Ok(Lsm {
        k1: c.positive(&format!("{section}.k1"), l.k1)?,
        k2: c.positive(&format!("{section}.k2"), l.k2)?,
        sigma: c.positive(&format!("{section}.sigma"), l.sigma)?,
        surface_gain: c.positive(&format!("{section}.surface_gain"), l.surface_gain)?,
    })
}

/// A TOML value as written in the default file.
fn fmt_f64(x: f64) -> String {
    format!("{x:?}")
}

fn fmt_arr(a: &[f64]) -> String {
    let items: Vec<String> = a.iter().map(|x| fmt_f64(*x)).collect();
    format!("[{}]", items.join(", "))
}

/// The embedded defaults as a commented TOML file. Parsing it gives
/// [`Config::default`] (a test holds this).
#[must_use]
pub fn default_toml() -> String {
    let d = Config::default();
    let mut o = String::new();
    let mut line = |s: &str| {
        o.push_str(s);
        o.push('\n');
    };
    line("# octohil configuration: the paper's scenario (Table 3, eqs. 49-50).");
    line("# Every key is optional; a missing key keeps the value shown here.");
    line("# Unknown keys and out-of-range values are errors. Units are in the key names.");
    line("# The readings behind the defaults are in MATH.md (D-numbers below).");
    line("");
    line("[scenario]");
    line("# Control and integration rate: one control update and one RK4 step per cycle.");
    line(&format!("rate_hz = {}", fmt_f64(d.scenario.rate_hz)));
    line("# Run length; 20 s is two periods of the desired roll (D16).");
    line(&format!("duration_s = {}", fmt_f64(d.scenario.duration_s)));
    line("# Seed of the measurement noise generator.");
    line(&format!("seed = {}", d.scenario.seed));
    line("# Noise preset: \"off\", \"default\" (the [noise] levels) or \"x10\".");
    line(&format!("noise = \"{}\"", d.scenario.noise.as_str()));
    line("# RK4 steps of the plant per control cycle, each 1 / (rate_hz * plant_substeps) s long.");
    line(&format!("plant_substeps = {}", d.scenario.plant_substeps));
    line("# How the plant and the controller carry the pose: \"twistor\" (six numbers,");
    line("# no constraint), \"dual-quaternion\" or \"newton-euler\" (position and");
    line("# quaternion apart). The three give the same loop to rounding (MATH.md D16).");
    line(&format!(
        "formulation = \"{}\"",
        d.scenario.formulation.formulation().as_str()
    ));
    line("");
    line("[noise]");
    line("# White Gaussian measurement noise, 1 sigma (D17; the paper gives none).");
    line(&format!("position_m = {}", fmt_f64(d.noise.position_m)));
    line("# A rotation vector composed on the body side.");
    line(&format!("attitude_rad = {}", fmt_f64(d.noise.attitude_rad)));
    line(&format!("velocity_mps = {}", fmt_f64(d.noise.velocity_mps)));
    line(&format!(
        "angular_velocity_radps = {}",
        fmt_f64(d.noise.angular_velocity_radps)
    ));
    line("");
    line("[vehicle]");
    line("# The simulated octorotor (Table 3; J read as x1e-3, D19).");
    line(&format!("mass_kg = {}", fmt_f64(d.vehicle.mass_kg)));
    line("# Diagonal of the inertia about the centre of mass, body axes.");
    line(&format!(
        "inertia_kg_m2 = {}",
        fmt_arr(&d.vehicle.inertia_kg_m2)
    ));
    line("# Gravity along -z of the inertial frame (z up, D16).");
    line(&format!(
        "gravity_mps2 = {}",
        fmt_f64(d.vehicle.gravity_mps2)
    ));
    line("");
    line("[initial]");
    line("# Position in the inertial frame.");
    line(&format!("position_m = {}", fmt_arr(&d.initial.position_m)));
    line("# Attitude as modified Rodrigues parameters, |p| <= 1 (Table 3).");
    line(&format!(
        "attitude_mrp = {}",
        fmt_arr(&d.initial.attitude_mrp)
    ));
    line("# Body-axes velocities.");
    line(&format!(
        "velocity_mps = {}",
        fmt_arr(&d.initial.velocity_mps)
    ));
    line(&format!(
        "angular_velocity_radps = {}",
        fmt_arr(&d.initial.angular_velocity_radps)
    ));
    line("");
    line("[trajectory]");
    line("# Desired pose (eqs. 49-50): r = [cx + R cos(w t), cy + R sin(w t), z0 + vz t],");
    line("# attitude rolling about x at roll_rate_radps (eq. 50: pi/5 rad/s).");
    line(&format!("center_m = {}", fmt_arr(&d.trajectory.center_m)));
    line(&format!("radius_m = {}", fmt_f64(d.trajectory.radius_m)));
    line(&format!(
        "circle_rate_radps = {}",
        fmt_f64(d.trajectory.circle_rate_radps)
    ));
    line(&format!(
        "start_height_m = {}",
        fmt_f64(d.trajectory.start_height_m)
    ));
    line(&format!(
        "climb_rate_mps = {}",
        fmt_f64(d.trajectory.climb_rate_mps)
    ));
    line(&format!(
        "roll_rate_radps = {}",
        fmt_f64(d.trajectory.roll_rate_radps)
    ));
    line("");
    line("[disturbance]");
    line("# External wrench on the vehicle, body axes, unknown to the controller.");
    line("# kind: \"none\", \"constant\" (force_n, torque_nm) or \"sinusoidal\"");
    line(
        "# (force_n + amplitude_force_n * sin(2 pi frequency_hz t + phase_rad), same for torque).",
    );
    line("kind = \"none\"");
    line(&format!("force_n = {}", fmt_arr(&d.disturbance.force_n)));
    line(&format!(
        "torque_nm = {}",
        fmt_arr(&d.disturbance.torque_nm)
    ));
    line(&format!(
        "amplitude_force_n = {}",
        fmt_arr(&d.disturbance.amplitude_force_n)
    ));
    line(&format!(
        "amplitude_torque_nm = {}",
        fmt_arr(&d.disturbance.amplitude_torque_nm)
    ));
    line(&format!(
        "frequency_hz = {}",
        fmt_f64(d.disturbance.frequency_hz)
    ));
    line(&format!("phase_rad = {}", fmt_f64(d.disturbance.phase_rad)));
    line("");
    line("[controller]");
    line("# Control law: \"fdsm\", \"lsm\", \"fsm\" or \"pd\".");
    line(&format!("law = \"{}\"", d.controller.law.as_str()));
    line("# Per-axis saturation of the applied wrench (Table 3).");
    line(&format!(
        "force_limit_n = {}",
        fmt_f64(d.controller.force_limit_n)
    ));
    line(&format!(
        "torque_limit_nm = {}",
        fmt_f64(d.controller.torque_limit_nm)
    ));
    line("");
    line("[controller.model]");
    line("# The controller's own model of the vehicle, for robustness studies.");
    line("# Unset keys take the [vehicle] values.");
    line(&format!("# mass_kg = {}", fmt_f64(d.vehicle.mass_kg)));
    line(&format!(
        "# inertia_kg_m2 = {}",
        fmt_arr(&d.vehicle.inertia_kg_m2)
    ));
    line(&format!(
        "# gravity_mps2 = {}",
        fmt_f64(d.vehicle.gravity_mps2)
    ));
    line("");
    let f = &d.controller.fdsm;
    line("[controller.fdsm]");
    line("# Finite-time double-hyperbolic sliding mode (eqs. 28, 31, 33; D7-D11).");
    line("# s = V + surface_gain*k1*e; reach = -k2|s|^alpha tanh(a s) - k3|s|^alpha cosh(b s) sgn(s).");
    line(&format!("k1 = {}", fmt_f64(f.k1)));
    line(&format!("k2 = {}", fmt_f64(f.k2)));
    line(&format!("k3 = {}", fmt_f64(f.k3)));
    line(&format!("a = {}", fmt_f64(f.a)));
    line(&format!("b = {}", fmt_f64(f.b)));
    line("# Exponent of |s|^alpha, in (0, 1); Table 3 gives none (D9).");
    line(&format!("alpha = {}", fmt_f64(f.alpha)));
    line("# 4 makes k1 the convergence rate and matches Table 4; 1 is eq. 28 as printed (D8).");
    line(&format!("surface_gain = {}", fmt_f64(f.surface_gain)));
    line("# \"odd\" (times sgn(s), a true reaching term) or \"literal\" (as printed, D10).");
    line("cosh = \"odd\"");
    line("# \"elementwise\" (each of the six components) or \"norm\" (one norm per part, D11).");
    line("pow_mode = \"elementwise\"");
    line("");
    let l = &d.controller.lsm;
    line("[controller.lsm]");
    line("# Linear sliding mode with a boundary layer (eqs. 28-29, D12).");
    line(&format!("k1 = {}", fmt_f64(l.k1)));
    line(&format!("k2 = {}", fmt_f64(l.k2)));
    line(&format!("sigma = {}", fmt_f64(l.sigma)));
    line(&format!("surface_gain = {}", fmt_f64(l.surface_gain)));
    line("");
    let z = &d.controller.fsm;
    line("[controller.fsm]");
    line("# Fuzzy sliding mode (eq. 48, Table 2, D13): LSM with k2 scaled by kappa in [0.5, 1.5].");
    line(&format!("k1 = {}", fmt_f64(z.k1)));
    line(&format!("k2 = {}", fmt_f64(z.k2)));
    line(&format!("sigma = {}", fmt_f64(z.sigma)));
    line(&format!("surface_gain = {}", fmt_f64(z.surface_gain)));
    line("# Fuzzy inputs: e_i / error_scale and V_i / velocity_scale, clipped to [-1, 1].");
    line(&format!("error_scale = {}", fmt_f64(z.error_scale)));
    line(&format!("velocity_scale = {}", fmt_f64(z.velocity_scale)));
    line("");
    let p = &d.controller.pd;
    line("[controller.pd]");
    line("# PD with model compensation, gains at acceleration level (D14).");
    line(&format!("kp = {}", fmt_f64(p.kp)));
    line(&format!("kd = {}", fmt_f64(p.kd)));
    line(&format!("surface_gain = {}", fmt_f64(p.surface_gain)));
    line("# \"vector\" (surface_gain * e) or \"twistor\" (the twistor itself).");
    line("pd_error = \"vector\"");
    line("");
    let r = &d.rotors;
    line("[rotors]");
    line("# Output-only rotor model (D15, D21): reported, never fed back.");
    line(&format!("arm_length_m = {}", fmt_f64(r.arm_length_m)));
    line("# k_f in T = k_f * Omega^2 per rotor.");
    line(&format!(
        "thrust_coefficient = {}",
        fmt_f64(r.thrust_coefficient)
    ));
    line("# C_M: yaw moment per newton of rotor thrust (Table 3).");
    line(&format!(
        "moment_coefficient_m = {}",
        fmt_f64(r.moment_coefficient_m)
    ));
    line(&format!("max_speed_radps = {}", fmt_f64(r.max_speed_radps)));
    line("");
    let e = &d.executive;
    line("[executive]");
    line("# The real-time loop of `octohil run` (plant and controller as separate processes).");
    line("# A late, missing, non-finite or out-of-limit wrench triggers the policy:");
    line("# \"hold\" (last good wrench), \"safe\" (gravity compensation, or safe_wrench),");
    line("# \"wait\" (strict lockstep up to supervision_timeout_s, then hold).");
    line(&format!("policy = \"{}\"", e.policy.as_str()));
    line("# Stop after this many consecutive misses; 0 never stops.");
    line(&format!("stop_after = {}", e.stop_after));
    line("# Restart a controller process that exits, and resume control.");
    line(&format!("respawn = {}", e.respawn));
    line("# The controller's deadline, a fraction of the period after the actual release.");
    line(&format!(
        "deadline_fraction = {}",
        fmt_f64(e.deadline_fraction)
    ));
    line("# Longest wait for a role before it counts as hung, and for a role to start.");
    line(&format!(
        "supervision_timeout_s = {}",
        fmt_f64(e.supervision_timeout_s)
    ));
    line(&format!(
        "startup_timeout_s = {}",
        fmt_f64(e.startup_timeout_s)
    ));
    line("# SCHED_FIFO priority of every cycle thread (0: normal scheduling).");
    line(&format!("priority = {}", e.priority));
    line("# CPU for the cycle threads; unset means the last CPU.");
    line("# cpu = 1");
    line(&format!("lock_memory = {}", e.lock_memory));
    line("# Hold /dev/cpu_dma_latency at 0 while running (needs root).");
    line(&format!("dma_latency = {}", e.dma_latency));
    line("# The safe wrench [fx, fy, fz, tx, ty, tz]; unset means gravity compensation.");
    line("# safe_wrench = [0.0, 0.0, 12.57642, 0.0, 0.0, 0.0]");
    line("# The controller is a flight board on this link (as --controller-link):");
    line("# controller_link = \"serial:/dev/ttyACM0@921600\"");
    line("# Numbers on the board link: \"f64\" (bit-exact) or \"f32\" (half the bytes).");
    line(&format!("link_precision = \"{}\"", e.link_precision));
    line("# Hold the board link to its nominal baud (for a pseudo-terminal).");
    line(&format!("link_pace = {}", e.link_pace));
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printed_defaults_parse_back_to_the_defaults() {
        let text = default_toml();
        let parsed = Config::parse(&text, "<defaults>").expect("defaults parse");
        assert_eq!(parsed, Config::default());
    }

    #[test]
    fn defaults_build_a_scenario() {
        let s = Config::default().scenario("<defaults>").expect("valid");
        assert_eq!(s.cycles, 20_000);
        assert_eq!(s.seed, 2025);
    }

    #[test]
    fn an_unknown_key_is_named() {
        let err =
            Config::parse("[controller.fdsm]\nk4 = 1.0\n", "bad.toml").expect_err("unknown key");
        let msg = err.to_string();
        assert!(msg.contains("bad.toml") && msg.contains("k4"), "{msg}");
    }

    #[test]
    fn a_wrong_type_is_named() {
        let err = Config::parse("[scenario]\nrate_hz = \"fast\"\n", "bad.toml").expect_err("type");
        let msg = err.to_string();
        assert!(msg.contains("bad.toml") && msg.contains("rate_hz"), "{msg}");
    }

    #[test]
    fn an_out_of_range_value_names_file_key_and_reason() {
        let err = Config::parse("[controller.fdsm]\nalpha = 1.5\n", "cfg.toml").expect_err("range");
        match err {
            ConfigError::Invalid { file, key, reason } => {
                assert_eq!(file, "cfg.toml");
                assert_eq!(key, "controller.fdsm.alpha");
                assert!(reason.contains("(0, 1)"), "{reason}");
            }
            other => panic!("unexpected {other}"),
        }
        let err = Config::parse("[vehicle]\nmass_kg = -1.0\n", "cfg.toml").expect_err("range");
        assert!(err.to_string().contains("vehicle.mass_kg"));
        let err =
            Config::parse("[initial]\nattitude_mrp = [2.0, 0.0, 0.0]\n", "c").expect_err("mrp");
        assert!(err.to_string().contains("initial.attitude_mrp"));
    }
}
