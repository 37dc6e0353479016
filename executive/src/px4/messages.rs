//! The HIL messages of MAVLink's common dialect, built from the synthesized
//! samples of `plant::sensors` and read back into motor commands.
//!
//! - `HIL_SENSOR` carries `time_usec = (k + 1) T` for cycle k (PX4 treats 0
//!   as invalid, and in lockstep SITL this is its clock), sensor `id` 0,
//!   and `fields_updated` for what is filled: accelerometer, gyroscope,
//!   magnetometer, absolute pressure, pressure altitude, temperature.
//! - `HIL_GPS` and `HIL_STATE_QUATERNION` carry Unix time in µs.
//! - `HIL_ACTUATOR_CONTROLS`: `controls[i]` is PX4's output i+1 in `[0, 1]`
//!   for a motor; it is applied only with the armed bit (128) of `mode` set,
//!   else every motor is 0. Output i drives the model rotor `motor_map[i]`.

use io::mavlink::common::{
    HilSensorUpdatedFlags, MavAutopilot, MavCmd, MavModeFlag, MavResult, MavState, MavType,
    COMMAND_ACK_DATA, COMMAND_LONG_DATA, HEARTBEAT_DATA, HIL_GPS_DATA, HIL_SENSOR_DATA,
    HIL_STATE_QUATERNION_DATA,
};
use io::mavlink::MavMessage;
use plant::motors::MotorCommand;
use plant::sensors::{GpsFix, GroundTruth, ImuSample, FIELDS_UPDATED};

/// `HIL_SENSOR.time_usec` of cycle `k` at `rate_hz`: `(k + 1) T` [µs].
#[must_use]
pub fn sensor_time_usec(k: u64, rate_hz: f64) -> u64 {
    ((k + 1) as f64 * 1e6 / rate_hz).round() as u64
}

/// `HIL_SENSOR` of one sample, every field updated.
#[must_use]
pub fn hil_sensor(time_usec: u64, s: &ImuSample) -> MavMessage {
    hil_sensor_with(time_usec, s, FIELDS_UPDATED)
}

/// `HIL_SENSOR` of one sample with `fields_updated` as given (a sensor
/// fault's lost reading is not marked updated).
#[must_use]
pub fn hil_sensor_with(time_usec: u64, s: &ImuSample, fields_updated: u32) -> MavMessage {
    let f = |x: f64| x as f32;
    MavMessage::HIL_SENSOR(HIL_SENSOR_DATA {
        time_usec,
        xacc: f(s.accel[0]),
        yacc: f(s.accel[1]),
        zacc: f(s.accel[2]),
        xgyro: f(s.gyro[0]),
        ygyro: f(s.gyro[1]),
        zgyro: f(s.gyro[2]),
        xmag: f(s.mag[0]),
        ymag: f(s.mag[1]),
        zmag: f(s.mag[2]),
        abs_pressure: f(s.abs_pressure_hpa),
        diff_pressure: 0.0,
        pressure_alt: f(s.pressure_alt_m),
        temperature: f(s.temperature_c),
        fields_updated: HilSensorUpdatedFlags::from_bits_truncate(fields_updated),
        id: 0,
    })
}

/// `HIL_GPS` of one fix.
#[must_use]
pub fn hil_gps(unix_usec: u64, g: &GpsFix) -> MavMessage {
    MavMessage::HIL_GPS(HIL_GPS_DATA {
        time_usec: unix_usec,
        lat: g.lat_e7,
        lon: g.lon_e7,
        alt: g.alt_mm,
        eph: g.eph,
        epv: g.epv,
        vel: g.vel_cms,
        vn: g.vel_ned_cms[0],
        ve: g.vel_ned_cms[1],
        vd: g.vel_ned_cms[2],
        cog: g.cog_cdeg,
        fix_type: g.fix_type,
        satellites_visible: g.satellites_visible,
        id: 0,
        yaw: 0,
    })
}

/// `HIL_STATE_QUATERNION` of the ground truth.
#[must_use]
pub fn hil_state_quaternion(unix_usec: u64, g: &GroundTruth) -> MavMessage {
    let q = g.attitude.map(|x| x as f32);
    MavMessage::HIL_STATE_QUATERNION(HIL_STATE_QUATERNION_DATA {
        time_usec: unix_usec,
        attitude_quaternion: q,
        rollspeed: g.rates[0] as f32,
        pitchspeed: g.rates[1] as f32,
        yawspeed: g.rates[2] as f32,
        lat: g.lat_e7,
        lon: g.lon_e7,
        alt: g.alt_mm,
        vx: g.vel_ned_cms[0],
        vy: g.vel_ned_cms[1],
        vz: g.vel_ned_cms[2],
        ind_airspeed: 0,
        true_airspeed: 0,
        xacc: g.accel_mg[0],
        yacc: g.accel_mg[1],
        zacc: g.accel_mg[2],
    })
}

/// The simulator's `HEARTBEAT`.
#[must_use]
pub fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GENERIC,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// A board's `HIL_ACTUATOR_CONTROLS`, as received.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controls {
    /// The board's time stamp: in lockstep SITL, the sensor time it answers.
    pub time_usec: u64,
    /// The armed bit of `mode`.
    pub armed: bool,
    /// PX4's outputs 1..16.
    pub outputs: [f32; 16],
}

/// The controls in `m`, if it is a `HIL_ACTUATOR_CONTROLS`.
#[must_use]
pub fn controls(m: &MavMessage) -> Option<Controls> {
    let MavMessage::HIL_ACTUATOR_CONTROLS(c) = m else {
        return None;
    };
    Some(Controls {
        time_usec: c.time_usec,
        armed: c.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
        outputs: c.controls,
    })
}

/// The model's motor commands from `c`: output i to rotor `map[i]`; all 0
/// while disarmed. Values are passed on as sent (the arbiter judges them).
#[must_use]
pub fn motors(c: &Controls, map: &[usize; 8]) -> MotorCommand {
    let mut u = [0.0; 8];
    if c.armed {
        for (i, &rotor) in map.iter().enumerate() {
            u[rotor] = f64::from(c.outputs[i]);
        }
    }
    u
}

/// What a board's `COMMAND_LONG` asks of the simulator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Request {
    /// `MAV_CMD_SET_MESSAGE_INTERVAL`: send message `id` every
    /// `interval_us` (-1: never, 0: the default rate).
    SetInterval {
        /// The message id.
        id: u32,
        /// The interval [µs].
        interval_us: f32,
    },
    /// Anything else: refused as unsupported.
    Other,
}

/// The request in a `COMMAND_LONG` and the `COMMAND_ACK` that answers it.
#[must_use]
pub fn answer(c: &COMMAND_LONG_DATA, sender: (u8, u8)) -> (Request, MavMessage) {
    let (request, result) = match c.command {
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => (
            Request::SetInterval {
                id: c.param1 as u32,
                interval_us: c.param2,
            },
            MavResult::MAV_RESULT_ACCEPTED,
        ),
        _ => (Request::Other, MavResult::MAV_RESULT_UNSUPPORTED),
    };
    let ack = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command: c.command,
        result,
        progress: 0,
        result_param2: 0,
        target_system: sender.0,
        target_component: sender.1,
    });
    (request, ack)
}

#[cfg(test)]
mod tests {
    use super::*;
    use io::mavlink::common::HIL_ACTUATOR_CONTROLS_DATA;

    fn controls_message(armed: bool) -> MavMessage {
        let mut c = HIL_ACTUATOR_CONTROLS_DATA {
            time_usec: 8000,
            mode: if armed {
                MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
                    | MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            } else {
                MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            },
            ..Default::default()
        };
        for (i, v) in c.controls.iter_mut().take(8).enumerate() {
            *v = 0.1 * (i + 1) as f32;
        }
        MavMessage::HIL_ACTUATOR_CONTROLS(c)
    }

    #[test]
    fn the_motor_map_puts_outputs_on_rotors() {
        let c = controls(&controls_message(true)).expect("controls");
        let identity = [0, 1, 2, 3, 4, 5, 6, 7];
        let u = motors(&c, &identity);
        assert!((u[0] - 0.1).abs() < 1e-6 && (u[7] - 0.8).abs() < 1e-6);
        // Output 1 to rotor 8, output 8 to rotor 1.
        let swapped = [7, 1, 2, 3, 4, 5, 6, 0];
        let v = motors(&c, &swapped);
        assert!((v[7] - 0.1).abs() < 1e-6 && (v[0] - 0.8).abs() < 1e-6);
    }

    #[test]
    fn disarmed_controls_turn_nothing() {
        let c = controls(&controls_message(false)).expect("controls");
        assert!(!c.armed);
        assert_eq!(motors(&c, &[0, 1, 2, 3, 4, 5, 6, 7]), [0.0; 8]);
        assert!(controls(&heartbeat()).is_none());
    }

    #[test]
    fn sensor_time_is_never_zero_and_counts_periods() {
        assert_eq!(sensor_time_usec(0, 250.0), 4000);
        assert_eq!(sensor_time_usec(249, 250.0), 1_000_000);
        assert_eq!(sensor_time_usec(0, 1000.0), 1000);
    }

    #[test]
    fn set_message_interval_is_accepted_and_others_refused() {
        let ask = COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            param1: 115.0,
            param2: 5000.0,
            ..Default::default()
        };
        let (r, ack) = answer(&ask, (1, 1));
        assert_eq!(
            r,
            Request::SetInterval {
                id: 115,
                interval_us: 5000.0
            }
        );
        let MavMessage::COMMAND_ACK(a) = ack else {
            panic!("an ack")
        };
        assert_eq!(a.result, MavResult::MAV_RESULT_ACCEPTED);
        let other = COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            ..Default::default()
        };
        let (r, ack) = answer(&other, (1, 1));
        assert_eq!(r, Request::Other);
        let MavMessage::COMMAND_ACK(a) = ack else {
            panic!("an ack")
        };
        assert_eq!(a.result, MavResult::MAV_RESULT_UNSUPPORTED);
    }

    #[test]
    fn a_sample_goes_out_with_its_fields_and_id_0() {
        let s = ImuSample {
            accel: [0.0, 0.0, -9.81],
            gyro: [0.01, 0.0, 0.0],
            mag: [0.2, 0.0, 0.4],
            abs_pressure_hpa: 955.0,
            pressure_alt_m: 488.0,
            temperature_c: 11.8,
        };
        let MavMessage::HIL_SENSOR(m) = hil_sensor(4000, &s) else {
            panic!("a sensor message")
        };
        assert_eq!((m.time_usec, m.id, m.zacc), (4000, 0, -9.81));
        assert_eq!(m.fields_updated.bits(), 0x1BFF);
    }
}
