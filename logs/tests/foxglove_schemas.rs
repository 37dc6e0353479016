//! Every message of a log on a `foxglove.*` channel against Foxglove's own
//! JSON Schema of that name (kept in `tests/data/foxglove-schemas`), so
//! Foxglove's panels and any other reader that validates accept them.
//!
//! The validator covers what those schemas use: `type`, `properties`,
//! `required`, `items`, `minimum`, `maximum`, `oneOf` with `const`.

use std::collections::BTreeMap;

mod common;

use logs::{CycleLog, EventLog, Level, LogOptions, LogSink};
use serde_json::Value;

/// Why `v` does not match `schema`, at `path`; `None` when it does.
fn invalid(schema: &Value, v: &Value, path: &str) -> Option<String> {
    if let Some(c) = schema.get("const") {
        return (c != v).then(|| format!("{path}: {v} is not {c}"));
    }
    if let Some(options) = schema.get("oneOf").and_then(Value::as_array) {
        let matching = options
            .iter()
            .filter(|o| invalid(o, v, path).is_none())
            .count();
        return (matching != 1).then(|| format!("{path}: {v} matches {matching} of oneOf"));
    }
    if let Some(t) = schema.get("type").and_then(Value::as_str) {
        let ok = match t {
            "object" => v.is_object(),
            "array" => v.is_array(),
            "number" => v.is_number(),
            "integer" => v.is_i64() || v.is_u64(),
            "string" => v.is_string(),
            "boolean" => v.is_boolean(),
            _ => return Some(format!("{path}: the schema's type {t} is not known here")),
        };
        if !ok {
            return Some(format!("{path}: {v} is not of type {t}"));
        }
    }
    if let (Some(min), Some(x)) = (schema.get("minimum").and_then(Value::as_f64), v.as_f64()) {
        if x < min {
            return Some(format!("{path}: {x} < {min}"));
        }
    }
    if let (Some(max), Some(x)) = (schema.get("maximum").and_then(Value::as_f64), v.as_f64()) {
        if x > max {
            return Some(format!("{path}: {x} > {max}"));
        }
    }
    for key in schema
        .get("required")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(Value::as_str)
    {
        if v.get(key).is_none() {
            return Some(format!("{path}: missing required {key}"));
        }
    }
    if let (Some(props), Some(obj)) = (
        schema.get("properties").and_then(Value::as_object),
        v.as_object(),
    ) {
        for (k, s) in props {
            if let Some(x) = obj.get(k) {
                if let Some(e) = invalid(s, x, &format!("{path}.{k}")) {
                    return Some(e);
                }
            }
        }
    }
    if let (Some(items), Some(arr)) = (schema.get("items"), v.as_array()) {
        for (i, x) in arr.iter().enumerate() {
            if let Some(e) = invalid(items, x, &format!("{path}[{i}]")) {
                return Some(e);
            }
        }
    }
    None
}

fn schema(name: &str) -> Value {
    let path = format!(
        "{}/tests/data/foxglove-schemas/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn the_validator_refuses_what_it_should() {
    let s = schema("foxglove.Log");
    let good = serde_json::json!({"timestamp": {"sec": 1, "nsec": 2}, "level": 2,
        "message": "m", "name": "n", "file": "", "line": 0});
    assert_eq!(invalid(&s, &good, "$"), None);
    let mut bad = good.clone();
    bad["level"] = 9.into();
    assert!(invalid(&s, &bad, "$").is_some(), "a level outside the enum");
    let mut bad = good.clone();
    bad["timestamp"]["nsec"] = 1_000_000_000u64.into();
    assert!(invalid(&s, &bad, "$").is_some(), "nsec out of range");
    let scene = schema("foxglove.SceneUpdate");
    let missing = serde_json::json!({"deletions": [], "entities": [{"timestamp": {"sec": 0, "nsec": 0},
        "frame_id": "body", "id": "x", "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": true,
        "cubes": [], "arrows": [], "cylinders": []}]});
    assert!(
        invalid(&scene, &missing, "$").is_some_and(|e| e.contains("required")),
        "an entity without its required arrays"
    );
}

#[test]
fn every_foxglove_message_of_a_log_is_valid_against_foxglove_s_schema() {
    let path = common::temp("schemas.mcap");
    let info = common::run_info("fdsm", "default", "realtime", 50);
    let sink =
        LogSink::create(&path, &info, BTreeMap::new(), &LogOptions::default()).expect("create");
    for k in 0..50 {
        sink.push_waiting(&CycleLog {
            cycle: k,
            log_time_ns: 1_000_000_000 + k * 1_000_000,
            ..CycleLog::default()
        });
    }
    assert!(sink.push_event(&EventLog {
        cycle: 3,
        log_time_ns: 1_003_000_000,
        level: Level::Warning,
        kind: "fallback_applied",
        detail: "last good wrench held",
    }));
    sink.finish(Vec::new()).expect("finish");
    let bytes = std::fs::read(&path).expect("read");
    let mut checked: BTreeMap<String, usize> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        let Some(s) = m
            .channel
            .schema
            .as_ref()
            .filter(|s| s.name.starts_with("foxglove."))
        else {
            continue;
        };
        let v: Value = serde_json::from_slice(&m.data).expect("JSON");
        if let Some(e) = invalid(&schema(&s.name), &v, &m.channel.topic) {
            panic!("{} on {}: {e}", s.name, m.channel.topic);
        }
        *checked.entry(s.name.clone()).or_default() += 1;
    }
    for name in [
        "foxglove.FrameTransforms",
        "foxglove.Log",
        "foxglove.SceneUpdate",
    ] {
        assert!(
            checked.get(name).is_some_and(|&n| n > 0),
            "no {name} checked: {checked:?}"
        );
    }
}
