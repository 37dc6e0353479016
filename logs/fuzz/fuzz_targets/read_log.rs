//! Any bytes into the log reader: an error or a log, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(log) = logs::RunLog::from_bytes(data) {
        // What a caller does next must not panic either.
        let _ = log.metrics(log.complete);
        let _ = log.timings().summary();
        let _ = log.misses();
    }
});
