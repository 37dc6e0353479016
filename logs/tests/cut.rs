//! Logs cut short at every few KiB, as a crash or a full disk leaves them:
//! the project's reader takes what is before the cut and never fails on it
//! once the run's description is on disk, and `recover` turns each cut file
//! into a complete, indexed one that a complete-file reader accepts, holding
//! every message the cut left whole, in order.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::OnceLock;

mod common;

use logs::recover::recover_bytes;
use logs::{CycleLog, LogOptions, LogSink, RunLog};

const CYCLES: u64 = 1500;

type Messages = Vec<(String, u32, u64, Vec<u8>)>;

/// A log of several small chunks, and every message in it (topic,
/// sequence, log time, data) in file order.
fn log() -> &'static (Vec<u8>, Messages) {
    static LOG: OnceLock<(Vec<u8>, Messages)> = OnceLock::new();
    LOG.get_or_init(|| write_log("cut.mcap", 32 * 1024, 200_000_000, CYCLES))
}

/// The same in chunks as large as the default's (1 MiB, several zstd
/// blocks each, so a cut through one leaves whole blocks before it).
fn log_of_large_chunks() -> &'static (Vec<u8>, Messages) {
    static LOG: OnceLock<(Vec<u8>, Messages)> = OnceLock::new();
    // Enough cycles for several such chunks of protobuf messages.
    LOG.get_or_init(|| write_log("large.mcap", 1 << 20, 60_000_000_000, 8 * CYCLES))
}

fn write_log(
    name: &str,
    chunk_size: u64,
    flush_interval_ns: u64,
    cycles: u64,
) -> (Vec<u8>, Messages) {
    {
        let path = common::temp(name);
        let info = common::run_info("fdsm", "default", "realtime", cycles);
        let options = LogOptions {
            chunk_size,
            flush_interval_ns,
            ..LogOptions::default()
        };
        let sink = LogSink::create(&path, &info, BTreeMap::new(), &options).expect("create");
        for k in 0..cycles {
            sink.push_waiting(&CycleLog {
                cycle: k,
                log_time_ns: k * 1_000_000,
                publish_time_ns: k * 1_000_000 + 5,
                wrench: [k as f64 * 0.1; 6],
                ..CycleLog::default()
            });
        }
        sink.finish(Vec::new()).expect("finish");
        let bytes = std::fs::read(&path).expect("read");
        let messages = messages(&bytes);
        (bytes, messages)
    }
}

/// The messages of a complete file, through mcap's own complete-file reader.
fn messages(bytes: &[u8]) -> Messages {
    mcap::MessageStream::new(bytes)
        .expect("a complete MCAP file")
        .map(|m| {
            let m = m.expect("a message");
            (
                m.channel.topic.clone(),
                m.sequence,
                m.log_time,
                m.data.into_owned(),
            )
        })
        .collect()
}

#[test]
fn every_cut_reads_as_far_as_it_goes_and_recovers_to_a_complete_file() {
    let (bytes, all) = log();
    assert!(
        bytes.len() > 64 * 1024,
        "several chunks: {} bytes",
        bytes.len()
    );
    let out = common::temp("recovered.mcap");
    let (mut last_cycles, mut last_messages) = (0, 0);
    let cuts: Vec<usize> = (8..bytes.len())
        .step_by(4096)
        .chain([bytes.len()])
        .collect();
    for n in cuts {
        let cut = &bytes[..n];
        let r = recover_bytes(cut, Path::new("cut"), &out).expect("recover");
        let fixed = std::fs::read(&out).expect("the recovered file");
        // A complete file: its summary is there, and every message in it is
        // the original's, in order, from the first.
        assert!(
            mcap::Summary::read(&fixed).expect("summary").is_some(),
            "cut at {n}: no summary"
        );
        let got = messages(&fixed);
        assert_eq!(got.len() as u64, r.messages, "cut at {n}");
        assert_eq!(&all[..got.len()], &got[..], "cut at {n}: not a prefix");
        assert!(
            got.len() >= last_messages,
            "cut at {n}: fewer than a shorter cut"
        );
        last_messages = got.len();
        // The reader takes what the cut left, once the run record is there.
        match RunLog::from_bytes(cut) {
            Ok(read) => {
                assert_eq!(read.complete, n == bytes.len(), "cut at {n}");
                let cycles = read.cycles.len();
                assert!(
                    cycles >= last_cycles,
                    "cut at {n}: {cycles} < {last_cycles}"
                );
                last_cycles = cycles;
                // The recovered file reads back to at least as many cycles.
                let again = RunLog::from_bytes(&fixed).expect("the recovered file reads");
                assert!(again.complete);
                assert!(again.cycles.len() >= cycles, "cut at {n}");
            }
            Err(e) => assert!(
                !got.iter().any(|m| m.0 == "/octohil/run"),
                "cut at {n}: the run record is there but the reader failed: {e}"
            ),
        }
    }
    assert_eq!(last_messages, all.len());
    assert_eq!(last_cycles as u64, CYCLES);
}

#[test]
fn a_chunk_cut_short_gives_up_its_whole_messages() {
    let (bytes, all) = log_of_large_chunks();
    // Half-way into the last data chunk: its first messages are whole in
    // the compressed stream, and recover takes them.
    let out = common::temp("partial.mcap");
    let whole_chunks =
        recover_bytes(&bytes[..bytes.len() / 2], Path::new("cut"), &out).expect("recover");
    assert!(whole_chunks.messages > 0 && (whole_chunks.messages as usize) < all.len());
    let mut salvaged = 0;
    for n in (8..bytes.len()).step_by(bytes.len() / 40) {
        let r = recover_bytes(&bytes[..n], Path::new("cut"), &out).expect("recover");
        // What came from the partial chunk is the original's too, in order.
        let got = messages(&std::fs::read(&out).expect("recovered"));
        assert_eq!(&all[..got.len()], &got[..], "cut at {n}");
        salvaged += usize::from(r.from_partial_chunk > 0);
    }
    assert!(
        salvaged > 0,
        "no cut salvaged anything from a partial chunk"
    );
}

#[test]
fn what_is_not_mcap_is_refused() {
    let out = common::temp("never.mcap");
    let e = recover_bytes(b"not an mcap file", Path::new("junk"), &out).expect_err("refused");
    assert!(e.to_string().contains("not an MCAP file"), "{e}");
}
