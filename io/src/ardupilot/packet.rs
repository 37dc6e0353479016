//! The servo packet ArduPilot SITL sends once per physics frame: SIM_JSON's
//! `servo_packet_16` / `servo_packet_32`, copied raw onto the wire (so
//! little-endian on every host ArduPilot runs on), without padding:
//!
//! | offset | type | field |
//! |---|---|---|
//! | 0 | u16 | magic: [`SERVO_MAGIC_16`] or [`SERVO_MAGIC_32`] |
//! | 2 | u16 | `frame_rate` [Hz] |
//! | 4 | u32 | `frame_count` |
//! | 8 | u16 × 16 or × 32 | `pwm` [µs], 0 for a channel nobody drives |
//!
//! 40 bytes with 16 channels, 72 with 32. A datagram is a packet only when
//! its length and its magic agree; anything else is refused with a
//! [`PacketError`] saying which. Decoding reads the bytes given, never past
//! them, and never allocates.

/// The magic of a 16-channel packet (40 bytes).
pub const SERVO_MAGIC_16: u16 = 18458;
/// The magic of a 32-channel packet (72 bytes), sent with `SERVO_32_ENABLE=1`.
pub const SERVO_MAGIC_32: u16 = 29569;
/// The most channels a packet carries.
pub const MAX_CHANNELS: usize = 32;
/// The length of a 16-channel packet [bytes].
pub const LEN_16: usize = 8 + 2 * 16;
/// The length of a 32-channel packet [bytes].
pub const LEN_32: usize = 8 + 2 * 32;

/// One servo packet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ServoPacket {
    /// SITL's frame rate [Hz], the physics' own step give or take 1 Hz.
    pub frame_rate: u16,
    /// Counts accepted replies: a repeat means the last reply was not used.
    pub frame_count: u32,
    /// 16 or 32: how many of `pwm` the packet carried.
    pub channels: u8,
    /// Pulse widths [µs], SERVO1 first; past `channels`, 0.
    pub pwm: [u16; MAX_CHANNELS],
}

/// A datagram that is not a servo packet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PacketError {
    /// Neither 40 nor 72 bytes.
    #[error("a servo packet is {LEN_16} or {LEN_32} bytes, not {len}")]
    Length {
        /// The datagram's length [bytes].
        len: usize,
    },
    /// The right length, but not a servo packet's magic.
    #[error(
        "magic {magic} in a {len}-byte datagram is not a servo packet's \
         ({SERVO_MAGIC_16} or {SERVO_MAGIC_32})"
    )]
    Magic {
        /// The first two bytes, little-endian.
        magic: u16,
        /// The datagram's length [bytes].
        len: usize,
    },
    /// A servo packet's magic on the other kind's length.
    #[error("magic {magic} is a {expected}-byte servo packet's, but the datagram is {len} bytes")]
    Mismatch {
        /// The magic.
        magic: u16,
        /// The datagram's length [bytes].
        len: usize,
        /// The length that magic goes with [bytes].
        expected: usize,
    },
}

fn u16_at(bytes: &[u8], at: usize) -> u16 {
    match bytes.get(at..at + 2) {
        Some(&[a, b]) => u16::from_le_bytes([a, b]),
        _ => 0,
    }
}

impl ServoPacket {
    /// The packet in `bytes`, a whole datagram: its length and its magic
    /// must agree.
    pub fn decode(bytes: &[u8]) -> Result<Self, PacketError> {
        let len = bytes.len();
        if len != LEN_16 && len != LEN_32 {
            return Err(PacketError::Length { len });
        }
        let magic = u16_at(bytes, 0);
        let channels = match magic {
            SERVO_MAGIC_16 => 16,
            SERVO_MAGIC_32 => 32,
            _ => return Err(PacketError::Magic { magic, len }),
        };
        let expected = 8 + 2 * channels;
        if len != expected {
            return Err(PacketError::Mismatch {
                magic,
                len,
                expected,
            });
        }
        let frame_count = match bytes.get(4..8) {
            Some(&[a, b, c, d]) => u32::from_le_bytes([a, b, c, d]),
            _ => 0,
        };
        let mut pwm = [0u16; MAX_CHANNELS];
        for (i, p) in pwm.iter_mut().take(channels).enumerate() {
            *p = u16_at(bytes, 8 + 2 * i);
        }
        Ok(Self {
            frame_rate: u16_at(bytes, 2),
            frame_count,
            channels: channels as u8,
            pwm,
        })
    }

    /// Writes the packet into `out` and returns its length: 72 bytes with
    /// `channels` 32, otherwise the 40 bytes of a 16-channel packet (the
    /// first 16 of `pwm`).
    pub fn encode(&self, out: &mut [u8; LEN_32]) -> usize {
        let (magic, channels) = if self.channels == 32 {
            (SERVO_MAGIC_32, 32)
        } else {
            (SERVO_MAGIC_16, 16)
        };
        out[0..2].copy_from_slice(&magic.to_le_bytes());
        out[2..4].copy_from_slice(&self.frame_rate.to_le_bytes());
        out[4..8].copy_from_slice(&self.frame_count.to_le_bytes());
        for (slot, p) in out[8..]
            .chunks_exact_mut(2)
            .zip(self.pwm.iter().take(channels))
        {
            slot.copy_from_slice(&p.to_le_bytes());
        }
        8 + 2 * channels
    }

    /// The pulse widths the packet carried.
    #[must_use]
    pub fn carried(&self) -> &[u16] {
        &self.pwm[..usize::from(self.channels).min(MAX_CHANNELS)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packet(channels: u8) -> ServoPacket {
        let mut pwm = [0u16; MAX_CHANNELS];
        for (i, p) in pwm.iter_mut().take(usize::from(channels)).enumerate() {
            *p = 1000 + 37 * i as u16;
        }
        ServoPacket {
            frame_rate: 1200,
            frame_count: 0x0102_0304,
            channels,
            pwm,
        }
    }

    #[test]
    fn both_sizes_round_trip_in_the_documented_layout() {
        for (channels, len, magic) in [(16, 40, SERVO_MAGIC_16), (32, 72, SERVO_MAGIC_32)] {
            let p = packet(channels);
            let mut out = [0u8; LEN_32];
            assert_eq!(p.encode(&mut out), len);
            assert_eq!(&out[0..2], &magic.to_le_bytes());
            assert_eq!(&out[2..4], &[0xB0, 0x04]);
            assert_eq!(&out[4..8], &[0x04, 0x03, 0x02, 0x01]);
            assert_eq!(&out[8..10], &1000u16.to_le_bytes());
            assert_eq!(ServoPacket::decode(&out[..len]), Ok(p));
            assert_eq!(p.carried().len(), usize::from(channels));
        }
    }

    #[test]
    fn a_packet_python_would_pack_decodes() {
        // struct.pack('<HHI16H', 18458, 400, 7, 1100, ..., 0)
        let mut bytes = vec![0x1A, 0x48, 0x90, 0x01, 7, 0, 0, 0];
        for i in 0..16u16 {
            bytes.extend_from_slice(&(if i < 8 { 1100 + i } else { 0 }).to_le_bytes());
        }
        let p = ServoPacket::decode(&bytes).expect("a 16-channel packet");
        assert_eq!((p.frame_rate, p.frame_count, p.channels), (400, 7, 16));
        assert_eq!(
            &p.pwm[..9],
            &[1100, 1101, 1102, 1103, 1104, 1105, 1106, 1107, 0]
        );
        assert!(p.pwm[16..].iter().all(|&x| x == 0));
    }

    #[test]
    fn wrong_lengths_magics_and_mismatches_are_refused_saying_which() {
        let mut out = [0u8; LEN_32];
        let n16 = packet(16).encode(&mut out);
        let short = ServoPacket::decode(&out[..n16 - 1]);
        assert_eq!(short, Err(PacketError::Length { len: 39 }));
        assert_eq!(
            ServoPacket::decode(&[]),
            Err(PacketError::Length { len: 0 })
        );
        assert_eq!(
            ServoPacket::decode(&[0x1A]),
            Err(PacketError::Length { len: 1 })
        );

        let mut bad = out;
        bad[0] ^= 1;
        let e = ServoPacket::decode(&bad[..n16]).expect_err("bad magic");
        assert!(matches!(e, PacketError::Magic { len: 40, .. }), "{e}");
        assert!(e.to_string().contains("18458"), "{e}");

        // A 16-channel magic on 72 bytes, and a 32-channel one on 40.
        let e = ServoPacket::decode(&out).expect_err("16 on 72");
        assert_eq!(
            e,
            PacketError::Mismatch {
                magic: SERVO_MAGIC_16,
                len: 72,
                expected: 40
            }
        );
        let n32 = packet(32).encode(&mut out);
        assert_eq!(n32, 72);
        let e = ServoPacket::decode(&out[..40]).expect_err("32 on 40");
        assert_eq!(
            e,
            PacketError::Mismatch {
                magic: SERVO_MAGIC_32,
                len: 40,
                expected: 72
            }
        );
    }

    #[test]
    fn another_channel_count_encodes_as_16() {
        let mut p = packet(16);
        p.channels = 8;
        let mut out = [0u8; LEN_32];
        assert_eq!(p.encode(&mut out), 40);
        let back = ServoPacket::decode(&out[..40]).expect("decodes");
        assert_eq!(back.channels, 16);
        assert_eq!(back.pwm, p.pwm);
    }
}
