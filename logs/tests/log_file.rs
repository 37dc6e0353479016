//! The log file itself: what goes in comes back bit for bit, every
//! per-cycle channel has one message per cycle, every message matches its
//! channel's schema, and a file cut short is readable up to its last
//! complete chunk.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

mod common;

use common::temp;
use logs::writer::topics;
use logs::{
    CycleLog, CycleStatus, CycleTiming, EventLog, Level, LogAttachment, LogOptions, LogSink,
    MeasuredState, Pose, RunInfo, RunLog,
};
use serde_json::Value;

/// A motor-level run, so the actuators' channel is written and read too.
fn info(mode: &str, cycles: u64) -> RunInfo {
    RunInfo {
        motor_level: true,
        faults: true,
        ..common::run_info("fdsm", "default", mode, cycles)
    }
}

/// A deterministic stream of awkward f64s: tiny, huge, negative, subnormal.
struct Values(u64);

impl Values {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let bits = self.0 >> 11;
        let x = bits as f64 / (1u64 << 53) as f64 - 0.5;
        match self.0 % 7 {
            0 => x * 1e-300,
            1 => x * 1e12,
            2 => f64::MIN_POSITIVE / 3.0,
            _ => x,
        }
    }
    fn array<const N: usize>(&mut self) -> [f64; N] {
        std::array::from_fn(|_| self.next())
    }
}

fn record(k: u64, v: &mut Values) -> CycleLog {
    CycleLog {
        cycle: k,
        log_time_ns: 1_700_000_000_000_000_000 + k * 1_000_000,
        publish_time_ns: 1_700_000_000_000_000_000 + k * 1_000_000 + 12_345,
        position_error: v.array(),
        attitude_error: v.array(),
        // The optional parts present in some cycles and not in others.
        surface: k.is_multiple_of(2).then(|| v.array()),
        wrench: v.array(),
        unsaturated: k.is_multiple_of(3).then(|| v.array()),
        measured: k.is_multiple_of(4).then(|| MeasuredState {
            position: v.array(),
            attitude: v.array(),
            velocity: v.array(),
            angular_velocity: v.array(),
        }),
        axis_thrust: v.array(),
        fallback: k.is_multiple_of(5),
        vehicle: Pose {
            position: v.array(),
            attitude: v.array(),
        },
        desired: Pose {
            position: v.array(),
            attitude: v.array(),
        },
        timing: CycleTiming {
            wakeup_ns: (!k.is_multiple_of(3)).then_some(k * 17),
            release_lag_ns: Some(k * 19),
            state_to_controller_ns: Some(4_000 + k),
            controller_compute_ns: (!k.is_multiple_of(4)).then_some(1_000),
            wrench_to_apply_ns: Some(3),
            cycle_ns: Some(50_000 + k),
            round_trip_ns: (!k.is_multiple_of(4)).then_some(9_000 + k),
            link_round_trip_ns: (k.is_multiple_of(2)).then_some(30_000 + k),
            link_offset_ns: (k.is_multiple_of(2)).then_some(-(k as i64)),
            plant_link_round_trip_ns: (k % 3 == 1).then_some(20_000 + k),
            plant_link_offset_ns: (k % 3 == 1).then_some(k as i64),
        },
        status: CycleStatus {
            host_late: k.is_multiple_of(11),
            late_wakeup: k.is_multiple_of(13),
            catch_up: k.is_multiple_of(17),
            controller_late: k.is_multiple_of(4),
            non_finite: false,
            out_of_limit: k.is_multiple_of(23),
            stale: (k % 7) as u32,
            out_of_order: u32::from(k.is_multiple_of(29)),
            fallback: k.is_multiple_of(5),
            link_rejected: (k.is_multiple_of(31)).into(),
        },
        // Every other cycle, as when a board's commands come and go.
        actuators: (k % 2 == 1).then(|| logs::Actuators {
            motors: v.array().map(|x: f64| x.abs().fract()),
            rotor_speed: v.array().map(f64::abs),
            sensors: logs::SensorSample::from_array(v.array()),
        }),
        environment: Some(logs::Environment {
            wind: v.array(),
            rotor_efficiency: v.array(),
        }),
    }
}

fn write_log(name: &str, n: u64, options: &LogOptions) -> (PathBuf, Vec<CycleLog>) {
    let path = temp(name);
    let mut meta = BTreeMap::new();
    meta.insert("config".to_string(), "{}".to_string());
    let sink = LogSink::create(&path, &info("realtime", n), meta, options).expect("create");
    let mut v = Values(42);
    let records: Vec<CycleLog> = (0..n).map(|k| record(k, &mut v)).collect();
    for r in &records {
        sink.push_waiting(r);
        if r.cycle % 100 == 0 {
            assert!(sink.push_event(&EventLog {
                cycle: r.cycle,
                log_time_ns: r.log_time_ns,
                level: Level::Warning,
                kind: "fallback_applied",
                detail: "last good wrench held",
            }));
        }
    }
    let mut rt = BTreeMap::new();
    rt.insert("sched_policy".to_string(), "SCHED_FIFO".to_string());
    sink.add_metadata("realtime", rt);
    let stats = sink
        .finish(vec![LogAttachment {
            name: "summary.json".to_string(),
            media_type: "application/json".to_string(),
            data: b"{\"ok\":true}".to_vec(),
        }])
        .expect("finish");
    assert_eq!(stats.records, n);
    assert_eq!(stats.dropped, 0);
    assert!(stats.bytes > 0);
    (path, records)
}

#[test]
fn what_is_written_reads_back_bit_for_bit() {
    let (path, records) = write_log("roundtrip.mcap", 1500, &LogOptions::default());
    let log = RunLog::read(&path).expect("read");
    assert!(log.complete);
    assert_eq!(log.info, info("realtime", 1500));
    assert_eq!(log.cycles.len(), records.len());
    for (a, b) in records.iter().zip(&log.cycles) {
        // Bit-exact: compare the f64s through their bits, so -0.0 and
        // subnormals count.
        let bits = |c: &CycleLog| -> Vec<u64> {
            let m = c.measured.unwrap_or_default();
            c.position_error
                .iter()
                .chain(&c.attitude_error)
                .chain(c.surface.iter().flatten())
                .chain(&c.wrench)
                .chain(c.unsaturated.iter().flatten())
                .chain(&m.position)
                .chain(&m.attitude)
                .chain(&m.velocity)
                .chain(&m.angular_velocity)
                .chain(&c.axis_thrust)
                .chain(&c.vehicle.position)
                .chain(&c.vehicle.attitude)
                .chain(&c.desired.position)
                .chain(&c.desired.attitude)
                .map(|x| x.to_bits())
                .collect()
        };
        assert_eq!(bits(a), bits(b), "cycle {}", a.cycle);
        let present = |c: &CycleLog| {
            (
                c.surface.is_some(),
                c.unsaturated.is_some(),
                c.measured.is_some(),
            )
        };
        assert_eq!(present(a), present(b), "cycle {}", a.cycle);
        assert_eq!(a.timing, b.timing, "cycle {}", a.cycle);
        assert_eq!(a.status, b.status, "cycle {}", a.cycle);
        assert_eq!(
            (a.cycle, a.log_time_ns, a.publish_time_ns, a.fallback),
            (b.cycle, b.log_time_ns, b.publish_time_ns, b.fallback)
        );
    }
    assert_eq!(log.events.len(), 15);
    assert_eq!(log.events[3].cycle, 300);
    assert_eq!(log.events[3].kind, "fallback_applied");
    assert_eq!(log.events[3].detail, "last good wrench held");
    assert_eq!(log.events[3].level, Level::Warning);
    assert_eq!(log.metadata["octohil"]["config"], "{}");
    assert_eq!(log.metadata["realtime"]["sched_policy"], "SCHED_FIFO");
    let summary = log.attachment("summary.json").expect("summary attached");
    assert_eq!(summary.data, b"{\"ok\":true}");

    // The timing and misses recomputed from the log are those of the records.
    let mut t = logs::Timings::new();
    let mut m = logs::Misses::default();
    for r in &records {
        t.record(&r.timing);
        m.add(&r.status);
    }
    assert_eq!(log.timings().summary(), t.summary());
    assert_eq!(log.misses(), m);
}

/// Every message of the file, as (topic, schema name, sequence, log time,
/// content), each decoded with the descriptors the file itself carries.
fn messages(path: &PathBuf) -> Vec<(String, String, u32, u64, Value)> {
    let bytes = std::fs::read(path).expect("read");
    let mut out = Vec::new();
    let whole = logs::text::messages(
        &bytes,
        |_| true,
        |m| {
            out.push((m.topic, m.schema, m.sequence, m.log_time_ns, m.value));
            Ok(())
        },
    )
    .expect("every message decodes");
    assert!(whole.whole, "read to the end");
    out
}

#[test]
fn every_per_cycle_channel_has_exactly_one_message_per_cycle() {
    let n = 800;
    let (path, records) = write_log("channels.mcap", n, &LogOptions::default());
    let all = messages(&path);
    for topic in [
        topics::CYCLE,
        topics::TIMING,
        topics::TF,
        topics::ENVIRONMENT,
    ] {
        let on: Vec<_> = all.iter().filter(|m| m.0 == topic).collect();
        let sequences: BTreeSet<u32> = on.iter().map(|m| m.2).collect();
        assert_eq!(on.len() as u64, n, "{topic}");
        assert_eq!(sequences, (0..n as u32).collect(), "{topic}: one per cycle");
        for m in &on {
            // log_time is the scheduled release of that cycle.
            assert_eq!(m.3, records[m.2 as usize].log_time_ns, "{topic}");
        }
    }
    for (topic, count) in [(topics::RUN, 1), (topics::SCENE, 1), (topics::EVENTS, 8)] {
        assert_eq!(
            all.iter().filter(|m| m.0 == topic).count(),
            count,
            "{topic}"
        );
    }
    let names: BTreeMap<&str, &str> = all.iter().map(|m| (m.0.as_str(), m.1.as_str())).collect();
    assert_eq!(names[topics::TF], "foxglove.FrameTransforms");
    assert_eq!(
        names.len(),
        8,
        "the run, the drawing, five per-cycle channels (cycle, timing, actuators, environment, tf) and the events: {names:?}"
    );
    assert_eq!(names[topics::SCENE], "foxglove.SceneUpdate");
    assert_eq!(names[topics::EVENTS], "foxglove.Log");
}

#[test]
fn every_channel_is_protobuf_with_descriptors_that_define_its_message() {
    let (path, _) = write_log("schemas.mcap", 300, &LogOptions::default());
    let bytes = std::fs::read(&path).expect("read");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a finished log has one");
    let mut names = BTreeSet::new();
    for channel in summary.channels.values() {
        assert_eq!(channel.message_encoding, "protobuf", "{}", channel.topic);
        let schema = channel.schema.as_ref().expect("every channel has a schema");
        assert_eq!(schema.encoding, "protobuf", "{}", channel.topic);
        let pool = prost_reflect::DescriptorPool::decode(&schema.data[..]).expect("descriptors");
        assert!(
            pool.get_message_by_name(&schema.name).is_some(),
            "{} names {}, which its descriptors define",
            channel.topic,
            schema.name
        );
        names.insert(schema.name.clone());
    }
    assert_eq!(names.len(), 8, "every schema was checked: {names:?}");
    // And every message decodes with them (`messages` fails otherwise).
    assert!(messages(&path).len() > 900);
}

#[test]
fn a_message_that_does_not_decode_is_an_error_naming_its_topic() {
    let path = temp("garbled.mcap");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&path).expect("create"),
    ))
    .expect("writer");
    let cycle = logs::schema::schemas::CYCLE;
    let schema = w
        .add_schema(cycle.name, "protobuf", cycle.data)
        .expect("schema");
    let channel = w
        .add_channel(schema, topics::CYCLE, "protobuf", &BTreeMap::new())
        .expect("channel");
    let header = mcap::records::MessageHeader {
        channel_id: channel,
        sequence: 3,
        log_time: 1,
        publish_time: 1,
    };
    // A length-delimited field whose length runs past the end.
    w.write_to_known_channel(&header, &[0x12, 0x40, 0x00])
        .expect("message");
    w.finish().expect("finish");
    drop(w);
    let bytes = std::fs::read(&path).expect("read");
    let e = logs::text::messages(&bytes, |_| true, |_| Ok(())).expect_err("garbled");
    assert!(e.contains("/octohil/cycle message 3"), "{e}");
    let e = RunLog::read(&path).expect_err("garbled");
    assert!(e.to_string().contains("/octohil/cycle message 3"), "{e}");
}

#[test]
fn a_file_cut_short_reads_up_to_its_last_complete_chunk() {
    // Small chunks, so the file has many.
    let options = LogOptions {
        chunk_size: 64 * 1024,
        ..LogOptions::default()
    };
    let (path, records) = write_log("cut.mcap", 3000, &options);
    let bytes = std::fs::read(&path).expect("read");
    let mut best = 0;
    for fraction in [0.3, 0.55, 0.8, 0.97] {
        let cut = (bytes.len() as f64 * fraction) as usize;
        let log = RunLog::from_bytes(&bytes[..cut]).expect("a cut file is still a log");
        assert!(!log.complete, "cut at {fraction}");
        assert!(
            !log.cycles.is_empty() && log.cycles.len() < records.len(),
            "cut at {fraction}: {} cycles",
            log.cycles.len()
        );
        assert!(
            log.cycles.len() >= best,
            "a longer file holds no fewer cycles"
        );
        best = log.cycles.len();
        // What is read is exactly the beginning of what was written.
        for (a, b) in records.iter().zip(&log.cycles) {
            assert_eq!(a.wrench.map(f64::to_bits), b.wrench.map(f64::to_bits));
        }
        assert!(
            log.attachment("summary.json").is_none(),
            "the summary is only at the end"
        );
    }
    assert!(
        best > 2000,
        "most of the file survives a cut at 97 %: {best}"
    );
}

#[test]
fn a_sim_log_has_no_timing_channel_and_a_file_that_is_not_a_log_is_an_error() {
    let path = temp("sim.mcap");
    let sink = LogSink::create(
        &path,
        &info("sim", 3),
        BTreeMap::new(),
        &LogOptions::default(),
    )
    .expect("create");
    let mut v = Values(1);
    for k in 0..3 {
        sink.push_waiting(&record(k, &mut v));
    }
    sink.finish(Vec::new()).expect("finish");
    assert!(messages(&path).iter().all(|m| m.0 != topics::TIMING));
    let log = RunLog::read(&path).expect("read");
    assert_eq!(log.cycles.len(), 3);
    assert_eq!(log.cycles[1].timing, CycleTiming::default());

    let junk = temp("junk.mcap");
    std::fs::write(&junk, b"not an mcap file at all").expect("write");
    let e = RunLog::read(&junk).expect_err("junk is not a log");
    assert!(e.to_string().contains("junk.mcap"), "{e}");
}

#[test]
fn a_full_queue_counts_what_it_drops_and_loses_nothing_else() {
    let n = 60_000u64;
    let path = temp("drops.mcap");
    let sink = LogSink::create(
        &path,
        &info("realtime", n),
        BTreeMap::new(),
        &LogOptions::default(),
    )
    .expect("create");
    let mut v = Values(3);
    let r = record(0, &mut v);
    let mut accepted = 0u64;
    for k in 0..n {
        // Pushed far faster than the writer encodes: the queue fills.
        if sink.push(&CycleLog {
            cycle: accepted,
            ..r
        }) {
            accepted += 1;
        }
        let _ = k;
    }
    let stats = sink.finish(Vec::new()).expect("finish");
    assert_eq!(stats.records + stats.dropped, n, "{stats:?}");
    assert_eq!(stats.records, accepted);
    assert!(stats.dropped > 0, "the queue never filled: {stats:?}");
    assert_eq!(
        RunLog::read(&path).expect("read").cycles.len() as u64,
        accepted
    );
}

/// Every message's log time within the cycles' releases and its publish
/// time within the first release and the last record: what a viewer sizes
/// its timeline from.
fn assert_inside_the_run(bytes: &[u8], what: &str) {
    let mut all = Vec::new();
    logs::text::messages(
        bytes,
        |_| true,
        |m| {
            all.push(m);
            Ok(())
        },
    )
    .expect("decodes");
    let cycles: Vec<_> = all.iter().filter(|m| m.topic == topics::CYCLE).collect();
    let first = cycles.first().expect("cycles").log_time_ns;
    let last = cycles.last().expect("cycles").log_time_ns;
    let last_publish = cycles.iter().map(|m| m.publish_time_ns).max().unwrap_or(0);
    for m in &all {
        assert!(
            (first..=last).contains(&m.log_time_ns),
            "{what}: {} message {} logged at {}, outside [{first}, {last}]",
            m.topic,
            m.sequence,
            m.log_time_ns
        );
        assert!(
            (first..=last_publish).contains(&m.publish_time_ns),
            "{what}: {} published at {}",
            m.topic,
            m.publish_time_ns
        );
    }
    for one_off in [topics::RUN, topics::SCENE] {
        let m = all.iter().find(|m| m.topic == one_off).expect("one-off");
        assert_eq!(
            m.log_time_ns, first,
            "{what}: {one_off} at cycle 0's release"
        );
    }
    // A viewer sizes its timeline from the summary: the statistics and
    // every chunk's index, an empty chunk's included.
    let summary = mcap::Summary::read(bytes)
        .expect("summary")
        .expect("a complete file");
    let stats = summary.stats.expect("statistics");
    assert_eq!(
        (stats.message_start_time, stats.message_end_time),
        (first, last),
        "{what}"
    );
    for c in &summary.chunk_indexes {
        let span = c.message_start_time..=c.message_end_time;
        assert!(
            (first..=last).contains(span.start()) && (first..=last).contains(span.end()),
            "{what}: a chunk indexed at {span:?}, outside [{first}, {last}]"
        );
    }
}

#[test]
fn every_message_of_a_log_and_of_its_recovered_copy_lies_in_the_run() {
    let options = LogOptions {
        chunk_size: 64 * 1024,
        ..LogOptions::default()
    };
    let (path, _) = write_log("inside.mcap", 2000, &options);
    let bytes = std::fs::read(&path).expect("read");
    assert_inside_the_run(&bytes, "the log");
    // Cut, as a SIGKILL leaves it, and recovered.
    let cut = temp("inside-cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).expect("write");
    let recovered = temp("inside-recovered.mcap");
    logs::recover::recover(&cut, &recovered).expect("recover");
    assert_inside_the_run(&std::fs::read(&recovered).expect("read"), "recovered");
}

#[test]
fn the_run_record_is_stamped_at_the_start_the_writer_is_told() {
    let path = temp("begin.mcap");
    let sink = LogSink::create(
        &path,
        &info("realtime", 2),
        BTreeMap::new(),
        &LogOptions::default(),
    )
    .expect("create");
    let mut v = Values(9);
    let start = 1_700_000_000_000_000_000;
    sink.begin(start);
    for k in 0..2 {
        sink.push_waiting(&CycleLog {
            log_time_ns: start + k * 1000,
            publish_time_ns: start + k * 1000,
            ..record(k, &mut v)
        });
    }
    sink.finish(Vec::new()).expect("finish");
    let all = messages(&path);
    let run = all.iter().find(|m| m.0 == topics::RUN).expect("run record");
    assert_eq!(run.3, start);
    // A log with no cycle at all still says what the run was.
    let empty = temp("begin-empty.mcap");
    let sink = LogSink::create(
        &empty,
        &info("realtime", 2),
        BTreeMap::new(),
        &LogOptions::default(),
    )
    .expect("create");
    sink.finish(Vec::new()).expect("finish");
    assert_eq!(
        RunLog::read(&empty).expect("read").info,
        info("realtime", 2)
    );
}

/// A tap that keeps what it is handed: (topic, log time).
struct Recorder(std::sync::Arc<std::sync::Mutex<Vec<(&'static str, u64)>>>);

impl logs::MessageTap for Recorder {
    fn channel(&mut self, _: &'static str, _: logs::schema::Schema) {}
    fn message(&mut self, topic: &'static str, log_time_ns: u64, _: &[u8]) {
        if let Ok(mut seen) = self.0.lock() {
            seen.push((topic, log_time_ns));
        }
    }
}

#[test]
fn a_board_s_stream_is_stamped_inside_its_run_too() {
    let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let tap = Box::new(Recorder(std::sync::Arc::clone(&seen)));
    let sink = LogSink::stream(&info("board", 50), &LogOptions::default(), tap).expect("stream");
    let mut v = Values(5);
    let records: Vec<CycleLog> = (0..50).map(|k| record(k, &mut v)).collect();
    for r in &records {
        sink.push_waiting(r);
    }
    sink.finish(Vec::new()).expect("finish");
    let seen = seen.lock().expect("seen");
    let (first, last) = (records[0].log_time_ns, records[49].log_time_ns);
    assert!(seen.iter().any(|(t, _)| *t == topics::RUN));
    for (topic, t) in seen.iter() {
        assert!((first..=last).contains(t), "{topic} at {t}");
    }
}
