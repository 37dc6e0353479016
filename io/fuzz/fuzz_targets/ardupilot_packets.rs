//! Any bytes as an ArduPilot servo packet and as an engine's JSON reply:
//! a value or a refusal, never a panic; whatever decodes re-encodes to
//! bytes that decode to itself (a servo packet to the very same bytes).
#![no_main]

use io::ardupilot::{PhysicsState, ReplyBuffer, ServoPacket};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(p) = ServoPacket::decode(data) {
        let mut out = [0u8; 72];
        let n = p.encode(&mut out);
        assert_eq!(&out[..n], data, "a servo packet re-encodes to itself");
        assert_eq!(ServoPacket::decode(&out[..n]), Ok(p));
    }
    if let Ok(s) = PhysicsState::decode(data) {
        let mut out = ReplyBuffer::default();
        let bytes = s.encode(&mut out).expect("a decoded state is finite");
        let again = PhysicsState::decode(bytes).expect("an encoded state decodes");
        let bits = |s: &PhysicsState| {
            let mut v = [0u64; 17];
            let all = [s.timestamp_s]
                .into_iter()
                .chain(s.gyro_radps)
                .chain(s.accel_body_mps2)
                .chain(s.position_ned_m)
                .chain(s.quaternion)
                .chain(s.velocity_ned_mps);
            for (slot, x) in v.iter_mut().zip(all) {
                *slot = x.to_bits();
            }
            v
        };
        assert_eq!(
            bits(&again),
            bits(&s),
            "decode(encode(x)) is x, bit for bit"
        );
    }
});
