//! Validation: every value of a [`Config`] checked, with an error that
//! names the file, the dotted key and the reason, and the checked values
//! turned into the pure cores' types (a [`Scenario`]). One function per
//! section, in the order of the file, so the first error reported is the
//! first in the file.

use std::path::Path;

use controller::{
    ControlModel, Controller, CoshTerm, Fdsm, Fsm, HelixTrajectory, Law, Limits, Lsm, Pd, PdError,
    PowMode,
};
use plant::disturbance::Disturbance;
use plant::nalgebra::Vector3;
use plant::rotors::{RotorModel, RotorParams};
use plant::{DualVector, MassProperties, NoiseLevels, PlantParams, PlantState};

use super::error::ConfigError;
use super::scenario::Scenario;
use super::schema::{
    Config, CoshReading, DisturbanceKind, LawName, LsmSection, PdErrorReading, PowReading,
};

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
        let text = std::fs::read_to_string(path).map_err(|error| ConfigError::Read {
            file: path.to_path_buf(),
            error,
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
        let (rate_hz, cycles) = self.timing(&c)?;
        let noise = self.noise_levels(&c)?;
        let (body, gravity) = self.vehicle(&c)?;
        let disturbance = self.disturbance(&c)?;
        let initial = self.initial(&c)?;
        let trajectory = self.trajectory(&c)?;
        let (limits, model) = self.control_model(&c)?;
        let law = self.law(&c)?;
        let rotors = self.rotors(&c)?;
        self.executive(&c)?;
        let s = &self.scenario;
        Ok(Scenario {
            rate_hz,
            cycles,
            seed: s.seed,
            plant_substeps: s.plant_substeps,
            formulation: s.formulation.formulation(),
            noise_preset: s.noise,
            noise,
            plant: PlantParams {
                body,
                gravity,
                disturbance,
            },
            initial,
            trajectory,
            controller: Controller { law, model, limits },
            law: self.controller.law,
            rotors,
        })
    }

    /// `[scenario]`: the rate and the number of cycles.
    fn timing(&self, c: &Checker<'_>) -> Result<(f64, u64), ConfigError> {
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
        Ok((rate_hz, cycles_f as u64))
    }

    /// `[noise]`, scaled by the preset.
    fn noise_levels(&self, c: &Checker<'_>) -> Result<NoiseLevels, ConfigError> {
        let s = &self.scenario;
        let n = &self.noise;
        Ok(NoiseLevels {
            position_m: c.non_negative("noise.position_m", n.position_m)?,
            attitude_rad: c.non_negative("noise.attitude_rad", n.attitude_rad)?,
            velocity_mps: c.non_negative("noise.velocity_mps", n.velocity_mps)?,
            angular_velocity_radps: c
                .non_negative("noise.angular_velocity_radps", n.angular_velocity_radps)?,
        }
        .scaled(s.noise.scale()))
    }

    /// `[vehicle]`: the rigid body and gravity.
    fn vehicle(&self, c: &Checker<'_>) -> Result<(MassProperties, f64), ConfigError> {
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

        Ok((body, gravity))
    }

    /// `[disturbance]`.
    fn disturbance(&self, c: &Checker<'_>) -> Result<Disturbance, ConfigError> {
        let d = &self.disturbance;
        c.all_finite("disturbance.force_n", &d.force_n)?;
        c.all_finite("disturbance.torque_nm", &d.torque_nm)?;
        c.all_finite("disturbance.amplitude_force_n", &d.amplitude_force_n)?;
        c.all_finite("disturbance.amplitude_torque_nm", &d.amplitude_torque_nm)?;
        c.non_negative("disturbance.frequency_hz", d.frequency_hz)?;
        c.finite("disturbance.phase_rad", d.phase_rad)?;
        let offset = DualVector::new(v3(d.force_n), v3(d.torque_nm));
        Ok(match d.kind {
            DisturbanceKind::None => Disturbance::None,
            DisturbanceKind::Constant => Disturbance::Constant(offset),
            DisturbanceKind::Sinusoidal => Disturbance::Sinusoidal {
                offset,
                amplitude: DualVector::new(v3(d.amplitude_force_n), v3(d.amplitude_torque_nm)),
                frequency_hz: d.frequency_hz,
                phase_rad: d.phase_rad,
            },
        })
    }

    /// `[initial]`: the state at t = 0.
    fn initial(&self, c: &Checker<'_>) -> Result<PlantState, ConfigError> {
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

        Ok(initial)
    }

    /// `[trajectory]`: the desired pose.
    fn trajectory(&self, c: &Checker<'_>) -> Result<HelixTrajectory, ConfigError> {
        let t = &self.trajectory;
        c.all_finite("trajectory.center_m", &t.center_m)?;
        Ok(HelixTrajectory {
            center_m: t.center_m,
            radius_m: c.non_negative("trajectory.radius_m", t.radius_m)?,
            circle_rate_radps: c.finite("trajectory.circle_rate_radps", t.circle_rate_radps)?,
            start_height_m: c.finite("trajectory.start_height_m", t.start_height_m)?,
            climb_rate_mps: c.finite("trajectory.climb_rate_mps", t.climb_rate_mps)?,
            roll_rate_radps: c.finite("trajectory.roll_rate_radps", t.roll_rate_radps)?,
        })
    }

    /// `[controller]` and `[controller.model]`: the limits and the
    /// controller's own model of the vehicle.
    fn control_model(&self, c: &Checker<'_>) -> Result<(Limits, ControlModel), ConfigError> {
        let v = &self.vehicle;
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
        Ok((limits, model))
    }

    /// The laws' sections and the law in use.
    fn law(&self, c: &Checker<'_>) -> Result<Law, ConfigError> {
        let ctl = &self.controller;
        // Every law's section is checked, not only the one in use, so a typo
        // in a gain never waits for the day that law is selected.
        let fdsm = self.fdsm(c)?;
        let lsm_gains = lsm(c, "controller.lsm", &ctl.lsm)?;
        let f = &ctl.fsm;
        let sliding = LsmSection {
            k1: f.k1,
            k2: f.k2,
            sigma: f.sigma,
            surface_gain: f.surface_gain,
        };
        let fsm = Fsm {
            lsm: lsm(c, "controller.fsm", &sliding)?,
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
        Ok(match ctl.law {
            LawName::Fdsm => Law::Fdsm(fdsm),
            LawName::Lsm => Law::Lsm(lsm_gains),
            LawName::Fsm => Law::Fsm(fsm),
            LawName::Pd => Law::Pd(pd),
        })
    }

    /// `[rotors]`.
    fn rotors(&self, c: &Checker<'_>) -> Result<RotorModel, ConfigError> {
        let r = &self.rotors;
        let rotor_params = RotorParams {
            arm_length_m: c.positive("rotors.arm_length_m", r.arm_length_m)?,
            thrust_coefficient: c.positive("rotors.thrust_coefficient", r.thrust_coefficient)?,
            moment_coefficient_m: c
                .positive("rotors.moment_coefficient_m", r.moment_coefficient_m)?,
            max_speed_radps: c.positive("rotors.max_speed_radps", r.max_speed_radps)?,
        };
        RotorModel::try_new(rotor_params)
            .ok_or_else(|| c.fail("rotors", "the allocation matrix is singular".into()))
    }

    /// `[executive]`.
    fn executive(&self, c: &Checker<'_>) -> Result<(), ConfigError> {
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
        for (key, link) in [
            ("executive.controller_link", &e.controller_link),
            ("executive.plant_link", &e.plant_link),
        ] {
            if let Some(link) = link {
                link.parse::<io::spec::LinkSpec>()
                    .map_err(|why| c.fail(key, why))?;
            }
        }
        Ok(())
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
