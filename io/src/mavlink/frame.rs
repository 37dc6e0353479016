//! MAVLink frames found in a byte stream, from this module's own buffer, and
//! MAVLink 2 frames written into a caller's buffer. No allocation, no I/O.
//!
//! The scanner takes whatever bytes a transport read ([`Scanner::push`]) and
//! hands out whole frames ([`Scanner::next_frame`]), MAVLink 2 (`0xFD`) and
//! MAVLink 1 (`0xFE`) alike. What it cannot use it says, so that the link
//! can count it: bytes between frames (`Skipped`), a frame of a known
//! message whose checksum is wrong (`BadCrc`), a frame with incompatibility
//! flags it does not know (`Incompatible`). A frame whose message is not in
//! the common dialect cannot have its checksum checked (its CRC_EXTRA is
//! unknown); it comes out as a frame with `known` false, to be forwarded or
//! ignored but never decoded, and only when no checked frame starts inside
//! it and a checked frame follows it: otherwise a start byte inside noise or
//! a damaged frame, read as an unknown message, would swallow the real
//! frames after it. (Such a frame therefore waits for the next known one,
//! and one followed by another unknown frame is taken as noise: a price
//! paid only by messages outside the dialect, which are never decoded.) A bad checksum costs only its start
//! byte: the scan resumes one byte later, so a frame hidden behind a false
//! start is still found.

use mavlink::dialects::common::MavMessage;
use mavlink::{calculate_crc, MavHeader, MavlinkVersion, Message as _};

/// MAVLink 2 start byte.
pub const STX_V2: u8 = 0xFD;
/// MAVLink 1 start byte.
pub const STX_V1: u8 = 0xFE;
/// The longest frame: MAVLink 2, 255 payload bytes, signed.
pub const MAX_FRAME: usize = 10 + 255 + 2 + 13;
/// Incompatibility flag of a signed MAVLink 2 frame.
const IFLAG_SIGNED: u8 = 0x01;

/// One whole frame in the scanner's buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame<'a> {
    /// Protocol version of the frame.
    pub version: MavlinkVersion,
    /// Sender and sequence.
    pub header: MavHeader,
    /// Message id.
    pub message_id: u32,
    /// The payload as sent (MAVLink 2 trims trailing zeros).
    pub payload: &'a [u8],
    /// The whole frame, start byte to checksum (and signature).
    pub bytes: &'a [u8],
    /// True when the message is in the common dialect and its checksum was
    /// checked.
    pub known: bool,
}

impl Frame<'_> {
    /// The message, decoded; `None` for a message outside the dialect or a
    /// payload the dialect refuses (an enum value out of range, say).
    #[must_use]
    pub fn decode(&self) -> Option<MavMessage> {
        if !self.known {
            return None;
        }
        MavMessage::parse(self.version, self.message_id, self.payload).ok()
    }
}

/// What the scanner found next.
#[derive(Debug, PartialEq, Eq)]
pub enum Scanned<'a> {
    /// A whole frame.
    Frame(Frame<'a>),
    /// This many bytes were not the start of any frame.
    Skipped(usize),
    /// A frame of a known message with a wrong checksum, dropped.
    BadCrc {
        /// Its message id.
        message_id: u32,
    },
    /// A MAVLink 2 frame with incompatibility flags this side does not
    /// know, dropped as the protocol requires.
    Incompatible,
}

/// The receive buffer: bytes pushed in, frames taken out.
pub struct Scanner {
    buf: [u8; 4 * MAX_FRAME],
    start: usize,
    end: usize,
}

impl Default for Scanner {
    fn default() -> Self {
        Self::new()
    }
}

impl Scanner {
    /// An empty scanner.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            buf: [0; 4 * MAX_FRAME],
            start: 0,
            end: 0,
        }
    }

    /// Room for this many more bytes.
    #[must_use]
    pub fn room(&self) -> usize {
        self.buf.len() - (self.end - self.start)
    }

    /// The free end of the buffer, after moving what is unread to its front:
    /// read into it, then [`Self::filled`] with the count.
    pub fn spare(&mut self) -> &mut [u8] {
        if self.start > 0 {
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
        &mut self.buf[self.end..]
    }

    /// Says that `n` bytes were read into [`Self::spare`].
    pub fn filled(&mut self, n: usize) {
        self.end = (self.end + n).min(self.buf.len());
    }

    /// Copies in as many of `bytes` as fit; returns how many did.
    pub fn push(&mut self, bytes: &[u8]) -> usize {
        let spare = self.spare();
        let n = bytes.len().min(spare.len());
        spare[..n].copy_from_slice(&bytes[..n]);
        self.filled(n);
        n
    }

    /// The next thing in the buffer, or `None` when it holds no whole frame
    /// yet (the bytes stay for the next push).
    pub fn next_frame(&mut self) -> Option<Scanned<'_>> {
        let data = &self.buf[self.start..self.end];
        let Some(at) = data.iter().position(|&b| b == STX_V2 || b == STX_V1) else {
            let n = data.len();
            self.start = self.end;
            return (n > 0).then_some(Scanned::Skipped(n));
        };
        if at > 0 {
            self.start += at;
            return Some(Scanned::Skipped(at));
        }
        let (len, version) = match frame_length(data) {
            Some(Ok(found)) => found,
            Some(Err(())) => {
                self.start += 1;
                return Some(Scanned::Incompatible);
            }
            // Not all here yet. If what is here already holds a whole,
            // checked frame further on, the start byte was a false one:
            // skip to that frame rather than wait behind it.
            None => {
                let later = (1..data.len()).find(|&p| checked_frame_at(&data[p..]))?;
                self.start += later;
                return Some(Scanned::Skipped(later));
            }
        };
        let checked = check(&data[..len], version);
        if matches!(checked, Check::Good { known: false }) {
            // Unverifiable: take it only when a checked frame follows it
            // (wait while nothing does yet) and none starts inside it.
            if let Some(p) = (1..len).find(|&p| checked_frame_at(&data[p..])) {
                self.start += p;
                return Some(Scanned::Skipped(p));
            }
            if data.len() == len {
                return None;
            }
            if !checked_frame_at(&data[len..]) {
                self.start += 1;
                return Some(Scanned::Skipped(1));
            }
        }
        match checked {
            Check::Good { known } => {
                let begin = self.start;
                self.start += len;
                Some(Scanned::Frame(frame_at(
                    &self.buf[begin..begin + len],
                    version,
                    known,
                )))
            }
            Check::Bad { message_id } => {
                self.start += 1;
                Some(Scanned::BadCrc { message_id })
            }
        }
    }
}

/// The length of the frame at the front of `data` and its version, `None`
/// when more bytes are needed, `Err` for unknown incompatibility flags.
fn frame_length(data: &[u8]) -> Option<Result<(usize, MavlinkVersion), ()>> {
    let payload = usize::from(*data.get(1)?);
    if data[0] == STX_V1 {
        let len = 6 + payload + 2;
        return (data.len() >= len).then_some(Ok((len, MavlinkVersion::V1)));
    }
    let flags = *data.get(2)?;
    if flags & !IFLAG_SIGNED != 0 {
        return Some(Err(()));
    }
    let signature = if flags & IFLAG_SIGNED != 0 { 13 } else { 0 };
    let len = 10 + payload + 2 + signature;
    (data.len() >= len).then_some(Ok((len, MavlinkVersion::V2)))
}

/// True when `data` starts with a whole frame of a known message whose
/// checksum is right.
fn checked_frame_at(data: &[u8]) -> bool {
    if !matches!(data.first(), Some(&(STX_V2 | STX_V1))) {
        return false;
    }
    match frame_length(data) {
        Some(Ok((len, version))) => {
            matches!(check(&data[..len], version), Check::Good { known: true })
        }
        _ => false,
    }
}

enum Check {
    Good { known: bool },
    Bad { message_id: u32 },
}

/// Header length and message id of a whole frame.
fn layout(frame: &[u8], version: MavlinkVersion) -> (usize, u32) {
    match version {
        MavlinkVersion::V1 => (6, u32::from(frame[5])),
        MavlinkVersion::V2 => (10, u32::from_le_bytes([frame[7], frame[8], frame[9], 0])),
    }
}

fn check(frame: &[u8], version: MavlinkVersion) -> Check {
    let (head, message_id) = layout(frame, version);
    if MavMessage::default_message_from_id(message_id).is_none() {
        return Check::Good { known: false };
    }
    let payload = usize::from(frame[1]);
    let crc_at = head + payload;
    let crc = calculate_crc(&frame[1..crc_at], MavMessage::extra_crc(message_id));
    if crc.to_le_bytes() == [frame[crc_at], frame[crc_at + 1]] {
        Check::Good { known: true }
    } else {
        Check::Bad { message_id }
    }
}

fn frame_at(frame: &[u8], version: MavlinkVersion, known: bool) -> Frame<'_> {
    let (head, message_id) = layout(frame, version);
    let (sequence, system_id, component_id) = match version {
        MavlinkVersion::V1 => (frame[2], frame[3], frame[4]),
        MavlinkVersion::V2 => (frame[4], frame[5], frame[6]),
    };
    Frame {
        version,
        header: MavHeader {
            system_id: u32::from(system_id),
            component_id,
            sequence,
        },
        message_id,
        payload: &frame[head..head + usize::from(frame[1])],
        bytes: frame,
        known,
    }
}

/// Writes `message` as an unsigned MAVLink 2 frame into `out`; returns its
/// length. Trailing zero bytes of the payload are trimmed as MAVLink 2 does.
pub fn write_v2(out: &mut [u8; MAX_FRAME], header: MavHeader, message: &MavMessage) -> usize {
    let mut payload = [0u8; 255];
    let mut len = message.ser(MavlinkVersion::V2, &mut payload);
    while len > 1 && payload[len - 1] == 0 {
        len -= 1;
    }
    let id = message.message_id().to_le_bytes();
    out[0] = STX_V2;
    out[1] = len as u8;
    out[2] = 0;
    out[3] = 0;
    out[4] = header.sequence;
    out[5] = header.system_id as u8;
    out[6] = header.component_id;
    out[7..10].copy_from_slice(&id[..3]);
    out[10..10 + len].copy_from_slice(&payload[..len]);
    let crc = calculate_crc(
        &out[1..10 + len],
        MavMessage::extra_crc(message.message_id()),
    );
    out[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
    12 + len
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{HEARTBEAT_DATA, HIL_ACTUATOR_CONTROLS_DATA};

    fn header(sequence: u8) -> MavHeader {
        MavHeader {
            system_id: 1,
            component_id: 1,
            sequence,
        }
    }

    fn controls(value: f32) -> MavMessage {
        let mut c = HIL_ACTUATOR_CONTROLS_DATA {
            time_usec: 4000,
            ..Default::default()
        };
        c.controls[..8].fill(value);
        MavMessage::HIL_ACTUATOR_CONTROLS(c)
    }

    fn frames(scanner: &mut Scanner) -> (Vec<MavMessage>, usize, usize) {
        let (mut got, mut skipped, mut bad) = (Vec::new(), 0, 0);
        while let Some(s) = scanner.next_frame() {
            match s {
                Scanned::Frame(f) => got.extend(f.decode()),
                Scanned::Skipped(n) => skipped += n,
                Scanned::BadCrc { .. } | Scanned::Incompatible => bad += 1,
            }
        }
        (got, skipped, bad)
    }

    #[test]
    fn a_written_frame_reads_back() {
        let mut out = [0; MAX_FRAME];
        let n = write_v2(&mut out, header(7), &controls(0.5));
        let mut s = Scanner::new();
        s.push(&out[..n]);
        let Some(Scanned::Frame(f)) = s.next_frame() else {
            panic!("no frame");
        };
        assert_eq!((f.header.sequence, f.message_id, f.known), (7, 93, true));
        assert_eq!(f.decode(), Some(controls(0.5)));
        assert_eq!(f.bytes, &out[..n]);
        assert!(s.next_frame().is_none());
    }

    #[test]
    fn the_crates_own_writer_agrees() {
        let m = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        let mut ours = [0; MAX_FRAME];
        let n = write_v2(&mut ours, header(3), &m);
        let mut theirs = Vec::new();
        mavlink::write_v2_msg(&mut theirs, header(3), &m).expect("writes to a Vec");
        assert_eq!(&ours[..n], &theirs[..]);
    }

    #[test]
    fn frames_split_anyhow_and_surrounded_by_noise_are_found() {
        let mut stream = vec![0x00, 0x13, STX_V2, 0x02];
        let mut out = [0; MAX_FRAME];
        for (i, v) in [0.1, 0.2, 0.3].into_iter().enumerate() {
            let n = write_v2(&mut out, header(i as u8), &controls(v));
            stream.extend_from_slice(&out[..n]);
            stream.extend_from_slice(&[0x55; 3]);
        }
        for chunk in [1, 2, 7, 64] {
            let mut s = Scanner::new();
            let mut got = Vec::new();
            for piece in stream.chunks(chunk) {
                s.push(piece);
                got.extend(frames(&mut s).0);
            }
            assert_eq!(
                got,
                vec![controls(0.1), controls(0.2), controls(0.3)],
                "chunk {chunk}"
            );
        }
    }

    #[test]
    fn a_damaged_frame_is_dropped_and_the_next_is_kept() {
        let mut out = [0; MAX_FRAME];
        let n = write_v2(&mut out, header(0), &controls(0.7));
        let mut stream = out[..n].to_vec();
        stream[12] ^= 0x40;
        stream.extend_from_slice(&out[..n]);
        let mut s = Scanner::new();
        s.push(&stream);
        let (got, _, bad) = frames(&mut s);
        assert_eq!((got, bad), (vec![controls(0.7)], 1));
    }

    #[test]
    fn an_unknown_message_is_a_frame_not_decoded() {
        // Message id 0x123456 is in no dialect.
        let mut f = vec![STX_V2, 2, 0, 0, 9, 1, 1, 0x56, 0x34, 0x12, 0xAA, 0xBB, 0, 0];
        let crc = calculate_crc(&f[1..12], 0);
        f[12..14].copy_from_slice(&crc.to_le_bytes());
        let mut s = Scanner::new();
        s.push(&f);
        assert!(s.next_frame().is_none(), "it waits for what follows");
        let mut out = [0; MAX_FRAME];
        let n = write_v2(&mut out, header(2), &controls(0.5));
        s.push(&out[..n]);
        let Some(Scanned::Frame(frame)) = s.next_frame() else {
            panic!("no frame");
        };
        assert!(!frame.known && frame.decode().is_none());
        assert_eq!(frame.bytes.len(), f.len());
    }

    #[test]
    fn a_false_start_claiming_more_bytes_than_came_does_not_hold_up_a_frame() {
        let mut stream = vec![STX_V2, 250, 0, 0, 0, 1, 1, 93, 0, 0];
        let mut out = [0; MAX_FRAME];
        let n = write_v2(&mut out, header(1), &controls(0.5));
        stream.extend_from_slice(&out[..n]);
        let mut s = Scanner::new();
        s.push(&stream);
        assert_eq!(frames(&mut s).0, vec![controls(0.5)]);
    }

    #[test]
    fn a_false_start_read_as_an_unknown_message_swallows_nothing() {
        // A start byte with a length and an id no dialect has, then the real
        // frame right inside the span that length claims.
        let mut stream = vec![STX_V2, 40, 0, 0, 0, 1, 1, 0x77, 0x77, 0x77];
        let mut out = [0; MAX_FRAME];
        let n = write_v2(&mut out, header(1), &controls(0.25));
        stream.extend_from_slice(&out[..n]);
        stream.extend_from_slice(&[0; 20]);
        let mut s = Scanner::new();
        s.push(&stream);
        assert_eq!(frames(&mut s).0, vec![controls(0.25)]);
    }
}
