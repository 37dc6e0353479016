//! Any byte stream, in any split, into the MAVLink scanner: frames or
//! counted rejections, never a panic, never a stall; every decoded message
//! re-encodes to a frame that scans and decodes to itself.
#![no_main]

use io::mavlink::frame::{write_v2, Scanned, Scanner, MAX_FRAME};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let split = usize::from(data.first().copied().unwrap_or(1)).max(1);
    let mut s = Scanner::new();
    for piece in data.chunks(split) {
        let mut left = piece;
        while !left.is_empty() {
            let n = s.push(left);
            left = &left[n..];
            while let Some(found) = s.next_frame() {
                let Scanned::Frame(f) = found else { continue };
                let Some(m) = f.decode() else { continue };
                let mut out = [0u8; MAX_FRAME];
                let n = write_v2(&mut out, f.header, &m);
                let mut again = Scanner::new();
                again.push(&out[..n]);
                match again.next_frame() {
                    Some(Scanned::Frame(g)) => assert_eq!(g.decode(), Some(m)),
                    other => panic!("a re-encoded frame did not scan: {other:?}"),
                }
            }
        }
    }
});
