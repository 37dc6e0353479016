//! Any sequence of CAN frame payloads into the reassembler: messages or
//! dropped transfers, never a panic.
#![no_main]

use io::link::can::Reassembler;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // The first byte of each chunk is its length (mod 65): frames of any size.
    let mut r = Reassembler::new();
    let mut rest = data;
    while let Some((&len, tail)) = rest.split_first() {
        let n = usize::from(len % 65).min(tail.len());
        let _ = r.push(&tail[..n]);
        rest = &tail[n..];
    }
});
