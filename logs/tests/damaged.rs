//! Damaged files into the reader: an error or a shorter log, never a panic
//! or a runaway allocation (the `cargo fuzz` target `read_log` explores the
//! same property without bounds; this keeps a sample of it in every test
//! run).

use std::collections::BTreeMap;
use std::sync::OnceLock;

mod common;

use logs::{CycleLog, LogOptions, LogSink, RunLog};
use proptest::prelude::*;

const CYCLES: u64 = 400;

/// A small valid log, made once.
fn valid() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let path = common::temp("valid.mcap");
        let info = common::run_info("pd", "off", "realtime", CYCLES);
        let options = LogOptions {
            chunk_size: 16 * 1024,
            ..LogOptions::default()
        };
        let sink = LogSink::create(&path, &info, BTreeMap::new(), &options).expect("create");
        for k in 0..CYCLES {
            sink.push_waiting(&CycleLog {
                cycle: k,
                wrench: [k as f64; 6],
                ..CycleLog::default()
            });
        }
        sink.finish(Vec::new()).expect("finish");
        std::fs::read(&path).expect("read")
    })
}

#[test]
fn the_valid_log_reads_whole() {
    let log = RunLog::from_bytes(valid()).expect("valid");
    assert!(log.complete);
    assert_eq!(log.cycles.len() as u64, CYCLES);
}

/// Found by the `read_log` fuzz target: a header record whose string
/// claims 4 GB made mcap's parser reserve 4 GB before reading it.
#[test]
fn a_length_prefix_beyond_its_record_is_refused_without_allocating_it() {
    let oom: [u8; 61] = [
        137, 77, 67, 65, 80, 48, 13, 10, 1, 40, 0, 0, 0, 0, 0, 0, 0, 0, 249, 249, 255, 255, 255,
        255, 178, 188, 65, 80, 48, 13, 10, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0, 137, 77, 155, 10, 255,
    ];
    assert!(RunLog::from_bytes(&oom).is_err());
    // The same trap in a channel record of a valid log: its topic's length
    // is set to 4 GB.
    let mut bytes = valid().to_vec();
    let channel = bytes
        .windows(b"/octohil/run".len())
        .position(|w| w == b"/octohil/run")
        .expect("the run channel's topic");
    bytes[channel - 4..channel].copy_from_slice(&u32::MAX.to_le_bytes());
    if let Ok(log) = RunLog::from_bytes(&bytes) {
        assert!(!log.complete);
    }
}

/// Found by the `read_log` fuzz target: a record longer than the
/// uncompressed chunk around it made mcap's reader panic (an unchecked
/// subtraction); the reader turns that into an error.
#[test]
fn a_record_longer_than_its_uncompressed_chunk_is_an_error_not_a_crash() {
    let crash: &[u8] = &[
        137, 77, 67, 65, 80, 48, 13, 10, 6, 231, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 0, 0, 0, 0, 0, 0,
        0, 0, 0, 0, 9, 0, 0, 0, 0, 0, 0, 199, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 0, 0, 0,
        0, 0, 8, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 48, 0, 48, 0, 0, 0, 0, 0, 13, 10, 21, 0, 21, 137,
        64, 21, 0,
    ];
    assert!(RunLog::from_bytes(crash).is_err());
    // Also found: a chunk cut short whose first record overruns it, and an
    // attachment whose data length overflows the reader's own arithmetic.
    let cut: &[u8] = &[
        137, 77, 67, 65, 80, 48, 13, 10, 6, 231, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 0, 9, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0, 3, 0, 191, 0, 0, 0, 0, 0, 3, 0, 0, 0, 0, 0, 0, 0, 0, 8, 0, 0, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 137, 21, 0,
    ];
    assert!(RunLog::from_bytes(cut).is_err());
    let attachment: &[u8] = &[
        137, 77, 67, 65, 80, 48, 13, 10, 9, 42, 0, 0, 0, 0, 0, 0, 0, 1, 0, 137, 77, 48, 65, 80, 67,
        13, 10, 12, 0, 21, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 223, 255, 255, 255, 255, 255, 255, 255,
        0, 125, 125, 125, 125, 125, 125, 125, 125, 125,
    ];
    assert!(RunLog::from_bytes(attachment).is_err());
}

/// The valid log with `flips` applied (each a byte XORed with a non-zero
/// value) and cut after the byte `cut` picks.
fn damaged(flips: &[(prop::sample::Index, u8)], cut: &prop::sample::Index) -> Vec<u8> {
    let mut bytes = valid().to_vec();
    for (at, value) in flips {
        let i = at.index(bytes.len());
        bytes[i] ^= value | 1;
    }
    bytes.truncate(cut.index(bytes.len()) + 1);
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn flipped_bytes_give_an_error_or_no_more_cycles(
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let bytes = damaged(&flips, &cut);
        if let Ok(log) = RunLog::from_bytes(&bytes) {
            prop_assert!(log.cycles.len() as u64 <= CYCLES);
            let _ = log.metrics(log.complete);
            let _ = log.timings().summary();
        }
    }

    #[test]
    fn recover_takes_any_damage_without_a_panic(
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let bytes = damaged(&flips, &cut);
        let out = common::temp("damaged-recovered.mcap");
        if logs::recover::recover_bytes(&bytes, std::path::Path::new("damaged"), &out).is_ok() {
            // Whatever was salvaged makes a complete file.
            let fixed = std::fs::read(&out).expect("written");
            prop_assert!(mcap::Summary::read(&fixed).is_ok_and(|s| s.is_some()));
        }
    }

    #[test]
    fn random_bytes_are_refused(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        prop_assert!(RunLog::from_bytes(&bytes).is_err());
    }
}
