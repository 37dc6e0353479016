//! The configuration's schema: every section and key of the TOML file,
//! declared once each (type, default, rule, and the doc that is both the
//! rustdoc and the default file's comment; see [`super::keys`]), with the
//! defaults of the paper's scenario (Table 3, eqs. 49-50, MATH.md D9-D21).
//! Plain data: checking the values is `validate`'s, the commented file
//! `default_file`'s. Units are in the key names.

use controller::{Fdsm, Fsm, HelixTrajectory, Limits, Lsm, Pd};
use plant::rotors::RotorParams;
use plant::sensors::{EarthField, Home, ImuRange, SensorNoise};
use plant::{Formulation, NoiseLevels};
use serde::{Deserialize, Serialize};
use std::net::SocketAddr;

use io::spec::LinkSpec;

use super::keys::{Keyed, Section};
use crate::{named, section};

named! {
    /// Which control law runs.
    pub enum LawName {
        /// Finite-time double-hyperbolic sliding mode (the paper's).
        Fdsm = "fdsm",
        /// Fuzzy sliding mode.
        Fsm = "fsm",
        /// Linear sliding mode.
        Lsm = "lsm",
        /// PD with model compensation.
        Pd = "pd",
    }
}

named! {
    /// Measurement noise preset: a multiple of the `[noise]` levels.
    pub enum NoisePreset {
        /// No noise.
        Off = "off",
        /// The `[noise]` levels (MATH.md D17 by default).
        Default = "default",
        /// Ten times the `[noise]` levels.
        X10 = "x10",
    }
}

impl NoisePreset {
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

named! {
    /// How the pose is carried in the plant and the controller (the `plant`
    /// crate's [`Formulation`]).
    #[default = Twistor]
    pub enum FormulationName {
        /// Twistor `Γ = p + ε b`: six numbers, no constraint.
        Twistor = "twistor",
        /// Unit dual quaternion: eight numbers, normalised after each step.
        DualQuaternion = "dual-quaternion",
        /// Position vector and unit quaternion, translation and rotation apart.
        NewtonEuler = "newton-euler",
    }
    into Formulation
}

named! {
    /// Disturbance kind.
    pub enum DisturbanceKind {
        /// No disturbance.
        None = "none",
        /// `force_n`, `torque_nm` held constant.
        Constant = "constant",
        /// `force_n + amplitude_force_n sin(2π f t + φ)` and likewise for torque.
        Sinusoidal = "sinusoidal",
    }
}

named! {
    /// What the run flies.
    #[default = Paper]
    pub enum ScenarioKind {
        /// The paper's scenario: a desired pose to track from Table 3's start.
        Paper = "paper",
        /// Free flight: landed at the home point on a ground plane, no desired
        /// trajectory; the board decides everything.
        Free = "free",
    }
}

named! {
    /// Reading of eq. 31's cosh term (MATH.md D10).
    pub enum CoshReading {
        /// `-k3 |s|^α cosh(b s) sgn(s)`.
        Odd = "odd",
        /// `-k3 |s|^α cosh(b s)` as printed.
        Literal = "literal",
    }
    into controller::CoshTerm
}

named! {
    /// Reading of `|s|^α` (MATH.md D11).
    pub enum PowReading {
        /// Per component.
        Elementwise = "elementwise",
        /// One norm per part.
        Norm = "norm",
    }
    into controller::PowMode
}

named! {
    /// The PD error (MATH.md D14).
    pub enum PdErrorReading {
        /// c·e.
        Vector = "vector",
        /// Γ.
        Twistor = "twistor",
    }
    into controller::PdError
}

named! {
    /// What the executive does when the controller's wrench for a cycle is
    /// late, missing, non-finite or out of limits.
    pub enum Policy {
        /// Apply the last good wrench (the safe one before any).
        Hold = "hold",
        /// Apply the safe wrench: gravity compensation from the last measured
        /// attitude, or `executive.safe_wrench`.
        Safe = "safe",
        /// Wait for the wrench (strict lockstep; simulated time slips) up to the
        /// supervision timeout, then hold.
        Wait = "wait",
    }
}

named! {
    /// Number width on a flight-board link.
    pub enum LinkPrecision {
        /// IEEE 754 binary64: bit-exact.
        F64 = "f64",
        /// IEEE 754 binary32: half the bytes (tolerance in io/PROTOCOL.md).
        F32 = "f32",
    }
    into io::link::Precision
}

section! {
    /// Timing, seed, noise, and what the run flies.
    ScenarioSection = "scenario" {
        /// Control and integration rate: one control update and one RK4 step per cycle.
        rate_hz: f64 = 1000.0, PositiveUpTo(1e6);
        /// Run length; 20 s is two periods of the desired roll (D16).
        duration_s: f64 = 20.0, Positive;
        /// Seed of the measurement noise generator.
        seed: u64 = 2025, Any;
        /// Noise preset: "off", "default" (the [noise] levels) or "x10".
        noise: NoisePreset = NoisePreset::Default, Any;
        /// RK4 steps of the plant per control cycle, each 1 / (rate_hz * plant_substeps) s long.
        plant_substeps: u32 = 1, Between(1.0, 1000.0);
        /// How the plant and the controller carry the pose: "twistor" (six numbers,
        /// no constraint), "dual-quaternion" or "newton-euler" (position and
        /// quaternion apart). The three give the same loop to rounding (MATH.md D16).
        formulation: FormulationName = FormulationName::Twistor, Any;
        /// What the run flies: "paper" (the desired pose of eqs. 49-50 from Table 3's start)
        /// or "free" (landed at the home point on a ground plane, no desired pose: a
        /// motor-level board, such as PX4 over MAVLink, decides everything).
        kind: ScenarioKind = ScenarioKind::Paper, Any;
    }
}

section! {
    /// White Gaussian measurement noise on the pose the controller is sent, 1 sigma
    /// (D17; the paper gives none), scaled by [scenario] noise.
    NoiseSection = "noise" {
        /// Position.
        position_m: f64 = NoiseLevels::DEFAULT.position_m, NonNegative;
        /// Attitude: a rotation vector composed on the body side.
        attitude_rad: f64 = NoiseLevels::DEFAULT.attitude_rad, NonNegative;
        /// Linear velocity, body axes.
        velocity_mps: f64 = NoiseLevels::DEFAULT.velocity_mps, NonNegative;
        /// Angular velocity, body axes.
        angular_velocity_radps: f64 = NoiseLevels::DEFAULT.angular_velocity_radps, NonNegative;
    }
    into NoiseLevels
}

section! {
    /// The simulated octorotor (Table 3; J read as x1e-3, D19).
    VehicleSection = "vehicle" {
        /// Mass.
        mass_kg: f64 = 1.282, Positive;
        /// Diagonal of the inertia about the centre of mass, body axes.
        inertia_kg_m2: [f64; 3] = [4.586e-3, 4.856e-3, 8.801e-3], Positive;
        /// Gravity along -z of the inertial frame (z up, D16).
        gravity_mps2: f64 = 9.81, NonNegative;
        /// Coulomb friction of the landing gear on the ground (free flight only).
        ground_friction: f64 = plant::ground::Ground::default().friction, NonNegative;
        /// The landing gear (free flight only): a spring and a damper that push, never
        /// pull, critically damped for Table 3's mass; the vehicle stands at z = 0 with
        /// the gear carrying its weight (MATH.md D22). The spring:
        gear_stiffness_n_per_m: f64 = plant::ground::Ground::default().stiffness_n_per_m, Positive;
        /// The gear's damper.
        gear_damping_n_s_per_m: f64 = plant::ground::Ground::default().damping_n_s_per_m, NonNegative;
        /// How far the gear compresses below its rest before it bottoms out.
        gear_travel_m: f64 = plant::ground::Ground::default().travel_m, Positive;
        /// Drag on the velocity relative to the air, per body axis x, y, z, in runs with
        /// a wind fault: F = -(linear v + quadratic |v| v) (MATH.md D25, estimates).
        drag_linear_n_per_mps: [f64; 3] = plant::environment::Drag::default().linear_n_per_mps, NonNegative;
        /// The quadratic part (1/2 rho C_d A).
        drag_quadratic_n_per_mps2: [f64; 3] = plant::environment::Drag::default().quadratic_n_per_mps2, NonNegative;
    }
}

section! {
    /// The vehicle's state at t = 0.
    InitialSection = "initial" {
        /// Position in the inertial frame.
        position_m: [f64; 3] = [0.0; 3], Finite;
        /// Attitude as modified Rodrigues parameters, |p| <= 1 (Table 3).
        attitude_mrp: [f64; 3] = [0.1346, -0.1567, 0.0951], Finite;
        /// Linear velocity, body axes.
        velocity_mps: [f64; 3] = [0.0; 3], Finite;
        /// Angular velocity, body axes.
        angular_velocity_radps: [f64; 3] = [0.0; 3], Finite;
    }
}

section! {
    /// Desired pose (eqs. 49-50): r = [cx + R cos(w t), cy + R sin(w t), z0 + vz t],
    /// attitude rolling about x at roll_rate_radps (eq. 50: pi/5 rad/s).
    TrajectorySection = "trajectory" {
        /// The circle's centre [cx, cy].
        center_m: [f64; 2] = HelixTrajectory::default().center_m, Finite;
        /// The circle's radius R.
        radius_m: f64 = HelixTrajectory::default().radius_m, NonNegative;
        /// The rate w along the circle.
        circle_rate_radps: f64 = HelixTrajectory::default().circle_rate_radps, Finite;
        /// The height z0 at t = 0.
        start_height_m: f64 = HelixTrajectory::default().start_height_m, Finite;
        /// The climb rate vz.
        climb_rate_mps: f64 = HelixTrajectory::default().climb_rate_mps, Finite;
        /// The roll rate of the desired attitude about x.
        roll_rate_radps: f64 = HelixTrajectory::default().roll_rate_radps, Finite;
    }
    into HelixTrajectory
}

section! {
    /// External wrench on the vehicle, body axes, unknown to the controller.
    DisturbanceSection = "disturbance" {
        /// "none", "constant" (force_n, torque_nm) or "sinusoidal"
        /// (force_n + amplitude_force_n * sin(2 pi frequency_hz t + phase_rad), same for torque).
        kind: DisturbanceKind = DisturbanceKind::None, Any;
        /// The constant force.
        force_n: [f64; 3] = [0.0; 3], Finite;
        /// The constant torque.
        torque_nm: [f64; 3] = [0.0; 3], Finite;
        /// The sinusoid's force amplitude.
        amplitude_force_n: [f64; 3] = [0.0; 3], Finite;
        /// The sinusoid's torque amplitude.
        amplitude_torque_nm: [f64; 3] = [0.0; 3], Finite;
        /// The sinusoid's frequency.
        frequency_hz: f64 = 0.0, NonNegative;
        /// The sinusoid's phase at t = 0.
        phase_rad: f64 = 0.0, Finite;
    }
}

section! {
    /// The control law, and the limits of the wrench it may apply.
    ControllerSection = "controller" {
        /// Control law: "fdsm", "lsm", "fsm" or "pd".
        law: LawName = LawName::Fdsm, Any;
        /// Per-axis saturation of the applied wrench (Table 3): force.
        force_limit_n: f64 = Limits::default().force_n, Positive;
        /// Torque.
        torque_limit_nm: f64 = Limits::default().torque_nm, Positive;
    }
    tables {
        /// `[controller.model]`.
        model: ModelSection,
        /// `[controller.fdsm]`.
        fdsm: FdsmSection,
        /// `[controller.lsm]`.
        lsm: LsmSection,
        /// `[controller.fsm]`.
        fsm: FsmSection,
        /// `[controller.pd]`.
        pd: PdSection,
    }
}

section! {
    /// The controller's own model of the vehicle, for robustness studies.
    /// Unset keys take the [vehicle] values.
    ModelSection = "controller.model" {
        /// Mass.
        mass_kg: Option<f64> = None, Positive, unset = "=vehicle.mass_kg";
        /// Inertia diagonal.
        inertia_kg_m2: Option<[f64; 3]> = None, Positive, unset = "=vehicle.inertia_kg_m2";
        /// Gravity.
        gravity_mps2: Option<f64> = None, NonNegative, unset = "=vehicle.gravity_mps2";
    }
}

section! {
    /// Finite-time double-hyperbolic sliding mode (eqs. 28, 31, 33; D7-D11).
    /// s = V + surface_gain*k1*e; reach = -k2|s|^alpha tanh(a s) - k3|s|^alpha cosh(b s) sgn(s).
    FdsmSection = "controller.fdsm" {
        /// Surface slope k1.
        k1: f64 = Fdsm::default().k1, Positive;
        /// tanh gain k2.
        k2: f64 = Fdsm::default().k2, Positive;
        /// cosh gain k3.
        k3: f64 = Fdsm::default().k3, NonNegative;
        /// tanh slope a.
        a: f64 = Fdsm::default().a, Positive;
        /// cosh scale b.
        b: f64 = Fdsm::default().b, NonNegative;
        /// Exponent of |s|^alpha, in (0, 1); Table 3 gives none (D9).
        alpha: f64 = Fdsm::default().alpha, Open01;
        /// 4 makes k1 the convergence rate and matches Table 4; 1 is eq. 28 as printed (D8).
        surface_gain: f64 = Fdsm::default().surface_gain, Positive;
        /// "odd" (times sgn(s), a true reaching term) or "literal" (as printed, D10).
        cosh: CoshReading = CoshReading::Odd, Any;
        /// "elementwise" (each of the six components) or "norm" (one norm per part, D11).
        pow_mode: PowReading = PowReading::Elementwise, Any;
    }
    into Fdsm
}

section! {
    /// Linear sliding mode with a boundary layer (eqs. 28-29, D12).
    LsmSection = "controller.lsm" {
        /// Surface slope k1.
        k1: f64 = Lsm::default().k1, Positive;
        /// Reaching gain k2.
        k2: f64 = Lsm::default().k2, Positive;
        /// Boundary layer width.
        sigma: f64 = Lsm::default().sigma, Positive;
        /// c in s = V + c k1 e.
        surface_gain: f64 = Lsm::default().surface_gain, Positive;
    }
    into Lsm
}

section! {
    /// Fuzzy sliding mode (eq. 48, Table 2, D13): LSM with k2 scaled by kappa in [0.5, 1.5].
    FsmSection = "controller.fsm" {
        /// Surface slope k1.
        k1: f64 = Fsm::default().lsm.k1, Positive;
        /// Reaching gain k2, before kappa.
        k2: f64 = Fsm::default().lsm.k2, Positive;
        /// Boundary layer width.
        sigma: f64 = Fsm::default().lsm.sigma, Positive;
        /// c in s = V + c k1 e.
        surface_gain: f64 = Fsm::default().lsm.surface_gain, Positive;
        /// Fuzzy inputs: e_i / error_scale and V_i / velocity_scale, clipped to [-1, 1].
        error_scale: f64 = Fsm::default().error_scale, Positive;
        /// The velocity that maps to the fuzzy input 1.
        velocity_scale: f64 = Fsm::default().velocity_scale, Positive;
    }
}

section! {
    /// PD with model compensation, gains at acceleration level (D14).
    PdSection = "controller.pd" {
        /// Proportional gain.
        kp: f64 = Pd::default().kp, NonNegative;
        /// Derivative gain.
        kd: f64 = Pd::default().kd, NonNegative;
        /// c multiplying the error vector.
        surface_gain: f64 = Pd::default().surface_gain, Positive;
        /// "vector" (surface_gain * e) or "twistor" (the twistor itself).
        pd_error: PdErrorReading = PdErrorReading::Vector, Any;
    }
}

section! {
    /// Output-only rotor model (D15, D21): reported, never fed back.
    RotorsSection = "rotors" {
        /// Centre to each coaxial pair.
        arm_length_m: f64 = RotorParams::default().arm_length_m, Positive;
        /// k_f in T = k_f * Omega^2 per rotor.
        thrust_coefficient: f64 = RotorParams::default().thrust_coefficient, Positive;
        /// C_M: yaw moment per newton of rotor thrust (Table 3).
        moment_coefficient_m: f64 = RotorParams::default().moment_coefficient_m, Positive;
        /// The rotor speed limit.
        max_speed_radps: f64 = RotorParams::default().max_speed_radps, Positive;
        /// Under a motor-level board: each motor's first-order time constant;
        /// unset, a rotor's speed follows its command u at once (Omega = u * max_speed_radps).
        motor_time_constant_s: Option<f64> = None, Positive, unset = "0.02";
    }
}

section! {
    /// The real-time loop of `octohil run` (plant and controller as separate processes).
    ExecutiveSection = "executive" {
        /// A late, missing, non-finite or out-of-limit wrench triggers the policy:
        /// "hold" (last good wrench), "safe" (gravity compensation, or safe_wrench),
        /// "wait" (strict lockstep up to supervision_timeout_s, then hold).
        policy: Policy = Policy::Hold, Any;
        /// Stop after this many consecutive misses; 0 never stops.
        stop_after: u64 = 0, Any;
        /// Restart a controller process that exits, and resume control.
        respawn: bool = false, Any;
        /// The controller's deadline, a fraction of the period after the actual release.
        deadline_fraction: f64 = 0.8, PositiveUpTo(1.0);
        /// Longest wait for a role before it counts as hung.
        supervision_timeout_s: f64 = 1.0, Positive;
        /// Longest a role may take to start.
        startup_timeout_s: f64 = 10.0, Positive;
        /// SCHED_FIFO priority of every cycle thread (0: normal scheduling).
        priority: u8 = 80, Between(0.0, 99.0);
        /// CPU for the cycle threads; unset means the last CPU.
        cpu: Option<usize> = None, Any, unset = "1";
        /// Lock memory (mlockall) in every process.
        lock_memory: bool = true, Any;
        /// Hold /dev/cpu_dma_latency at 0 while running (needs root).
        dma_latency: bool = true, Any;
        /// The safe wrench [fx, fy, fz, tx, ty, tz]; unset means gravity compensation.
        safe_wrench: Option<[f64; 6]> = None, Finite, unset = "[0.0, 0.0, 12.57642, 0.0, 0.0, 0.0]";
        /// The controller is a flight board on this link (as --controller-link):
        #[serde(with = "as_text")]
        controller_link: Option<LinkSpec> = None, Any, unset = "\"serial:/dev/ttyACM0@921600\"";
        /// The plant is a flight board on this link (as --plant-link):
        #[serde(with = "as_text")]
        plant_link: Option<LinkSpec> = None, Any, unset = "\"serial:/dev/ttyACM1@921600\"";
        /// Numbers on the board link: "f64" (bit-exact) or "f32" (half the bytes).
        link_precision: LinkPrecision = LinkPrecision::F64, Any;
        /// Hold the board link to its nominal baud (for a pseudo-terminal).
        link_pace: bool = false, Any;
        /// Spin on the clock for the last spin_us before each release instead of
        /// sleeping all the way: releases on time to the clock, for a CPU kept busy
        /// that long each cycle at real-time priority (0: sleep; under half the period).
        spin_us: u64 = 0, Any;
        /// Polled hops: the plant and the controller poll for their input from poll_us
        /// before each release until poll_us after it, the executive for the answers
        /// until poll_us after it, then each blocks as with 0 (events only). Faster hops
        /// for CPU time on both CPUs; needs two CPUs, real time, and no board link
        /// (under a quarter of the period).
        poll_us: u64 = 0, Any;
    }
}

impl ExecutiveSection {
    /// True when the controller is a PX4 board over MAVLink.
    #[must_use]
    pub fn mavlink_controller(&self) -> bool {
        self.controller_link
            .as_ref()
            .is_some_and(|l| l.mavlink().is_some())
    }

    /// True when the controller is ArduPilot SITL's JSON backend.
    #[must_use]
    pub fn ardupilot_controller(&self) -> bool {
        self.controller_link
            .as_ref()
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

section! {
    /// A PX4 board over MAVLink (--controller-link mavlink+serial:, +tcp:, +udp:).
    MavlinkSection = "mavlink" {
        /// The model rotor (1-8, README's numbering) that PX4's output 1, 2, ..., 8 drives.
        motor_map: [u8; 8] = [1, 2, 3, 4, 5, 6, 7, 8], Any;
        /// HIL_GPS rate (0: none).
        gps_hz: f64 = 10.0, NonNegative;
        /// HIL_STATE_QUATERNION (ground truth) rate until the board asks for another
        /// with SET_MESSAGE_INTERVAL (PX4 SITL asks for 200 Hz); 0: none. Keep it 0 in
        /// HITL: PX4 on a board takes it as its real attitude.
        state_quaternion_hz: f64 = 0.0, NonNegative;
        /// UDP address the board's other messages are forwarded to (QGroundControl
        /// listens on 14550), and from which messages go back to the board; "": none.
        #[serde(with = "address_or_empty")]
        ground_station: Option<SocketAddr> = Some(SocketAddr::from(([127, 0, 0, 1], 14550))), Any;
        /// In real time: how many cycles old the newest motor command may be and still apply.
        max_command_age_cycles: u64 = 3, Any;
        /// Home point (the inertial origin): PX4's default simulation home. Latitude:
        home_latitude_deg: f64 = Home::default().latitude_deg, Finite;
        /// Longitude.
        home_longitude_deg: f64 = Home::default().longitude_deg, Finite;
        /// Altitude above mean sea level.
        home_altitude_m: f64 = Home::default().altitude_m, Finite;
        /// Earth field at home (PX4's WMM table at the default home): total intensity.
        mag_strength_gauss: f64 = EarthField::default().strength_gauss, Positive;
        /// Declination, east positive.
        mag_declination_deg: f64 = EarthField::default().declination_deg, Finite;
        /// Inclination, down positive.
        mag_inclination_deg: f64 = EarthField::default().inclination_deg, Finite;
        /// Air temperature; unset: ISA at the altitude.
        temperature_c: Option<f64> = None, Finite, unset = "15.0";
        /// IMU and barometer noise (1 sigma per sample) and bias: a quiet MEMS IMU's
        /// (MATH.md D23). PX4 refuses a sensor whose readings never change, so keep
        /// them above 0 for a PX4 board. The [noise] levels act on the pose of the
        /// paper's scenario, not on these sensors. Accelerometer noise:
        accel_noise_mps2: f64 = SensorNoise::MEMS.accel_mps2, NonNegative;
        /// Accelerometer bias, FRD.
        accel_bias_mps2: [f64; 3] = SensorNoise::MEMS.accel_bias_mps2, Finite;
        /// Gyroscope noise.
        gyro_noise_radps: f64 = SensorNoise::MEMS.gyro_radps, NonNegative;
        /// Gyroscope bias, FRD.
        gyro_bias_radps: [f64; 3] = SensorNoise::MEMS.gyro_bias_radps, Finite;
        /// Magnetometer noise.
        mag_noise_gauss: f64 = SensorNoise::MEMS.mag_gauss, NonNegative;
        /// Barometer noise.
        baro_noise_hpa: f64 = SensorNoise::MEMS.baro_hpa, NonNegative;
        /// IMU full scale, each axis: a reading beyond it saturates (PX4's +-16 g and
        /// +-2000 deg/s). Accelerometer:
        accel_range_mps2: f64 = ImuRange::default().accel_mps2, Positive;
        /// Gyroscope.
        gyro_range_radps: f64 = ImuRange::default().gyro_radps, Positive;
        /// Longest wait for a board on TCP (PX4 SITL) to connect when the run starts;
        /// start PX4 within it. A board on a serial port or UDP is not waited for: until
        /// its first command every motor stays at 0 and no cycle is a miss.
        connect_timeout_s: f64 = 60.0, Positive;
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

section! {
    /// ArduPilot SITL through its JSON backend (--controller-link ardupilot+udp:...);
    /// its IMU noise and range are [mavlink]'s.
    ArdupilotSection = "ardupilot" {
        /// The model rotor (1-8) that ArduPilot's motor 1, 2, ..., 8 drives: OCTAQUAD X,
        /// motors 1-4 on top.
        motor_map: [u8; 8] = OCTAQUAD_X_MOTOR_MAP, Any;
        /// PWM of a motor at rest (MOT_PWM_MIN).
        pwm_min_us: u16 = 1000, Any;
        /// PWM of a motor at full command (MOT_PWM_MAX).
        pwm_max_us: u16 = 2000, Any;
        /// Longest wait for ArduPilot's first servo packet when the run starts.
        connect_timeout_s: f64 = 60.0, Positive;
        /// In lockstep: after this long with no servo packet, the last state goes to
        /// ArduPilot again (a datagram lost either way costs this, not ArduPilot's 1 s).
        resend_after_s: f64 = 0.25, Positive;
    }
}

section! {
    /// What the MCAP log keeps, and the live view.
    LogsSection = "logs" {
        /// Keep each cycle's measured state (what the controller saw) in the log even
        /// when replay can draw it again from the seed; a plant board's is always kept.
        measured: bool = true, Any;
        /// Serve every run live to Foxglove on this address, as run --live ADDR:PORT
        /// (no authentication: keep it on loopback unless the network is yours).
        live: Option<SocketAddr> = None, Any, unset = "\"127.0.0.1:8765\"";
        /// Thin the live stream's per-cycle messages to this rate (the log keeps every
        /// cycle); unset: every cycle.
        live_hz: Option<f64> = None, Positive, unset = "50.0";
    }
}

/// Every section, in the order of the default file.
pub const SECTIONS: &[Section] = &[
    ScenarioSection::SECTION,
    NoiseSection::SECTION,
    VehicleSection::SECTION,
    InitialSection::SECTION,
    TrajectorySection::SECTION,
    DisturbanceSection::SECTION,
    ControllerSection::SECTION,
    ModelSection::SECTION,
    FdsmSection::SECTION,
    LsmSection::SECTION,
    FsmSection::SECTION,
    PdSection::SECTION,
    RotorsSection::SECTION,
    ExecutiveSection::SECTION,
    MavlinkSection::SECTION,
    ArdupilotSection::SECTION,
    LogsSection::SECTION,
];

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

named! {
    /// Which link a `link` fault cuts.
    pub enum LinkName {
        /// The controller's: the states it is sent and its answers.
        Controller = "controller",
        /// The plant's (refused: a lockstep run cannot go on without its state).
        Plant = "plant",
    }
}

named! {
    /// A board's sensor, for a `sensor` fault.
    pub enum SensorName {
        /// The gyroscope.
        Gyro = "gyro",
        /// The accelerometer.
        Accel = "accel",
        /// The magnetometer.
        Mag = "mag",
        /// The barometer (pressure, its altitude, the temperature).
        Baro = "baro",
        /// The GPS fix.
        Gps = "gps",
        /// The measured pose the paper's controller (or an octolink board) is
        /// sent: bias and noise on the position [m], freeze of the whole state.
        Pose = "pose",
    }
}

named! {
    /// How a `sensor` fault corrupts its sensor.
    pub enum SensorMode {
        /// `value` added to each axis (the sensor's units).
        Bias = "bias",
        /// White noise of 1 sigma `value` added to each axis.
        Noise = "noise",
        /// The reading of the window's first cycle, held.
        Freeze = "freeze",
        /// No reading: the field is not marked updated (`gps`: no fix).
        Loss = "loss",
    }
}

named! {
    /// MIL-HDBK-1797's turbulence severities.
    pub enum TurbulenceName {
        /// Wind at 6 m of 15 kn.
        Light = "light",
        /// 30 kn.
        Moderate = "moderate",
        /// 45 kn.
        Severe = "severe",
    }
    into plant::dryden::Severity
}

/// One `[[faults]]` table: when, and what; a kind takes its own keys and
/// no other (serde refuses the rest, naming the ones it takes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultEntry {
    /// When it starts [s].
    pub at_s: f64,
    /// When it ends [s]; unset: at the end of the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until_s: Option<f64>,
    /// What fails: `kind` and its keys.
    #[serde(flatten)]
    pub what: FaultWhat,
}

/// What a scheduled fault is (`kind`), with the keys of that kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", deny_unknown_fields)]
pub enum FaultWhat {
    /// A rotor makes a share of its thrust.
    #[serde(rename = "rotor")]
    Rotor {
        /// The model rotor, 1-8.
        rotor: u8,
        /// The share of its thrust it still makes, in [0, 1].
        efficiency: f64,
    },
    /// The air moves.
    #[serde(rename = "wind")]
    Wind {
        /// The steady wind, inertial frame [m/s].
        velocity_mps: [f64; 3],
        /// Dryden turbulence about it; unset: none.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        turbulence: Option<TurbulenceName>,
    },
    /// A board's sensor reads wrong.
    #[serde(rename = "sensor")]
    Sensor {
        /// Which.
        sensor: SensorName,
        /// How it reads wrong.
        mode: SensorMode,
        /// The bias, or the noise's sigma, in the sensor's units (rad/s,
        /// m/s², gauss, hPa); for `bias` and `noise` only.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        value: Option<f64>,
    },
    /// The link to the controller carries nothing over the window, or,
    /// with `delay_ms`, carries it late.
    #[serde(rename = "link")]
    Link {
        /// Which link.
        link: LinkName,
        /// The delay added to every state the controller is sent [ms];
        /// unset: an outage.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        delay_ms: Option<f64>,
    },
}

/// An optional value the file spells as text (a link): parsed by its
/// `FromStr` once, at load, its refusal the error; written by `Display`.
mod as_text {
    use serde::{de::Error as _, Deserialize, Deserializer, Serializer};
    use std::fmt::Display;
    use std::str::FromStr;

    pub fn serialize<T: Display, S: Serializer>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => s.serialize_some(&v.to_string()),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, T, D>(d: D) -> Result<Option<T>, D::Error>
    where
        T: FromStr,
        T::Err: Display,
        D: Deserializer<'de>,
    {
        Option::<String>::deserialize(d)?
            .map(|text| text.parse().map_err(D::Error::custom))
            .transpose()
    }
}

/// An address the file may leave empty (`""`: none): parsed once, at
/// load, into a `SocketAddr`.
mod address_or_empty {
    use serde::{de::Error as _, Deserialize, Deserializer, Serializer};
    use std::net::SocketAddr;

    pub fn serialize<S: Serializer>(v: &Option<SocketAddr>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&v.map(|a| a.to_string()).unwrap_or_default())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<SocketAddr>, D::Error> {
        let text = String::deserialize(d)?;
        if text.is_empty() {
            return Ok(None);
        }
        text.parse().map(Some).map_err(|e| {
            D::Error::custom(format!(
                "expected HOST:PORT with a numeric host, or \"\" for none, got {text:?} ({e})"
            ))
        })
    }
}
