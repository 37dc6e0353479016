//! The Foxglove layouts shipped in `logs/foxglove/` name only topics and
//! fields that a log of their kind has in every mode it can be run in (a
//! plot of a field the mode never writes is an empty panel), and every
//! panel has a title in both viewers' keys, so they cannot rot unnoticed.

use std::collections::BTreeMap;

mod common;

use logs::{CycleLog, CycleTiming, LogOptions, LogSink, MeasuredState, RunInfo};
use serde_json::Value;

const PAPER: &str = include_str!("../foxglove/octohil.layout.json");
const FREE_FLIGHT: &str = include_str!("../foxglove/octohil-free-flight.layout.json");
const PAPER_FAULTS: &str = include_str!("../foxglove/octohil-faults.layout.json");
const FREE_FLIGHT_FAULTS: &str = include_str!("../foxglove/octohil-free-flight-faults.layout.json");

/// The timing a cycle of `mode` measures: no sleep under `afap`, so no
/// wake-up; no board link in these runs.
fn timing(mode: &str) -> CycleTiming {
    let slept = (mode == "realtime").then_some(1);
    CycleTiming {
        wakeup_ns: slept,
        release_lag_ns: slept,
        state_to_controller_ns: Some(1),
        controller_compute_ns: Some(1),
        wrench_to_apply_ns: Some(1),
        cycle_ns: Some(1),
        round_trip_ns: Some(1),
        ..CycleTiming::default()
    }
}

/// One message of each topic of a short log of `info`'s kind, as JSON.
fn sample_messages(info: &RunInfo) -> BTreeMap<String, Value> {
    let path = common::temp(&format!("layout-{}-{}.mcap", info.scenario, info.mode));
    let sink =
        LogSink::create(&path, info, BTreeMap::new(), &LogOptions::default()).expect("create");
    for k in 0..2 {
        sink.push_waiting(&CycleLog {
            cycle: k,
            log_time_ns: 1_000 + k,
            timing: timing(&info.mode),
            measured: Some(MeasuredState::default()),
            actuators: info.motor_level.then(logs::Actuators::default),
            environment: info.faults.then(logs::Environment::default),
            ..CycleLog::default()
        });
    }
    sink.push_event(&logs::EventLog {
        cycle: 0,
        log_time_ns: 1_000,
        level: logs::Level::Info,
        kind: "started",
        detail: "test",
    });
    sink.finish(Vec::new()).expect("finish");
    let bytes = std::fs::read(&path).expect("read");
    let mut out = BTreeMap::new();
    logs::text::messages(
        &bytes,
        |_| true,
        |m| {
            out.entry(m.topic).or_insert(m.value);
            Ok(())
        },
    )
    .expect("decodes");
    out
}

/// Follows `a.b[2].c` into `v`.
fn field<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    let mut at = v;
    for part in path.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, i)) => (n, Some(i.trim_end_matches(']').parse::<usize>().ok()?)),
            None => (part, None),
        };
        at = at.get(name)?;
        if let Some(i) = index {
            at = at.get(i)?;
        }
    }
    Some(at)
}

/// Checks `layout` against the logs of `infos`; the number of references
/// checked.
fn check(name: &str, layout: &str, infos: &[RunInfo]) -> usize {
    let layout: Value = serde_json::from_str(layout).expect("the layout is JSON");
    let panels = layout["configById"].as_object().expect("configById");
    let mut checked = 0;
    for info in infos {
        let messages = sample_messages(info);
        let mode = format!("{name}, a {} log in {}", info.scenario, info.mode);
        for (id, config) in panels {
            for key in ["foxglovePanelTitle", "lichtblickPanelTitle"] {
                let title = config[key].as_str().unwrap_or_default();
                assert!(!title.is_empty(), "{mode}: {id} has no {key}");
            }
            for p in config["paths"].as_array().into_iter().flatten() {
                let value = p["value"].as_str().expect("a message path");
                let (topic, rest) = value.split_at(value.find('.').expect("topic.field"));
                let message = messages
                    .get(topic)
                    .unwrap_or_else(|| panic!("{mode}: {id}: no topic {topic}"));
                let v = field(message, &rest[1..])
                    .unwrap_or_else(|| panic!("{mode}: {id}: {topic} has no field {}", &rest[1..]));
                // 64-bit integers are strings in JSON; the viewers plot them.
                // A state-transitions row takes any text (the events).
                let numeric = v.as_str().is_some_and(|s| s.parse::<u64>().is_ok());
                let states = id.starts_with("StateTransitions!") && v.is_string();
                assert!(
                    v.is_number() || v.is_boolean() || numeric || states,
                    "{mode}: {id}: {value} is not plottable: {v}"
                );
                checked += 1;
            }
            if let Some(frame) = config["followTf"].as_str() {
                let frames: Vec<&str> = messages["/tf"]["transforms"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|t| t["child_frame_id"].as_str())
                    .collect();
                assert!(
                    frames.contains(&frame),
                    "{mode}: {id} follows {frame}, not in {frames:?}"
                );
                checked += 1;
            }
            for topic in config["topics"]
                .as_object()
                .into_iter()
                .flat_map(|t| t.keys().map(String::as_str))
                .chain(config["topicToRender"].as_str())
            {
                assert!(
                    messages.contains_key(topic),
                    "{mode}: {id}: no topic {topic}"
                );
                checked += 1;
            }
        }
    }
    // The layout's tree names only configured panels.
    fn leaves(node: &Value, out: &mut Vec<String>) {
        match node {
            Value::String(s) => out.push(s.clone()),
            Value::Object(o) => {
                for key in ["first", "second"] {
                    if let Some(n) = o.get(key) {
                        leaves(n, out);
                    }
                }
            }
            _ => {}
        }
    }
    let mut ids = Vec::new();
    leaves(&layout["layout"], &mut ids);
    assert_eq!(
        ids.len(),
        panels.len(),
        "{name}: every panel is placed once"
    );
    for id in ids {
        assert!(
            panels.contains_key(&id),
            "{name}: {id} is placed but not configured"
        );
    }
    checked
}

#[test]
fn every_path_of_the_paper_layout_is_in_a_real_time_and_an_afap_log() {
    let infos = ["realtime", "afap"].map(|mode| common::run_info("fdsm", "default", mode, 2));
    let checked = check("octohil.layout.json", PAPER, &infos);
    assert!(checked >= 40, "only {checked} references checked");
}

#[test]
fn every_path_of_the_fault_layouts_is_in_a_log_with_a_fault_schedule() {
    let paper = ["realtime", "afap"].map(|mode| RunInfo {
        faults: true,
        ..common::run_info("fdsm", "default", mode, 2)
    });
    let checked = check("octohil-faults.layout.json", PAPER_FAULTS, &paper);
    assert!(checked >= 60, "only {checked} references checked");
    let free = RunInfo {
        scenario: "free".to_string(),
        motor_level: true,
        faults: true,
        ..common::run_info("mavlink", "off", "realtime", 2)
    };
    let checked = check(
        "octohil-free-flight-faults.layout.json",
        FREE_FLIGHT_FAULTS,
        std::slice::from_ref(&free),
    );
    assert!(checked >= 30, "only {checked} references checked");
    // The environment is what the fault layouts add, and only they.
    for (name, with, without) in [
        ("paper", PAPER_FAULTS, PAPER),
        ("free flight", FREE_FLIGHT_FAULTS, FREE_FLIGHT),
    ] {
        assert!(with.contains("/octohil/environment.wind[0]"), "{name}");
        assert!(
            with.contains("/octohil/environment.rotor_efficiency[7]"),
            "{name}"
        );
        assert!(!without.contains("/octohil/environment"), "{name}");
    }
}

#[test]
fn every_path_of_the_free_flight_layout_is_in_a_free_flight_log() {
    let info = RunInfo {
        scenario: "free".to_string(),
        motor_level: true,
        ..common::run_info("mavlink", "off", "realtime", 2)
    };
    let checked = check(
        "octohil-free-flight.layout.json",
        FREE_FLIGHT,
        std::slice::from_ref(&info),
    );
    assert!(checked >= 20, "only {checked} references checked");
    // And the free-flight log has nothing the paper's layout would need.
    let messages = sample_messages(&info);
    let cycle = &messages["/octohil/cycle"];
    assert_eq!(
        cycle["position_error"],
        Value::Array(Vec::new()),
        "no tracking errors"
    );
    let frames = messages["/tf"]["transforms"]
        .as_array()
        .expect("transforms")
        .len();
    assert_eq!(
        frames, 2,
        "body and vehicle, no desired frame in free flight"
    );
}
