//! ArduPilot SITL through its JSON backend, the decisions (pure): which
//! model rotor each servo output drives and how far, what state a servo
//! packet is answered with, which packets are new frames, and the
//! ArduPilot parameters for this vehicle. The UDP side is
//! `io::ardupilot`; the process that runs it is
//! `run::role::ardupilot_bridge`.
//!
//! **Frames.** ArduPilot's `libraries/SITL/SIM_JSON.cpp` sends one servo
//! packet per physics frame and waits for one JSON state back; its
//! `frame_count` moves on only when it accepted a reply. So the packet of
//! frame n+1 is ArduPilot's answer to the state sent for frame n: the
//! bridge sends cycle k's state as the reply to the newest packet, and the
//! next new packet carries the motor commands for cycle k. A repeated
//! `frame_count` means the reply did not arrive: it is answered again with
//! the same state, and nothing steps.
//!
//! **The state.** `timestamp` is the cycle's time `k T` (ArduPilot's clock
//! in lockstep); `imu.gyro` and `imu.accel_body` are the synthesized IMU of
//! `plant::sensors` (FRD, its noise and full scale: the `[mavlink]`
//! keys); `position` and `velocity` are NED from home; `quaternion` is the
//! attitude FRD to NED, `[w, x, y, z]`. ArduPilot makes its magnetometer,
//! barometer and GPS from these itself.

pub mod defaults;
pub mod session;

use io::ardupilot::PhysicsState;
use plant::dual_quaternion::rotate;
use plant::measurement::Measurement;
use plant::ned;
use plant::sensors::ImuSample;

use crate::config::ArdupilotSettings;

/// ArduPilot's OCTAQUAD X, motor 1 to 8 (`AP_MotorsMatrix`): the arm's
/// angle from the nose, clockwise seen from above [deg], and the yaw factor
/// (+1 for a rotor turning anticlockwise seen from above).
pub const OCTAQUAD_X: [(f64, f64); 8] = [
    (45.0, 1.0),
    (-45.0, -1.0),
    (-135.0, 1.0),
    (135.0, -1.0),
    (-45.0, 1.0),
    (45.0, -1.0),
    (135.0, 1.0),
    (-135.0, -1.0),
];

/// The model's motor commands `u ∈ [0, 1]` from ArduPilot's PWM: motor i
/// (`pwm[i]`) on model rotor `motor_map[i]`, `(pwm − min) / (max − min)`
/// held to `[0, 1]`. An output ArduPilot does not drive reads 0 µs: off.
#[must_use]
pub fn motors_from_pwm(pwm: &[u16; 32], settings: &ArdupilotSettings) -> [f64; 8] {
    let (lo, hi) = (
        f64::from(settings.pwm_min_us),
        f64::from(settings.pwm_max_us),
    );
    let mut u = [0.0; 8];
    for (i, &rotor) in settings.motor_map.iter().enumerate() {
        u[rotor] = ((f64::from(pwm[i]) - lo) / (hi - lo)).clamp(0.0, 1.0);
    }
    u
}

/// The PWM that commands `u` (model order), for the project's stand-in and
/// tests: the inverse of [`motors_from_pwm`] to the microsecond.
#[must_use]
pub fn pwm_from_motors(u: &[f64; 8], settings: &ArdupilotSettings) -> [u16; 32] {
    let (lo, hi) = (
        f64::from(settings.pwm_min_us),
        f64::from(settings.pwm_max_us),
    );
    let mut pwm = [0u16; 32];
    for (i, &rotor) in settings.motor_map.iter().enumerate() {
        let us = lo + u[rotor].clamp(0.0, 1.0) * (hi - lo);
        // In [min, max] after the clamp, so within u16.
        pwm[i] = us.round() as u16;
    }
    pwm
}

/// The state ArduPilot is sent for cycle `k` at `rate_hz`: the true pose
/// and velocity in NED, the IMU sample as synthesized.
#[must_use]
pub fn physics_state(k: u64, rate_hz: f64, truth: &Measurement, imu: &ImuSample) -> PhysicsState {
    let velocity = ned::inertial_to_ned(&rotate(&truth.attitude, &truth.velocity));
    let position = ned::inertial_to_ned(&truth.position);
    let q = ned::attitude_to_ned(&truth.attitude);
    PhysicsState {
        timestamp_s: k as f64 / rate_hz,
        gyro_radps: imu.gyro,
        accel_body_mps2: imu.accel,
        position_ned_m: position.into(),
        velocity_ned_mps: velocity.into(),
        quaternion: [q.w, q.i, q.j, q.k],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use plant::rotors::{RotorParams, YAW_SIGN};

    fn settings() -> ArdupilotSettings {
        Config::default()
            .scenario("<default>")
            .expect("the default configuration")
            .ardupilot
    }

    #[test]
    fn each_octaquad_motor_drives_the_model_rotor_at_its_place_turning_its_way() {
        let s = settings();
        let p = RotorParams::default();
        let mut upper = 0;
        for (i, &(angle, yaw)) in OCTAQUAD_X.iter().enumerate() {
            let j = s.motor_map[i];
            let r = p.rotor_position(j);
            // The model's x forward, y left: ArduPilot's angle is clockwise
            // from the nose seen from above, so towards the right (-y).
            let model_angle = (-r.y).atan2(r.x).to_degrees();
            assert!(
                (model_angle - angle).abs() < 1e-9,
                "motor {}: {model_angle} vs {angle}",
                i + 1
            );
            // The model's +1 turns clockwise seen from above.
            assert_eq!(-YAW_SIGN[j], yaw, "motor {} on rotor {}", i + 1, j + 1);
            if i < 4 && j.is_multiple_of(2) {
                upper += 1;
            }
        }
        assert_eq!(upper, 4, "motors 1-4 are the upper rotors");
    }

    #[test]
    fn pwm_maps_to_commands_and_back() {
        let s = settings();
        let mut pwm = [0u16; 32];
        pwm[0] = 1500;
        pwm[1] = 2100;
        pwm[2] = 900;
        pwm[3] = 1250;
        let u = motors_from_pwm(&pwm, &s);
        assert_eq!(u[s.motor_map[0]], 0.5);
        assert_eq!(u[s.motor_map[1]], 1.0);
        assert_eq!(u[s.motor_map[2]], 0.0);
        assert_eq!(u[s.motor_map[3]], 0.25);
        // Undriven outputs (0 µs) are off.
        assert_eq!(u[s.motor_map[7]], 0.0);
        let back = pwm_from_motors(&u, &s);
        assert_eq!(&back[..4], &[1500, 2000, 1000, 1250]);
        assert!(back[8..].iter().all(|&p| p == 0));
    }

    #[test]
    fn at_rest_level_nose_north_the_state_is_ardupilots_frames() {
        use plant::nalgebra::{Quaternion, Vector3};
        // The model's inertial frame is east-north-up; nose north is a
        // quarter turn about z from nose east.
        let north = plant::dual_quaternion::from_rotation_vector(&Vector3::new(
            0.0,
            0.0,
            core::f64::consts::FRAC_PI_2,
        ));
        let truth = Measurement {
            position: Vector3::new(3.0, 2.0, 1.0),
            attitude: north,
            velocity: Vector3::new(0.5, 0.0, 0.0),
            angular_velocity: Vector3::zeros(),
        };
        let imu = ImuSample {
            accel: [0.0, 0.0, -9.81],
            gyro: [0.1, 0.2, 0.3],
            mag: [0.0; 3],
            abs_pressure_hpa: 1000.0,
            pressure_alt_m: 0.0,
            temperature_c: 15.0,
        };
        let s = physics_state(400, 400.0, &truth, &imu);
        assert_eq!(s.timestamp_s, 1.0);
        assert_eq!(s.position_ned_m, [2.0, 3.0, -1.0]);
        // Forward (body x) is north.
        assert!(
            (s.velocity_ned_mps[0] - 0.5).abs() < 1e-15,
            "{:?}",
            s.velocity_ned_mps
        );
        let q = Quaternion::new(
            s.quaternion[0],
            s.quaternion[1],
            s.quaternion[2],
            s.quaternion[3],
        );
        assert!((q.norm() - 1.0).abs() < 1e-12);
        assert!(
            q.i.abs() < 1e-12 && q.j.abs() < 1e-12 && q.k.abs() < 1e-12,
            "{q}"
        );
        assert_eq!(s.gyro_radps, imu.gyro);
        assert_eq!(s.accel_body_mps2, imu.accel);
    }
}
