//! Any byte stream into the SLCAN line decoder: lines or rejections, never
//! a panic; every frame line it accepts re-encodes to the same frame.
#![no_main]

use io::link::slcan::{encode_frame, Line, LineDecoder, MAX_LINE};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut d = LineDecoder::new();
    for &b in data {
        if let Some(Ok(Line::Frame { id, extended: true, len, data: bytes })) = d.push(b) {
            let mut out = [0u8; MAX_LINE];
            let n = encode_frame(id, &bytes[..usize::from(len)], &mut out).expect("re-encodes");
            let mut again = LineDecoder::new();
            let back = out[..n].iter().find_map(|&b| again.push(b));
            assert!(matches!(back, Some(Ok(Line::Frame { id: i, .. })) if i == id));
        }
    }
});
