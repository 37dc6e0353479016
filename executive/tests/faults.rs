//! The fault schedule through the real commands: `sim`, `run --afap` (the
//! separate processes) and `replay`. A rotor stopped at 2 s in the paper's
//! scenario leaves everything before it as it was and changes what comes
//! after, says so in an event and in `faults`, and replays bit for bit; a
//! wind fault pushes the vehicle and is reported.

mod common;

use common::{octohil, temp};
use serde_json::Value;

const ROTOR_3_AT_2_S: &str =
    "[[faults]]\nkind = \"rotor\"\nat_s = 2.0\nrotor = 3\nefficiency = 0.0\n";

fn config(name: &str, faults: &str) -> String {
    let path = temp(name);
    std::fs::write(&path, format!("[scenario]\nduration_s = 3.0\n{faults}")).expect("written");
    path.display().to_string()
}

fn json_of(args: &[&str]) -> Value {
    let out = octohil(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn trace_rows(path: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .expect("the trace")
        .lines()
        .skip(1)
        .map(str::to_string)
        .collect()
}

#[test]
fn a_rotor_stopped_at_2_s_changes_only_what_comes_after_and_says_so() {
    let (healthy, faulty) = (temp("healthy.csv"), temp("faulty.csv"));
    let plain = config("plain.toml", "");
    let rotor = config("rotor.toml", ROTOR_3_AT_2_S);
    let h = json_of(&[
        "sim",
        "--config",
        &plain,
        "--json",
        "--trace",
        healthy.to_str().expect("utf-8"),
    ]);
    let f = json_of(&[
        "sim",
        "--config",
        &rotor,
        "--json",
        "--trace",
        faulty.to_str().expect("utf-8"),
    ]);
    assert!(h.get("faults").is_none(), "no faults, no key: {h}");
    let fault = &f["faults"][0];
    assert_eq!(fault["kind"], "rotor");
    assert_eq!(fault["rotor"], 3);
    assert_eq!(fault["started_cycle"], 2000, "{fault}");
    assert!(fault["ended_cycle"].is_null());
    let (a, b) = (trace_rows(&healthy), trace_rows(&faulty));
    assert_eq!(a.len(), b.len());
    // Cycle k's row is the state at t_k: the same through cycle 2000, whose
    // integration is the first the fault acts on.
    assert_eq!(a[..=2000], b[..=2000]);
    assert_ne!(a[2001], b[2001]);
    assert_ne!(h["position"], f["position"], "the tracking figures change");
    // The command line's short form is the same fault.
    let flag = json_of(&[
        "sim",
        "--config",
        &plain,
        "--json",
        "--fault",
        "rotor:3:0@2",
    ]);
    assert_eq!(flag["position"], f["position"]);
    assert_eq!(flag["faults"], f["faults"]);
    let bad = octohil(&["sim", "--config", &plain, "--fault", "rotor:9:0@2"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("faults[0].rotor"));
}

#[test]
fn in_the_real_run_the_fault_is_an_event_in_the_report_and_replays_bit_for_bit() {
    let rotor = config("rotor-run.toml", ROTOR_3_AT_2_S);
    let log = temp("rotor.mcap");
    let log = log.to_str().expect("utf-8");
    let r = json_of(&[
        "run", "--afap", "--config", &rotor, "--json", "--quiet", "--log", log,
    ]);
    assert_eq!(r["faults"][0]["started_cycle"], 2000, "{r}");
    let events = r["events"].as_array().expect("events");
    let started = events
        .iter()
        .find(|e| e["kind"] == "fault_started")
        .expect("a fault_started event");
    assert_eq!(started["cycle"], 2000, "{started}");
    assert_eq!(started["detail"], "rotor 3 loses thrust");
    // The same figures as sim's: one loop, two ways of running it.
    let s = json_of(&["sim", "--config", &rotor, "--json"]);
    assert_eq!(r["position"], s["position"]);
    let replay = json_of(&["replay", log, "--json"]);
    assert_eq!(replay["replay"]["identical"], true, "{replay}");
    let read = logs::RunLog::read(std::path::Path::new(log)).expect("the log");
    let efficiency = |k: usize| {
        read.cycles[k]
            .environment
            .expect("every cycle")
            .rotor_efficiency
    };
    assert_eq!(efficiency(1999), [1.0; 8]);
    assert_eq!(efficiency(2000), [1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
}

#[test]
fn a_steady_wind_pushes_the_tracking_off_and_is_reported() {
    let calm = config("calm.toml", "");
    let windy = config(
        "wind.toml",
        "[[faults]]\nkind = \"wind\"\nat_s = 1.0\nuntil_s = 2.5\nvelocity_mps = [0.0, 5.0, 0.0]\nturbulence = \"moderate\"\n",
    );
    let (calm_log, windy_log) = (temp("calm.mcap"), temp("windy.mcap"));
    let c = json_of(&[
        "sim",
        "--config",
        &calm,
        "--json",
        "--log",
        calm_log.to_str().expect("utf-8"),
    ]);
    let w = json_of(&[
        "sim",
        "--config",
        &windy,
        "--json",
        "--log",
        windy_log.to_str().expect("utf-8"),
    ]);
    let fault = &w["faults"][0];
    assert_eq!(fault["kind"], "wind");
    assert_eq!(fault["turbulence"], "moderate");
    assert_eq!(
        (
            fault["started_cycle"].as_u64(),
            fault["ended_cycle"].as_u64()
        ),
        (Some(1000), Some(2500))
    );
    assert_eq!(w["outcome"], "completed");
    assert_ne!(c["position"], w["position"]);
    // The same seed, the same gusts.
    let again = json_of(&["sim", "--config", &windy, "--json"]);
    assert_eq!(w["position"], again["position"]);
    // /octohil/environment: every cycle of a run with faults, still air
    // outside the window, the wind about 5 m/s north inside it.
    let calm = logs::RunLog::read(&calm_log).expect("the calm log");
    assert!(
        calm.cycles.iter().all(|c| c.environment.is_none()),
        "no faults, no channel"
    );
    let windy = logs::RunLog::read(&windy_log).expect("the windy log");
    let env = |k: usize| windy.cycles[k].environment.expect("every cycle");
    assert_eq!(env(500).wind, [0.0; 3]);
    assert_eq!(env(500).rotor_efficiency, [1.0; 8]);
    let inside: Vec<[f64; 3]> = (1100..2500).map(|k| env(k).wind).collect();
    let mean_y = inside.iter().map(|w| w[1]).sum::<f64>() / inside.len() as f64;
    assert!((mean_y - 5.0).abs() < 3.0, "mean northward wind {mean_y}");
    assert!(inside.windows(2).any(|p| p[0] != p[1]), "the gusts move");
    assert_eq!(env(2600).wind, [0.0; 3]);
}

/// The PX4 stand-in's mission (arm, 2 m up, 3 m east, hover 5 s, land) in
/// lockstep with `faults` appended to its configuration: the flight as
/// (t, position, first motor), and run's JSON.
fn mission_with(name: &str, faults: &str) -> (Value, Vec<(f64, [f64; 3], f64)>) {
    let config = common::px4::config(name, 250.0, faults);
    let (json, trace) = common::px4::lockstep_over_tcp(&config, name, &[], &[]);
    (json, common::px4::flight(&trace))
}

/// The flight's positions from `from_s` to `to_s`.
fn window(rows: &[(f64, [f64; 3], f64)], from_s: f64, to_s: f64) -> Vec<[f64; 3]> {
    rows.iter()
        .filter(|r| r.0 >= from_s && r.0 < to_s)
        .map(|r| r.1)
        .collect()
}

#[test]
fn the_px4_stand_in_flies_its_mission_with_a_rotor_of_a_pair_stopped_and_in_a_wind() {
    let (clean, calm) = mission_with("calm", "");
    // Rotor 2, the lower of the front-left pair, stops for good at 8 s.
    let (broken, one_off) = mission_with(
        "rotor-off",
        "[[faults]]\nkind = \"rotor\"\nat_s = 8.0\nrotor = 2\nefficiency = 0.0\n",
    );
    // A steady 3 m/s wind from the south (blowing north, +y) all along.
    let (windy, blown) = mission_with(
        "wind",
        "[[faults]]\nkind = \"wind\"\nat_s = 0.0\nvelocity_mps = [0.0, 3.0, 0.0]\n",
    );
    for j in [&clean, &broken, &windy] {
        assert_eq!(j["outcome"], "completed", "{j}");
    }
    assert_eq!(
        broken["faults"][0]["started_cycle"], 2000,
        "{}",
        broken["faults"]
    );
    // Calm: the mission as ever.
    let last = calm.last().expect("rows").1;
    assert!(
        (last[0] - 3.0).abs() < 0.1 && last[2].abs() < 1e-6,
        "{last:?}"
    );
    // The motor-level fault acts from its cycle on: the same flight before
    // 8 s (cycle 2000 at 250 Hz), another after it. The stand-in's
    // allocation knows nothing of the fault, and it loses the vehicle.
    assert_eq!(calm[..=2000], one_off[..=2000]);
    assert_ne!(calm[2001..2100], one_off[2001..2100]);
    // The wind: the stand-in's position loop has no integral term, so the
    // vehicle holds off its set point downwind (north, +y) while it hovers
    // on the climb's waypoint; its mission waits to be within 0.1 m of it.
    let mean_y = |p: &[[f64; 3]]| p.iter().map(|q| q[1]).sum::<f64>() / p.len() as f64;
    let hover = window(&blown, 9.0, 12.0);
    assert!(mean_y(&hover) > 0.2, "drifted {} m north", mean_y(&hover));
    let across = hover.iter().map(|q| q[0].abs()).fold(0.0, f64::max);
    assert!(across < 0.1 * mean_y(&hover), "across the wind: {across} m");
    assert_eq!(windy["faults"][0]["kind"], "wind");
}

#[test]
fn a_px4_board_is_sent_the_frozen_gyro_inside_the_window_and_the_live_one_after() {
    let config = common::px4::config(
        "gyro-freeze.toml",
        250.0,
        "[[faults]]\nkind = \"sensor\"\nat_s = 3.0\nuntil_s = 4.0\nsensor = \"gyro\"\nmode = \"freeze\"\n",
    );
    let log = temp("gyro-freeze.mcap");
    let log_arg = log.display().to_string();
    let (json, _) =
        common::px4::lockstep_over_tcp(&config, "gyro-freeze", &[], &["--log", &log_arg]);
    assert_eq!(json["faults"][0]["sensor"], "gyro", "{}", json["faults"]);
    assert_eq!(json["faults"][0]["mode"], "freeze");
    let run = logs::RunLog::read(&log).expect("the log reads");
    let gyro = |k: usize| {
        run.cycles[k]
            .actuators
            .expect("a motor-level cycle")
            .sensors
            .gyro
    };
    // What the board was sent, as the log keeps it: cycles 750-999 hold
    // cycle 750's sample; noise moves it on either side.
    for k in 751..1000 {
        assert_eq!(gyro(k), gyro(750), "cycle {k}");
    }
    assert_ne!(gyro(749), gyro(748));
    assert_ne!(gyro(1000), gyro(750));
    assert_ne!(gyro(1001), gyro(1000));
}

#[test]
fn a_px4_board_loses_its_gps_fix_over_the_window_and_has_it_again_after() {
    let config = common::px4::config(
        "gps-loss.toml",
        250.0,
        "[[faults]]\nkind = \"sensor\"\nat_s = 4.0\nuntil_s = 6.0\nsensor = \"gps\"\nmode = \"loss\"\n",
    );
    let (json, _) = common::px4::lockstep_over_tcp(&config, "gps-loss", &[], &[]);
    assert_eq!(json["outcome"], "completed", "{json}");
    assert_eq!(json["faults"][0]["sensor"], "gps");
    // The stand-in says when HIL_GPS's fix type changes: a fix from the
    // first message, none from the window's first GPS sample (at most a
    // GPS period, 0.1 s, in) to its end, and a fix again after.
    let said = common::px4::stand_in_said("gps-loss");
    let changes: Vec<(f64, &str)> = said
        .lines()
        .filter_map(|l| l.strip_prefix("octohil autopilot: t = "))
        .filter_map(|l| l.split_once(" s: "))
        .filter(|(_, what)| what.starts_with("GPS"))
        .map(|(t, what)| (t.parse().expect("a time"), what))
        .collect();
    assert_eq!(changes.len(), 3, "{said}");
    assert_eq!(changes[0].1, "GPS fix");
    assert!(changes[0].0 < 0.2, "{changes:?}");
    assert_eq!(changes[1].1, "GPS fix lost");
    assert!((4.0..4.1).contains(&changes[1].0), "{changes:?}");
    assert_eq!(changes[2].1, "GPS fix");
    assert!((6.0..6.1).contains(&changes[2].0), "{changes:?}");
}

#[test]
fn a_frozen_measured_pose_is_replayed_as_the_plant_drew_it() {
    let frozen = config(
        "pose.toml",
        "[[faults]]\nkind = \"sensor\"\nat_s = 1.0\nuntil_s = 1.5\nsensor = \"pose\"\nmode = \"freeze\"\n",
    );
    let log = temp("pose.mcap");
    let log = log.to_str().expect("utf-8");
    let r = json_of(&[
        "run", "--afap", "--config", &frozen, "--json", "--quiet", "--log", log,
    ]);
    assert_eq!(r["outcome"], "completed", "{r}");
    assert_eq!(r["faults"][0]["sensor"], "pose");
    let plain = config("pose-plain.toml", "");
    let p = json_of(&["sim", "--config", &plain, "--json"]);
    assert_ne!(
        r["force_variance"], p["force_variance"],
        "the controller saw a held pose"
    );
    // replay draws each measured state again, faults included, and checks
    // it against the one the plant process logged.
    let replay = json_of(&["replay", log, "--json"]);
    assert_eq!(replay["replay"]["identical"], true, "{replay}");
}

#[test]
fn a_cut_controller_link_in_real_time_costs_its_cycles_and_control_resumes() {
    // A board on a pseudo-terminal, the controller's link cut for 200 ms.
    let config = config(
        "cut.toml",
        "[[faults]]\nkind = \"link\"\nat_s = 0.8\nuntil_s = 1.0\nlink = \"controller\"\n",
    );
    let rate = ["--rate", "250", "--duration", "2"];
    let board = common::Board::start(&[&rate[..], &["--config", &config]].concat());
    let link = board.link();
    let mut args = vec![
        "run",
        "--json",
        "--quiet",
        "--config",
        &config,
        "--controller-link",
        &link,
    ];
    args.extend(rate);
    let r = json_of(&args);
    assert_eq!(r["outcome"], "completed", "{r}");
    let fault = &r["faults"][0];
    assert_eq!(
        (fault["kind"].as_str(), fault["link"].as_str()),
        (Some("link"), Some("controller"))
    );
    assert_eq!(
        (
            fault["started_cycle"].as_u64(),
            fault["ended_cycle"].as_u64()
        ),
        (Some(200), Some(250))
    );
    // Every cycle of the window went unanswered, whatever else the host's
    // load cost.
    let late = r["misses"]["controller_late"].as_u64().expect("misses");
    assert!(late >= 50, "{} late, {}", late, r["misses"]);
    let events = r["events"].as_array().expect("events");
    let at = |kind: &str| {
        events
            .iter()
            .filter(|e| e["kind"] == kind)
            .filter_map(|e| e["cycle"].as_u64())
            .collect::<Vec<_>>()
    };
    assert_eq!(at("fault_started"), [200]);
    assert_eq!(at("fault_ended"), [250]);
    assert!(
        at("control_resumed").iter().any(|&c| c >= 250),
        "{events:?}"
    );
}

#[test]
fn a_slowed_controller_link_in_real_time_makes_its_window_late_and_control_resumes() {
    // 5 ms on every state at 250 Hz: past the 3.2-ms deadline, so each
    // cycle of the 0.5-s window is answered late; the process controller.
    let config = config(
        "slow.toml",
        "[[faults]]\nkind = \"link\"\nat_s = 0.5\nuntil_s = 1.0\nlink = \"controller\"\ndelay_ms = 5.0\n",
    );
    let r = json_of(&[
        "run",
        "--json",
        "--quiet",
        "--config",
        &config,
        "--rate",
        "250",
        "--duration",
        "2",
    ]);
    assert_eq!(r["outcome"], "completed", "{r}");
    let fault = &r["faults"][0];
    assert_eq!(fault["delay_ms"], 5.0, "{fault}");
    assert_eq!(
        (
            fault["started_cycle"].as_u64(),
            fault["ended_cycle"].as_u64()
        ),
        (Some(125), Some(250))
    );
    let late = r["misses"]["controller_late"].as_u64().expect("misses");
    assert!(late >= 125, "{} late, {}", late, r["misses"]);
    let events = r["events"].as_array().expect("events");
    assert!(
        events
            .iter()
            .any(|e| e["kind"] == "fault_ended" && e["cycle"] == 250),
        "{events:?}"
    );
    assert!(
        events.iter().any(
            |e| e["kind"] == "control_resumed" && e["cycle"].as_u64().is_some_and(|c| c >= 250)
        ),
        "{events:?}"
    );
}
