//! The MCAP logger at 10 kHz: `cargo bench -p executive --bench logger`.
//!
//! Records come from the paper's scenario (`octohil sim`'s loop, default
//! noise), so the values compress as a run's do, with per-cycle timings
//! filled in. Side by side, in one go, one thing at a time:
//!
//! 1. for each chunk compression (zstd, lz4, none): a producer thread at
//!    SCHED_FIFO on the last CPU, released every 100 µs on an absolute
//!    schedule, pushes one record per release, as `octohil run`'s cycle
//!    thread does; measured: records dropped, the cost of `push` on the
//!    producer (one clock read included), bytes per cycle in the file;
//! 2. the writer's capacity: records per second when it is fed as fast as
//!    it takes them (`push_waiting`, as `sim` does);
//! 3. the encoding: the same six messages per cycle as JSON (what the log
//!    writes) against raw little-endian numbers (the floor of any protobuf
//!    encoding of the same fields), both through zstd MCAP chunks: bytes
//!    per cycle and encoding time per cycle.
//!
//! It prints a markdown table for BENCHMARKS.md. `LOGGER_BENCH_SECONDS`
//! sets the real-time duration of each of step 1's runs (default 60).
#![allow(missing_docs)]

use std::collections::BTreeMap;
use std::time::Instant;

use executive::config::Config;
use executive::logging::{cycle_log, run_info, TimeBase};
use executive::rt::{monotonic_ns, setup_current_thread, sleep_until, RealtimeRequest};
use logs::{Compression, CycleLog, CycleStatus, CycleTiming, Latency, LogOptions, LogSink};

const RATE_HZ: u64 = 10_000;

/// The scenario's records (20 s at 1 kHz), with plausible timings.
fn scenario_records() -> Vec<CycleLog> {
    let config = Config::default();
    let scenario = config
        .scenario("the default configuration")
        .expect("defaults are valid");
    let time = TimeBase {
        start_unix_ns: 1_765_000_000_000_000_000,
        period_ns: 1_000_000_000 / RATE_HZ,
    };
    let mut out = Vec::with_capacity(scenario.cycles as usize);
    executive::sim::run(&scenario, |c| {
        let k = c.k;
        let timing = CycleTiming {
            wakeup_ns: Some(20_000 + (k * 7919) % 9_000),
            release_lag_ns: Some(20_000 + (k * 7919) % 9_000),
            state_to_controller_ns: Some(6_000 + (k * 104_729) % 3_000),
            controller_compute_ns: Some(900 + (k * 31) % 400),
            wrench_to_apply_ns: Some(5_000 + (k * 1_299_709) % 2_000),
            cycle_ns: Some(60_000 + (k * 15_485_863) % 20_000),
            round_trip_ns: Some(25_000 + (k * 32_452_843) % 9_000),
            link_round_trip_ns: None,
            link_offset_ns: None,
            plant_link_round_trip_ns: None,
            plant_link_offset_ns: None,
        };
        let publish = time.release(k) + 70_000;
        out.push(cycle_log(
            c,
            &time,
            publish,
            &timing,
            &CycleStatus::default(),
        ));
    });
    out
}

fn scenario_info(cycles: u64) -> logs::RunInfo {
    let config = Config::default();
    let scenario = config
        .scenario("the default configuration")
        .expect("defaults are valid");
    let mut info = run_info(&scenario, "realtime");
    info.rate_hz = RATE_HZ as f64;
    info.planned_cycles = cycles;
    info
}

struct RealTimeFigures {
    compression: &'static str,
    cycles: u64,
    dropped: u64,
    push: logs::LatencySummary,
    bytes_per_cycle: f64,
}

/// Step 1: a real-time producer at 10 kHz for `seconds`; with no
/// compression given, the baseline: the same loop with the same timed
/// window left empty and no logger running (two clock reads: the host's own
/// noise in that window).
fn real_time(
    records: &[CycleLog],
    compression: Option<Compression>,
    seconds: u64,
) -> RealTimeFigures {
    let cycles = seconds * RATE_HZ;
    let name = compression.map_or("baseline (no logger)", Compression::as_str);
    let path = std::env::temp_dir().join(format!("octohil-logger-bench-{}.mcap", name.len()));
    let sink = compression.map(|compression| {
        let options = LogOptions {
            compression,
            queue_capacity: std::env::var("LOGGER_BENCH_QUEUE")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(logs::writer::QUEUE_CAPACITY),
            ..LogOptions::default()
        };
        LogSink::create(&path, &scenario_info(cycles), BTreeMap::new(), &options).expect("log")
    });
    let cpus = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let push = std::thread::scope(|s| {
        s.spawn(|| {
            let report = setup_current_thread(&RealtimeRequest {
                priority: Some(80),
                cpu: Some(cpus - 1),
                lock_memory: true,
            });
            for r in &report.refused {
                eprintln!("logger bench: refused: {r}");
            }
            // As the executive does: no deep idle states between releases.
            let _dma = executive::rt::DmaLatencyGuard::hold().ok();
            let mut push = Latency::new();
            let period = 1_000_000_000 / RATE_HZ;
            let t0 = monotonic_ns() + 1_000_000;
            for k in 0..cycles {
                sleep_until(t0 + k * period);
                // The record is made before the timed window, as the
                // executive's is (from hot data): the window holds the push.
                let mut r = records[(k as usize) % records.len()];
                r.cycle = k;
                r.log_time_ns = 1_765_000_000_000_000_000 + k * period;
                std::hint::black_box(&r);
                let before = monotonic_ns();
                if let Some(sink) = &sink {
                    sink.push(&r);
                }
                push.record(monotonic_ns() - before);
            }
            push
        })
        .join()
        .expect("producer")
    });
    let stats = sink
        .map(|s| s.finish(Vec::new()).expect("finish"))
        .unwrap_or_default();
    let _ = std::fs::remove_file(&path);
    RealTimeFigures {
        compression: name,
        cycles,
        dropped: stats.dropped,
        push: push.summary(),
        bytes_per_cycle: stats.bytes as f64 / cycles as f64,
    }
}

/// Step 2: records per second the writer takes when fed without pause.
fn capacity(records: &[CycleLog], compression: Compression) -> f64 {
    let n = 200_000u64;
    let path = std::env::temp_dir().join("octohil-logger-bench-capacity.mcap");
    let options = LogOptions {
        compression,
        ..LogOptions::default()
    };
    let sink = LogSink::create(&path, &scenario_info(n), BTreeMap::new(), &options).expect("log");
    let start = Instant::now();
    for k in 0..n {
        let mut r = records[(k as usize) % records.len()];
        r.cycle = k;
        sink.push_waiting(&r);
    }
    sink.finish(Vec::new()).expect("finish");
    let rate = n as f64 / start.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&path);
    rate
}

/// The numbers of one cycle's six messages, as raw little-endian bytes.
fn binary_messages(r: &CycleLog, out: &mut [Vec<u8>; 6]) {
    for b in out.iter_mut() {
        b.clear();
    }
    let put = |b: &mut Vec<u8>, xs: &[f64]| {
        for x in xs {
            b.extend_from_slice(&x.to_le_bytes());
        }
    };
    let [cycle, timing, tf_body, tf_desired, pose_body, pose_desired] = out;
    cycle.extend_from_slice(&r.cycle.to_le_bytes());
    for xs in [
        &r.position_error[..],
        &r.attitude_error,
        &r.surface,
        &r.wrench,
        &r.unsaturated,
        &r.position,
        &r.attitude,
        &r.velocity,
        &r.angular_velocity,
        &r.axis_thrust,
        &r.rotor_speed,
    ] {
        put(cycle, xs);
    }
    cycle.push(u8::from(r.fallback));
    for t in [
        r.timing.wakeup_ns,
        r.timing.release_lag_ns,
        r.timing.state_to_controller_ns,
        r.timing.controller_compute_ns,
        r.timing.wrench_to_apply_ns,
        r.timing.cycle_ns,
        r.timing.round_trip_ns,
    ] {
        timing.extend_from_slice(&t.unwrap_or(0).to_le_bytes());
    }
    timing.extend_from_slice(&[0; 11]);
    for (b, p) in [
        (tf_body, &r.vehicle),
        (tf_desired, &r.desired),
        (pose_body, &r.vehicle),
        (pose_desired, &r.desired),
    ] {
        b.extend_from_slice(&r.log_time_ns.to_le_bytes());
        put(b, &p.position);
        put(b, &p.attitude);
    }
}

struct EncodingFigures {
    bytes_per_cycle: f64,
    ns_per_cycle: f64,
}

/// Step 3, binary: the same messages, raw, through zstd MCAP chunks.
fn binary_encoding(records: &[CycleLog]) -> EncodingFigures {
    let path = std::env::temp_dir().join("octohil-logger-bench-binary.mcap");
    let file = std::io::BufWriter::new(std::fs::File::create(&path).expect("file"));
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(1 << 20))
        .compression_threads(0)
        .create(file)
        .expect("mcap");
    let schema = w.add_schema("raw", "", b"").expect("schema");
    let channels: Vec<u16> = (0..6)
        .map(|i| {
            w.add_channel(schema, &format!("/c{i}"), "binary", &BTreeMap::new())
                .expect("channel")
        })
        .collect();
    let mut bufs: [Vec<u8>; 6] = Default::default();
    let n = records.len() * 5;
    let start = Instant::now();
    for k in 0..n {
        let r = &records[k % records.len()];
        binary_messages(r, &mut bufs);
        for (c, b) in channels.iter().zip(&bufs) {
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: *c,
                    sequence: k as u32,
                    log_time: r.log_time_ns,
                    publish_time: r.publish_time_ns,
                },
                b,
            )
            .expect("write");
        }
    }
    w.finish().expect("finish");
    let ns = start.elapsed().as_nanos() as f64 / n as f64;
    drop(w);
    let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
    let _ = std::fs::remove_file(&path);
    EncodingFigures {
        bytes_per_cycle: bytes as f64 / n as f64,
        ns_per_cycle: ns,
    }
}

/// Step 3, JSON: what the log writes, timed end to end through the sink.
fn json_encoding(records: &[CycleLog]) -> EncodingFigures {
    let n = (records.len() * 5) as u64;
    let path = std::env::temp_dir().join("octohil-logger-bench-json.mcap");
    let sink = LogSink::create(
        &path,
        &scenario_info(n),
        BTreeMap::new(),
        &LogOptions::default(),
    )
    .expect("log");
    let start = Instant::now();
    for k in 0..n {
        let mut r = records[(k as usize) % records.len()];
        r.cycle = k;
        sink.push_waiting(&r);
    }
    let stats = sink.finish(Vec::new()).expect("finish");
    let ns = start.elapsed().as_nanos() as f64 / n as f64;
    let _ = std::fs::remove_file(&path);
    EncodingFigures {
        bytes_per_cycle: stats.bytes as f64 / n as f64,
        ns_per_cycle: ns,
    }
}

fn main() {
    let seconds: u64 = std::env::var("LOGGER_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    let records = scenario_records();
    println!(
        "## Logger at {} kHz, {seconds} s per compression ({} scenario records of {} bytes replayed)\n",
        RATE_HZ / 1000,
        records.len(),
        std::mem::size_of::<CycleLog>()
    );
    println!("| compression | cycles | dropped | push p50 [ns] | p99 [ns] | p99.9 [ns] | max [ns] | bytes/cycle | writer capacity [cycles/s] |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for c in [
        None,
        Some(Compression::Zstd),
        Some(Compression::Lz4),
        Some(Compression::None),
    ] {
        let f = real_time(&records, c, seconds);
        let cap = c.map_or(0.0, |c| capacity(&records, c));
        let ns = |us: Option<f64>| us.map_or("-".to_string(), |v| format!("{:.0}", v * 1000.0));
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.0} | {:.0} |",
            f.compression,
            f.cycles,
            f.dropped,
            ns(f.push.p50_us),
            ns(f.push.p99_us),
            ns(f.push.p999_us),
            ns(f.push.max_us),
            f.bytes_per_cycle,
            cap
        );
    }
    let json = json_encoding(&records);
    let binary = binary_encoding(&records);
    println!("\n| encoding (zstd chunks) | bytes/cycle | encode+write [ns/cycle] |");
    println!("|---|---|---|");
    println!(
        "| JSON + JSON Schema (the log) | {:.0} | {:.0} |",
        json.bytes_per_cycle, json.ns_per_cycle
    );
    println!(
        "| raw little-endian numbers (protobuf's floor) | {:.0} | {:.0} |",
        binary.bytes_per_cycle, binary.ns_per_cycle
    );
    println!(
        "| ratio JSON / raw | {:.2} | {:.2} |",
        json.bytes_per_cycle / binary.bytes_per_cycle,
        json.ns_per_cycle / binary.ns_per_cycle
    );
}
