//! The configuration's keys, their order and their meanings: the one
//! table the commented default file is written from (the values come from
//! the schema's `Default`s, serialised). A test holds the table and the
//! schema to the same keys, so a key added to one and not the other fails.

/// A key of a section, with the comment lines printed before it.
pub struct Key {
    /// The key's name in its section.
    pub name: &'static str,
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

/// Every section and key, in order.
pub const SECTIONS: &[Section] = &[
    Section {
        name: "scenario",
        keys: &[
            Key {
                name: "rate_hz",
                doc: &["Control and integration rate: one control update and one RK4 step per cycle."],
                unset_example: None,
            },
            Key {
                name: "duration_s",
                doc: &["Run length; 20 s is two periods of the desired roll (D16)."],
                unset_example: None,
            },
            Key {
                name: "seed",
                doc: &["Seed of the measurement noise generator."],
                unset_example: None,
            },
            Key {
                name: "noise",
                doc: &["Noise preset: \"off\", \"default\" (the [noise] levels) or \"x10\"."],
                unset_example: None,
            },
            Key {
                name: "plant_substeps",
                doc: &["RK4 steps of the plant per control cycle, each 1 / (rate_hz * plant_substeps) s long."],
                unset_example: None,
            },
            Key {
                name: "formulation",
                doc: &["How the plant and the controller carry the pose: \"twistor\" (six numbers,", "no constraint), \"dual-quaternion\" or \"newton-euler\" (position and", "quaternion apart). The three give the same loop to rounding (MATH.md D16)."],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "noise",
        keys: &[
            Key {
                name: "position_m",
                doc: &["White Gaussian measurement noise, 1 sigma (D17; the paper gives none)."],
                unset_example: None,
            },
            Key {
                name: "attitude_rad",
                doc: &["A rotation vector composed on the body side."],
                unset_example: None,
            },
            Key {
                name: "velocity_mps",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "angular_velocity_radps",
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
                doc: &["The simulated octorotor (Table 3; J read as x1e-3, D19)."],
                unset_example: None,
            },
            Key {
                name: "inertia_kg_m2",
                doc: &["Diagonal of the inertia about the centre of mass, body axes."],
                unset_example: None,
            },
            Key {
                name: "gravity_mps2",
                doc: &["Gravity along -z of the inertial frame (z up, D16)."],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "initial",
        keys: &[
            Key {
                name: "position_m",
                doc: &["Position in the inertial frame."],
                unset_example: None,
            },
            Key {
                name: "attitude_mrp",
                doc: &["Attitude as modified Rodrigues parameters, |p| <= 1 (Table 3)."],
                unset_example: None,
            },
            Key {
                name: "velocity_mps",
                doc: &["Body-axes velocities."],
                unset_example: None,
            },
            Key {
                name: "angular_velocity_radps",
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
                doc: &["Desired pose (eqs. 49-50): r = [cx + R cos(w t), cy + R sin(w t), z0 + vz t],", "attitude rolling about x at roll_rate_radps (eq. 50: pi/5 rad/s)."],
                unset_example: None,
            },
            Key {
                name: "radius_m",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "circle_rate_radps",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "start_height_m",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "climb_rate_mps",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "roll_rate_radps",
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
                doc: &["External wrench on the vehicle, body axes, unknown to the controller.", "kind: \"none\", \"constant\" (force_n, torque_nm) or \"sinusoidal\"", "(force_n + amplitude_force_n * sin(2 pi frequency_hz t + phase_rad), same for torque)."],
                unset_example: None,
            },
            Key {
                name: "force_n",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "torque_nm",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "amplitude_force_n",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "amplitude_torque_nm",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "frequency_hz",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "phase_rad",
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
                doc: &["Control law: \"fdsm\", \"lsm\", \"fsm\" or \"pd\"."],
                unset_example: None,
            },
            Key {
                name: "force_limit_n",
                doc: &["Per-axis saturation of the applied wrench (Table 3)."],
                unset_example: None,
            },
            Key {
                name: "torque_limit_nm",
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
                doc: &["The controller's own model of the vehicle, for robustness studies.", "Unset keys take the [vehicle] values."],
                unset_example: Some("=vehicle.mass_kg"),
            },
            Key {
                name: "inertia_kg_m2",
                doc: &[],
                unset_example: Some("=vehicle.inertia_kg_m2"),
            },
            Key {
                name: "gravity_mps2",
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
                doc: &["Finite-time double-hyperbolic sliding mode (eqs. 28, 31, 33; D7-D11).", "s = V + surface_gain*k1*e; reach = -k2|s|^alpha tanh(a s) - k3|s|^alpha cosh(b s) sgn(s)."],
                unset_example: None,
            },
            Key {
                name: "k2",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "k3",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "a",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "b",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "alpha",
                doc: &["Exponent of |s|^alpha, in (0, 1); Table 3 gives none (D9)."],
                unset_example: None,
            },
            Key {
                name: "surface_gain",
                doc: &["4 makes k1 the convergence rate and matches Table 4; 1 is eq. 28 as printed (D8)."],
                unset_example: None,
            },
            Key {
                name: "cosh",
                doc: &["\"odd\" (times sgn(s), a true reaching term) or \"literal\" (as printed, D10)."],
                unset_example: None,
            },
            Key {
                name: "pow_mode",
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
                doc: &["Linear sliding mode with a boundary layer (eqs. 28-29, D12)."],
                unset_example: None,
            },
            Key {
                name: "k2",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "sigma",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "surface_gain",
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
                doc: &["Fuzzy sliding mode (eq. 48, Table 2, D13): LSM with k2 scaled by kappa in [0.5, 1.5]."],
                unset_example: None,
            },
            Key {
                name: "k2",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "sigma",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "surface_gain",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "error_scale",
                doc: &["Fuzzy inputs: e_i / error_scale and V_i / velocity_scale, clipped to [-1, 1]."],
                unset_example: None,
            },
            Key {
                name: "velocity_scale",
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
                doc: &["PD with model compensation, gains at acceleration level (D14)."],
                unset_example: None,
            },
            Key {
                name: "kd",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "surface_gain",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "pd_error",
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
                doc: &["Output-only rotor model (D15, D21): reported, never fed back."],
                unset_example: None,
            },
            Key {
                name: "thrust_coefficient",
                doc: &["k_f in T = k_f * Omega^2 per rotor."],
                unset_example: None,
            },
            Key {
                name: "moment_coefficient_m",
                doc: &["C_M: yaw moment per newton of rotor thrust (Table 3)."],
                unset_example: None,
            },
            Key {
                name: "max_speed_radps",
                doc: &[],
                unset_example: None,
            },
        ],
    },
    Section {
        name: "executive",
        keys: &[
            Key {
                name: "policy",
                doc: &["The real-time loop of `octohil run` (plant and controller as separate processes).", "A late, missing, non-finite or out-of-limit wrench triggers the policy:", "\"hold\" (last good wrench), \"safe\" (gravity compensation, or safe_wrench),", "\"wait\" (strict lockstep up to supervision_timeout_s, then hold)."],
                unset_example: None,
            },
            Key {
                name: "stop_after",
                doc: &["Stop after this many consecutive misses; 0 never stops."],
                unset_example: None,
            },
            Key {
                name: "respawn",
                doc: &["Restart a controller process that exits, and resume control."],
                unset_example: None,
            },
            Key {
                name: "deadline_fraction",
                doc: &["The controller's deadline, a fraction of the period after the actual release."],
                unset_example: None,
            },
            Key {
                name: "supervision_timeout_s",
                doc: &["Longest wait for a role before it counts as hung, and for a role to start."],
                unset_example: None,
            },
            Key {
                name: "startup_timeout_s",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "priority",
                doc: &["SCHED_FIFO priority of every cycle thread (0: normal scheduling)."],
                unset_example: None,
            },
            Key {
                name: "cpu",
                doc: &["CPU for the cycle threads; unset means the last CPU."],
                unset_example: Some("1"),
            },
            Key {
                name: "lock_memory",
                doc: &[],
                unset_example: None,
            },
            Key {
                name: "dma_latency",
                doc: &["Hold /dev/cpu_dma_latency at 0 while running (needs root)."],
                unset_example: None,
            },
            Key {
                name: "safe_wrench",
                doc: &["The safe wrench [fx, fy, fz, tx, ty, tz]; unset means gravity compensation."],
                unset_example: Some("[0.0, 0.0, 12.57642, 0.0, 0.0, 0.0]"),
            },
            Key {
                name: "controller_link",
                doc: &["The controller is a flight board on this link (as --controller-link):"],
                unset_example: Some("\"serial:/dev/ttyACM0@921600\""),
            },
            Key {
                name: "plant_link",
                doc: &["The plant is a flight board on this link (as --plant-link):"],
                unset_example: Some("\"serial:/dev/ttyACM1@921600\""),
            },
            Key {
                name: "link_precision",
                doc: &["Numbers on the board link: \"f64\" (bit-exact) or \"f32\" (half the bytes)."],
                unset_example: None,
            },
            Key {
                name: "link_pace",
                doc: &["Hold the board link to its nominal baud (for a pseudo-terminal)."],
                unset_example: None,
            },
        ],
    },
];
