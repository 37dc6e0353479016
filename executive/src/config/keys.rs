//! The configuration's keys, their order, their meanings and the rule each
//! value must keep: the one table the commented default file is written
//! from (the values come from the schema's `Default`s, serialised) and the
//! range checks are read from. A test holds the table and the schema to the
//! same keys, so a key added to one and not the other fails.

/// What a key's value must be, checked before anything is built from it
/// (every element, for an array). Rules that span keys, enums and integer
/// ranges are `validate`'s own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// Anything its type allows.
    Any,
    /// A finite number.
    Finite,
    /// A finite number > 0.
    Positive,
    /// A finite number >= 0.
    NonNegative,
    /// A number in (0, 1).
    Open01,
}

/// A key of a section, with the comment lines printed before it.
pub struct Key {
    /// The key's name in its section.
    pub name: &'static str,
    /// What its value must be.
    pub rule: Rule,
    /// Comment lines printed before the key.
    pub doc: &'static [&'static str],
    /// For a key that is unset by default: the example printed, commented
    /// out, in its place (a TOML value, or `=path` for another key's
    /// default value).
    pub unset_example: Option<&'static str>,
}

/// A section of the file, in the order printed.
pub struct Section {
    /// The dotted section name (`controller.fdsm`).
    pub name: &'static str,
    /// Its keys, in the order printed.
    pub keys: &'static [Key],
}

/// The lines at the top of the file.
pub const PREAMBLE: &[&str] = &[
    "octohil configuration: the paper's scenario (Table 3, eqs. 49-50).",
    "Every key is optional; a missing key keeps the value shown here.",
    "Unknown keys and out-of-range values are errors. Units are in the key names.",
    "The readings behind the defaults are in MATH.md (D-numbers below).",
];

/// The lines at the end of the file: the fault schedule, empty by
/// default, as a commented example (its keys are checked by `validate`).
pub const FAULTS_EXAMPLE: &[&str] = &[
    "A fault schedule, none by default (README \"Faults and wind\"); one table a fault:",
    "[[faults]]",
    "kind = \"rotor\"                  # or \"wind\", \"sensor\", \"link\"",
    "at_s = 5.0                      # when it starts",
    "until_s = 8.0                   # when it ends; unset: at the end of the run",
    "rotor = 1                       # rotor: the model rotor, 1-8",
    "efficiency = 0.0                # rotor: the share of its thrust it still makes, 0-1",
    "velocity_mps = [0.0, 5.0, 0.0]  # wind: the steady wind, inertial x, y, z",
    "turbulence = \"moderate\"        # wind: Dryden \"light\", \"moderate\" or \"severe\"; unset: none",
    "sensor = \"gyro\"                 # sensor: gyro, accel, mag, baro, gps (a board's) or pose",
    "mode = \"bias\"                   # sensor: bias, noise, freeze or loss",
    "value = 0.05                    # sensor: the bias, or the noise's sigma (rad/s, m/s^2, G, hPa)",
    "link = \"controller\"             # link: the link that carries nothing over the window,",
    "delay_ms = 5.0                  # link: or that carries each state this much late",
];

/// Every section and key, in order.
pub const SECTIONS: &[Section] = &[
    Section {
        name: "scenario",
        keys: &[
            Key {
                name: "rate_hz",
                rule: Rule::Positive,
                doc: &["Control and integration rate: one control update and one RK4 step per cycle."],
                unset_example: None,
            },
            Key {
                name: "duration_s",
                rule: Rule::Positive,
                doc: &["Run length; 20 s is two periods of the desired roll (D16)."],
                unset_example: None,
            },
            Key {
                name: "seed",
                rule: Rule::Any,
                doc: &["Seed of the measurement noise generator."],
                unset_example: None,
            },
            Key {
                name: "noise",
                rule: Rule::Any,
                doc: &["Noise preset: \"off\", \"default\" (the [noise] levels) or \"x10\"."],
                unset_example: None,
            },
            Key {
                name: "plant_substeps",
                rule: Rule::Any,
                doc: &["RK4 steps of the plant per control cycle, each 1 / (rate_hz * plant_substeps) s long."],
                unset_example: None,
            },
            Key {
                name: "formulation",
                rule: Rule::Any,
                doc: &["How the plant and the controller carry the pose: \"twistor\" (six numbers,", "no constraint), \"dual-quaternion\" or \"newton-euler\" (position and", "quaternion apart). The three give the same loop to rounding (MATH.md D16)."],
                unset_example: None,
            },
            Key {
                name: "kind",
                rule: Rule::Any,
                doc: &["What the run flies: \"paper\" (the desired pose of eqs. 49-50 from Table 3's start)", "or \"free\" (landed at the home point on a ground plane, no desired pose: a", "motor-level board, such as PX4 over MAVLink, decides everything)."],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "noise",
        keys: &[
            Key {
                name: "position_m",
                rule: Rule::NonNegative,
                doc: &["White Gaussian measurement noise, 1 sigma (D17; the paper gives none)."],
                unset_example: None,
            },
            Key {
                name: "attitude_rad",
                rule: Rule::NonNegative,
                doc: &["A rotation vector composed on the body side."],
                unset_example: None,
            },
            Key {
                name: "velocity_mps",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "angular_velocity_radps",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "vehicle",
        keys: &[
            Key {
                name: "mass_kg",
                rule: Rule::Positive,
                doc: &["The simulated octorotor (Table 3; J read as x1e-3, D19)."],
                unset_example: None,
            },
            Key {
                name: "inertia_kg_m2",
                rule: Rule::Positive,
                doc: &["Diagonal of the inertia about the centre of mass, body axes."],
                unset_example: None,
            },
            Key {
                name: "gravity_mps2",
                rule: Rule::NonNegative,
                doc: &["Gravity along -z of the inertial frame (z up, D16)."],
                unset_example: None,
            },
            Key {
                name: "ground_friction",
                rule: Rule::NonNegative,
                doc: &["Coulomb friction of the landing gear on the ground (free flight only)."],
                unset_example: None,
            },
            Key {
                name: "gear_stiffness_n_per_m",
                rule: Rule::Positive,
                doc: &["The landing gear (free flight only): a spring and a damper that push, never", "pull, critically damped for Table 3's mass; the vehicle stands at z = 0 with", "the gear carrying its weight (MATH.md D22)."],
                unset_example: None,
            },
            Key {
                name: "gear_damping_n_s_per_m",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "gear_travel_m",
                rule: Rule::Positive,
                doc: &["How far the gear compresses below its rest before it bottoms out."],
                unset_example: None,
            },
            Key {
                name: "drag_linear_n_per_mps",
                rule: Rule::NonNegative,
                doc: &["Drag on the velocity relative to the air, per body axis x, y, z, in runs with", "a wind fault: F = -(linear v + quadratic |v| v) (MATH.md D25, estimates)."],
                unset_example: None,
            },
            Key {
                name: "drag_quadratic_n_per_mps2",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "initial",
        keys: &[
            Key {
                name: "position_m",
                rule: Rule::Finite,
                doc: &["Position in the inertial frame."],
                unset_example: None,
            },
            Key {
                name: "attitude_mrp",
                rule: Rule::Finite,
                doc: &["Attitude as modified Rodrigues parameters, |p| <= 1 (Table 3)."],
                unset_example: None,
            },
            Key {
                name: "velocity_mps",
                rule: Rule::Finite,
                doc: &["Body-axes velocities."],
                unset_example: None,
            },
            Key {
                name: "angular_velocity_radps",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "trajectory",
        keys: &[
            Key {
                name: "center_m",
                rule: Rule::Finite,
                doc: &["Desired pose (eqs. 49-50): r = [cx + R cos(w t), cy + R sin(w t), z0 + vz t],", "attitude rolling about x at roll_rate_radps (eq. 50: pi/5 rad/s)."],
                unset_example: None,
            },
            Key {
                name: "radius_m",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "circle_rate_radps",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "start_height_m",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "climb_rate_mps",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "roll_rate_radps",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "disturbance",
        keys: &[
            Key {
                name: "kind",
                rule: Rule::Any,
                doc: &["External wrench on the vehicle, body axes, unknown to the controller.", "kind: \"none\", \"constant\" (force_n, torque_nm) or \"sinusoidal\"", "(force_n + amplitude_force_n * sin(2 pi frequency_hz t + phase_rad), same for torque)."],
                unset_example: None,
            },
            Key {
                name: "force_n",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "torque_nm",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "amplitude_force_n",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "amplitude_torque_nm",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "frequency_hz",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "phase_rad",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "controller",
        keys: &[
            Key {
                name: "law",
                rule: Rule::Any,
                doc: &["Control law: \"fdsm\", \"lsm\", \"fsm\" or \"pd\"."],
                unset_example: None,
            },
            Key {
                name: "force_limit_n",
                rule: Rule::Positive,
                doc: &["Per-axis saturation of the applied wrench (Table 3)."],
                unset_example: None,
            },
            Key {
                name: "torque_limit_nm",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "controller.model",
        keys: &[
            Key {
                name: "mass_kg",
                rule: Rule::Positive,
                doc: &["The controller's own model of the vehicle, for robustness studies.", "Unset keys take the [vehicle] values."],
                unset_example: Some("=vehicle.mass_kg"),
            },
            Key {
                name: "inertia_kg_m2",
                rule: Rule::Positive,
                doc: &[],
                unset_example: Some("=vehicle.inertia_kg_m2"),
            },
            Key {
                name: "gravity_mps2",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: Some("=vehicle.gravity_mps2"),
            },
        ],
    },
    Section {
        name: "controller.fdsm",
        keys: &[
            Key {
                name: "k1",
                rule: Rule::Positive,
                doc: &["Finite-time double-hyperbolic sliding mode (eqs. 28, 31, 33; D7-D11).", "s = V + surface_gain*k1*e; reach = -k2|s|^alpha tanh(a s) - k3|s|^alpha cosh(b s) sgn(s)."],
                unset_example: None,
            },
            Key {
                name: "k2",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "k3",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "a",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "b",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "alpha",
                rule: Rule::Open01,
                doc: &["Exponent of |s|^alpha, in (0, 1); Table 3 gives none (D9)."],
                unset_example: None,
            },
            Key {
                name: "surface_gain",
                rule: Rule::Positive,
                doc: &["4 makes k1 the convergence rate and matches Table 4; 1 is eq. 28 as printed (D8)."],
                unset_example: None,
            },
            Key {
                name: "cosh",
                rule: Rule::Any,
                doc: &["\"odd\" (times sgn(s), a true reaching term) or \"literal\" (as printed, D10)."],
                unset_example: None,
            },
            Key {
                name: "pow_mode",
                rule: Rule::Any,
                doc: &["\"elementwise\" (each of the six components) or \"norm\" (one norm per part, D11)."],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "controller.lsm",
        keys: &[
            Key {
                name: "k1",
                rule: Rule::Positive,
                doc: &["Linear sliding mode with a boundary layer (eqs. 28-29, D12)."],
                unset_example: None,
            },
            Key {
                name: "k2",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "sigma",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "surface_gain",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "controller.fsm",
        keys: &[
            Key {
                name: "k1",
                rule: Rule::Positive,
                doc: &["Fuzzy sliding mode (eq. 48, Table 2, D13): LSM with k2 scaled by kappa in [0.5, 1.5]."],
                unset_example: None,
            },
            Key {
                name: "k2",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "sigma",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "surface_gain",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "error_scale",
                rule: Rule::Positive,
                doc: &["Fuzzy inputs: e_i / error_scale and V_i / velocity_scale, clipped to [-1, 1]."],
                unset_example: None,
            },
            Key {
                name: "velocity_scale",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "controller.pd",
        keys: &[
            Key {
                name: "kp",
                rule: Rule::NonNegative,
                doc: &["PD with model compensation, gains at acceleration level (D14)."],
                unset_example: None,
            },
            Key {
                name: "kd",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "surface_gain",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "pd_error",
                rule: Rule::Any,
                doc: &["\"vector\" (surface_gain * e) or \"twistor\" (the twistor itself)."],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "rotors",
        keys: &[
            Key {
                name: "arm_length_m",
                rule: Rule::Positive,
                doc: &["Output-only rotor model (D15, D21): reported, never fed back."],
                unset_example: None,
            },
            Key {
                name: "thrust_coefficient",
                rule: Rule::Positive,
                doc: &["k_f in T = k_f * Omega^2 per rotor."],
                unset_example: None,
            },
            Key {
                name: "moment_coefficient_m",
                rule: Rule::Positive,
                doc: &["C_M: yaw moment per newton of rotor thrust (Table 3)."],
                unset_example: None,
            },
            Key {
                name: "max_speed_radps",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "motor_time_constant_s",
                rule: Rule::Positive,
                doc: &["Under a motor-level board: each motor's first-order time constant;", "unset, a rotor's speed follows its command u at once (Omega = u * max_speed_radps)."],
                unset_example: Some("0.02"),
            },
        ],
    },
    Section {
        name: "executive",
        keys: &[
            Key {
                name: "policy",
                rule: Rule::Any,
                doc: &["The real-time loop of `octohil run` (plant and controller as separate processes).", "A late, missing, non-finite or out-of-limit wrench triggers the policy:", "\"hold\" (last good wrench), \"safe\" (gravity compensation, or safe_wrench),", "\"wait\" (strict lockstep up to supervision_timeout_s, then hold)."],
                unset_example: None,
            },
            Key {
                name: "stop_after",
                rule: Rule::Any,
                doc: &["Stop after this many consecutive misses; 0 never stops."],
                unset_example: None,
            },
            Key {
                name: "respawn",
                rule: Rule::Any,
                doc: &["Restart a controller process that exits, and resume control."],
                unset_example: None,
            },
            Key {
                name: "deadline_fraction",
                rule: Rule::Positive,
                doc: &["The controller's deadline, a fraction of the period after the actual release."],
                unset_example: None,
            },
            Key {
                name: "supervision_timeout_s",
                rule: Rule::Positive,
                doc: &["Longest wait for a role before it counts as hung, and for a role to start."],
                unset_example: None,
            },
            Key {
                name: "startup_timeout_s",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "priority",
                rule: Rule::Any,
                doc: &["SCHED_FIFO priority of every cycle thread (0: normal scheduling)."],
                unset_example: None,
            },
            Key {
                name: "cpu",
                rule: Rule::Any,
                doc: &["CPU for the cycle threads; unset means the last CPU."],
                unset_example: Some("1"),
            },
            Key {
                name: "lock_memory",
                rule: Rule::Any,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "dma_latency",
                rule: Rule::Any,
                doc: &["Hold /dev/cpu_dma_latency at 0 while running (needs root)."],
                unset_example: None,
            },
            Key {
                name: "safe_wrench",
                rule: Rule::Finite,
                doc: &["The safe wrench [fx, fy, fz, tx, ty, tz]; unset means gravity compensation."],
                unset_example: Some("[0.0, 0.0, 12.57642, 0.0, 0.0, 0.0]"),
            },
            Key {
                name: "controller_link",
                rule: Rule::Any,
                doc: &["The controller is a flight board on this link (as --controller-link):"],
                unset_example: Some("\"serial:/dev/ttyACM0@921600\""),
            },
            Key {
                name: "plant_link",
                rule: Rule::Any,
                doc: &["The plant is a flight board on this link (as --plant-link):"],
                unset_example: Some("\"serial:/dev/ttyACM1@921600\""),
            },
            Key {
                name: "link_precision",
                rule: Rule::Any,
                doc: &["Numbers on the board link: \"f64\" (bit-exact) or \"f32\" (half the bytes)."],
                unset_example: None,
            },
            Key {
                name: "link_pace",
                rule: Rule::Any,
                doc: &["Hold the board link to its nominal baud (for a pseudo-terminal)."],
                unset_example: None,
            },
            Key {
                name: "spin_us",
                rule: Rule::Any,
                doc: &[
                    "Spin on the clock for the last spin_us before each release instead of",
                    "sleeping all the way: releases on time to the clock, for a CPU kept busy",
                    "that long each cycle at real-time priority (0: sleep; under half the period).",
                ],
                unset_example: None,
            },
            Key {
                name: "poll_us",
                rule: Rule::Any,
                doc: &[
                    "Polled hops: the plant and the controller poll for their input from poll_us",
                    "before each release until poll_us after it, the executive for the answers",
                    "until poll_us after it, then each blocks as with 0 (events only). Faster hops",
                    "for CPU time on both CPUs; needs two CPUs, real time, and no board link",
                    "(under a quarter of the period).",
                ],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "mavlink",
        keys: &[
            Key {
                name: "motor_map",
                rule: Rule::Any,
                doc: &["A PX4 board over MAVLink (--controller-link mavlink+serial:, +tcp:, +udp:).", "The model rotor (1-8, README's numbering) that PX4's output 1, 2, ..., 8 drives."],
                unset_example: None,
            },
            Key {
                name: "gps_hz",
                rule: Rule::NonNegative,
                doc: &["HIL_GPS rate (0: none)."],
                unset_example: None,
            },
            Key {
                name: "state_quaternion_hz",
                rule: Rule::NonNegative,
                doc: &["HIL_STATE_QUATERNION (ground truth) rate until the board asks for another", "with SET_MESSAGE_INTERVAL (PX4 SITL asks for 200 Hz); 0: none. Keep it 0 in", "HITL: PX4 on a board takes it as its real attitude."],
                unset_example: None,
            },
            Key {
                name: "ground_station",
                rule: Rule::Any,
                doc: &["UDP address the board's other messages are forwarded to (QGroundControl", "listens on 14550), and from which messages go back to the board; \"\": none."],
                unset_example: None,
            },
            Key {
                name: "max_command_age_cycles",
                rule: Rule::Any,
                doc: &["In real time: how many cycles old the newest motor command may be and still apply."],
                unset_example: None,
            },
            Key {
                name: "home_latitude_deg",
                rule: Rule::Finite,
                doc: &["Home point (the inertial origin): PX4's default simulation home."],
                unset_example: None,
            },
            Key {
                name: "home_longitude_deg",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "home_altitude_m",
                rule: Rule::Finite,
                doc: &["Above mean sea level."],
                unset_example: None,
            },
            Key {
                name: "mag_strength_gauss",
                rule: Rule::Positive,
                doc: &["Earth field at home (PX4's WMM table at the default home)."],
                unset_example: None,
            },
            Key {
                name: "mag_declination_deg",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "mag_inclination_deg",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "temperature_c",
                rule: Rule::Finite,
                doc: &["Air temperature; unset: ISA at the altitude."],
                unset_example: Some("15.0"),
            },
            Key {
                name: "accel_noise_mps2",
                rule: Rule::NonNegative,
                doc: &["IMU and barometer noise (1 sigma per sample) and bias: a quiet MEMS IMU's", "(MATH.md D23). PX4 refuses a sensor whose readings never change, so keep", "them above 0 for a PX4 board. The [noise] levels act on the pose of the", "paper's scenario, not on these sensors."],
                unset_example: None,
            },
            Key {
                name: "accel_bias_mps2",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "gyro_noise_radps",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "gyro_bias_radps",
                rule: Rule::Finite,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "mag_noise_gauss",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "baro_noise_hpa",
                rule: Rule::NonNegative,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "accel_range_mps2",
                rule: Rule::Positive,
                doc: &["IMU full scale, each axis: a reading beyond it saturates (PX4's +-16 g and", "+-2000 deg/s)."],
                unset_example: None,
            },
            Key {
                name: "gyro_range_radps",
                rule: Rule::Positive,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "connect_timeout_s",
                rule: Rule::Positive,
                doc: &["Longest wait for a board on TCP (PX4 SITL) to connect when the run starts;", "start PX4 within it. A board on a serial port or UDP is not waited for: until", "its first command every motor stays at 0 and no cycle is a miss."],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "ardupilot",
        keys: &[
            Key {
                name: "motor_map",
                rule: Rule::Any,
                doc: &["ArduPilot SITL through its JSON backend (--controller-link ardupilot+udp:...);", "its IMU noise and range are [mavlink]'s. The model rotor (1-8) that", "ArduPilot's motor 1, 2, ..., 8 drives: OCTAQUAD X, motors 1-4 on top."],
                unset_example: None,
            },
            Key {
                name: "pwm_min_us",
                rule: Rule::Any,
                doc: &["PWM of a motor at rest and at full command (MOT_PWM_MIN, MOT_PWM_MAX)."],
                unset_example: None,
            },
            Key {
                name: "pwm_max_us",
                rule: Rule::Any,
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "connect_timeout_s",
                rule: Rule::Positive,
                doc: &["Longest wait for ArduPilot's first servo packet when the run starts."],
                unset_example: None,
            },
            Key {
                name: "resend_after_s",
                rule: Rule::Positive,
                doc: &["In lockstep: after this long with no servo packet, the last state goes to", "ArduPilot again (a datagram lost either way costs this, not ArduPilot's 1 s)."],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "logs",
        keys: &[
            Key {
                name: "measured",
                rule: Rule::Any,
                doc: &["Keep each cycle's measured state (what the controller saw) in the log even", "when replay can draw it again from the seed; a plant board's is always kept."],
                unset_example: None,
            },
            Key {
                name: "live",
                rule: Rule::Any,
                doc: &["Serve every run live to Foxglove on this address, as run --live ADDR:PORT", "(no authentication: keep it on loopback unless the network is yours)."],
                unset_example: Some("\"127.0.0.1:8765\""),
            },
            Key {
                name: "live_hz",
                rule: Rule::Positive,
                doc: &["Thin the live stream's per-cycle messages to this rate (the log keeps every", "cycle); unset: every cycle."],
                unset_example: Some("50.0"),
            },
        ],
    },
];
