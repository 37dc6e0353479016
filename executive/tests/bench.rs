//! `octohil bench`, run as a user runs it, briefly: the JSON's shape and
//! its null rule, and the refusal of a bad `--seconds`. (Its own test
//! binary, so no other test runs beside it: the bench measures one thing
//! at a time.)

mod common;

use common::{json, octohil};
use serde_json::Value;

/// The bench measures one thing at a time: its tests take turns.
static ONE_BENCH_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn bench(args: &[&str]) -> std::process::Output {
    let _turn = ONE_BENCH_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    octohil(args)
}

/// `bench ARGS`, which must succeed: its JSON and its stderr.
fn bench_json(args: &[&str]) -> (Value, String) {
    let out = bench(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    (json(&out), stderr)
}

/// True when `v` is null or zero: a denominator that allows a null ratio.
fn zero_or_missing(v: &Value) -> bool {
    v.is_null() || v.as_f64() == Some(0.0)
}

#[test]
fn bench_json_has_every_ratio_and_nulls_only_over_missing_figures() {
    // One round: the ratios are exactly the figures' quotients.
    let (v, stderr) = bench_json(&["bench", "--json", "--seconds", "0.5", "--rounds", "1"]);
    let ratios = &v["ratios"];
    assert!(ratios.is_object(), "{v}");
    for key in [
        "cyclictest_1000hz",
        "executive_1000hz",
        "cyclictest_10000hz",
        "executive_10000hz",
        "raw_round_trip",
        "executive_round_trip",
        "afap",
        "campaign",
        "logger",
        "machine",
        "ratios_10000hz",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    // The executive's own figures are read from a real `run --json`, typed:
    // a renamed field would leave them null with its name in `errors`.
    assert!(
        v["executive_1000hz"]["cycles"].as_u64() > Some(0),
        "{}",
        v["errors"]
    );
    assert!(
        v["afap"]["realtime_factor"].as_f64() > Some(0.0),
        "{}",
        v["errors"]
    );
    // Each wake-up ratio: a number, or null over a missing or zero figure.
    for (ratios, exec, ct) in [
        (ratios, &v["executive_1000hz"], &v["cyclictest_1000hz"]),
        (
            &v["ratios_10000hz"],
            &v["executive_10000hz"],
            &v["cyclictest_10000hz"],
        ),
    ] {
        for (key, figure) in [
            ("wakeup_p50", "p50_us"),
            ("wakeup_p90", "p90_us"),
            ("wakeup_p99", "p99_us"),
            ("late_share", "late_share"),
        ] {
            let r = ratios
                .get(key)
                .unwrap_or_else(|| panic!("ratio {key}: {v}"));
            if r.is_null() {
                assert!(
                    exec[figure].is_null() || zero_or_missing(&ct[figure]),
                    "{key} is null over {} / {}",
                    exec[figure],
                    ct[figure]
                );
            } else {
                let e = exec[figure].as_f64().expect("numerator");
                let c = ct[figure].as_f64().expect("denominator");
                let r = r.as_f64().expect("a number");
                assert!((r - e / c).abs() <= 1e-9 * r.abs().max(1.0), "{key}");
            }
        }
    }
    let rt = ratios.get("round_trip").expect("round_trip");
    if rt.is_null() {
        assert!(
            v["executive_round_trip"]["p50_us"].is_null()
                || zero_or_missing(&v["raw_round_trip"]["p50_us"]),
            "{v}"
        );
    } else {
        assert!(rt.as_f64().is_some_and(|r| r > 0.0), "{rt}");
    }
    let afap = ratios["afap_realtime_factor"].as_f64();
    assert!(afap.is_some_and(|f| f > 0.0), "afap: {v}\n{stderr}");
    assert_eq!(Some(afap), Some(v["afap"]["realtime_factor"].as_f64()));
    assert!(ratios["logger_drops"].is_u64(), "logger: {v}\n{stderr}");
    assert_eq!(ratios["logger_drops"], v["logger"]["drops"]);
    assert!(v["machine"]["nproc"].as_u64().is_some_and(|n| n >= 1));
    check_polled(&v, &stderr);
    // It kept to --seconds: 0.5 s of 1-kHz cycles, however long a busy
    // host took to run them (a wall-clock bound here failed beside CPU hogs).
    assert_eq!(v["executive_1000hz"]["cycles"], 500, "{v}");
}

/// The polled executive in a bench's JSON: its stages as run --json names
/// them, what each process spent, and its round trip over the raw polled one.
fn check_polled(v: &serde_json::Value, stderr: &str) {
    let polled = &v["executive_polled"];
    if v["machine"]["nproc"].as_u64().is_some_and(|n| n >= 2) {
        for stage in ["cycle", "round_trip", "state_to_controller"] {
            assert!(
                polled["timing"][stage]["count"]
                    .as_u64()
                    .is_some_and(|n| n > 0),
                "executive_polled.timing.{stage}: {v}\n{stderr}"
            );
        }
        // A wake-up is a cycle that slept; one that was already due is a
        // catch-up. How many of each is the host's (on a starved one every
        // cycle catches up); that they add up to the cycles is the loop's.
        let count = |x: &serde_json::Value| x.as_u64().unwrap_or(u64::MAX);
        assert_eq!(
            count(&polled["timing"]["wakeup"]["count"]).saturating_add(count(&polled["catch_up"])),
            count(&polled["cycles"]),
            "executive_polled: wake-ups and catch-ups: {v}\n{stderr}"
        );
        for role in ["executive", "plant", "controller"] {
            assert!(
                polled["cpu_time_s"][role].as_f64().is_some(),
                "{role}: {polled}"
            );
        }
        assert_eq!(v["poll_us"], 50);
        let (e, raw) = (
            polled["timing"]["round_trip"]["p50_us"].as_f64(),
            v["raw_round_trip_polled"]["p50_us"].as_f64(),
        );
        match (e, raw, v["ratios_polled"]["round_trip"].as_f64()) {
            (Some(e), Some(raw), Some(r)) if raw > 0.0 => {
                assert!((r - e / raw).abs() <= 1e-9 * r.abs().max(1.0), "{v}");
            }
            _ => panic!("ratios_polled.round_trip: {v}\n{stderr}"),
        }
    }
}

#[test]
fn bench_refuses_a_duration_that_is_not_positive_and_finite() {
    for bad in ["0", "-1", "nan", "inf"] {
        let out = octohil(&["bench", "--json", "--seconds", bad]);
        assert_eq!(out.status.code(), Some(2), "--seconds {bad}");
        assert!(out.stdout.is_empty(), "nothing measured, nothing printed");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--seconds must be a finite number of seconds greater than 0"),
            "{err}"
        );
    }
    let out = octohil(&["bench", "--json", "--rounds", "0"]);
    assert_eq!(out.status.code(), Some(2), "--rounds 0");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--rounds must be 1 to 50"));
}

#[test]
fn bench_write_refuses_a_file_with_one_marker_before_measuring() {
    let path = common::temp("BENCHMARKS.md");
    let text = "# Benchmarks\n\n<!-- octohil bench: begin -->\nold figures\n";
    std::fs::write(&path, text).expect("write");
    let start = std::time::Instant::now();
    let out = octohil(&[
        "bench",
        "--seconds",
        "0.5",
        "--write",
        path.to_str().expect("utf-8 path"),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(start.elapsed().as_secs() < 5, "refused before measuring");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("BENCHMARKS.md") && err.contains("<!-- octohil bench: end -->"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&path).expect("read"), text);
}

#[test]
fn bench_rounds_give_medians_within_their_spreads() {
    let (v, stderr) = bench_json(&["bench", "--json", "--seconds", "0.6", "--rounds", "3"]);
    let rounds = v["rounds"].as_array().expect("rounds");
    assert_eq!(rounds.len(), 3, "{v}");
    assert_eq!(v["spin_us"], 100);
    for (kind, spread) in [
        ("ratios", "ratios"),
        ("ratios_spin", "ratios_spin"),
        ("ratios_10000hz", "ratios_10000hz"),
    ] {
        for key in ["wakeup_p50", "wakeup_p90", "wakeup_p99", "late_share"] {
            let each: Vec<f64> = rounds
                .iter()
                .filter_map(|r| r[kind][key].as_f64())
                .collect();
            let median = &v[kind][key];
            if each.is_empty() {
                assert!(median.is_null(), "{kind}.{key}: {v}");
                continue;
            }
            let mut sorted = each.clone();
            sorted.sort_by(f64::total_cmp);
            assert_eq!(
                median.as_f64(),
                Some(sorted[sorted.len() / 2]),
                "{kind}.{key}"
            );
            let (lo, hi) = (
                &v["spread"][spread]["min"][key],
                &v["spread"][spread]["max"][key],
            );
            assert_eq!(lo.as_f64(), sorted.first().copied(), "{kind}.{key} min");
            assert_eq!(hi.as_f64(), sorted.last().copied(), "{kind}.{key} max");
        }
    }
    assert!(
        stderr.contains("round 3: executive 1000 Hz, --spin-us 100"),
        "{stderr}"
    );
}
