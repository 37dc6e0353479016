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
//!    producer (one clock read included), bytes per cycle in the file
//!    (`executive::bench::logger`, which `octohil bench` runs with zstd);
//! 2. the writer's capacity: records per second when it is fed as fast as
//!    it takes them (`push_waiting`, as `sim` does);
//! 3. the encoding: the log's own (protobuf, through the sink end to end)
//!    against raw little-endian numbers of the same fields (the floor of
//!    any encoding that keeps the doubles), both through zstd MCAP chunks:
//!    bytes per cycle and encoding time per cycle.
//!
//! It prints a markdown table for BENCHMARKS.md. `LOGGER_BENCH_SECONDS`
//! sets the real-time duration of each of step 1's runs (default 60).
#![allow(missing_docs)]

use std::collections::BTreeMap;
use std::time::Instant;

use executive::bench::logger::{self, LoggerFigures, RATE_HZ};
use logs::{Compression, CycleLog, LogOptions, LogSink};

/// Step 1: `executive::bench::logger::real_time` (what `octohil bench`
/// measures, there with zstd only) for each compression and the baseline.
fn real_time(
    records: &[CycleLog],
    compression: Option<Compression>,
    seconds: u64,
) -> LoggerFigures {
    let queue = std::env::var("LOGGER_BENCH_QUEUE")
        .ok()
        .and_then(|s| s.parse().ok());
    logger::real_time(
        records,
        compression,
        seconds as f64,
        queue,
        executive::bench::cpu(),
    )
    .expect("logger run")
}

fn scenario_info(cycles: u64) -> logs::RunInfo {
    logger::scenario_info(cycles).expect("defaults are valid")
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

/// The numbers of one cycle's four messages, as raw little-endian bytes.
fn binary_messages(r: &CycleLog, out: &mut [Vec<u8>; 4]) {
    for b in out.iter_mut() {
        b.clear();
    }
    let put = |b: &mut Vec<u8>, xs: &[f64]| {
        for x in xs {
            b.extend_from_slice(&x.to_le_bytes());
        }
    };
    let [cycle, timing, tf_body, tf_desired] = out;
    cycle.extend_from_slice(&r.cycle.to_le_bytes());
    for xs in [
        &r.position_error[..],
        &r.attitude_error,
        &r.wrench,
        &r.axis_thrust,
    ] {
        put(cycle, xs);
    }
    for xs in [r.surface, r.unsaturated].iter().flatten() {
        put(cycle, xs);
    }
    if let Some(m) = &r.measured {
        for xs in [
            &m.position[..],
            &m.attitude,
            &m.velocity,
            &m.angular_velocity,
        ] {
            put(cycle, xs);
        }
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
    for (b, p) in [(tf_body, &r.vehicle), (tf_desired, &r.desired)] {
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
    let channels: Vec<u16> = (0..4)
        .map(|i| {
            w.add_channel(schema, &format!("/c{i}"), "binary", &BTreeMap::new())
                .expect("channel")
        })
        .collect();
    let mut bufs: [Vec<u8>; 4] = Default::default();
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

/// Step 3, the log: what it writes, timed end to end through the sink.
fn log_encoding(records: &[CycleLog]) -> EncodingFigures {
    let n = (records.len() * 5) as u64;
    let path = std::env::temp_dir().join("octohil-logger-bench-log.mcap");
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
    let records = logger::scenario_records().expect("the scenario's records");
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
            f.drops,
            ns(f.push.p50_us),
            ns(f.push.p99_us),
            ns(f.push.p999_us),
            ns(f.push.max_us),
            f.bytes_per_cycle,
            cap
        );
    }
    let log = log_encoding(&records);
    let binary = binary_encoding(&records);
    println!("\n| encoding (zstd chunks) | bytes/cycle | encode+write [ns/cycle] |");
    println!("|---|---|---|");
    println!(
        "| protobuf (the log) | {:.0} | {:.0} |",
        log.bytes_per_cycle, log.ns_per_cycle
    );
    println!(
        "| raw little-endian numbers (the floor) | {:.0} | {:.0} |",
        binary.bytes_per_cycle, binary.ns_per_cycle
    );
    println!(
        "| ratio log / raw | {:.2} | {:.2} |",
        log.bytes_per_cycle / binary.bytes_per_cycle,
        log.ns_per_cycle / binary.ns_per_cycle
    );
}
