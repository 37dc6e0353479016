//! Serial framing (`PROTOCOL.md`, "Serial framing"): a message, its CRC-32C,
//! COBS, a zero delimiter; and the byte-at-a-time decoder that finds frames
//! in a stream, resyncs after garbage and counts what it throws away.

use super::cobs;
use super::crc::crc32c;
use super::message::{CodecError, Message, MAX_MESSAGE_LEN};

/// Longest frame a receiver holds before its delimiter [bytes].
pub const MAX_FRAME: usize = 512;
/// Longest frame this protocol sends, delimiter included.
pub const MAX_ENCODED_FRAME: usize = cobs::max_encoded_len(MAX_MESSAGE_LEN + 4) + 1;

/// Writes `msg` as one frame, delimiter included; returns its length.
pub fn encode_frame(msg: &Message, out: &mut [u8]) -> Result<usize, CodecError> {
    let mut raw = [0u8; MAX_MESSAGE_LEN];
    let n = msg.encode(&mut raw)?;
    frame_bytes(&raw[..n], out)
}

/// [`encode_frame`] with one bit of the CRC flipped: a frame every receiver
/// must refuse (`crc`), for testing a peer.
pub fn encode_damaged_frame(msg: &Message, out: &mut [u8]) -> Result<usize, CodecError> {
    let mut raw = [0u8; MAX_MESSAGE_LEN + 4];
    let n = msg.encode(&mut raw)?;
    let crc = crc32c(&raw[..n]) ^ 1;
    raw[n..n + 4].copy_from_slice(&crc.to_le_bytes());
    let m = cobs::encode(&raw[..n + 4], out).map_err(|_| CodecError::BufferTooSmall)?;
    *out.get_mut(m).ok_or(CodecError::BufferTooSmall)? = 0;
    Ok(m + 1)
}

/// Writes the encoded message `message` as one frame (its CRC-32C, COBS,
/// the delimiter); returns its length. For peers and tests that build a
/// message's bytes themselves.
pub fn frame_bytes(message: &[u8], out: &mut [u8]) -> Result<usize, CodecError> {
    let n = message.len();
    let mut raw = [0u8; MAX_MESSAGE_LEN + 4];
    raw.get_mut(..n)
        .ok_or(CodecError::BufferTooSmall)?
        .copy_from_slice(message);
    let crc = crc32c(&raw[..n]);
    raw[n..n + 4].copy_from_slice(&crc.to_le_bytes());
    let m = cobs::encode(&raw[..n + 4], out).map_err(|_| CodecError::BufferTooSmall)?;
    *out.get_mut(m).ok_or(CodecError::BufferTooSmall)? = 0;
    Ok(m + 1)
}

/// Why a frame was thrown away.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Longer than [`MAX_FRAME`] before its delimiter.
    Oversize,
    /// Not valid COBS.
    Framing,
    /// The CRC does not match.
    Crc,
    /// The CRC matches but the message is not one.
    Malformed(CodecError),
}

/// Frames thrown away, by cause.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameCounts {
    /// Frames decoded.
    pub ok: u64,
    /// [`FrameError::Oversize`].
    pub oversize: u64,
    /// [`FrameError::Framing`].
    pub framing: u64,
    /// [`FrameError::Crc`].
    pub crc: u64,
    /// [`FrameError::Malformed`].
    pub malformed: u64,
}

impl FrameCounts {
    fn count(&mut self, r: &Result<Message, FrameError>) {
        match r {
            Ok(_) => self.ok += 1,
            Err(FrameError::Oversize) => self.oversize += 1,
            Err(FrameError::Framing) => self.framing += 1,
            Err(FrameError::Crc) => self.crc += 1,
            Err(FrameError::Malformed(_)) => self.malformed += 1,
        }
    }

    /// Every frame thrown away.
    #[must_use]
    pub fn rejected(&self) -> u64 {
        self.oversize + self.framing + self.crc + self.malformed
    }
}

/// Finds frames in a byte stream.
pub struct FrameDecoder {
    buf: [u8; MAX_FRAME],
    len: usize,
    overflow: bool,
    counts: FrameCounts,
}

impl Default for FrameDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameDecoder {
    /// A decoder waiting for its first delimiter-ended frame.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_FRAME],
            len: 0,
            overflow: false,
            counts: FrameCounts {
                ok: 0,
                oversize: 0,
                framing: 0,
                crc: 0,
                malformed: 0,
            },
        }
    }

    /// Takes one byte; at a delimiter, the frame it ends. Empty frames (two
    /// delimiters in a row, which a sender may use to flush a line) are
    /// skipped silently.
    pub fn push(&mut self, byte: u8) -> Option<Result<Message, FrameError>> {
        if byte != 0 {
            if self.len < MAX_FRAME {
                self.buf[self.len] = byte;
                self.len += 1;
            } else {
                self.overflow = true;
            }
            return None;
        }
        let (len, overflow) = (self.len, self.overflow);
        self.len = 0;
        self.overflow = false;
        if len == 0 && !overflow {
            return None;
        }
        let result = if overflow {
            Err(FrameError::Oversize)
        } else {
            Self::frame(&self.buf[..len])
        };
        self.counts.count(&result);
        Some(result)
    }

    fn frame(encoded: &[u8]) -> Result<Message, FrameError> {
        let mut raw = [0u8; MAX_FRAME];
        let n = cobs::decode(encoded, &mut raw).map_err(|_| FrameError::Framing)?;
        if n < 4 {
            return Err(FrameError::Framing);
        }
        let (body, crc) = raw[..n].split_at(n - 4);
        let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
        if crc32c(body) != crc {
            return Err(FrameError::Crc);
        }
        Message::decode(body).map_err(FrameError::Malformed)
    }

    /// What it has thrown away so far, by cause.
    #[must_use]
    pub fn counts(&self) -> FrameCounts {
        self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::super::message::{Body, Precision, TimeBlock, WrenchBody};
    use super::*;

    fn wrench(cycle: u32) -> Message {
        Message {
            cycle,
            precision: Precision::F64,
            fallback: false,
            body: Body::Wrench(WrenchBody {
                time: TimeBlock { rx_ns: 1, tx_ns: 2 },
                wrench: [0.0, -1.5, 12.6, 0.0, 1e-3, -0.0],
                extended: None,
            }),
        }
    }

    fn feed(d: &mut FrameDecoder, bytes: &[u8]) -> ([Option<Message>; 8], usize) {
        let mut got = [None; 8];
        let mut n = 0;
        for &b in bytes {
            if let Some(Ok(m)) = d.push(b) {
                got[n] = Some(m);
                n += 1;
            }
        }
        (got, n)
    }

    #[test]
    fn a_frame_is_the_message_plus_six_bytes_and_decodes() {
        let mut out = [0u8; MAX_ENCODED_FRAME];
        let n = encode_frame(&wrench(3), &mut out).expect("fits");
        assert_eq!(n, 70 + 6);
        assert_eq!(out[n - 1], 0);
        assert!(!out[..n - 1].contains(&0));
        let mut d = FrameDecoder::new();
        let (got, k) = feed(&mut d, &out[..n]);
        assert_eq!(k, 1);
        assert_eq!(got[0], Some(wrench(3)));
    }

    #[test]
    fn garbage_costs_one_frame_and_is_counted() {
        let mut d = FrameDecoder::new();
        let mut out = [0u8; MAX_ENCODED_FRAME];
        // Noise, then the tail of a frame whose start was lost, then two
        // good frames.
        let n = encode_frame(&wrench(9), &mut out).expect("fits");
        let mut stream = [0u8; 600];
        let mut len = 0;
        for b in [0x55u8, 0x13, 0xFF, 0x00, 0x42, 0x42] {
            stream[len] = b;
            len += 1;
        }
        stream[len..len + n - 10].copy_from_slice(&out[10..n]);
        len += n - 10;
        for c in [10, 11] {
            let n = encode_frame(&wrench(c), &mut out).expect("fits");
            stream[len..len + n].copy_from_slice(&out[..n]);
            len += n;
        }
        let (got, k) = feed(&mut d, &stream[..len]);
        assert_eq!(k, 2, "both good frames after the garbage");
        assert_eq!(got[0].map(|m| m.cycle), Some(10));
        assert_eq!(got[1].map(|m| m.cycle), Some(11));
        assert_eq!(d.counts().ok, 2);
        assert_eq!(d.counts().rejected(), 2);
    }

    #[test]
    fn an_endless_line_is_oversize_not_a_hang() {
        let mut d = FrameDecoder::new();
        for _ in 0..10_000 {
            assert_eq!(d.push(0x7E), None);
        }
        assert_eq!(d.push(0), Some(Err(FrameError::Oversize)));
        let mut out = [0u8; MAX_ENCODED_FRAME];
        let n = encode_frame(&wrench(1), &mut out).expect("fits");
        let (_, k) = feed(&mut d, &out[..n]);
        assert_eq!(k, 1, "in step again at once");
    }

    #[test]
    fn a_flipped_bit_is_a_crc_error() {
        let mut out = [0u8; MAX_ENCODED_FRAME];
        let n = encode_frame(&wrench(5), &mut out).expect("fits");
        let mut d = FrameDecoder::new();
        let mut bad = out;
        bad[20] ^= 0x04;
        let mut last = None;
        for &b in &bad[..n] {
            last = d.push(b).or(last);
        }
        assert!(matches!(
            last,
            Some(Err(FrameError::Crc | FrameError::Framing))
        ));
    }
}
