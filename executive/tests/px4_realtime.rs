//! A PX4 board in the loop in real time: `octohil run` at 250 Hz over a
//! pseudo-terminal against the stand-in autopilot, the mission checked from
//! the trace. Alone in its binary: a real-time run shares its CPUs with
//! nothing else the tests start.

mod common;

use common::px4::{assert_mission, config, StandIn};
use common::{command, temp};

#[test]
fn over_a_pseudo_terminal_in_real_time_at_250_hz() {
    let config = config("realtime.toml", 250.0, "");
    // As a board would, on a processor of its own: real-time priority on the
    // CPU the executive leaves to the rest (a plain process loses its turns
    // to any load on a 2-vCPU host, and the flight with it).
    let (_board, path) = StandIn::on_pty(&config, &["--priority", "70", "--cpu", "0"]);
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
    // Shown on failure: what the loop and the bridge saw.
    eprintln!("misses {} mavlink {}", json["misses"], json["mavlink"]);
    assert_mission(&std::fs::read_to_string(&trace).expect("trace"), 250.0);
    assert!(
        json["mavlink"]["command_age_us"]["p50"].is_number(),
        "{}",
        json["mavlink"]
    );
}
