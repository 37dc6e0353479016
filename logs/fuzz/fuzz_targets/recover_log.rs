//! Any bytes into `log recover`: a recovered file or an error, never a
//! panic, and never more memory than a chunk may declare.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let out = std::env::temp_dir().join(format!("recover-fuzz-{}.mcap", std::process::id()));
    let _ = logs::recover::recover_bytes(data, std::path::Path::new("fuzz"), &out);
});
