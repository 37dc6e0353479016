//! A flight board over a pseudo-terminal: `cargo bench -p executive --bench link`.
//!
//! One thing at a time, each a real `octohil run` in real time against
//! `octohil board` on a new pty:
//!
//! 1. held to 921600 baud (`--link-pace` on both ends): for f64 and f32,
//!    a ladder of loop rates with the share of cycles that missed their
//!    deadline and the link's round trip at each; the highest rate with
//!    fewer than 10 % misses. (The host's own stalls cost a few per cent at
//!    any rate on this VM, so 1 % would measure the host, not the link; past
//!    the link's limit the share jumps towards 100 %);
//! 2. unpaced, at 1 kHz, serial and SLCAN: the link round trip and misses,
//!    the pty's own speed.
//!
//! Prints markdown for BENCHMARKS.md. `LINK_BENCH_SECONDS` sets each run's
//! length (default 5).
#![allow(missing_docs)]

use std::io::{BufRead as _, BufReader};
use std::process::{Child, Command, Stdio};

use serde_json::Value;

const LADDER: [u32; 8] = [100, 200, 250, 300, 350, 400, 450, 500];

struct Board(Child, String);

impl Board {
    fn start(scheme: &str, rate: u32, pace: bool) -> Self {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_octohil"));
        cmd.args([
            "board",
            "--role",
            "controller",
            "--link",
            &format!("{scheme}:pty"),
            "--rate",
            &rate.to_string(),
        ]);
        if pace {
            cmd.arg("--link-pace");
        }
        let mut child = cmd
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("board starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().expect("stdout"))
            .read_line(&mut line)
            .expect("board prints its path");
        Self(child, format!("{scheme}:{}", line.trim()))
    }
}

impl Drop for Board {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn run(board: &Board, rate: u32, precision: &str, pace: bool, seconds: f64) -> Option<Value> {
    let substeps = (1000 / rate).max(1).to_string();
    let mut args = vec![
        "run".to_string(),
        "--json".into(),
        "--duration".into(),
        seconds.to_string(),
        "--rate".into(),
        rate.to_string(),
        "--plant-substeps".into(),
        substeps,
        "--controller-link".into(),
        board.1.clone(),
        "--link-precision".into(),
        precision.into(),
    ];
    if pace {
        args.push("--link-pace".into());
    }
    // Measure past the budget too: the misses tell whether it fits.
    args.push("--ignore-link-budget".into());
    let out = Command::new(env!("CARGO_BIN_EXE_octohil"))
        .args(&args)
        .current_dir(std::env::temp_dir())
        .output()
        .ok()?;
    let v = serde_json::from_slice(&out.stdout).ok();
    if v.is_none() {
        let err = String::from_utf8_lossy(&out.stderr);
        eprintln!(
            "link bench: run at {rate} Hz gave no report: {}",
            err.trim_end()
        );
    }
    v
}

fn share_missed(v: &Value) -> f64 {
    let cycles = v["cycles"].as_f64().unwrap_or(1.0).max(1.0);
    v["misses"]["fallback_applied"].as_f64().unwrap_or(cycles) / cycles
}

fn us(v: &Value, key: &str, q: &str) -> String {
    v["timing"][key][q]
        .as_f64()
        .map_or("-".to_string(), |x| format!("{x:.0}"))
}

fn main() {
    let seconds: f64 = std::env::var("LINK_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5.0);
    println!("## Board link over a pseudo-terminal ({seconds} s per run)\n");
    println!(
        "| link | numbers | rate [Hz] | cycles missed | link round trip p50 [us] | p99 [us] |"
    );
    println!("|---|---|---|---|---|---|");
    let mut summary = Vec::new();
    for precision in ["f64", "f32"] {
        let p = if precision == "f64" {
            io::link::Precision::F64
        } else {
            io::link::Precision::F32
        };
        let spec: io::spec::LinkSpec = "serial:/dev/null@921600".parse().expect("spec");
        let budget = spec
            .budget(p, io::link::Role::Controller)
            .expect("serial budget");
        let mut best = None;
        for rate in LADDER {
            // The board's configuration must have the run's rate.
            let board = Board::start("serial", rate, true);
            let Some(v) = run(&board, rate, precision, true, seconds) else {
                continue;
            };
            let missed = share_missed(&v);
            println!(
                "| serial 921600, paced | {precision} | {rate} | {:.1} % | {} | {} |",
                100.0 * missed,
                us(&v, "link_round_trip", "p50_us"),
                us(&v, "link_round_trip", "p99_us"),
            );
            if missed < 0.10 {
                best = Some(rate);
            }
        }
        summary.push(format!(
            "- {precision}: {} bytes/cycle to the board, {} back; highest rate with < 10 % misses: {}",
            budget.to_board,
            budget.from_board,
            best.map_or("none of the ladder".to_string(), |r| format!("{r} Hz"))
        ));
    }
    for scheme in ["serial", "slcan"] {
        let board = Board::start(scheme, 1000, false);
        if let Some(v) = run(&board, 1000, "f64", false, seconds) {
            println!(
                "| {scheme} pty, unpaced | f64 | 1000 | {:.1} % | {} | {} |",
                100.0 * share_missed(&v),
                us(&v, "link_round_trip", "p50_us"),
                us(&v, "link_round_trip", "p99_us"),
            );
        }
    }
    println!();
    for line in summary {
        println!("{line}");
    }
}
