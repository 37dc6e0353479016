//! The logs as people hold them: one written by the last JSON build (test
//! data) still gives its figures, replays bit for bit, recovers whole and
//! prints with `log cat`; a log of today's build has every message inside
//! the run's span and prints as text that `jq` can take.

mod common;

use std::path::{Path, PathBuf};

use common::{assert_same, json, octohil, succeeded, temp, REPRODUCED};
use serde_json::Value;

/// The JSON-era log and what its run printed.
fn old_log() -> (PathBuf, Value) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../logs/tests/data/json-log");
    let printed = std::fs::read(dir.join("run-afap.json")).expect("the run's JSON");
    (
        dir.join("run-afap.mcap"),
        serde_json::from_slice(&printed).expect("JSON"),
    )
}

fn path(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

/// `log cat --json` of `log`, with `extra` arguments, as parsed lines.
fn cat(log: &Path, extra: &[&str]) -> Vec<Value> {
    let mut args = vec!["log", "cat", path(log), "--json"];
    args.extend_from_slice(extra);
    let out = octohil(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object a line"))
        .collect()
}

#[test]
fn a_json_log_gives_its_figures_replays_and_recovers_whole() {
    let (log, printed) = old_log();
    let report = succeeded(&["report", path(&log), "--json"]);
    assert_same(&printed, &report, &REPRODUCED);
    let replay = octohil(&["replay", path(&log), "--json"]);
    let r = json(&replay);
    assert_eq!(replay.status.code(), Some(0), "{r}");
    assert_eq!(r["replay"]["identical"], true, "{r}");
    assert_eq!(r["replay"]["cycles"], 250);
    // Recovered, every message is still there, as it was.
    let copy = temp("json-recovered.mcap");
    let rec = succeeded(&["log", "recover", path(&log), path(&copy), "--json"]);
    let before = cat(&log, &[]);
    let after = cat(&copy, &[]);
    assert_eq!(rec["messages"].as_u64(), Some(before.len() as u64));
    // The same messages, but for the two one-offs the JSON build stamped at
    // time 0, which recover stamps at the run's first time.
    assert_eq!(rec["restamped"], 2, "{rec}");
    let first = after
        .iter()
        .find(|m| m["topic"] == "/octohil/cycle")
        .map(|m| m["log_time_ns"].clone());
    for (b, a) in before.iter().zip(&after) {
        assert_eq!(b["message"], a["message"]);
        if b["log_time_ns"] == "0" {
            assert_eq!(Some(a["log_time_ns"].clone()), first, "{a}");
        } else {
            assert_eq!(b, a);
        }
    }
    let again = succeeded(&["report", path(&copy), "--json"]);
    assert_same(&printed, &again, &REPRODUCED);
}

#[test]
fn log_cat_prints_a_json_log_with_wide_integers_as_strings() {
    let (log, _) = old_log();
    let cycles = cat(&log, &["--topic", "/octohil/cycle"]);
    assert_eq!(cycles.len(), 250);
    let first = &cycles[0];
    assert_eq!(first["topic"], "/octohil/cycle");
    assert_eq!(first["schema"], "octohil.Cycle");
    // The old JSON held its times as numbers beyond 2^53.
    assert!(first["message"]["log_time_ns"].is_string(), "{first}");
    assert!(first["log_time_ns"].is_string(), "{first}");
    assert_eq!(first["message"]["wrench"].as_array().map(Vec::len), Some(6));
}

#[test]
fn a_log_of_today_lies_in_the_run_and_prints_every_cycle_with_its_measured_state() {
    let log = temp("today.mcap");
    let run = common::afap_json("0.5", &["--quiet", "--log", path(&log)]);
    assert_eq!(run["cycles"], 500);
    let all = cat(&log, &[]);
    let time = |m: &Value, key: &str| -> u64 {
        m[key]
            .as_str()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("{key} in {m}"))
    };
    let cycles: Vec<&Value> = all
        .iter()
        .filter(|m| m["topic"] == "/octohil/cycle")
        .collect();
    assert_eq!(cycles.len(), 500);
    let (first, last) = (
        time(cycles[0], "log_time_ns"),
        time(cycles[499], "log_time_ns"),
    );
    for m in &all {
        for key in ["log_time_ns", "publish_time_ns"] {
            let t = time(m, key);
            assert!(
                (first..=last).contains(&t),
                "{} {} {key} {t} outside [{first}, {last}]",
                m["topic"],
                m["sequence"]
            );
        }
    }
    let m = &cycles[7]["message"];
    assert_eq!(m["cycle"], "7", "a u64 is a string: {m}");
    assert_eq!(m["measured"]["position"].as_array().map(Vec::len), Some(3));
    // A topic the log does not have is an error that lists those it has.
    let out = octohil(&["log", "cat", path(&log), "--topic", "/nope"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no topic /nope") && err.contains("/octohil/cycle"),
        "{err}"
    );
    // Plain text: one line a message, time from the start, topic, content.
    let out = octohil(&["log", "cat", path(&log), "--topic", "/tf"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), 500);
    assert!(
        text.lines()
            .nth(1)
            .is_some_and(|l| l.contains(" s  /tf  {")),
        "{text:.300}"
    );
}
