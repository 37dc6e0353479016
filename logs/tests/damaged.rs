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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn flipped_bytes_give_an_error_or_no_more_cycles(
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let mut bytes = valid().to_vec();
        for (at, value) in &flips {
            let i = at.index(bytes.len());
            bytes[i] ^= value | 1;
        }
        let len = cut.index(bytes.len()) + 1;
        if let Ok(log) = RunLog::from_bytes(&bytes[..len]) {
            prop_assert!(log.cycles.len() as u64 <= CYCLES);
            let _ = log.metrics(log.complete);
            let _ = log.timings().summary();
        }
    }

    #[test]
    fn random_bytes_are_refused(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        prop_assert!(RunLog::from_bytes(&bytes).is_err());
    }
}
