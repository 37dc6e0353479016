//! Any bytes as a message: a message or an error, never a panic; an
//! accepted message re-encodes to bytes of the same length that decode to
//! the same kind and cycle (not always the same bits: an f32 signalling NaN
//! comes back quiet through f64).
#![no_main]

use io::link::message::{Message, MAX_MESSAGE_LEN};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = Message::decode(data) {
        let mut out = [0u8; MAX_MESSAGE_LEN];
        let n = m.encode(&mut out).expect("re-encodes");
        assert_eq!(n, data.len());
        let back = Message::decode(&out[..n]).expect("decodes again");
        assert_eq!((back.kind(), back.cycle), (m.kind(), m.cycle));
    }
    let _ = Message::decode_padded(data);
});
