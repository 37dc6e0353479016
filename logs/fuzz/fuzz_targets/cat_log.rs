//! Any bytes into `log cat`'s decoder (schemas from the file itself, every
//! message decoded with them): text or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = logs::text::messages(data, |_| true, |m| {
        let _ = m.to_json().to_string();
        Ok(())
    });
});
