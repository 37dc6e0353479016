//! The configuration's schema: every section and key of the TOML file,
//! typed, with its default (the paper's scenario: Table 3, eqs. 49-50,
//! MATH.md D9-D21). Plain data: checking the values is `validate`'s, the
//! commented file `default_file`'s.

use controller::{Fdsm, Fsm, HelixTrajectory, Limits, Lsm, Pd};
use plant::rotors::RotorParams;
use plant::{Formulation, NoiseLevels};
use serde::{Deserialize, Serialize};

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

    /// The multiple of the `[noise]` levels.
    #[must_use]
    pub fn scale(self) -> f64 {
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

/// What the run flies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScenarioKind {
    /// The paper's scenario: a desired pose to track from Table 3's start.
    #[default]
    Paper,
    /// Free flight: landed at the home point on a ground plane, no desired
    /// trajectory; the board decides everything.
    Free,
}

impl ScenarioKind {
    /// The name used in the TOML and the JSON.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Free => "free",
        }
    }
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
    /// The paper's scenario or free flight.
    pub kind: ScenarioKind,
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
    /// Coulomb friction of the landing gear on the ground (free flight).
    pub ground_friction: f64,
    /// The landing gear's spring [N/m] (free flight).
    pub gear_stiffness_n_per_m: f64,
    /// The landing gear's damper [N·s/m] (free flight).
    pub gear_damping_n_s_per_m: f64,
    /// How far the gear compresses below its rest before a rigid stop [m].
    pub gear_travel_m: f64,
    /// Drag on the air-relative velocity, linear, body x, y, z [N/(m/s)].
    pub drag_linear_n_per_mps: [f64; 3],
    /// Drag, quadratic (`½ ρ C_d A`), body x, y, z [N/(m/s)²].
    pub drag_quadratic_n_per_mps2: [f64; 3],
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
    /// First-order time constant of each motor under a motor-level board;
    /// unset: the speed follows the command at once [s].
    pub motor_time_constant_s: Option<f64>,
}

/// `[mavlink]`: a PX4 board over MAVLink (`--controller-link mavlink+...`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MavlinkSection {
    /// Model rotor (1-8) driven by PX4's output 1, 2, ..., 8.
    pub motor_map: [u8; 8],
    /// HIL_GPS rate [Hz]; 0 sends none.
    pub gps_hz: f64,
    /// HIL_STATE_QUATERNION rate [Hz] until the board asks for another
    /// (PX4 SITL asks for 200 Hz); 0 sends none.
    pub state_quaternion_hz: f64,
    /// Ground station: the board's other messages go to this UDP address and
    /// what comes back from it goes to the board; "" forwards nothing.
    pub ground_station: String,
    /// In real time, how many cycles old the newest command may be and
    /// still apply.
    pub max_command_age_cycles: u64,
    /// Home point: latitude [deg].
    pub home_latitude_deg: f64,
    /// Home point: longitude [deg].
    pub home_longitude_deg: f64,
    /// Home point: altitude above mean sea level [m].
    pub home_altitude_m: f64,
    /// Earth field at home: total intensity [gauss].
    pub mag_strength_gauss: f64,
    /// Earth field: declination, east positive [deg].
    pub mag_declination_deg: f64,
    /// Earth field: inclination, down positive [deg].
    pub mag_inclination_deg: f64,
    /// Air temperature; unset: ISA at the altitude [°C].
    pub temperature_c: Option<f64>,
    /// Accelerometer white noise, 1σ [m/s²].
    pub accel_noise_mps2: f64,
    /// Accelerometer bias, FRD [m/s²].
    pub accel_bias_mps2: [f64; 3],
    /// Gyroscope white noise, 1σ [rad/s].
    pub gyro_noise_radps: f64,
    /// Gyroscope bias, FRD [rad/s].
    pub gyro_bias_radps: [f64; 3],
    /// Magnetometer white noise, 1σ [gauss].
    pub mag_noise_gauss: f64,
    /// Barometer white noise, 1σ [hPa].
    pub baro_noise_hpa: f64,
    /// Accelerometer full scale, each axis [m/s²].
    pub accel_range_mps2: f64,
    /// Gyroscope full scale, each axis [rad/s].
    pub gyro_range_radps: f64,
    /// Longest wait for a board on TCP (PX4 SITL) to connect when the run
    /// starts [s].
    pub connect_timeout_s: f64,
}

impl Default for MavlinkSection {
    fn default() -> Self {
        let home = plant::sensors::Home::default();
        let field = plant::sensors::EarthField::default();
        let noise = plant::sensors::SensorNoise::MEMS;
        let range = plant::sensors::ImuRange::default();
        Self {
            motor_map: [1, 2, 3, 4, 5, 6, 7, 8],
            gps_hz: 10.0,
            state_quaternion_hz: 0.0,
            ground_station: "127.0.0.1:14550".to_string(),
            max_command_age_cycles: 3,
            home_latitude_deg: home.latitude_deg,
            home_longitude_deg: home.longitude_deg,
            home_altitude_m: home.altitude_m,
            mag_strength_gauss: field.strength_gauss,
            mag_declination_deg: field.declination_deg,
            mag_inclination_deg: field.inclination_deg,
            temperature_c: None,
            accel_noise_mps2: noise.accel_mps2,
            accel_bias_mps2: noise.accel_bias_mps2,
            gyro_noise_radps: noise.gyro_radps,
            gyro_bias_radps: noise.gyro_bias_radps,
            mag_noise_gauss: noise.mag_gauss,
            baro_noise_hpa: noise.baro_hpa,
            accel_range_mps2: range.accel_mps2,
            gyro_range_radps: range.gyro_radps,
            connect_timeout_s: 60.0,
        }
    }
}

/// The model rotor under ArduPilot's OCTAQUAD X motor i (`FRAME_CLASS 4`,
/// `FRAME_TYPE 1`; `AP_MotorsMatrix::setup_octaquad_matrix`): motor 1
/// front-right anticlockwise seen from above, 2 front-left clockwise, 3
/// rear-left anticlockwise, 4 rear-right clockwise, and 5-8 the other rotor
/// of the front-left, front-right, rear-right and rear-left pairs, turning
/// the other way. Motors 1-4 are taken as the upper rotors, as ArduPilot's
/// own pictures draw them; the model's rotors turn as README's table says.
pub const OCTAQUAD_X_MOTOR_MAP: [u8; 8] = [7, 1, 3, 5, 2, 8, 6, 4];

/// `[ardupilot]`: ArduPilot SITL through its JSON backend
/// (`--controller-link ardupilot+udp:...`). Its IMU is `[mavlink]`'s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArdupilotSection {
    /// Model rotor (1-8) driven by ArduPilot's motor 1, 2, ..., 8 (its
    /// servo outputs 1-8 under the default `SERVOn_FUNCTION`).
    pub motor_map: [u8; 8],
    /// The PWM of a motor at rest [µs] (`MOT_PWM_MIN`).
    pub pwm_min_us: u16,
    /// The PWM of a motor at full command [µs] (`MOT_PWM_MAX`).
    pub pwm_max_us: u16,
    /// Longest wait for ArduPilot's first servo packet when the run starts [s].
    pub connect_timeout_s: f64,
    /// In lockstep, how long a silent ArduPilot waits before the last state
    /// is sent to it again [s].
    pub resend_after_s: f64,
}

impl Default for ArdupilotSection {
    fn default() -> Self {
        Self {
            motor_map: OCTAQUAD_X_MOTOR_MAP,
            pwm_min_us: 1000,
            pwm_max_us: 2000,
            connect_timeout_s: 60.0,
            resend_after_s: 0.25,
        }
    }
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

/// Number width on a flight-board link.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum LinkPrecision {
    /// IEEE 754 binary64: bit-exact.
    F64,
    /// IEEE 754 binary32: half the bytes (tolerance in io/PROTOCOL.md).
    F32,
}

impl LinkPrecision {
    /// The link's precision.
    #[must_use]
    pub fn precision(self) -> io::link::Precision {
        match self {
            Self::F64 => io::link::Precision::F64,
            Self::F32 => io::link::Precision::F32,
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
    /// The plant is a flight board on this link (the grammar of
    /// `--plant-link`); unset: the plant process.
    pub plant_link: Option<String>,
    /// Numbers on the board link.
    pub link_precision: LinkPrecision,
    /// Hold the board link to its nominal baud.
    pub link_pace: bool,
    /// Spin on the clock for the last this-many µs before each release
    /// instead of sleeping; 0 sleeps all the way.
    pub spin_us: u64,
    /// Polled hops: each role polls for its input in a window of this
    /// many µs around when it is due, then blocks; 0 blocks on events.
    pub poll_us: u64,
}

impl ExecutiveSection {
    fn controller_spec(&self) -> Option<io::spec::LinkSpec> {
        self.controller_link.as_deref().and_then(|l| l.parse().ok())
    }

    /// True when the controller is a PX4 board over MAVLink.
    #[must_use]
    pub fn mavlink_controller(&self) -> bool {
        self.controller_spec()
            .is_some_and(|l| l.mavlink().is_some())
    }

    /// True when the controller is ArduPilot SITL's JSON backend.
    #[must_use]
    pub fn ardupilot_controller(&self) -> bool {
        self.controller_spec()
            .is_some_and(|l| l.ardupilot().is_some())
    }

    /// True when the controller is a board that commands motors and flies
    /// itself (PX4 or ArduPilot): the one question the run, its log and
    /// its set-up all ask.
    #[must_use]
    pub fn motor_board(&self) -> bool {
        self.mavlink_controller() || self.ardupilot_controller()
    }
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
            plant_link: None,
            link_precision: LinkPrecision::F64,
            link_pace: false,
            spin_us: 0,
            poll_us: 0,
        }
    }
}

/// `[logs]`: what the MCAP log keeps, and the live view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LogsSection {
    /// Keep each cycle's measured state, what the controller saw, even when
    /// `replay` can draw it again from the seed: on by default, since a
    /// person asking why a controller did something needs its input.
    pub measured: bool,
    /// Serve the run live on this address (as `run --live ADDR:PORT`).
    pub live: Option<String>,
    /// Thin the live stream of per-cycle messages to this rate [Hz]; unset:
    /// every cycle.
    pub live_hz: Option<f64>,
}

impl Default for LogsSection {
    fn default() -> Self {
        Self {
            measured: true,
            live: None,
            live_hz: None,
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
    /// A PX4 board over MAVLink.
    pub mavlink: MavlinkSection,
    /// ArduPilot SITL through its JSON backend.
    pub ardupilot: ArdupilotSection,
    /// The log and the live view.
    pub logs: LogsSection,
    /// The fault schedule: `[[faults]]` tables, none by default.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultEntry>,
}

/// What a scheduled fault is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FaultKindName {
    /// A rotor makes a share of its thrust (`rotor`, `efficiency`).
    Rotor,
    /// The air moves (`velocity_mps`, `turbulence`).
    Wind,
    /// A board's sensor reads wrong (`sensor`, `mode`, `value`).
    Sensor,
    /// The link to the controller carries nothing (`link`).
    Link,
}

impl FaultKindName {
    /// The name in the TOML and the JSON.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Rotor => "rotor",
            Self::Wind => "wind",
            Self::Sensor => "sensor",
            Self::Link => "link",
        }
    }
}

/// Which link a `link` fault cuts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinkName {
    /// The controller's: the states it is sent and its answers.
    Controller,
    /// The plant's (refused: a lockstep run cannot go on without its state).
    Plant,
}

/// A board's sensor, for a `sensor` fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorName {
    /// The gyroscope.
    Gyro,
    /// The accelerometer.
    Accel,
    /// The magnetometer.
    Mag,
    /// The barometer (pressure, its altitude, the temperature).
    Baro,
    /// The GPS fix.
    Gps,
    /// The measured pose the paper's controller (or an octolink board) is
    /// sent: bias and noise on the position [m], freeze of the whole state.
    Pose,
}

impl SensorName {
    /// The name in the TOML and the JSON.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Gyro => "gyro",
            Self::Accel => "accel",
            Self::Mag => "mag",
            Self::Baro => "baro",
            Self::Gps => "gps",
            Self::Pose => "pose",
        }
    }
}

/// How a `sensor` fault corrupts its sensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorMode {
    /// `value` added to each axis (the sensor's units).
    Bias,
    /// White noise of 1 sigma `value` added to each axis.
    Noise,
    /// The reading of the window's first cycle, held.
    Freeze,
    /// No reading: the field is not marked updated (`gps`: no fix).
    Loss,
}

impl SensorMode {
    /// The name in the TOML and the JSON.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Bias => "bias",
            Self::Noise => "noise",
            Self::Freeze => "freeze",
            Self::Loss => "loss",
        }
    }
}

/// MIL-HDBK-1797's turbulence severities.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TurbulenceName {
    /// Wind at 6 m of 15 kn.
    Light,
    /// 30 kn.
    Moderate,
    /// 45 kn.
    Severe,
}

/// One `[[faults]]` table: when, and what. The keys a kind does not use
/// must be absent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultEntry {
    /// What fails.
    pub kind: FaultKindName,
    /// When it starts [s].
    pub at_s: f64,
    /// When it ends [s]; unset: at the end of the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until_s: Option<f64>,
    /// `rotor`: the model rotor, 1-8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotor: Option<u8>,
    /// `rotor`: the share of its thrust it still makes, in [0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<f64>,
    /// `wind`: the steady wind, inertial frame [m/s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_mps: Option<[f64; 3]>,
    /// `wind`: Dryden turbulence about it; unset: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<TurbulenceName>,
    /// `sensor`: which.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<SensorName>,
    /// `sensor`: how it reads wrong.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<SensorMode>,
    /// `sensor`: the bias, or the noise's sigma, in the sensor's units
    /// (rad/s, m/s², gauss, hPa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// `link`: the link that carries nothing over the window, or, with
    /// `delay_ms`, carries it late.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkName>,
    /// `link`: the delay added to every state the controller is sent [ms];
    /// unset: an outage.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay_ms: Option<f64>,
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
            kind: ScenarioKind::Paper,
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
        let gear = plant::ground::Ground::default();
        let drag = plant::environment::Drag::default();
        Self {
            mass_kg: 1.282,
            inertia_kg_m2: [4.586e-3, 4.856e-3, 8.801e-3],
            gravity_mps2: 9.81,
            ground_friction: gear.friction,
            gear_stiffness_n_per_m: gear.stiffness_n_per_m,
            gear_damping_n_s_per_m: gear.damping_n_s_per_m,
            gear_travel_m: gear.travel_m,
            drag_linear_n_per_mps: drag.linear_n_per_mps,
            drag_quadratic_n_per_mps2: drag.quadratic_n_per_mps2,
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
            motor_time_constant_s: None,
        }
    }
}
