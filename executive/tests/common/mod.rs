//! Helpers shared by the command-line tests: run the real `octohil`, make
//! temporary files, parse the one JSON object a command prints.
#![allow(dead_code)] // each test binary uses its own subset

use std::path::PathBuf;
use std::process::{Command, Output};

/// `octohil`, started in the test's temporary folder, so the logs that
/// `run` writes by default (under `runs/`) never land in the source tree.
pub fn command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_octohil"));
    c.current_dir(temp(""));
    c
}

/// Runs `octohil` with `args` and waits for it.
pub fn octohil(args: &[&str]) -> Output {
    command().args(args).output().expect("octohil starts")
}

/// A path in this test process's own temporary folder.
pub fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("octohil-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// The single JSON object on stdout.
pub fn json(out: &Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        text.trim_end().lines().count(),
        1,
        "one JSON line: {text}\nstderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&text).expect("stdout is one JSON object")
}

/// Runs `octohil`, asserts it succeeded (showing its stderr if not) and
/// returns its JSON object.
pub fn succeeded(args: &[&str]) -> serde_json::Value {
    let out = octohil(args);
    assert!(
        out.status.success(),
        "octohil {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    json(&out)
}

/// The keys of `report --json` that must equal the run's own JSON.
pub const REPRODUCED: [&str; 6] = [
    "position",
    "attitude",
    "force_variance",
    "torque_variance",
    "timing",
    "misses",
];

/// Asserts that `run` and `report` agree on every key in `keys`.
pub fn assert_same(run: &serde_json::Value, report: &serde_json::Value, keys: &[&str]) {
    for key in keys {
        assert_eq!(run[*key], report[*key], "{key}");
    }
}
