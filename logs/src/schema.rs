//! The log's published schema: the `octohil.*` protobuf messages of
//! `proto/octohil.proto` (compiled by the build script into prost types),
//! the descriptors every log carries, and the conversions between the
//! project's records and those messages, both ways.
//!
//! Owns what a message holds and the checks that a read one is whole; not
//! where it goes (the writer) nor how the file is walked (the reader). Pure:
//! no file, no clock. The fill functions reuse the message's buffers, so the
//! writer encodes a cycle without allocating.

use foxglove::Encode;

use crate::record::{Actuators, CycleLog, MeasuredState, RunInfo, SensorSample};
use crate::timing::{CycleStatus, CycleTiming};

/// The prost types generated from `proto/octohil.proto`; their docs are the
/// file's comments.
#[allow(missing_docs, clippy::all, clippy::pedantic)]
pub mod octohil {
    include!(concat!(env!("OUT_DIR"), "/octohil.rs"));
}

/// `proto/octohil.proto` as a serialised `FileDescriptorSet`: the data of
/// every `octohil.*` schema record.
pub const OCTOHIL_DESCRIPTORS: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/octohil.descriptors.bin"));

/// The message encoding of every channel this version writes.
pub const MESSAGE_ENCODING: &str = "protobuf";
/// The schema encoding of every schema this version writes.
pub const SCHEMA_ENCODING: &str = "protobuf";

/// A channel's schema: its full message name and a serialised
/// `FileDescriptorSet` that defines it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Schema {
    /// The message's full name, `octohil.Cycle` or `foxglove.Log`.
    pub name: &'static str,
    /// The descriptors.
    pub data: &'static [u8],
}

impl Schema {
    const fn octohil(name: &'static str) -> Self {
        Self {
            name,
            data: OCTOHIL_DESCRIPTORS,
        }
    }

    /// A Foxglove message's schema, as the `foxglove` crate ships it.
    fn foxglove<T: Encode>(name: &'static str) -> Self {
        let data = T::get_schema()
            .and_then(|s| match s.data {
                std::borrow::Cow::Borrowed(b) => Some(b),
                std::borrow::Cow::Owned(_) => None,
            })
            .unwrap_or_default();
        Self { name, data }
    }
}

/// The schemas of the log, by message.
pub mod schemas {
    use super::Schema;
    use foxglove::messages as fox;

    /// `octohil.RunInfo`.
    pub const RUN_INFO: Schema = Schema::octohil("octohil.RunInfo");
    /// `octohil.Cycle`.
    pub const CYCLE: Schema = Schema::octohil("octohil.Cycle");
    /// `octohil.Timing`.
    pub const TIMING: Schema = Schema::octohil("octohil.Timing");
    /// `octohil.Actuators`.
    pub const ACTUATORS: Schema = Schema::octohil("octohil.Actuators");
    /// `octohil.Environment`.
    pub const ENVIRONMENT: Schema = Schema::octohil("octohil.Environment");

    /// `foxglove.FrameTransforms`.
    #[must_use]
    pub fn frame_transforms() -> Schema {
        Schema::foxglove::<fox::FrameTransforms>("foxglove.FrameTransforms")
    }

    /// `foxglove.SceneUpdate`.
    #[must_use]
    pub fn scene_update() -> Schema {
        Schema::foxglove::<fox::SceneUpdate>("foxglove.SceneUpdate")
    }

    /// `foxglove.Log`.
    #[must_use]
    pub fn log() -> Schema {
        Schema::foxglove::<fox::Log>("foxglove.Log")
    }
}

/// Replaces `v`'s values with `x`'s, keeping its buffer.
fn refill(v: &mut Vec<f64>, x: &[f64]) {
    v.clear();
    v.extend_from_slice(x);
}

/// Fills `m` with the `/octohil/cycle` message of `rec`; in free flight the
/// tracking errors stay empty (there is no desired pose).
pub fn fill_cycle(m: &mut octohil::Cycle, rec: &CycleLog, free_flight: bool) {
    m.cycle = rec.cycle;
    if free_flight {
        m.position_error.clear();
        m.attitude_error.clear();
    } else {
        refill(&mut m.position_error, &rec.position_error);
        refill(&mut m.attitude_error, &rec.attitude_error);
    }
    refill(&mut m.wrench, &rec.wrench);
    refill(&mut m.axis_thrust, &rec.axis_thrust);
    m.fallback = rec.fallback;
    refill(
        &mut m.unsaturated,
        rec.unsaturated.as_ref().map_or(&[], |u| u),
    );
    refill(&mut m.surface, rec.surface.as_ref().map_or(&[], |s| s));
    match &rec.measured {
        Some(s) => {
            let into = m.measured.get_or_insert_with(Default::default);
            refill(&mut into.position, &s.position);
            refill(&mut into.attitude, &s.attitude);
            refill(&mut into.velocity, &s.velocity);
            refill(&mut into.angular_velocity, &s.angular_velocity);
        }
        // A run keeps the measured state in every cycle or in none, so
        // dropping the buffers here costs no allocation in practice.
        None => m.measured = None,
    }
}

/// Encodes a message into `buf` (cleared first). Into a `Vec`,
/// prost's encoding cannot fail.
pub fn encode(m: &impl prost::Message, buf: &mut Vec<u8>) {
    buf.clear();
    m.encode_raw(buf);
}

/// Exactly `N` values, or why not.
fn exactly<const N: usize>(v: &[f64], what: &str) -> Result<[f64; N], String> {
    <[f64; N]>::try_from(v).map_err(|_| format!("{what} has {} values, not {N}", v.len()))
}

/// None for an empty list, else exactly `N` values.
fn present<const N: usize>(v: &[f64], what: &str) -> Result<Option<[f64; N]>, String> {
    if v.is_empty() {
        Ok(None)
    } else {
        exactly(v, what).map(Some)
    }
}

/// The record a read `/octohil/cycle` message holds (its poses, timing and
/// actuators come from their own channels; its times from the MCAP header).
pub fn cycle_of(m: &octohil::Cycle) -> Result<CycleLog, String> {
    let measured = match &m.measured {
        None => None,
        Some(s) => Some(MeasuredState {
            position: exactly(&s.position, "measured.position")?,
            attitude: exactly(&s.attitude, "measured.attitude")?,
            velocity: exactly(&s.velocity, "measured.velocity")?,
            angular_velocity: exactly(&s.angular_velocity, "measured.angular_velocity")?,
        }),
    };
    Ok(CycleLog {
        cycle: m.cycle,
        position_error: present(&m.position_error, "position_error")?.unwrap_or_default(),
        attitude_error: present(&m.attitude_error, "attitude_error")?.unwrap_or_default(),
        surface: present(&m.surface, "surface")?,
        wrench: exactly(&m.wrench, "wrench")?,
        unsaturated: present(&m.unsaturated, "unsaturated")?,
        measured,
        axis_thrust: exactly(&m.axis_thrust, "axis_thrust")?,
        fallback: m.fallback,
        ..CycleLog::default()
    })
}

/// The `/octohil/timing` message of a cycle.
#[must_use]
pub fn timing_message(cycle: u64, t: &CycleTiming, s: &CycleStatus) -> octohil::Timing {
    octohil::Timing {
        cycle,
        wakeup_ns: t.wakeup_ns,
        release_lag_ns: t.release_lag_ns,
        state_to_controller_ns: t.state_to_controller_ns,
        controller_compute_ns: t.controller_compute_ns,
        wrench_to_apply_ns: t.wrench_to_apply_ns,
        cycle_ns: t.cycle_ns,
        round_trip_ns: t.round_trip_ns,
        link_round_trip_ns: t.link_round_trip_ns,
        link_offset_ns: t.link_offset_ns,
        plant_link_round_trip_ns: t.plant_link_round_trip_ns,
        plant_link_offset_ns: t.plant_link_offset_ns,
        status: Some(octohil::CycleStatus::from(s)),
    }
}

/// The timing and status a read `/octohil/timing` message holds.
#[must_use]
pub fn timing_of(m: &octohil::Timing) -> (CycleTiming, CycleStatus) {
    let s = m.status.unwrap_or_default();
    (
        CycleTiming {
            wakeup_ns: m.wakeup_ns,
            release_lag_ns: m.release_lag_ns,
            state_to_controller_ns: m.state_to_controller_ns,
            controller_compute_ns: m.controller_compute_ns,
            wrench_to_apply_ns: m.wrench_to_apply_ns,
            cycle_ns: m.cycle_ns,
            round_trip_ns: m.round_trip_ns,
            link_round_trip_ns: m.link_round_trip_ns,
            link_offset_ns: m.link_offset_ns,
            plant_link_round_trip_ns: m.plant_link_round_trip_ns,
            plant_link_offset_ns: m.plant_link_offset_ns,
        },
        CycleStatus::from(&s),
    )
}

/// `From` both ways between a cycle's status and its message: the fields
/// named once.
macro_rules! status_both_ways {
    ($($field:ident),+) => {
        impl From<&CycleStatus> for octohil::CycleStatus {
            fn from(s: &CycleStatus) -> Self {
                Self { $($field: s.$field),+ }
            }
        }

        impl From<&octohil::CycleStatus> for CycleStatus {
            fn from(s: &octohil::CycleStatus) -> Self {
                Self { $($field: s.$field),+ }
            }
        }
    };
}

status_both_ways!(
    host_late,
    late_wakeup,
    catch_up,
    controller_late,
    non_finite,
    out_of_limit,
    stale,
    out_of_order,
    fallback,
    link_rejected
);

/// The `/octohil/environment` message of a cycle.
#[must_use]
pub fn environment_message(cycle: u64, e: &crate::record::Environment) -> octohil::Environment {
    octohil::Environment {
        cycle,
        wind: e.wind.to_vec(),
        rotor_efficiency: e.rotor_efficiency.to_vec(),
    }
}

/// What a read `/octohil/environment` message holds.
pub fn environment_of(m: &octohil::Environment) -> Result<crate::record::Environment, String> {
    let wind = m
        .wind
        .as_slice()
        .try_into()
        .map_err(|_| format!("environment: {} wind components, not 3", m.wind.len()))?;
    let rotor_efficiency = m.rotor_efficiency.as_slice().try_into().map_err(|_| {
        format!(
            "environment: {} rotor efficiencies, not 8",
            m.rotor_efficiency.len()
        )
    })?;
    Ok(crate::record::Environment {
        wind,
        rotor_efficiency,
    })
}

/// Fills `m` with the `/octohil/actuators` message of a cycle.
pub fn fill_actuators(m: &mut octohil::Actuators, cycle: u64, a: &Actuators) {
    let s = &a.sensors;
    m.cycle = cycle;
    refill(&mut m.motors, &a.motors);
    refill(&mut m.rotor_speed, &a.rotor_speed);
    let into = m.sensors.get_or_insert_with(Default::default);
    refill(&mut into.accel, &s.accel);
    refill(&mut into.gyro, &s.gyro);
    refill(&mut into.mag, &s.mag);
    into.abs_pressure_hpa = Some(s.abs_pressure_hpa);
    into.pressure_alt_m = Some(s.pressure_alt_m);
    into.temperature_c = Some(s.temperature_c);
}

/// What a read `/octohil/actuators` message holds.
pub fn actuators_of(m: &octohil::Actuators) -> Result<Actuators, String> {
    let s = m
        .sensors
        .as_ref()
        .ok_or_else(|| "actuators without their sensor sample".to_string())?;
    let scalar = |x: Option<f64>, what: &str| x.ok_or_else(|| format!("sensors.{what} missing"));
    Ok(Actuators {
        motors: exactly(&m.motors, "motors")?,
        rotor_speed: exactly(&m.rotor_speed, "rotor_speed")?,
        sensors: SensorSample {
            accel: exactly(&s.accel, "sensors.accel")?,
            gyro: exactly(&s.gyro, "sensors.gyro")?,
            mag: exactly(&s.mag, "sensors.mag")?,
            abs_pressure_hpa: scalar(s.abs_pressure_hpa, "abs_pressure_hpa")?,
            pressure_alt_m: scalar(s.pressure_alt_m, "pressure_alt_m")?,
            temperature_c: scalar(s.temperature_c, "temperature_c")?,
        },
    })
}

/// The `/octohil/run` message.
#[must_use]
pub fn run_info_message(i: &RunInfo) -> octohil::RunInfo {
    octohil::RunInfo {
        controller: i.controller.clone(),
        noise: i.noise.clone(),
        seed: i.seed,
        formulation: i.formulation.clone(),
        rate_hz: i.rate_hz,
        planned_cycles: i.planned_cycles,
        mode: i.mode.clone(),
        arm_length_m: i.arm_length_m,
        motor_level: i.motor_level,
        scenario: i.scenario.clone(),
        faults: i.faults,
    }
}

/// What a read `/octohil/run` message says.
#[must_use]
pub fn run_info_of(m: octohil::RunInfo) -> RunInfo {
    RunInfo {
        controller: m.controller,
        noise: m.noise,
        seed: m.seed,
        formulation: m.formulation,
        rate_hz: m.rate_hz,
        planned_cycles: m.planned_cycles,
        mode: m.mode,
        arm_length_m: m.arm_length_m,
        motor_level: m.motor_level,
        scenario: m.scenario,
        faults: m.faults,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost::Message;

    fn awkward() -> CycleLog {
        CycleLog {
            cycle: 7,
            position_error: [-0.0, f64::MIN_POSITIVE / 3.0, 1e300],
            attitude_error: [0.0, -1.5, 0.25],
            wrench: [1.0, -0.0, 3.0, 4.0, 5.0, 6.0],
            unsaturated: Some([9.0; 6]),
            measured: Some(MeasuredState {
                position: [1.0, 2.0, -0.0],
                attitude: [1.0, 0.0, 0.0, 0.0],
                velocity: [0.1; 3],
                angular_velocity: [-0.2; 3],
            }),
            axis_thrust: [2.5; 4],
            fallback: true,
            ..CycleLog::default()
        }
    }

    fn bits<const N: usize>(v: [f64; N]) -> [u64; N] {
        v.map(f64::to_bits)
    }

    #[test]
    fn a_cycle_reads_back_to_the_same_bits_minus_zero_included() {
        let rec = awkward();
        let (mut m, mut buf) = (octohil::Cycle::default(), Vec::new());
        fill_cycle(&mut m, &rec, false);
        encode(&m, &mut buf);
        let back = cycle_of(&octohil::Cycle::decode(&buf[..]).expect("decodes")).expect("whole");
        assert_eq!(bits(back.position_error), bits(rec.position_error));
        assert_eq!(bits(back.wrench), bits(rec.wrench));
        assert_eq!(back.measured, rec.measured);
        assert_eq!(back.unsaturated, rec.unsaturated);
        assert_eq!((back.cycle, back.fallback), (7, true));
    }

    #[test]
    fn a_reused_message_forgets_what_the_next_cycle_lacks() {
        let (mut m, mut buf) = (octohil::Cycle::default(), Vec::new());
        fill_cycle(&mut m, &awkward(), false);
        let plain = CycleLog {
            cycle: 8,
            ..CycleLog::default()
        };
        fill_cycle(&mut m, &plain, true);
        encode(&m, &mut buf);
        let m2 = octohil::Cycle::decode(&buf[..]).expect("decodes");
        assert!(m2.measured.is_none() && m2.unsaturated.is_empty());
        assert!(m2.position_error.is_empty(), "free flight: no errors");
        assert_eq!(cycle_of(&m2).expect("whole").measured, None);
    }

    #[test]
    fn a_cycle_missing_its_wrench_is_refused_with_the_field_named() {
        let m = octohil::Cycle {
            wrench: vec![1.0; 5],
            axis_thrust: vec![0.0; 4],
            ..octohil::Cycle::default()
        };
        let e = cycle_of(&m).expect_err("five values are not a wrench");
        assert!(e.contains("wrench has 5 values"), "{e}");
    }

    #[test]
    fn timing_and_actuators_read_back() {
        let t = CycleTiming {
            wakeup_ns: None,
            link_offset_ns: Some(-5),
            cycle_ns: Some(u64::MAX),
            ..CycleTiming::default()
        };
        let s = CycleStatus {
            stale: 3,
            catch_up: true,
            ..CycleStatus::default()
        };
        let m = timing_message(4, &t, &s);
        let back = octohil::Timing::decode(&m.encode_to_vec()[..]).expect("decodes");
        assert_eq!(timing_of(&back), (t, s));
        let a = Actuators {
            motors: [0.5; 8],
            rotor_speed: [-0.0; 8],
            sensors: SensorSample::from_array([1.0; 12]),
        };
        let mut m = octohil::Actuators::default();
        fill_actuators(&mut m, 4, &a);
        let back = octohil::Actuators::decode(&m.encode_to_vec()[..]).expect("decodes");
        assert_eq!(actuators_of(&back).expect("whole"), a);
    }

    /// The hex lines of the first code block after `## A test vector` in
    /// `logs/SCHEMA.md`, one field a line.
    fn schema_page_vector() -> Vec<u8> {
        let page = include_str!("../SCHEMA.md");
        let after = page.split("## A test vector").nth(1).unwrap_or_default();
        let block = after.split("```").nth(1).unwrap_or_default();
        let hex: String = block.split_whitespace().collect();
        (0..hex.len())
            .step_by(2)
            .filter_map(|i| hex.get(i..i + 2))
            .filter_map(|b| u8::from_str_radix(b, 16).ok())
            .collect()
    }

    #[test]
    fn the_schema_page_s_test_vector_is_what_the_writer_encodes() {
        let rec = CycleLog {
            cycle: 1,
            wrench: [0.0, 0.0, 12.5, 0.0, 0.0, -0.0],
            axis_thrust: [3.125; 4],
            fallback: true,
            ..CycleLog::default()
        };
        let (mut m, mut buf) = (octohil::Cycle::default(), Vec::new());
        fill_cycle(&mut m, &rec, false);
        encode(&m, &mut buf);
        let hex: String = buf.iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(
            schema_page_vector(),
            buf,
            "SCHEMA.md's vector; the writer's: {hex}"
        );
        let words: Vec<&str> = include_str!("../SCHEMA.md").split_whitespace().collect();
        let length = format!("{}", buf.len());
        assert!(
            words.windows(2).any(|w| w == [length.as_str(), "bytes"]),
            "the page gives the vector's length, {length} bytes"
        );
    }

    #[test]
    fn the_foxglove_schemas_are_the_crates_and_name_their_message() {
        for s in [
            schemas::frame_transforms(),
            schemas::scene_update(),
            schemas::log(),
        ] {
            assert!(!s.data.is_empty(), "{} has descriptors", s.name);
        }
        let set = prost_reflect::DescriptorPool::decode(OCTOHIL_DESCRIPTORS).expect("descriptors");
        for s in [
            schemas::RUN_INFO,
            schemas::CYCLE,
            schemas::TIMING,
            schemas::ACTUATORS,
        ] {
            assert!(set.get_message_by_name(s.name).is_some(), "{}", s.name);
        }
    }
}
