//! A PX4 board in the loop, end to end: `octohil run` with the MAVLink
//! bridge, against `octohil board --role autopilot` (the stand-in that
//! connects as PX4 does), in free flight over the ground plane.
//!
//! The mission the stand-in flies (arm, take off to 2 m, fly 3 m east,
//! hover 5 s, land, disarm) is checked from the run's trace, whose
//! free-flight columns carry the true position (x east, y north, z up) and
//! the motor commands: over TCP in lockstep twice with the same trace (and
//! once more through a garbled stream, which must change nothing); a board
//! that boots silently keeps the motors off; a board that falls silent gets
//! the fallback; a ground station hears the board. The real-time flight over
//! a pseudo-terminal is `px4_realtime.rs`, a binary of its own, so that no
//! other run shares the CPUs with it.

mod common;

use common::px4::{assert_mission, config, flight, lockstep_over_tcp};
use common::temp;

#[test]
fn over_tcp_in_lockstep_the_mission_flies_twice_alike_and_garbling_changes_nothing() {
    let config = config("lockstep.toml", 250.0, "");
    let log = temp("first.mcap");
    let log_arg = log.display().to_string();
    let (first, trace) = lockstep_over_tcp(&config, "first", &[], &["--log", &log_arg]);
    assert_eq!(first["outcome"], "completed", "{first}");
    assert_eq!(first["scenario"], "free");
    assert!(
        first["position"].is_null() && first["attitude"].is_null(),
        "no tracking in free flight"
    );
    assert_mission(&trace, 250.0);
    let m = &first["mavlink"];
    assert_eq!(m["messages"]["hil_sensor"], 5000, "{m}");
    assert_eq!(m["messages"]["hil_actuator_controls"], 5000, "{m}");
    assert_eq!(m["garbled"], 0, "{m}");
    assert_eq!(first["allocations"]["controller"], 0);
    assert_eq!(first["allocations"]["executive"], 0);
    assert_log_has_the_actuators(&log);
    let (_, again) = lockstep_over_tcp(&config, "again", &[], &[]);
    assert!(trace == again, "two lockstep runs give the same trace");
    let (garbled, through_noise) =
        lockstep_over_tcp(&config, "garbled", &["--garble-every", "7"], &[]);
    assert!(
        garbled["mavlink"]["garbled"]
            .as_u64()
            .is_some_and(|n| n >= 700),
        "{}",
        garbled["mavlink"]
    );
    assert!(
        trace == through_noise,
        "damaged answers are dropped, never applied"
    );
}

#[test]
fn nothing_reaches_the_plant_before_the_first_command() {
    let config = config("boot.toml", 250.0, "");
    let (json, trace) = lockstep_over_tcp(&config, "boot", &["--boot-silence", "0.5"], &[]);
    assert_eq!(json["outcome"], "completed", "{json}");
    assert_eq!(
        json["misses"]["fallback_applied"], 0,
        "booting is not a miss"
    );
    let rows = flight(&trace);
    for (t, p, u) in rows.iter().take_while(|r| r.0 < 0.5) {
        assert_eq!(
            (*u, p[2]),
            (0.0, 0.0),
            "at {t} s the motors are off and the vehicle down"
        );
    }
    assert_mission(&trace, 250.0);
}

#[test]
fn a_board_that_falls_silent_gets_the_fallback_and_the_run_says_so() {
    let config = config(
        "silent.toml",
        250.0,
        "[executive]\nsupervision_timeout_s = 0.2\n",
    );
    let (json, _) = lockstep_over_tcp(
        &config,
        "silent",
        &["--silent-after", "6"],
        &["--stop-after", "5"],
    );
    assert_eq!(json["stop_reason"], "too_many_misses", "{json}");
    let events = json["events"].as_array().expect("events");
    let fallback = events
        .iter()
        .find(|e| e["kind"] == "fallback_applied")
        .expect("a fallback event");
    let cycle = fallback["cycle"].as_u64().expect("its cycle");
    assert!(
        fallback["detail"]
            .as_str()
            .is_some_and(|d| d.contains("board is silent")),
        "{fallback}"
    );
    assert_eq!(
        cycle, 1499,
        "the first cycle without an answer (6 s at 250 Hz is cycle 1499's sample)"
    );
}

/// The log's `/octohil/actuators`: on the ground before arming the board
/// read about -9.81 m/s² on FRD z with the motors off; climbing at 2 s, it
/// commanded the rotors.
fn assert_log_has_the_actuators(path: &std::path::Path) {
    let log = logs::RunLog::read(path).expect("the log reads");
    assert!(log.info.motor_level);
    let on_ground = log.cycles[100].actuators.expect("cycle 100 has actuators");
    assert_eq!(on_ground.motors, [0.0; 8]);
    // Within 6 sigma of the default sensor noise (a 1-m height is 0.12 hPa).
    let noise = plant::sensors::SensorNoise::MEMS;
    let a = on_ground.sensors.accel;
    let within = 6.0 * noise.accel_mps2;
    assert!(
        a[0].abs() < within && a[1].abs() < within && (a[2] + 9.81).abs() < within,
        "{a:?}"
    );
    let metres = 6.0 * noise.baro_hpa / 0.12;
    assert!((on_ground.sensors.pressure_alt_m - 488.0).abs() < metres);
    let still = log.cycles[101].actuators.expect("cycle 101 has actuators");
    assert_ne!(still.sensors.accel, a, "the noise changes every sample");
    let climbing = log.cycles[500].actuators.expect("cycle 500 has actuators");
    assert!(
        climbing.motors.iter().all(|&u| u > 0.2),
        "{:?}",
        climbing.motors
    );
    assert!(
        climbing.rotor_speed.iter().all(|&w| w > 200.0),
        "{:?}",
        climbing.rotor_speed
    );
}

#[test]
fn a_ground_station_hears_the_board_and_is_heard() {
    use io::mavlink::frame::{write_v2, Scanned, Scanner, MAX_FRAME};
    use io::mavlink::{MavHeader, MavMessage};
    let gcs = std::net::UdpSocket::bind("127.0.0.1:0").expect("a UDP port");
    gcs.set_read_timeout(Some(std::time::Duration::from_millis(200)))
        .expect("a timeout");
    let addr = gcs.local_addr().expect("its address");
    let config = config("gcs.toml", 250.0, "");
    let text = std::fs::read_to_string(&config).expect("config").replace(
        "ground_station = \"\"",
        &format!("ground_station = \"{addr}\""),
    );
    std::fs::write(&config, text).expect("config");
    // The ground station: collects what reaches it, answers each datagram
    // with a HEARTBEAT of its own (system 255, as QGroundControl).
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let run_over = std::sync::Arc::clone(&done);
    let listener = std::thread::spawn(move || {
        let mut heard = Vec::new();
        let mut buf = [0u8; 2048];
        let mut out = [0u8; MAX_FRAME];
        let header = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 0,
        };
        let beat = MavMessage::HEARTBEAT(Default::default());
        // Stops only once the run is over and a read has timed out, so
        // what was buffered before the end is still heard: a listener
        // starved of the CPU during a short run must not hear nothing.
        loop {
            let Ok((n, from)) = gcs.recv_from(&mut buf) else {
                if run_over.load(std::sync::atomic::Ordering::Relaxed) {
                    break;
                }
                continue;
            };
            let mut s = Scanner::new();
            s.push(&buf[..n]);
            while let Some(found) = s.next_frame() {
                if let Scanned::Frame(f) = found {
                    heard.push((f.header.system_id, f.message_id));
                }
            }
            let len = write_v2(&mut out, header, &beat);
            let _ = gcs.send_to(&out[..len], from);
        }
        heard
    });
    let (json, _) = lockstep_over_tcp(&config, "gcs", &[], &["--duration", "3"]);
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    let heard = listener.join().expect("the listener");
    let forwarded = &json["mavlink"]["forwarded"];
    assert!(
        heard.contains(&(1, 0)),
        "the board's HEARTBEAT reached the ground station: heard {heard:?}, bridge {}",
        json["mavlink"]
    );
    assert!(
        forwarded["to_ground_station"]
            .as_u64()
            .is_some_and(|n| n >= 1),
        "{forwarded}"
    );
    assert!(
        forwarded["from_ground_station"]
            .as_u64()
            .is_some_and(|n| n >= 1),
        "{forwarded}"
    );
}
