//! The fault schedule as the plant meets it (pure): which rotors make less
//! thrust, which wind blows, at each cycle, and the wrench the vehicle
//! feels for it (MATH.md D25, D26).
//!
//! A rotor fault acts where the thrusts are: here, on the paper's 6-D
//! wrench through the allocation, when the loop applies a wrench; in the
//! executive's actuator stage (`actuation.rs`), on each rotor's thrust,
//! when a motor-level board commands the rotors. The wind acts here for
//! both, through the drag on the air-relative velocity: in a run whose
//! schedule has a wind fault the drag acts from the start, in still air
//! until the wind does. A run without faults has no [`PlantFaults`] at all
//! and integrates exactly as before. Allocates only when built.

use plant::environment::{Drag, RotorHealth, Wind};
use plant::nalgebra::Vector3;
use plant::rotors::RotorModel;
use plant::{DualVector, Measurement};

use plant::measurement::NormalStream;
use plant::sensors::{GpsFix, ImuSample};

use crate::config::{Fault, FaultEffect, Scenario, ScenarioKind, SensorMode, SensorName};

/// The rotors' health at `cycle` under `faults`: the product of the
/// efficiencies of the rotor faults acting then.
#[must_use]
pub fn rotor_health(faults: &[Fault], cycle: u64) -> RotorHealth {
    let mut h = RotorHealth::default();
    for f in faults.iter().filter(|f| f.acts_at(cycle)) {
        if let FaultEffect::Rotor { rotor, efficiency } = f.effect {
            h.efficiency[rotor] *= efficiency;
        }
    }
    h
}

/// What an event says when a fault starts (`true`) or ends at a cycle:
/// which rotor, or the wind (its figures are in the run's `faults`).
/// Static, so recording it never allocates.
#[must_use]
pub fn edge_detail(f: &Fault, starts: bool) -> &'static str {
    const FAILS: [&str; 8] = [
        "rotor 1 loses thrust",
        "rotor 2 loses thrust",
        "rotor 3 loses thrust",
        "rotor 4 loses thrust",
        "rotor 5 loses thrust",
        "rotor 6 loses thrust",
        "rotor 7 loses thrust",
        "rotor 8 loses thrust",
    ];
    const MENDS: [&str; 8] = [
        "rotor 1 is whole again",
        "rotor 2 is whole again",
        "rotor 3 is whole again",
        "rotor 4 is whole again",
        "rotor 5 is whole again",
        "rotor 6 is whole again",
        "rotor 7 is whole again",
        "rotor 8 is whole again",
    ];
    match (f.effect, starts) {
        (FaultEffect::Rotor { rotor, .. }, true) => FAILS[rotor % 8],
        (FaultEffect::Rotor { rotor, .. }, false) => MENDS[rotor % 8],
        (
            FaultEffect::Wind {
                turbulence: None, ..
            },
            true,
        ) => "the wind rises",
        (FaultEffect::Wind { .. }, true) => "the wind rises, turbulent",
        (FaultEffect::Wind { .. }, false) => "the wind drops",
        (FaultEffect::ControllerLinkOutage, true) => "the controller's link is cut",
        (FaultEffect::ControllerLinkOutage, false) => "the controller's link is back",
        (FaultEffect::ControllerLinkDelay { .. }, true) => "the controller's link is slowed",
        (FaultEffect::ControllerLinkDelay { .. }, false) => {
            "the controller's link is back to speed"
        }
        (FaultEffect::Sensor { sensor, .. }, true) => match sensor {
            SensorName::Gyro => "the gyroscope reads wrong",
            SensorName::Accel => "the accelerometer reads wrong",
            SensorName::Mag => "the magnetometer reads wrong",
            SensorName::Baro => "the barometer reads wrong",
            SensorName::Gps => "the GPS fix goes wrong",
            SensorName::Pose => "the measured pose goes wrong",
        },
        (FaultEffect::Sensor { sensor, .. }, false) => match sensor {
            SensorName::Gyro => "the gyroscope reads right again",
            SensorName::Accel => "the accelerometer reads right again",
            SensorName::Mag => "the magnetometer reads right again",
            SensorName::Baro => "the barometer reads right again",
            SensorName::Gps => "the GPS fix is right again",
            SensorName::Pose => "the measured pose is right again",
        },
    }
}

/// The faults that start (`true`) or end at `cycle`, in schedule order.
pub fn edges(faults: &[Fault], cycle: u64) -> impl Iterator<Item = (&Fault, bool)> {
    faults.iter().flat_map(move |f| {
        let start = (f.started_cycle == cycle).then_some((f, true));
        let end = (f.ended_cycle == Some(cycle)).then_some((f, false));
        start.into_iter().chain(end)
    })
}

/// `HIL_SENSOR.fields_updated` bits of each sensor.
fn field_bits(sensor: SensorName) -> u32 {
    match sensor {
        SensorName::Accel => 0b111,
        SensorName::Gyro => 0b111 << 3,
        SensorName::Mag => 0b111 << 6,
        SensorName::Baro => (1 << 9) | (1 << 11) | (1 << 12),
        SensorName::Gps | SensorName::Pose => 0,
    }
}

/// What `sensor` faults do to the samples a board is sent: bias and noise
/// added, a reading held from the window's first cycle, a reading lost.
/// Its noise is a stream of its own, seeded from the run's seed, so the
/// samples a run sends are the same on every run of it.
#[derive(Clone, Debug)]
pub struct SensorFaults {
    faults: Vec<Fault>,
    /// The held reading of each fault, once its window began.
    frozen: Vec<Option<[f64; 3]>>,
    frozen_fix: Option<GpsFix>,
    normal: NormalStream,
}

impl SensorFaults {
    /// The `sensor` faults of `s`; `None` when it has none.
    #[must_use]
    pub fn new(s: &Scenario) -> Option<Self> {
        let faults: Vec<Fault> = s
            .faults
            .iter()
            .filter(|f| matches!(f.effect, FaultEffect::Sensor { .. }))
            .copied()
            .collect();
        (!faults.is_empty()).then(|| Self {
            frozen: vec![None; faults.len()],
            faults,
            frozen_fix: None,
            normal: NormalStream::seeded(s.seed ^ 0x5E45_FA17_0000_0005),
        })
    }

    /// Corrupts `imu`, cycle `cycle`'s sample, as the faults acting then
    /// say; the `fields_updated` bits to send (`all` less the lost ones).
    pub fn imu(&mut self, cycle: u64, imu: &mut ImuSample, all: u32) -> u32 {
        let Self {
            faults,
            frozen,
            normal,
            ..
        } = self;
        release_frozen(faults, frozen, cycle);
        let mut fields = all;
        for (i, sensor, mode, value) in acting_sensors(faults, cycle) {
            let reading = match sensor {
                SensorName::Gyro => &mut imu.gyro,
                SensorName::Accel => &mut imu.accel,
                SensorName::Mag => &mut imu.mag,
                // The barometer after the three, below.
                SensorName::Baro | SensorName::Gps | SensorName::Pose => {
                    if sensor == SensorName::Baro && mode == SensorMode::Loss {
                        fields &= !field_bits(sensor);
                    }
                    continue;
                }
            };
            match mode {
                SensorMode::Bias => reading.iter_mut().for_each(|x| *x += value),
                SensorMode::Noise => {
                    for x in reading.iter_mut() {
                        *x += value * normal.sample();
                    }
                }
                SensorMode::Freeze => *reading = *frozen[i].get_or_insert(*reading),
                SensorMode::Loss => fields &= !field_bits(sensor),
            }
        }
        self.baro(cycle, imu);
        fields
    }

    /// The barometer's bias, noise and freeze (on the pressure; its
    /// altitude follows it).
    fn baro(&mut self, cycle: u64, imu: &mut ImuSample) {
        let Self {
            faults,
            frozen,
            normal,
            ..
        } = self;
        for (i, sensor, mode, value) in acting_sensors(faults, cycle) {
            if sensor != SensorName::Baro {
                continue;
            }
            let held = [imu.abs_pressure_hpa, imu.pressure_alt_m, imu.temperature_c];
            match mode {
                SensorMode::Bias => imu.abs_pressure_hpa += value,
                SensorMode::Noise => imu.abs_pressure_hpa += value * normal.sample(),
                SensorMode::Freeze => {
                    let [p, alt, t] = *frozen[i].get_or_insert(held);
                    (imu.abs_pressure_hpa, imu.pressure_alt_m, imu.temperature_c) = (p, alt, t);
                    continue;
                }
                SensorMode::Loss => continue,
            }
            imu.pressure_alt_m = plant::sensors::pressure_altitude_m(imu.abs_pressure_hpa * 100.0);
        }
    }

    /// Cycle `cycle`'s GPS fix as the faults say: no fix (fix type 0, no
    /// satellites) while lost, the window's first fix while frozen.
    pub fn gps(&mut self, cycle: u64, fix: &mut GpsFix) {
        let mut frozen_now = false;
        for (_, sensor, mode, _) in acting_sensors(&self.faults, cycle) {
            match (sensor, mode) {
                (SensorName::Gps, SensorMode::Loss) => {
                    fix.fix_type = 0;
                    fix.satellites_visible = 0;
                }
                (SensorName::Gps, SensorMode::Freeze) => {
                    frozen_now = true;
                    *fix = *self.frozen_fix.get_or_insert(*fix);
                }
                _ => {}
            }
        }
        if !frozen_now {
            self.frozen_fix = None;
        }
    }
}

/// The `sensor` faults of `faults` acting at `cycle`, with their index in
/// `faults`: the one shape every sensor's corruption walks.
fn acting_sensors(
    faults: &[Fault],
    cycle: u64,
) -> impl Iterator<Item = (usize, SensorName, SensorMode, f64)> + '_ {
    faults
        .iter()
        .enumerate()
        .filter_map(move |(i, f)| match f.effect {
            FaultEffect::Sensor {
                sensor,
                mode,
                value,
            } if f.acts_at(cycle) => Some((i, sensor, mode, value)),
            _ => None,
        })
}

/// Forgets the reading held by each fault (by index) not acting at
/// `cycle`, so a freeze holds its own window's first reading.
fn release_frozen<T>(faults: &[Fault], frozen: &mut [Option<T>], cycle: u64) {
    for (held, f) in frozen.iter_mut().zip(faults) {
        if !f.acts_at(cycle) {
            *held = None;
        }
    }
}

/// True when a `link` fault cuts the controller's link at `cycle`.
#[must_use]
pub fn controller_cut(faults: &[Fault], cycle: u64) -> bool {
    faults
        .iter()
        .any(|f| f.effect == FaultEffect::ControllerLinkOutage && f.acts_at(cycle))
}

/// The delay a `link` fault adds to the controller's states at `cycle`
/// [ns]; 0 when none acts (the largest when several do).
#[must_use]
pub fn controller_delay_ns(faults: &[Fault], cycle: u64) -> u64 {
    faults
        .iter()
        .filter(|f| f.acts_at(cycle))
        .filter_map(|f| match f.effect {
            FaultEffect::ControllerLinkDelay { delay_ns } => Some(delay_ns),
            _ => None,
        })
        .max()
        .unwrap_or(0)
}

/// What the schedule does to the plant of one run.
#[derive(Clone, Debug)]
pub struct PlantFaults {
    faults: Vec<Fault>,
    /// One wind a wind fault, in schedule order, its gusts seeded apart.
    winds: Vec<(usize, Wind)>,
    drag: Drag,
    /// The allocation, when the loop applies the paper's wrench.
    wrench_level: Option<RotorModel>,
    /// The `pose` faults' held states and their noise.
    frozen_pose: Vec<Option<Measurement>>,
    /// The air's velocity of the last step [m/s].
    air: Vector3<f64>,
    normal: NormalStream,
}

impl PlantFaults {
    /// The scenario's schedule; `None` when it has no fault.
    #[must_use]
    pub fn new(s: &Scenario) -> Option<Self> {
        if s.faults.is_empty() {
            return None;
        }
        let winds = s
            .faults
            .iter()
            .enumerate()
            .filter_map(|(i, f)| match f.effect {
                FaultEffect::Wind {
                    velocity,
                    turbulence,
                } => Some((i, Wind::new(velocity, turbulence, s.seed ^ (i as u64 + 1)))),
                FaultEffect::Rotor { .. }
                | FaultEffect::Sensor { .. }
                | FaultEffect::ControllerLinkOutage
                | FaultEffect::ControllerLinkDelay { .. } => None,
            })
            .collect();
        Some(Self {
            faults: s.faults.clone(),
            winds,
            drag: s.drag,
            wrench_level: (s.kind == ScenarioKind::Paper).then_some(s.rotors),
            frozen_pose: vec![None; s.faults.len()],
            air: Vector3::zeros(),
            normal: NormalStream::seeded(s.seed ^ 0x9053_FA17_0000_0006),
        })
    }

    /// The air's velocity the last step ended in, inertial [m/s].
    #[must_use]
    pub fn air(&self) -> [f64; 3] {
        self.air.into()
    }

    /// The measured state of cycle `cycle` as the `pose` faults acting then
    /// say: bias or noise on the position [m], or the window's first
    /// measured state held.
    pub fn pose(&mut self, cycle: u64, m: &mut Measurement) {
        release_frozen(&self.faults, &mut self.frozen_pose, cycle);
        for (i, sensor, mode, value) in acting_sensors(&self.faults, cycle) {
            if sensor != SensorName::Pose {
                continue;
            }
            match mode {
                SensorMode::Bias => m.position.add_scalar_mut(value),
                SensorMode::Noise => {
                    for x in m.position.iter_mut() {
                        *x += value * self.normal.sample();
                    }
                }
                SensorMode::Freeze => *m = *self.frozen_pose[i].get_or_insert(*m),
                SensorMode::Loss => {}
            }
        }
    }

    /// The wrench felt over a step of `h` from `state` in cycle `cycle`,
    /// when `applied` is applied: less a failed rotor's share (wrench
    /// level), plus the drag of the wind acting then (the newest acting
    /// wind fault; still air between them).
    pub fn felt(
        &mut self,
        cycle: u64,
        applied: &DualVector,
        state: &Measurement,
        h: f64,
    ) -> DualVector {
        let mut w = match &self.wrench_level {
            Some(model) => rotor_health(&self.faults, cycle).wrench(model, applied),
            None => *applied,
        };
        if self.winds.is_empty() {
            return w;
        }
        let velocity = plant::dual_quaternion::rotate(&state.attitude, &state.velocity);
        let mut air = Vector3::zeros();
        for (i, wind) in &mut self.winds {
            if self.faults[*i].acts_at(cycle) {
                air = wind.step(h, state.position.z, &velocity);
            }
        }
        self.air = air;
        let relative = plant::dual_quaternion::rotate_inverse(&state.attitude, &(velocity - air));
        w.re += self.drag.force(&relative);
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn scenario(faults: &str) -> Scenario {
        let text = format!("[scenario]\nduration_s = 10.0\n{faults}");
        Config::parse(&text, "<test>")
            .and_then(|c| c.scenario("<test>"))
            .expect("a valid schedule")
    }

    #[test]
    fn no_schedule_no_faults() {
        assert!(PlantFaults::new(&scenario("")).is_none());
    }

    #[test]
    fn a_rotor_fault_acts_over_its_cycles_only() {
        let s = scenario(
            "[[faults]]\nkind = \"rotor\"\nat_s = 2.0\nuntil_s = 3.0\nrotor = 3\nefficiency = 0.0\n",
        );
        let f = &s.faults[0];
        assert_eq!((f.started_cycle, f.ended_cycle), (2000, Some(3000)));
        assert!(rotor_health(&s.faults, 1999).healthy());
        assert_eq!(rotor_health(&s.faults, 2000).efficiency[2], 0.0);
        assert_eq!(rotor_health(&s.faults, 2999).efficiency[2], 0.0);
        assert!(rotor_health(&s.faults, 3000).healthy());
        let mut p = PlantFaults::new(&s).expect("a fault");
        let state = s.initial.measure();
        let w = DualVector::new(Vector3::new(0.0, 0.0, 12.6), Vector3::zeros());
        assert_eq!(p.felt(1999, &w, &state, 0.001), w);
        assert!(p.felt(2000, &w, &state, 0.001).re.z < 12.6 * 0.9);
    }

    #[test]
    fn a_wind_pushes_the_vehicle_downwind_through_the_drag() {
        let s =
            scenario("[[faults]]\nkind = \"wind\"\nat_s = 1.0\nvelocity_mps = [3.0, 0.0, 0.0]\n");
        let mut p = PlantFaults::new(&s).expect("a fault");
        let mut state = s.initial.measure();
        state.velocity = Vector3::zeros();
        // Level, so the per-axis drag is along the wind.
        state.attitude = plant::nalgebra::Quaternion::identity();
        let zero = DualVector::zero();
        // Still air before it, and at rest: nothing.
        assert_eq!(p.felt(999, &zero, &state, 0.001), zero);
        let f =
            plant::dual_quaternion::rotate(&state.attitude, &p.felt(1000, &zero, &state, 0.001).re);
        assert!(f.x > 0.0 && f.y.abs() < 1e-12 && f.z.abs() < 1e-12, "{f}");
    }

    fn px4_scenario(faults: &str) -> Scenario {
        let text = format!(
            "[scenario]\nkind = \"free\"\nrate_hz = 250.0\nduration_s = 10.0\n[executive]\ncontroller_link = \"mavlink+tcp:127.0.0.1:4560\"\n{faults}"
        );
        Config::parse(&text, "<test>")
            .and_then(|c| c.scenario("<test>"))
            .expect("a valid schedule")
    }

    fn sample(k: u64) -> ImuSample {
        let x = k as f64;
        ImuSample {
            accel: [x, 0.0, -9.81],
            gyro: [0.1 * x, 0.0, 0.0],
            mag: [0.2, 0.0, 0.4],
            abs_pressure_hpa: 950.0 + x,
            pressure_alt_m: 500.0,
            temperature_c: 15.0,
        }
    }

    #[test]
    fn a_frozen_gyro_holds_its_first_sample_and_a_lost_baro_is_not_marked() {
        let s = px4_scenario(
            "[[faults]]\nkind = \"sensor\"\nat_s = 1.0\nuntil_s = 2.0\nsensor = \"gyro\"\nmode = \"freeze\"\n\
             [[faults]]\nkind = \"sensor\"\nat_s = 1.0\nuntil_s = 2.0\nsensor = \"baro\"\nmode = \"loss\"\n\
             [[faults]]\nkind = \"sensor\"\nat_s = 0.0\nsensor = \"accel\"\nmode = \"bias\"\nvalue = 0.5\n",
        );
        let mut f = SensorFaults::new(&s).expect("sensor faults");
        let all = plant::sensors::FIELDS_UPDATED;
        let read = |f: &mut SensorFaults, k: u64| {
            let mut imu = sample(k);
            let fields = f.imu(k, &mut imu, all);
            (imu, fields)
        };
        let (before, fields) = read(&mut f, 249);
        assert_eq!((before.gyro, fields), (sample(249).gyro, all));
        assert_eq!(before.accel, [249.5, 0.5, -9.31]);
        let (first, fields) = read(&mut f, 250);
        assert_eq!(fields & (1 << 9), 0, "the pressure is not marked updated");
        assert_eq!(fields & 0b111_111_111, 0b111_111_111);
        for k in 251..500 {
            assert_eq!(read(&mut f, k).0.gyro, first.gyro, "cycle {k}");
        }
        let (after, fields) = read(&mut f, 500);
        assert_eq!((after.gyro, fields), (sample(500).gyro, all));
    }

    #[test]
    fn a_lost_gps_has_no_fix_inside_its_window_only() {
        let s = px4_scenario(
            "[[faults]]\nkind = \"sensor\"\nat_s = 2.0\nuntil_s = 3.0\nsensor = \"gps\"\nmode = \"loss\"\n",
        );
        let mut f = SensorFaults::new(&s).expect("sensor faults");
        let sensors = plant::sensors::Sensors::new(s.mavlink.sensors, 1);
        let fix = sensors.gps(&s.initial.measure());
        for (k, fixed) in [(499, true), (500, false), (749, false), (750, true)] {
            let mut g = fix;
            f.gps(k, &mut g);
            assert_eq!(g.fix_type > 0, fixed, "cycle {k}");
            assert_eq!(g.satellites_visible > 0, fixed, "cycle {k}");
        }
    }

    #[test]
    fn a_pose_bias_shifts_the_measured_position_and_a_freeze_holds_the_state() {
        let s = scenario(
            "[[faults]]\nkind = \"sensor\"\nat_s = 1.0\nuntil_s = 2.0\nsensor = \"pose\"\nmode = \"bias\"\nvalue = 0.25\n\
             [[faults]]\nkind = \"sensor\"\nat_s = 3.0\nsensor = \"pose\"\nmode = \"freeze\"\n",
        );
        let mut p = PlantFaults::new(&s).expect("faults");
        let truth = s.initial.measure();
        let mut m = truth;
        p.pose(999, &mut m);
        assert_eq!(m, truth);
        p.pose(1000, &mut m);
        assert_eq!(m.position, truth.position.add_scalar(0.25));
        let mut first = truth;
        p.pose(3000, &mut first);
        let mut later = truth;
        later.position.x += 1.0;
        p.pose(3500, &mut later);
        assert_eq!(later, first, "held from the window's first cycle");
    }

    #[test]
    fn bad_schedules_name_the_key() {
        let bad = |faults: &str, key: &str| {
            let text = format!("[scenario]\nduration_s = 10.0\n{faults}");
            let e = Config::parse(&text, "<test>")
                .and_then(|c| c.scenario("<test>"))
                .expect_err(faults)
                .to_string();
            assert!(e.contains("faults[0]") && e.contains(key), "{e}");
        };
        bad(
            "[[faults]]\nkind = \"rotor\"\nat_s = 1.0\nrotor = 9\nefficiency = 0.0\n",
            "faults[0].rotor",
        );
        bad(
            "[[faults]]\nkind = \"rotor\"\nat_s = 1.0\nrotor = 2\nefficiency = 1.5\n",
            "faults[0].efficiency",
        );
        bad("[[faults]]\nkind = \"rotor\"\nat_s = 2.0\nuntil_s = 1.0\nrotor = 2\nefficiency = 0.5\n", "faults[0].until_s");
        bad(
            "[[faults]]\nkind = \"wind\"\nat_s = 1.0\n",
            "missing field `velocity_mps`",
        );
        bad(
            "[[faults]]\nkind = \"wind\"\nat_s = 1.0\nvelocity_mps = [1.0, 0.0, 0.0]\nrotor = 1\n",
            "unknown field `rotor`, expected `velocity_mps` or `turbulence`",
        );
        bad(
            "[[faults]]\nkind = \"sensor\"\nat_s = 1.0\nsensor = \"gyro\"\nmode = \"freeze\"\n",
            "faults[0].sensor",
        );
        bad("[[faults]]\nkind = \"rain\"\nat_s = 1.0\n", "rain");
        bad(
            "[[faults]]\nkind = \"sensor\"\nat_s = 1.0\nsensor = \"pose\"\nmode = \"loss\"\n",
            "faults[0].mode",
        );
    }
}
