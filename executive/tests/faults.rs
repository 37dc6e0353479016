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
}

#[test]
fn a_steady_wind_pushes_the_tracking_off_and_is_reported() {
    let calm = config("calm.toml", "");
    let windy = config(
        "wind.toml",
        "[[faults]]\nkind = \"wind\"\nat_s = 1.0\nuntil_s = 2.5\nvelocity_mps = [0.0, 5.0, 0.0]\nturbulence = \"moderate\"\n",
    );
    let c = json_of(&["sim", "--config", &calm, "--json"]);
    let w = json_of(&["sim", "--config", &windy, "--json"]);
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
}
