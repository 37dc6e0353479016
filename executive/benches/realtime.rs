//! The executive against the host's own limits, measured side by side:
//! `cargo bench -p executive --bench realtime`.
//!
//! In one go, one thing at a time (never two at once on 2 vCPUs):
//!
//! 1. cyclictest at 1 kHz, then the executive in real time at 1 kHz, with
//!    the same priority, CPU and period: wake-up percentiles and the share
//!    of wake-ups later than T/2, and their ratios;
//! 2. the same pair at 10 kHz;
//! 3. a raw iceoryx2 round trip between two processes, in the executive's
//!    wake-up mode (blocking ppoll, SCHED_FIFO, one CPU), against the
//!    executive's state -> controller -> wrench round trip;
//! 4. `run --afap`: the real-time factor.
//!
//! It prints a markdown table (for BENCHMARKS.md). cyclictest comes from
//! Debian's rt-tests, installed here if missing. Set `REALTIME_BENCH_SECONDS`
//! to shorten the runs (default 20 s at 1 kHz, 10 s at 10 kHz).
#![allow(missing_docs)]

use std::process::Command;
use std::time::{Duration, Instant};

use executive::rt::{
    monotonic_ns, setup_current_thread, sleep_until, DmaLatencyGuard, RealtimeRequest,
};
use io::ipc::IpcNode;
use io::transport::{Receiver as _, Sender as _};
use io::wire::StateMessage;
use serde_json::Value;

const PRIORITY: u8 = 80;

fn cpu() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZero::get) - 1
}

/// Percentiles [us] of a sample.
#[derive(Clone, Copy, Debug, Default)]
struct Figures {
    p50: f64,
    p90: f64,
    p99: f64,
    max: f64,
    late_share: f64,
    count: u64,
}

fn from_histogram(hist: &[(u64, u64)], late_us: u64) -> Figures {
    let total: u64 = hist.iter().map(|(_, c)| c).sum();
    let mut acc = 0;
    let mut f = Figures {
        count: total,
        ..Figures::default()
    };
    let (mut got50, mut got90, mut got99) = (false, false, false);
    let mut late = 0;
    for &(us, c) in hist {
        acc += c;
        let q = acc as f64 / total.max(1) as f64;
        if !got50 && q >= 0.5 {
            f.p50 = us as f64;
            got50 = true;
        }
        if !got90 && q >= 0.9 {
            f.p90 = us as f64;
            got90 = true;
        }
        if !got99 && q >= 0.99 {
            f.p99 = us as f64;
            got99 = true;
        }
        if c > 0 {
            f.max = us as f64;
        }
        if us > late_us {
            late += c;
        }
    }
    f.late_share = late as f64 / total.max(1) as f64;
    f
}

fn ensure_cyclictest() -> bool {
    if Command::new("cyclictest").arg("--help").output().is_ok() {
        return true;
    }
    eprintln!("cyclictest missing: installing Debian's rt-tests");
    let _ = Command::new("apt-get").args(["update", "-qq"]).status();
    let _ = Command::new("apt-get")
        .args(["install", "-y", "-qq", "rt-tests"])
        .status();
    Command::new("cyclictest").arg("--help").output().is_ok()
}

/// cyclictest with the executive's priority, CPU and period; its histogram
/// has 1 us buckets up to 20 ms and an overflow count.
fn cyclictest(period_us: u64, loops: u64) -> Option<Figures> {
    let out = Command::new("cyclictest")
        .args(["-m", "-p", &PRIORITY.to_string(), "-a", &cpu().to_string()])
        .args([
            "-i",
            &period_us.to_string(),
            "-l",
            &loops.to_string(),
            "-h",
            "20000",
            "-q",
        ])
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let mut hist = Vec::new();
    let mut overflow = 0;
    let mut max = 0.0;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("# Histogram Overflows: ") {
            overflow = rest.trim().parse().unwrap_or(0);
        } else if let Some(rest) = line.strip_prefix("# Max Latencies: ") {
            max = rest.trim().parse::<f64>().unwrap_or(0.0);
        } else if !line.starts_with('#') {
            let mut p = line.split_whitespace();
            if let (Some(a), Some(b)) = (p.next(), p.next()) {
                if let (Ok(us), Ok(c)) = (a.parse::<u64>(), b.parse::<u64>()) {
                    hist.push((us, c));
                }
            }
        }
    }
    hist.push((20_001, overflow));
    let mut f = from_histogram(&hist, period_us / 2);
    f.max = max;
    Some(f)
}

fn octohil(args: &[&str]) -> Option<Value> {
    let out = Command::new(env!("CARGO_BIN_EXE_octohil"))
        .args(args)
        .output()
        .ok()?;
    serde_json::from_slice(&out.stdout).ok()
}

fn executive(rate: u32, seconds: f64) -> Option<(Figures, Figures, Value)> {
    let v = octohil(&[
        "run",
        "--json",
        "--rate",
        &rate.to_string(),
        "--duration",
        &seconds.to_string(),
    ])?;
    let t = &v["timing"];
    let get = |h: &Value| Figures {
        p50: h["p50_us"].as_f64().unwrap_or(f64::NAN),
        p90: h["p90_us"].as_f64().unwrap_or(f64::NAN),
        p99: h["p99_us"].as_f64().unwrap_or(f64::NAN),
        max: h["max_us"].as_f64().unwrap_or(f64::NAN),
        late_share: 0.0,
        count: h["count"].as_u64().unwrap_or(0),
    };
    let mut wake = get(&t["wakeup"]);
    // Like cyclictest's: late wake-ups among the wake-ups from a sleep.
    // (Overdue cycles run at once to catch up, where cyclictest skips.)
    wake.late_share =
        v["misses"]["late_wakeups"].as_f64().unwrap_or(0.0) / (wake.count.max(1) as f64);
    Some((wake, get(&t["round_trip"]), v))
}

/// The echo side of the raw round trip: answers every message at once.
fn echo(run_id: &str) {
    let _ = setup_current_thread(&RealtimeRequest {
        priority: Some(PRIORITY),
        cpu: Some(cpu()),
        lock_memory: true,
    });
    let node = IpcNode::new(run_id, "echo").expect("echo node");
    let mut rx = node
        .receiver::<StateMessage>("ping")
        .expect("ping receiver");
    let mut tx = node.sender::<StateMessage>("pong").expect("pong sender");
    println!("ready");
    let idle_limit = Instant::now() + Duration::from_secs(120);
    while Instant::now() < idle_limit {
        // The controller's wait: long, only to notice the end.
        if let Ok(Some(m)) = rx.receive_until(Instant::now() + Duration::from_millis(100)) {
            if m.status == u32::MAX {
                return;
            }
            let _ = tx.send(&m);
        }
    }
}

/// Raw iceoryx2 round trips paced at `period_ns`. With `deadline_wait` the
/// pinging side waits as the executive does, in slices bounded by 0.8 T;
/// without, in one long wait (no short timer armed).
fn raw_round_trip(period_ns: u64, samples: u64, deadline_wait: bool) -> Option<Figures> {
    let run_id = format!("bench-{}", std::process::id());
    let node = IpcNode::new(&run_id, "ping").ok()?;
    let _channels = [
        node.create_channel::<StateMessage>("ping").ok()?,
        node.create_channel::<StateMessage>("pong").ok()?,
    ];
    let mut tx = node.sender::<StateMessage>("ping").ok()?;
    let mut rx = node.receiver::<StateMessage>("pong").ok()?;
    let mut child = Command::new(std::env::current_exe().ok()?)
        .args(["--echo", &run_id])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .ok()?;
    let mut line = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(child.stdout.take()?),
        &mut line,
    )
    .ok()?;
    let report = setup_current_thread(&RealtimeRequest {
        priority: Some(PRIORITY),
        cpu: Some(cpu()),
        lock_memory: true,
    });
    let mut us: Vec<u64> = Vec::with_capacity(samples as usize);
    let t0 = monotonic_ns() + 10 * period_ns;
    for k in 0..samples + 100 {
        sleep_until(t0 + k * period_ns);
        let sent = monotonic_ns();
        let msg = StateMessage {
            cycle: k,
            sent_ns: sent,
            ..StateMessage::default()
        };
        tx.send(&msg).ok()?;
        // The executive's wake-up mode: each wait bounded by its deadline
        // (0.8 T), which on a VM costs a timer reprogramming per wait.
        let give_up = Instant::now() + Duration::from_secs(1);
        while Instant::now() < give_up {
            let slice = if deadline_wait {
                Duration::from_nanos(period_ns * 4 / 5)
            } else {
                Duration::from_secs(1)
            };
            match rx.receive_until(Instant::now() + slice) {
                Ok(Some(back)) if back.cycle == k => {
                    if k >= 100 {
                        us.push((monotonic_ns() - sent) / 1000);
                    }
                    break;
                }
                Ok(_) => {}
                Err(_) => break,
            }
        }
    }
    let _ = tx.send(&StateMessage {
        status: u32::MAX,
        ..StateMessage::default()
    });
    let _ = child.wait();
    drop(report);
    us.sort_unstable();
    let mut hist: Vec<(u64, u64)> = Vec::new();
    for v in us {
        match hist.last_mut() {
            Some((last, c)) if *last == v => *c += 1,
            _ => hist.push((v, 1)),
        }
    }
    Some(from_histogram(&hist, u64::MAX))
}

fn ratio(a: f64, b: f64) -> String {
    if b == 0.0 || !a.is_finite() || !b.is_finite() {
        "n/a".to_string()
    } else {
        format!("{:.2}", a / b)
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--echo") {
        echo(&args[i + 1]);
        return;
    }
    // cargo bench passes --bench; any other filter argument means "not me".
    if args.iter().skip(1).any(|a| !a.starts_with("--")) {
        return;
    }
    let seconds: f64 = std::env::var("REALTIME_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20.0);
    let _dma = DmaLatencyGuard::hold().ok();
    if !ensure_cyclictest() {
        eprintln!("cyclictest is not available; no reference, no ratios");
    }
    let host = Command::new("uname")
        .arg("-r")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    println!(
        "host: kernel {host}, {} CPUs, cycle threads SCHED_FIFO {PRIORITY} on CPU {}",
        cpu() + 1,
        cpu()
    );
    println!();
    println!("| measurement | p50 (us) | p90 (us) | p99 (us) | max (us) | late share (> T/2) | samples |");
    println!("|---|---|---|---|---|---|---|");
    let row = |name: &str, f: &Figures| {
        println!(
            "| {name} | {:.1} | {:.1} | {:.1} | {:.1} | {:.4} | {} |",
            f.p50, f.p90, f.p99, f.max, f.late_share, f.count
        );
    };
    let mut ratios = Vec::new();
    for (rate, secs) in [(1000u32, seconds), (10_000, seconds / 2.0)] {
        let period_us = 1_000_000 / u64::from(rate);
        let loops = (secs * f64::from(rate)) as u64;
        let ct = cyclictest(period_us, loops);
        let ex = executive(rate, secs);
        if let Some(c) = &ct {
            row(&format!("cyclictest {rate} Hz"), c);
        }
        if let Some((w, _, _)) = &ex {
            row(&format!("executive wake-up {rate} Hz"), w);
        }
        if let (Some(c), Some((w, _, v))) = (&ct, &ex) {
            ratios.push(format!(
                "{rate} Hz, executive / cyclictest: wake-up p50 {}, p90 {}, p99 {}, late share {} (executive {:.4}, cyclictest {:.4}); of {} cycles {} ran late to catch up; controller misses {}",
                ratio(w.p50, c.p50),
                ratio(w.p90, c.p90),
                ratio(w.p99, c.p99),
                ratio(w.late_share, c.late_share),
                w.late_share,
                c.late_share,
                v["cycles"],
                v["misses"]["catch_up"],
                v["misses"]["controller_late"]
            ));
        }
    }
    let raw_long = raw_round_trip(1_000_000, (seconds * 500.0) as u64, false);
    let raw = raw_round_trip(1_000_000, (seconds * 500.0) as u64, true);
    let exec_rt = executive(1000, seconds / 2.0);
    if let Some(r) = &raw_long {
        row(
            "raw iceoryx2 round trip, one long wait (2 processes, 1 kHz)",
            r,
        );
    }
    if let Some(r) = &raw {
        row(
            "raw iceoryx2 round trip, waits bounded by 0.8 T as the executive's (1 kHz)",
            r,
        );
    }
    if let Some((_, rt, _)) = &exec_rt {
        row(
            "executive round trip state -> controller -> wrench (1 kHz)",
            rt,
        );
    }
    for (mode, r) in [
        ("deadline-bounded waits (the executive's mode)", &raw),
        ("one long wait", &raw_long),
    ] {
        if let (Some(r), Some((_, rt, _))) = (r, &exec_rt) {
            ratios.push(format!(
                "round trip, executive / raw iceoryx2 with {mode}: p50 {}, p90 {}, p99 {}",
                ratio(rt.p50, r.p50),
                ratio(rt.p90, r.p90),
                ratio(rt.p99, r.p99)
            ));
        }
    }
    let mut factors = Vec::new();
    for _ in 0..5 {
        if let Some(v) = octohil(&["run", "--afap", "--json"]) {
            factors.push(v["realtime_factor"].as_f64().unwrap_or(0.0));
        }
    }
    factors.sort_by(f64::total_cmp);
    if let Some(m) = factors.get(factors.len() / 2) {
        ratios.push(format!(
            "run --afap, 20-s scenario: median of 5 runs {m:.0}x real time (all: {factors:.0?})"
        ));
    }
    println!();
    for r in ratios {
        println!("- {r}");
    }
}
