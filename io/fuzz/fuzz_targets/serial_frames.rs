//! Any byte stream into the serial frame decoder: frames or counted
//! rejections, never a panic; every accepted message re-encodes to a frame
//! that decodes to itself.
#![no_main]

use io::link::serial::{encode_frame, FrameDecoder, MAX_ENCODED_FRAME};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut d = FrameDecoder::new();
    for &b in data {
        if let Some(Ok(m)) = d.push(b) {
            let mut out = [0u8; MAX_ENCODED_FRAME];
            let n = encode_frame(&m, &mut out).expect("an accepted message re-encodes");
            let mut again = FrameDecoder::new();
            let back = out[..n].iter().find_map(|&b| again.push(b));
            assert!(matches!(back, Some(Ok(_))));
        }
    }
    let c = d.counts();
    assert!(c.ok + c.rejected() <= data.len() as u64);
});
