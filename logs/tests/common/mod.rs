//! Helpers shared by the log tests: a temporary folder per test process,
//! and the description of a run.
#![allow(dead_code)] // each test binary uses its own subset

use std::path::PathBuf;

use logs::RunInfo;

/// A path in this test process's own temporary folder.
pub fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("octohil-logs-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// A run of `cycles` at 1 kHz in `mode`, with `controller` and `noise`.
pub fn run_info(controller: &str, noise: &str, mode: &str, cycles: u64) -> RunInfo {
    RunInfo {
        controller: controller.to_string(),
        noise: noise.to_string(),
        seed: 7,
        formulation: "twistor".to_string(),
        rate_hz: 1000.0,
        planned_cycles: cycles,
        mode: mode.to_string(),
        arm_length_m: 0.225,
        motor_level: false,
        faults: false,
        scenario: "paper".to_string(),
    }
}
