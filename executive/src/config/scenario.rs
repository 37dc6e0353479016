//! A [`Scenario`]: everything a run needs, in the pure cores' types,
//! built from a checked configuration (`Config::scenario`).

use controller::{Controller, HelixTrajectory};
use plant::ground::Ground;
use plant::rotors::RotorModel;
use plant::sensors::SensorParams;
use plant::{Formulation, NoiseLevels, PlantParams, PlantState};

use super::schema::{LawName, NoisePreset, ScenarioKind};

/// How a PX4 board over MAVLink is fed and read (`[mavlink]`).
#[derive(Clone, Debug, PartialEq)]
pub struct MavlinkSettings {
    /// The model rotor (0-based) that PX4's output i drives.
    pub motor_map: [usize; 8],
    /// HIL_GPS rate [Hz]; 0: none.
    pub gps_hz: f64,
    /// HIL_STATE_QUATERNION rate [Hz] until the board asks; 0: none.
    pub state_quaternion_hz: f64,
    /// Where the board's other messages are forwarded; `None`: nowhere.
    pub ground_station: Option<std::net::SocketAddr>,
    /// In real time, the oldest command that still applies [cycles].
    pub max_command_age_cycles: u64,
    /// What the synthesized sensors need.
    pub sensors: SensorParams,
}

/// How ArduPilot SITL is fed and read (`[ardupilot]`); its IMU is
/// [`MavlinkSettings::sensors`]'.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArdupilotSettings {
    /// The model rotor (0-based) that ArduPilot's motor i drives.
    pub motor_map: [usize; 8],
    /// PWM at rest [µs].
    pub pwm_min_us: u16,
    /// PWM at full command [µs].
    pub pwm_max_us: u16,
    /// Longest wait for the first servo packet [s].
    pub connect_timeout_s: f64,
    /// In lockstep, the silence after which the last state is sent again [s].
    pub resend_after_s: f64,
}

/// What a scheduled fault does while it acts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultEffect {
    /// Model rotor `rotor` (0-based) makes `efficiency` of its thrust.
    Rotor {
        /// 0-based.
        rotor: usize,
        /// In [0, 1].
        efficiency: f64,
    },
    /// The air moves at `velocity` (inertial) with `turbulence` about it.
    Wind {
        /// Steady wind [m/s].
        velocity: plant::nalgebra::Vector3<f64>,
        /// Dryden severity; `None`: steady only.
        turbulence: Option<plant::dryden::Severity>,
    },
    /// A board's sensor reads wrong.
    Sensor {
        /// Which.
        sensor: super::schema::SensorName,
        /// How.
        mode: super::schema::SensorMode,
        /// Bias or sigma (0 for freeze and loss).
        value: f64,
    },
    /// The controller's link carries nothing: no state reaches it, no
    /// answer comes back.
    ControllerLinkOutage,
    /// Every state reaches the controller this long after the plant sent
    /// it [ns].
    ControllerLinkDelay {
        /// The added delay [ns].
        delay_ns: u64,
    },
}

/// One fault of the schedule, checked, with the cycles it covers: it acts
/// over the cycles `[started_cycle, ended_cycle)`, those whose interval
/// starts at or after `at_s` and before `until_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// When it starts [s].
    pub at_s: f64,
    /// When it ends [s]; `None`: at the end of the run.
    pub until_s: Option<f64>,
    /// The first cycle it acts on.
    pub started_cycle: u64,
    /// The first cycle it no longer acts on; `None`: never.
    pub ended_cycle: Option<u64>,
    /// What it does.
    pub effect: FaultEffect,
}

impl Fault {
    /// True over the cycles it covers.
    #[must_use]
    pub fn acts_at(&self, cycle: u64) -> bool {
        cycle >= self.started_cycle && self.ended_cycle.is_none_or(|e| cycle < e)
    }

    /// Its kind's name.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self.effect {
            FaultEffect::Rotor { .. } => "rotor",
            FaultEffect::Wind { .. } => "wind",
            FaultEffect::Sensor { .. } => "sensor",
            FaultEffect::ControllerLinkOutage | FaultEffect::ControllerLinkDelay { .. } => "link",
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
    /// The paper's scenario or free flight.
    pub kind: ScenarioKind,
    /// The ground plane (free flight); `None`: the vehicle flies in free
    /// space, as in the paper.
    pub ground: Option<Ground>,
    /// Each motor's time constant under a motor-level board [s].
    pub motor_time_constant_s: Option<f64>,
    /// A PX4 board over MAVLink.
    pub mavlink: MavlinkSettings,
    /// ArduPilot SITL's JSON backend.
    pub ardupilot: ArdupilotSettings,
    /// The fault schedule, in the order of the file.
    pub faults: Vec<Fault>,
    /// The airframe's drag on the air-relative velocity (acts in runs
    /// with a wind fault).
    pub drag: plant::environment::Drag,
}

impl Scenario {
    /// The step length [s].
    #[must_use]
    pub fn step_s(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// The period T to the nanosecond, as the executive schedules it [ns].
    #[must_use]
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.rate_hz).round() as u64
    }

    /// The nominal duration, cycles / rate [s].
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.cycles as f64 / self.rate_hz
    }
}
