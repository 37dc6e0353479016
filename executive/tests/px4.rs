//! A PX4 board in the loop, end to end: `octohil run` with the MAVLink
//! bridge, against `octohil board --role autopilot` (the stand-in that
//! connects as PX4 does), in free flight over the ground plane.
//!
//! The mission the stand-in flies (arm, take off to 2 m, fly 3 m east,
//! hover 5 s, land, disarm) is checked from the run's trace, whose
//! free-flight columns carry the true position (x east, y north, z up) and
//! the motor commands: over TCP in lockstep twice with the same trace (and
//! once more through a garbled stream, which must change nothing), over a
//! pseudo-terminal in real time at 250 Hz; a board that boots silently
//! keeps the motors off; a board that falls silent gets the fallback.

mod common;

use std::io::BufRead as _;
use std::process::{Child, Stdio};

use common::{command, temp};

/// Free flight at `rate_hz` for 20 s, no ground station (a test must not
/// send to a real QGroundControl), with `extra` lines appended.
fn config(name: &str, rate_hz: f64, extra: &str) -> String {
    let path = temp(name);
    let text = format!(
        "[scenario]\nkind = \"free\"\nrate_hz = {rate_hz:.1}\nduration_s = 20.0\n[mavlink]\nground_station = \"\"\n{extra}"
    );
    std::fs::write(&path, text).expect("config written");
    path.display().to_string()
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

/// The stand-in on `link`, and the first line it printed.
struct StandIn {
    child: Child,
    first_line: String,
}

impl StandIn {
    fn start(link: &str, config: &str, extra: &[&str]) -> Self {
        let mut child = command()
            .args([
                "board",
                "--role",
                "autopilot",
                "--link",
                link,
                "--config",
                config,
            ])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("the stand-in starts");
        let mut first_line = String::new();
        std::io::BufReader::new(child.stdout.take().expect("stdout"))
            .read_line(&mut first_line)
            .expect("the stand-in says where it is");
        Self { child, first_line }
    }

    /// A stand-in on a new pseudo-terminal, and its path.
    fn on_pty(config: &str, extra: &[&str]) -> (Self, String) {
        let s = Self::start("mavlink+serial:pty", config, extra);
        let path = s
            .first_line
            .trim()
            .trim_start_matches("autopilot on ")
            .to_string();
        assert!(path.starts_with("/dev/pts/"), "{:?}", s.first_line);
        (s, path)
    }
}

impl Drop for StandIn {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `octohil run` against a stand-in started on the same TCP port; the
/// JSON and the trace.
fn lockstep_over_tcp(
    config: &str,
    name: &str,
    stand_in: &[&str],
    run: &[&str],
) -> (serde_json::Value, String) {
    let link = format!("mavlink+tcp:127.0.0.1:{}", free_port());
    let trace = temp(&format!("{name}.csv"));
    // The stand-in keeps trying to connect until octohil listens.
    let board_link = link.clone();
    let board_config = config.to_string();
    let extra: Vec<String> = stand_in.iter().map(|s| (*s).to_string()).collect();
    let board = std::thread::spawn(move || {
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        StandIn::start(&board_link, &board_config, &extra)
    });
    let out = command()
        .args([
            "run",
            "--afap",
            "--json",
            "--config",
            config,
            "--controller-link",
            &link,
        ])
        .args(["--trace", &trace.display().to_string()])
        .args(run)
        .output()
        .expect("octohil run starts");
    drop(board.join().expect("the stand-in thread"));
    let json = common::json(&out);
    (json, std::fs::read_to_string(&trace).expect("the trace"))
}

/// The trace's rows as (t, position, first motor command).
fn flight(trace: &str) -> Vec<(f64, [f64; 3], f64)> {
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (t, x, y, z, u1) = (at("t"), at("x"), at("y"), at("z"), at("u1"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.parse().expect("a number")).collect();
            (v[t], [v[x], v[y], v[z]], v[u1])
        })
        .collect()
}

/// Checks the mission: up to 2 m, 3 m east, 5 s of hover within 0.1 m of
/// (3, 0, 2), back on the ground with the motors off.
fn assert_mission(trace: &str, rate_hz: f64) {
    let rows = flight(trace);
    let top = rows.iter().map(|r| r.1[2]).fold(f64::MIN, f64::max);
    assert!((1.95..2.1).contains(&top), "highest point {top} m");
    let mut longest = 0usize;
    let mut run = 0usize;
    for (_, p, _) in &rows {
        let d = ((p[0] - 3.0).powi(2) + p[1].powi(2) + (p[2] - 2.0).powi(2)).sqrt();
        run = if d < 0.1 { run + 1 } else { 0 };
        longest = longest.max(run);
    }
    assert!(
        longest as f64 / rate_hz >= 5.0,
        "hovered {} s within 0.1 m",
        longest as f64 / rate_hz
    );
    let (_, end, u) = rows.last().copied().expect("rows");
    assert!(
        (end[0] - 3.0).abs() < 0.1 && end[1].abs() < 0.1,
        "landed at {end:?}"
    );
    assert_eq!(end[2], 0.0, "on the ground, not in it");
    assert_eq!(u, 0.0, "disarmed");
}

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
fn over_a_pseudo_terminal_in_real_time_at_250_hz() {
    let config = config("realtime.toml", 250.0, "");
    let (_board, path) = StandIn::on_pty(&config, &[]);
    let trace = temp("realtime.csv");
    let out = command()
        .args(["run", "--json", "--config", &config])
        .args(["--controller-link", &format!("mavlink+serial:{path}")])
        .args(["--trace", &trace.display().to_string()])
        .output()
        .expect("octohil run starts");
    let json = common::json(&out);
    assert_eq!(json["outcome"], "completed", "{json}");
    assert_eq!(json["mode"], "realtime");
    assert_mission(&std::fs::read_to_string(&trace).expect("trace"), 250.0);
    assert!(
        json["mavlink"]["command_age_us"]["p50"].is_number(),
        "{}",
        json["mavlink"]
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
    let a = on_ground.sensors.accel;
    assert!(
        a[0].abs() < 1e-9 && a[1].abs() < 1e-9 && (a[2] + 9.81).abs() < 1e-6,
        "{a:?}"
    );
    assert!((on_ground.sensors.pressure_alt_m - 488.0).abs() < 1e-3);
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
        while !run_over.load(std::sync::atomic::Ordering::Relaxed) {
            let Ok((n, from)) = gcs.recv_from(&mut buf) else {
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
    assert!(
        heard.contains(&(1, 0)),
        "the board's HEARTBEAT reached the ground station: {heard:?}"
    );
    let forwarded = &json["mavlink"]["forwarded"];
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
