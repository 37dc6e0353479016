//! The Foxglove layout shipped in `logs/foxglove/` names only topics and
//! fields that a log of `octohil run` has, so it cannot rot unnoticed.

use std::collections::BTreeMap;

mod common;

use logs::{CycleLog, CycleTiming, LogOptions, LogSink};
use serde_json::Value;

const LAYOUT: &str = include_str!("../foxglove/octohil.layout.json");

/// One message of each topic of a short real-time-mode log.
fn sample_messages() -> BTreeMap<String, Value> {
    let path = common::temp("layout.mcap");
    let info = common::run_info("fdsm", "off", "realtime", 2);
    let sink =
        LogSink::create(&path, &info, BTreeMap::new(), &LogOptions::default()).expect("create");
    for k in 0..2 {
        sink.push_waiting(&CycleLog {
            cycle: k,
            timing: CycleTiming {
                wakeup_ns: Some(1),
                release_lag_ns: Some(1),
                state_to_controller_ns: Some(1),
                controller_compute_ns: Some(1),
                wrench_to_apply_ns: Some(1),
                cycle_ns: Some(1),
                round_trip_ns: Some(1),
                link_round_trip_ns: Some(1),
                link_offset_ns: Some(-1),
                plant_link_round_trip_ns: Some(1),
                plant_link_offset_ns: Some(1),
            },
            ..CycleLog::default()
        });
    }
    sink.push_event(&logs::EventLog {
        cycle: 0,
        log_time_ns: 0,
        level: logs::Level::Info,
        kind: "started",
        detail: "test",
    });
    sink.finish(Vec::new()).expect("finish");
    let bytes = std::fs::read(&path).expect("read");
    let mut out = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        out.entry(m.channel.topic.clone())
            .or_insert_with(|| serde_json::from_slice(&m.data).expect("json"));
    }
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

#[test]
fn every_path_and_topic_of_the_layout_is_in_a_run_log() {
    let layout: Value = serde_json::from_str(LAYOUT).expect("the layout is JSON");
    let messages = sample_messages();
    let panels = layout["configById"].as_object().expect("configById");
    let mut checked = 0;
    for (id, config) in panels {
        for p in config["paths"].as_array().into_iter().flatten() {
            let value = p["value"].as_str().expect("a message path");
            let (topic, rest) = value.split_at(value.find('.').expect("topic.field"));
            let message = messages
                .get(topic)
                .unwrap_or_else(|| panic!("{id}: no topic {topic} in a run log"));
            let v = field(message, &rest[1..])
                .unwrap_or_else(|| panic!("{id}: {topic} has no field {}", &rest[1..]));
            assert!(
                v.is_number() || v.is_boolean(),
                "{id}: {value} is not plottable"
            );
            checked += 1;
        }
        for topic in config["topics"]
            .as_object()
            .into_iter()
            .flat_map(|t| t.keys())
        {
            assert!(messages.contains_key(topic), "{id}: no topic {topic}");
            checked += 1;
        }
        if let Some(topic) = config["topicToRender"].as_str() {
            assert!(messages.contains_key(topic), "{id}: no topic {topic}");
            checked += 1;
        }
    }
    assert!(checked >= 20, "only {checked} references checked");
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
    assert_eq!(ids.len(), panels.len(), "every panel is placed once");
    for id in ids {
        assert!(
            panels.contains_key(&id),
            "{id} is placed but not configured"
        );
    }
}
