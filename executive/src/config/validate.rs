//! Validation: every value of a [`Config`] checked, with an error that
//! names the file, the dotted key and the reason, and the checked values
//! turned into the pure cores' types (a [`Scenario`]). First every key's
//! own rule, read from the keys table (`keys.rs`) in the order of the file;
//! then what spans keys or is not a range (the run's length, a rigid body,
//! |p| <= 1, a link's grammar), one function per section.

use std::path::Path;

use controller::{ControlModel, Controller, Fdsm, Fsm, HelixTrajectory, Law, Limits, Lsm, Pd};
use plant::disturbance::Disturbance;
use plant::nalgebra::Vector3;
use plant::rotors::{RotorModel, RotorParams};
use plant::{DualVector, MassProperties, NoiseLevels, PlantParams, PlantState};

use super::error::ConfigError;
use super::keys::Rule;
use super::scenario::{ArdupilotSettings, Fault, FaultEffect, MavlinkSettings, Scenario};
use super::schema::{
    Config, DisturbanceKind, FaultEntry, FaultWhat, LawName, LinkName, ScenarioKind, SensorMode,
    SensorName, SECTIONS,
};
use plant::ground::Ground;
use plant::sensors::{EarthField, Home, ImuRange, SensorNoise, SensorParams};

/// Free flight's start: on the ground at the home point, level, at rest,
/// nose north (a quarter turn about up from the model's east-pointing x:
/// PX4 reads yaw 0).
fn landed_at_home() -> PlantState {
    let quarter_turn = (core::f64::consts::FRAC_PI_2 / 4.0).tan();
    PlantState::at_rest(&Vector3::new(0.0, 0.0, quarter_turn), &Vector3::zeros())
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// Collects range errors against one file name.
struct Checker<'a> {
    file: &'a str,
    /// False while a file is read: what the command line may still change
    /// (the links a `sensor` fault needs) is checked when the run's
    /// scenario is built.
    whole: bool,
}

impl Checker<'_> {
    fn fail(&self, key: &str, reason: String) -> ConfigError {
        ConfigError::Invalid {
            file: self.file.to_string(),
            key: key.to_string(),
            reason,
        }
    }

    /// `value` (a number, or an array of them) against `rule`.
    fn rule(&self, key: &str, rule: Rule, value: &toml::Value) -> Result<(), ConfigError> {
        let number = |v: &toml::Value| match v {
            toml::Value::Float(x) => Some(*x),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        };
        match value {
            toml::Value::Array(items) => {
                for (i, x) in items.iter().filter_map(number).enumerate() {
                    if let Some(why) = refusal(rule, x) {
                        return Err(self.fail(key, format!("element {i} {why}, got {x}")));
                    }
                }
            }
            v => {
                if let Some((why, x)) = number(v).and_then(|x| Some((refusal(rule, x)?, x))) {
                    return Err(self.fail(key, format!("{why}, got {x}")));
                }
            }
        }
        Ok(())
    }
}

/// Which sensors the run's controller is sent, for `sensor` faults.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BoardSensors {
    /// None: the paper's controller gets the measured pose.
    None,
    /// A PX4 board over MAVLink: every one.
    Mavlink,
    /// ArduPilot's JSON backend: its IMU (it makes the rest itself).
    Ardupilot,
    /// Not known yet: the file is being read, the command line may name
    /// the board.
    NotYetKnown,
}

/// One `[[faults]]` entry (`key`, `faults[i]`), checked, in cycles at
/// `rate_hz`, for a run whose controller is sent `sensors`. Which keys a
/// kind takes, serde has checked.
fn fault(
    c: &Checker<'_>,
    key: &str,
    f: &FaultEntry,
    rate_hz: f64,
    sensors: BoardSensors,
) -> Result<Fault, ConfigError> {
    let fail = |name: &str, why: String| c.fail(&format!("{key}.{name}"), why);
    if !(f.at_s.is_finite() && f.at_s >= 0.0) {
        return Err(fail(
            "at_s",
            format!("must be a finite number >= 0, got {}", f.at_s),
        ));
    }
    if let Some(u) = f.until_s {
        if !(u.is_finite() && u > f.at_s) {
            return Err(fail(
                "until_s",
                format!("must be after at_s ({}), got {u}", f.at_s),
            ));
        }
    }
    let effect = match f.what {
        FaultWhat::Rotor { rotor, efficiency } => {
            if !(1..=8).contains(&rotor) {
                return Err(fail(
                    "rotor",
                    format!("must be a model rotor 1-8, got {rotor}"),
                ));
            }
            if !(0.0..=1.0).contains(&efficiency) {
                return Err(fail(
                    "efficiency",
                    format!("must be in [0, 1], got {efficiency}"),
                ));
            }
            FaultEffect::Rotor {
                rotor: usize::from(rotor - 1),
                efficiency,
            }
        }
        FaultWhat::Wind {
            velocity_mps: v,
            turbulence,
        } => {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(fail("velocity_mps", format!("must be finite, got {v:?}")));
            }
            FaultEffect::Wind {
                velocity: v3(v),
                turbulence: turbulence.map(Into::into),
            }
        }
        FaultWhat::Sensor {
            sensor,
            mode,
            value,
        } => sensor_fault(&fail, sensor, mode, value, sensors)?,
        FaultWhat::Link {
            link: LinkName::Controller,
            delay_ms: None,
        } => FaultEffect::ControllerLinkOutage,
        FaultWhat::Link {
            link: LinkName::Controller,
            delay_ms: Some(d),
        } => {
            if !(d.is_finite() && d > 0.0 && d <= 60_000.0) {
                return Err(fail(
                    "delay_ms",
                    format!("must be a delay in (0, 60000] ms, got {d}"),
                ));
            }
            FaultEffect::ControllerLinkDelay {
                delay_ns: (d * 1e6).round() as u64,
            }
        }
        FaultWhat::Link {
            link: LinkName::Plant,
            ..
        } => {
            return Err(fail(
                "link",
                "plant: the run cannot go on without the plant's state; cut the controller's"
                    .into(),
            ))
        }
    };
    // The first cycle whose interval starts at or after the time; the
    // tolerance keeps 2.0 s at 1 kHz on cycle 2000.
    let cycle_at = |t: f64| (t * rate_hz - 1e-9).ceil().max(0.0) as u64;
    Ok(Fault {
        at_s: f.at_s,
        until_s: f.until_s,
        started_cycle: cycle_at(f.at_s),
        ended_cycle: f.until_s.map(cycle_at),
        effect,
    })
}

type Fail<'a> = dyn Fn(&str, String) -> ConfigError + 'a;

/// A `sensor` fault, for a run whose controller is sent `sensors`.
fn sensor_fault(
    fail: &Fail<'_>,
    sensor: SensorName,
    mode: SensorMode,
    value: Option<f64>,
    sensors: BoardSensors,
) -> Result<FaultEffect, ConfigError> {
    let name = sensor.as_str();
    match sensors {
        BoardSensors::None | BoardSensors::Mavlink | BoardSensors::Ardupilot
            if (sensor == SensorName::Pose) != (sensors == BoardSensors::None) =>
        {
            return Err(fail(
                "sensor",
                format!("{name}: the run's controller is not sent it (the paper's controller and an octolink board are sent the pose; a PX4 board over MAVLink its sensors; ArduPilot its IMU)"),
            ))
        }
        BoardSensors::Ardupilot if !matches!(sensor, SensorName::Gyro | SensorName::Accel) => {
            return Err(fail(
                "sensor",
                format!("{name}: ArduPilot's JSON backend is sent only the IMU's gyro and accel"),
            ))
        }
        BoardSensors::Ardupilot if mode == SensorMode::Loss => {
            return Err(fail(
                "mode",
                "loss: ArduPilot's JSON backend needs the IMU in every reply".into(),
            ))
        }
        _ => {}
    }
    if sensor == SensorName::Gps && matches!(mode, SensorMode::Bias | SensorMode::Noise) {
        return Err(fail(
            "mode",
            format!("{}: gps takes freeze or loss", mode.as_str()),
        ));
    }
    if sensor == SensorName::Pose && mode == SensorMode::Loss {
        return Err(fail(
            "mode",
            "loss: the controller is sent a pose every cycle; freeze holds the last".into(),
        ));
    }
    let value = match mode {
        SensorMode::Bias | SensorMode::Noise => {
            let v = value.ok_or_else(|| {
                fail(
                    "value",
                    format!("is needed for mode = \"{}\"", mode.as_str()),
                )
            })?;
            if !v.is_finite() || (mode == SensorMode::Noise && v < 0.0) {
                return Err(fail(
                    "value",
                    format!("must be finite (a sigma >= 0), got {v}"),
                ));
            }
            v
        }
        SensorMode::Freeze | SensorMode::Loss => {
            if value.is_some() {
                return Err(fail(
                    "value",
                    format!("is not taken by mode = \"{}\"", mode.as_str()),
                ));
            }
            0.0
        }
    };
    Ok(FaultEffect::Sensor {
        sensor,
        mode,
        value,
    })
}

/// A motor map (`key`): each model rotor 1-8 named once; 0-based.
fn motor_map(c: &Checker<'_>, key: &str, map: &[u8; 8]) -> Result<[usize; 8], ConfigError> {
    let mut seen = [false; 8];
    let mut out = [0usize; 8];
    for (i, &rotor) in map.iter().enumerate() {
        let j = usize::from(rotor).wrapping_sub(1);
        if j >= 8 || seen[j] {
            return Err(c.fail(
                key,
                format!("must name each rotor 1 to 8 once, got {map:?}"),
            ));
        }
        seen[j] = true;
        out[i] = j;
    }
    Ok(out)
}

/// Why `x` breaks `rule`, if it does.
fn refusal(rule: Rule, x: f64) -> Option<String> {
    rule.refuses(x)
        .then(|| format!("must be {}", rule.asks().unwrap_or_default()))
}

/// Largest run accepted, in cycles: one hour at 100 kHz.
const MAX_CYCLES: f64 = 3.6e8;

impl Config {
    /// Reads and parses a TOML file; errors name the file and the key.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|error| ConfigError::Read {
            file: path.to_path_buf(),
            error,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses TOML text, naming `file` in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, ConfigError> {
        let parse = |key: Option<String>, e: toml::de::Error| ConfigError::Parse {
            file: file.to_string(),
            message: match key {
                Some(key) => format!("key `{key}`: {}", e.to_string().trim_end()),
                None => e.to_string().trim_end().to_string(),
            },
        };
        let document = toml::Deserializer::parse(text).map_err(|e| parse(None, e))?;
        // The path names the dotted key of a value of the wrong type or
        // refused by its own parser (a link), as a range error names it.
        let config: Self = serde_path_to_error::deserialize(document).map_err(|e| {
            let key = e.path().to_string();
            parse((key != ".").then_some(key), e.into_inner())
        })?;
        config.build(&Checker { file, whole: false })?;
        Ok(config)
    }

    /// Checks every value and builds the run's [`Scenario`].
    pub fn scenario(&self, file: &str) -> Result<Scenario, ConfigError> {
        self.build(&Checker { file, whole: true })
    }

    /// [`Self::scenario`] for a board emulator or stand-in: the board's
    /// side of a run, to which the host's `sensor` faults do not apply, so
    /// they are not held to a board link this configuration may not name.
    pub fn board_scenario(&self, file: &str) -> Result<Scenario, ConfigError> {
        self.build(&Checker { file, whole: false })
    }

    fn build(&self, c: &Checker<'_>) -> Result<Scenario, ConfigError> {
        self.rules(c)?;
        let (rate_hz, cycles) = self.timing(c)?;
        let noise = self.noise_levels();
        let (body, gravity) = self.vehicle(c)?;
        let disturbance = self.disturbance();
        let initial = self.initial(c)?;
        let trajectory = HelixTrajectory::from(&self.trajectory);
        let (limits, model) = self.control_model(c)?;
        let law = self.law();
        let rotors = self.rotors(c)?;
        self.executive(c)?;
        let mavlink = self.mavlink(c)?;
        let ardupilot = self.ardupilot(c)?;
        let faults = self.faults(c, rate_hz)?;
        let s = &self.scenario;
        let free = s.kind == ScenarioKind::Free;
        Ok(Scenario {
            rate_hz,
            cycles,
            seed: s.seed,
            plant_substeps: s.plant_substeps,
            formulation: s.formulation.into(),
            noise_preset: s.noise,
            noise,
            plant: PlantParams {
                body,
                gravity,
                disturbance,
            },
            initial: if free { landed_at_home() } else { initial },
            trajectory,
            controller: Controller { law, model, limits },
            law: self.controller.law,
            rotors,
            kind: s.kind,
            ground: free.then_some(Ground {
                friction: self.vehicle.ground_friction,
                stiffness_n_per_m: self.vehicle.gear_stiffness_n_per_m,
                damping_n_s_per_m: self.vehicle.gear_damping_n_s_per_m,
                travel_m: self.vehicle.gear_travel_m,
                mass_kg: body.mass,
                gravity,
            }),
            motor_time_constant_s: self.rotors.motor_time_constant_s,
            mavlink,
            ardupilot,
            faults,
            drag: plant::environment::Drag {
                linear_n_per_mps: self.vehicle.drag_linear_n_per_mps,
                quadratic_n_per_mps2: self.vehicle.drag_quadratic_n_per_mps2,
            },
        })
    }

    /// The live view's address, when the run is served live (`[logs] live`
    /// or `--live`).
    #[must_use]
    pub fn live_address(&self) -> Option<std::net::SocketAddr> {
        self.logs.live
    }

    /// `[[faults]]`: each entry's window and its kind's keys.
    fn faults(&self, c: &Checker<'_>, rate_hz: f64) -> Result<Vec<Fault>, ConfigError> {
        let sensors = if !c.whole {
            BoardSensors::NotYetKnown
        } else if self.executive.mavlink_controller() {
            BoardSensors::Mavlink
        } else if self.executive.ardupilot_controller() {
            BoardSensors::Ardupilot
        } else {
            BoardSensors::None
        };
        self.faults
            .iter()
            .enumerate()
            .map(|(i, f)| fault(c, &format!("faults[{i}]"), f, rate_hz, sensors))
            .collect()
    }

    /// `[ardupilot]`.
    fn ardupilot(&self, c: &Checker<'_>) -> Result<ArdupilotSettings, ConfigError> {
        let a = &self.ardupilot;
        let motor_map = motor_map(c, "ardupilot.motor_map", &a.motor_map)?;
        if a.pwm_min_us >= a.pwm_max_us {
            return Err(c.fail(
                "ardupilot.pwm_max_us",
                format!(
                    "must be above pwm_min_us ({}), got {}",
                    a.pwm_min_us, a.pwm_max_us
                ),
            ));
        }
        Ok(ArdupilotSettings {
            motor_map,
            pwm_min_us: a.pwm_min_us,
            pwm_max_us: a.pwm_max_us,
            connect_timeout_s: a.connect_timeout_s,
            resend_after_s: a.resend_after_s,
        })
    }

    /// `[mavlink]`.
    fn mavlink(&self, c: &Checker<'_>) -> Result<MavlinkSettings, ConfigError> {
        let m = &self.mavlink;
        let motor_map = motor_map(c, "mavlink.motor_map", &m.motor_map)?;
        Ok(MavlinkSettings {
            motor_map,
            gps_hz: m.gps_hz,
            state_quaternion_hz: m.state_quaternion_hz,
            ground_station: m.ground_station,
            max_command_age_cycles: m.max_command_age_cycles,
            sensors: SensorParams {
                home: Home {
                    latitude_deg: m.home_latitude_deg,
                    longitude_deg: m.home_longitude_deg,
                    altitude_m: m.home_altitude_m,
                },
                field: EarthField {
                    strength_gauss: m.mag_strength_gauss,
                    declination_deg: m.mag_declination_deg,
                    inclination_deg: m.mag_inclination_deg,
                },
                temperature_c: m.temperature_c,
                noise: SensorNoise {
                    accel_mps2: m.accel_noise_mps2,
                    accel_bias_mps2: m.accel_bias_mps2,
                    gyro_radps: m.gyro_noise_radps,
                    gyro_bias_radps: m.gyro_bias_radps,
                    mag_gauss: m.mag_noise_gauss,
                    baro_hpa: m.baro_noise_hpa,
                },
                range: ImuRange {
                    accel_mps2: m.accel_range_mps2,
                    gyro_radps: m.gyro_range_radps,
                },
            },
        })
    }

    /// Every key's rule (`keys.rs`), in the order of the file, on the values
    /// as parsed; an unset optional key has nothing to check.
    fn rules(&self, c: &Checker<'_>) -> Result<(), ConfigError> {
        let values = toml::Value::try_from(self)
            .map_err(|e| c.fail("<configuration>", format!("cannot be read back: {e}")))?;
        for section in SECTIONS {
            let table = section
                .name
                .split('.')
                .try_fold(&values, |v, part| v.get(part));
            for key in section.keys {
                if let Some(value) = table.and_then(|t| t.get(key.name)) {
                    c.rule(&format!("{}.{}", section.name, key.name), key.rule, value)?;
                }
            }
        }
        Ok(())
    }

    /// `[scenario]`: the rate and the number of cycles.
    fn timing(&self, c: &Checker<'_>) -> Result<(f64, u64), ConfigError> {
        let s = &self.scenario;
        let rate_hz = s.rate_hz;
        let duration = s.duration_s;
        let cycles_f = (duration * rate_hz).round();
        if !(1.0..=MAX_CYCLES).contains(&cycles_f) {
            return Err(c.fail(
                "scenario.duration_s",
                format!("gives {cycles_f} cycles at {rate_hz} Hz; must be 1 to {MAX_CYCLES}"),
            ));
        }
        Ok((rate_hz, cycles_f as u64))
    }

    /// `[noise]`, scaled by the preset.
    fn noise_levels(&self) -> NoiseLevels {
        NoiseLevels::from(&self.noise).scaled(self.scenario.noise.scale())
    }

    /// `[vehicle]`: the rigid body and gravity.
    fn vehicle(&self, c: &Checker<'_>) -> Result<(MassProperties, f64), ConfigError> {
        let v = &self.vehicle;
        let gravity = v.gravity_mps2;
        let body =
            MassProperties::try_diagonal(v.mass_kg, v3(v.inertia_kg_m2)).ok_or_else(|| {
                c.fail(
                    "vehicle",
                    "mass and inertia do not form a rigid body".into(),
                )
            })?;

        Ok((body, gravity))
    }

    /// `[disturbance]`.
    fn disturbance(&self) -> Disturbance {
        let d = &self.disturbance;
        let offset = DualVector::new(v3(d.force_n), v3(d.torque_nm));
        match d.kind {
            DisturbanceKind::None => Disturbance::None,
            DisturbanceKind::Constant => Disturbance::Constant(offset),
            DisturbanceKind::Sinusoidal => Disturbance::Sinusoidal {
                offset,
                amplitude: DualVector::new(v3(d.amplitude_force_n), v3(d.amplitude_torque_nm)),
                frequency_hz: d.frequency_hz,
                phase_rad: d.phase_rad,
            },
        }
    }

    /// `[initial]`: the state at t = 0.
    fn initial(&self, c: &Checker<'_>) -> Result<PlantState, ConfigError> {
        let i = &self.initial;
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

        Ok(initial)
    }

    /// `[controller]` and `[controller.model]`: the limits and the
    /// controller's own model of the vehicle.
    fn control_model(&self, c: &Checker<'_>) -> Result<(Limits, ControlModel), ConfigError> {
        let v = &self.vehicle;
        let ctl = &self.controller;
        let limits = Limits {
            force_n: ctl.force_limit_n,
            torque_nm: ctl.torque_limit_nm,
        };
        let m = &ctl.model;
        let model_mass = m.mass_kg.unwrap_or(v.mass_kg);
        let model_inertia = m.inertia_kg_m2.unwrap_or(v.inertia_kg_m2);
        let model = ControlModel {
            body: MassProperties::try_diagonal(model_mass, v3(model_inertia)).ok_or_else(|| {
                c.fail(
                    "controller.model",
                    "mass and inertia do not form a rigid body".into(),
                )
            })?,
            gravity: m.gravity_mps2.unwrap_or(v.gravity_mps2),
        };
        Ok((limits, model))
    }

    /// The laws' sections and the law in use.
    fn law(&self) -> Law {
        let ctl = &self.controller;
        // Every law's section is checked, not only the one in use, so a typo
        // in a gain never waits for the day that law is selected.
        let fdsm = Fdsm::from(&ctl.fdsm);
        let lsm_gains = Lsm::from(&ctl.lsm);
        let f = &ctl.fsm;
        let fsm = Fsm {
            lsm: Lsm {
                k1: f.k1,
                k2: f.k2,
                sigma: f.sigma,
                surface_gain: f.surface_gain,
            },
            error_scale: f.error_scale,
            velocity_scale: f.velocity_scale,
        };
        let p = &ctl.pd;
        let pd = Pd {
            kp: p.kp,
            kd: p.kd,
            surface_gain: p.surface_gain,
            error: p.pd_error.into(),
        };
        match ctl.law {
            LawName::Fdsm => Law::Fdsm(fdsm),
            LawName::Lsm => Law::Lsm(lsm_gains),
            LawName::Fsm => Law::Fsm(fsm),
            LawName::Pd => Law::Pd(pd),
        }
    }

    /// `[rotors]`.
    fn rotors(&self, c: &Checker<'_>) -> Result<RotorModel, ConfigError> {
        let r = &self.rotors;
        let rotor_params = RotorParams {
            arm_length_m: r.arm_length_m,
            thrust_coefficient: r.thrust_coefficient,
            moment_coefficient_m: r.moment_coefficient_m,
            max_speed_radps: r.max_speed_radps,
        };
        RotorModel::try_new(rotor_params)
            .ok_or_else(|| c.fail("rotors", "the allocation matrix is singular".into()))
    }

    /// `[executive]`.
    fn executive(&self, c: &Checker<'_>) -> Result<(), ConfigError> {
        let e = &self.executive;
        let period_us = 1e6 / self.scenario.rate_hz;
        if e.spin_us as f64 >= period_us / 2.0 {
            return Err(c.fail(
                "executive.spin_us",
                format!(
                    "must be under half the period ({:.0} us), got {}",
                    period_us / 2.0,
                    e.spin_us
                ),
            ));
        }
        if e.poll_us as f64 >= period_us / 4.0 {
            return Err(c.fail(
                "executive.poll_us",
                format!(
                    "must be under a quarter of the period ({:.0} us), got {}",
                    period_us / 4.0,
                    e.poll_us
                ),
            ));
        }
        if e.poll_us > 0 && (e.controller_link.is_some() || e.plant_link.is_some()) {
            return Err(c.fail(
                "executive.poll_us",
                "polled hops are between the simulated roles; a board link blocks on its own \
                 (set poll_us = 0 with a controller_link or plant_link)"
                    .to_string(),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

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
    fn an_address_is_parsed_at_load_and_empty_means_none() {
        let none = Config::parse("[mavlink]\nground_station = \"\"\n", "c").expect("empty");
        assert_eq!(none.mavlink.ground_station, None);
        let err = Config::parse("[mavlink]\nground_station = \"gcs:14550\"\n", "c")
            .expect_err("a host name");
        let msg = err.to_string();
        assert!(
            msg.contains("`mavlink.ground_station`") && msg.contains("numeric host"),
            "{msg}"
        );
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

    /// The default (or, for a key unset by default, its example) of every
    /// key, as TOML.
    fn shapes() -> Vec<(String, String, super::Rule, toml::Value)> {
        let defaults = toml::Value::try_from(Config::default()).expect("serialisable");
        let mut out = Vec::new();
        for section in super::SECTIONS {
            let table = section.name.split('.').try_fold(&defaults, |v, p| v.get(p));
            for key in section.keys {
                let value = match (table.and_then(|t| t.get(key.name)), key.unset_example) {
                    (Some(v), _) => v.clone(),
                    (None, Some(example)) => match example.strip_prefix('=') {
                        Some(path) => path
                            .split('.')
                            .try_fold(&defaults, |v, p| v.get(p))
                            .expect("the example's key")
                            .clone(),
                        None => toml::from_str::<toml::Table>(&format!("v = {example}"))
                            .expect("a TOML value")["v"]
                            .clone(),
                    },
                    (None, None) => panic!("{}.{} has no value", section.name, key.name),
                };
                out.push((
                    section.name.to_string(),
                    key.name.to_string(),
                    key.rule,
                    value,
                ));
            }
        }
        out
    }

    #[test]
    fn every_number_key_has_a_rule_in_the_table() {
        // Integers carry their own ranges in code (or need none); every
        // float must say what it may be.
        for (section, key, rule, value) in shapes() {
            let floats = match &value {
                toml::Value::Float(_) => true,
                toml::Value::Array(a) => a.iter().all(toml::Value::is_float),
                _ => false,
            };
            if floats {
                assert_ne!(rule, super::Rule::Any, "{section}.{key} has no rule");
            }
        }
    }

    #[test]
    fn each_rule_refuses_its_bad_values_and_names_the_key() {
        for (section, key, rule, value) in shapes() {
            let integer = matches!(value, toml::Value::Integer(_));
            let bad: Vec<String> = match rule {
                super::Rule::Any => continue,
                super::Rule::Finite => vec!["nan".into(), "inf".into()],
                super::Rule::Positive => vec!["nan".into(), "0.0".into(), "-1.0".into()],
                super::Rule::NonNegative => vec!["nan".into(), "-inf".into(), "-1e-9".into()],
                super::Rule::Open01 => vec!["nan".into(), "0.0".into(), "1.0".into()],
                super::Rule::PositiveUpTo(hi) => {
                    vec!["0.0".into(), format!("{:?}", hi * (1.0 + 1e-9))]
                }
                // An unsigned key's type refuses what is under 0 itself.
                super::Rule::Between(lo, hi) if integer => [lo - 1.0, hi + 1.0]
                    .iter()
                    .filter(|x| **x >= 0.0)
                    .map(|x| format!("{x:.0}"))
                    .collect(),
                super::Rule::Between(lo, hi) => {
                    vec![format!("{:?}", lo - 1.0), format!("{:?}", hi + 1.0)]
                }
            };
            for b in bad {
                let text = match &value {
                    toml::Value::Array(a) => {
                        // The bad value in the last place of the array.
                        let mut items = vec!["1.0"; a.len() - 1];
                        items.push(b.as_str());
                        format!("[{section}]\n{key} = [{}]\n", items.join(", "))
                    }
                    _ => format!("[{section}]\n{key} = {b}\n"),
                };
                match Config::parse(&text, "t.toml") {
                    Err(ConfigError::Invalid { key: k, .. }) => {
                        assert_eq!(k, format!("{section}.{key}"), "{text}");
                    }
                    other => panic!("{text}: {other:?}"),
                }
            }
        }
    }
}
