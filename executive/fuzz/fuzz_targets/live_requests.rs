//! Any text a live-view client sends, into the request reader: a request,
//! or an error the server answers with a warning, never a panic.
#![no_main]

use executive::live::protocol::{choose_subprotocol, parse_client};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = parse_client(text);
        // The handshake's header is client text too.
        let _ = choose_subprotocol(text);
    }
});
