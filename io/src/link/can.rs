//! The CAN mapping (`PROTOCOL.md`, "CAN mapping"): the 29-bit identifier,
//! transfers split into classic (8-byte) or FD (up to 64-byte) frames with a
//! tail byte, the transfer CRC, and reassembly that refuses frames out of
//! order. No allocation: frames go to a caller's closure.

use super::crc::crc16_ccitt_false;
use super::message::{CodecError, Kind, Message, MAX_MESSAGE_LEN};

/// The host's node id.
pub const HOST_NODE: u8 = 1;
/// The board's node id.
pub const BOARD_NODE: u8 = 16;

/// Tail byte bits.
const START: u8 = 0x80;
const END: u8 = 0x40;
const TOGGLE: u8 = 0x20;

/// Breaks a transfer on purpose (a conformance test of a peer): the first
/// frame's toggle bit cleared, which every receiver must refuse.
pub fn damage_first_frame(data: &mut [u8]) {
    if let Some(tail) = data.last_mut() {
        *tail &= !TOGGLE;
    }
}
const TID_MASK: u8 = 0x1F;

/// Classic CAN or CAN FD.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CanKind {
    /// CAN 2.0B: 8 data bytes a frame.
    Classic,
    /// CAN FD: up to 64 data bytes a frame.
    Fd,
}

impl CanKind {
    /// Transfer bytes a frame carries besides its tail byte.
    #[must_use]
    pub const fn payload_per_frame(self) -> usize {
        match self {
            Self::Classic => 7,
            Self::Fd => 63,
        }
    }
}

/// The fields of a 29-bit identifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CanId {
    /// 0-7, lower wins arbitration.
    pub priority: u8,
    /// The message kind.
    pub kind: u8,
    /// The cycle number modulo 32.
    pub transfer_id: u8,
    /// Sender node.
    pub source: u8,
    /// Receiver node.
    pub destination: u8,
}

impl CanId {
    /// The identifier of message `kind` for `cycle` from `source` to
    /// `destination`, with the protocol's priority for that kind.
    #[must_use]
    pub fn for_message(kind: Kind, cycle: u32, source: u8, destination: u8) -> Self {
        let priority = match kind {
            Kind::State | Kind::Wrench => 1,
            Kind::TimeSync | Kind::TimeSyncReply => 3,
            Kind::Heartbeat => 4,
            Kind::Hello | Kind::HelloAck | Kind::Bye => 5,
        };
        Self {
            priority,
            kind: kind as u8,
            transfer_id: (cycle & u32::from(TID_MASK)) as u8,
            source,
            destination,
        }
    }

    /// The 29-bit identifier.
    #[must_use]
    pub fn pack(&self) -> u32 {
        (u32::from(self.priority & 0x7) << 26)
            | (u32::from(self.kind & 0x1F) << 21)
            | (u32::from(self.transfer_id & TID_MASK) << 16)
            | (u32::from(self.source) << 8)
            | u32::from(self.destination)
    }

    /// The fields of a 29-bit identifier.
    #[must_use]
    pub fn unpack(id: u32) -> Self {
        Self {
            priority: ((id >> 26) & 0x7) as u8,
            kind: ((id >> 21) & 0x1F) as u8,
            transfer_id: ((id >> 16) & 0x1F) as u8,
            source: (id >> 8) as u8,
            destination: id as u8,
        }
    }
}

/// The data lengths a CAN FD frame can have.
const FD_LENGTHS: [usize; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64];

/// The shortest valid frame length of `kind` that holds `n` bytes.
fn frame_len(kind: CanKind, n: usize) -> usize {
    match kind {
        CanKind::Classic => n,
        CanKind::Fd => FD_LENGTHS.iter().copied().find(|&l| l >= n).unwrap_or(64),
    }
}

/// Longest transfer: the longest message, its CRC, and FD padding.
const MAX_TRANSFER: usize = MAX_MESSAGE_LEN + 2 + 64;

/// Splits `msg` into frames of `kind`, calling `emit(id, data)` for each in
/// order; returns how many frames it took.
pub fn split_message(
    msg: &Message,
    kind: CanKind,
    source: u8,
    destination: u8,
    mut emit: impl FnMut(u32, &[u8]),
) -> Result<usize, CodecError> {
    let mut payload = [0u8; MAX_TRANSFER];
    let n = msg.encode(&mut payload)?;
    let id = CanId::for_message(msg.kind(), msg.cycle, source, destination).pack();
    let tid = (msg.cycle as u8) & TID_MASK;
    let per = kind.payload_per_frame();
    if n <= per {
        // One frame: no transfer CRC (the frame's own CRC covers it).
        let len = frame_len(kind, n + 1);
        let mut frame = [0u8; 64];
        frame[..n].copy_from_slice(&payload[..n]);
        frame[len - 1] = START | END | TOGGLE | tid;
        emit(id, &frame[..len]);
        return Ok(1);
    }
    // Several frames: pad the last frame (FD), then the CRC over all of it.
    let frames_needed = (n + 2).div_ceil(per);
    let last_payload = n + 2 - (frames_needed - 1) * per;
    let last_len = frame_len(kind, last_payload + 1);
    let padding = last_len - 1 - last_payload;
    let total = n + padding;
    // payload[n..total] is already zero.
    let crc = crc16_ccitt_false(&payload[..total]);
    payload[total..total + 2].copy_from_slice(&crc.to_be_bytes());
    let total = total + 2;
    let mut toggle = TOGGLE;
    let mut at = 0;
    let mut count = 0;
    while at < total {
        let take = per.min(total - at);
        let mut frame = [0u8; 64];
        frame[..take].copy_from_slice(&payload[at..at + take]);
        let mut tail = toggle | tid;
        if at == 0 {
            tail |= START;
        }
        if at + take == total {
            tail |= END;
        }
        frame[take] = tail;
        emit(id, &frame[..=take]);
        at += take;
        toggle ^= TOGGLE;
        count += 1;
    }
    Ok(count)
}

/// Why a transfer was dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransferError {
    /// A frame with no data (no tail byte).
    Empty,
    /// A frame that continues no transfer, or a transfer restarted midway.
    OutOfOrder,
    /// A frame whose toggle bit repeats the last one (a duplicate).
    Toggle,
    /// A frame of another transfer id in the middle of a transfer.
    TransferId,
    /// Longer than the longest message.
    TooLong,
    /// The transfer CRC does not match.
    Crc,
    /// The bytes are not a message.
    Malformed(CodecError),
}

impl super::serial::FrameCounts {
    /// Counts a dropped transfer under the cause it maps to.
    pub fn reject_transfer(&mut self, e: TransferError) {
        match e {
            TransferError::Crc => self.crc += 1,
            TransferError::TooLong => self.oversize += 1,
            TransferError::Malformed(_) => self.malformed += 1,
            TransferError::Empty
            | TransferError::OutOfOrder
            | TransferError::Toggle
            | TransferError::TransferId => self.framing += 1,
        }
    }
}

/// Reassembles the transfers of one (source, kind) stream of frames.
pub struct Reassembler {
    buf: [u8; MAX_TRANSFER],
    len: usize,
    active: bool,
    toggle: u8,
    tid: u8,
    frames: usize,
    abandoned: u64,
}

impl Default for Reassembler {
    fn default() -> Self {
        Self::new()
    }
}

impl Reassembler {
    /// Waiting for a start frame.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_TRANSFER],
            len: 0,
            active: false,
            toggle: 0,
            tid: 0,
            frames: 0,
            abandoned: 0,
        }
    }

    /// Transfers that a new start frame cut off before their end.
    #[must_use]
    pub fn abandoned(&self) -> u64 {
        self.abandoned
    }

    /// Takes one frame's data; when it ends a transfer, the message (or why
    /// the transfer was dropped).
    pub fn push(&mut self, data: &[u8]) -> Option<Result<Message, TransferError>> {
        let Some((&tail, body)) = data.split_last() else {
            return Some(Err(TransferError::Empty));
        };
        let (start, end, toggle, tid) = (
            tail & START != 0,
            tail & END != 0,
            tail & TOGGLE,
            tail & TID_MASK,
        );
        if start {
            if self.active {
                // The last transfer never ended: lost, and counted.
                self.abandoned += 1;
                self.active = false;
            }
            if toggle != TOGGLE {
                return Some(Err(TransferError::Toggle));
            }
            self.begin(tid);
            return self.take(body, end);
        }
        if !self.active {
            return Some(Err(TransferError::OutOfOrder));
        }
        if tid != self.tid {
            self.active = false;
            return Some(Err(TransferError::TransferId));
        }
        if toggle != self.toggle {
            self.active = false;
            return Some(Err(TransferError::Toggle));
        }
        self.take(body, end)
    }

    fn begin(&mut self, tid: u8) {
        self.active = true;
        self.len = 0;
        self.tid = tid;
        self.toggle = TOGGLE;
        self.frames = 0;
    }

    fn take(&mut self, body: &[u8], end: bool) -> Option<Result<Message, TransferError>> {
        if self.len + body.len() > self.buf.len() {
            self.active = false;
            return Some(Err(TransferError::TooLong));
        }
        self.buf[self.len..self.len + body.len()].copy_from_slice(body);
        self.len += body.len();
        self.toggle ^= TOGGLE;
        self.frames += 1;
        let single = self.frames == 1;
        if !end {
            return None;
        }
        self.active = false;
        let bytes = &self.buf[..self.len];
        if single {
            // One frame: no transfer CRC.
            return Some(Message::decode_padded(bytes).map_err(TransferError::Malformed));
        }
        if bytes.len() < 2 {
            return Some(Err(TransferError::Crc));
        }
        let (content, crc) = bytes.split_at(bytes.len() - 2);
        if crc16_ccitt_false(content) != u16::from_be_bytes([crc[0], crc[1]]) {
            return Some(Err(TransferError::Crc));
        }
        Some(Message::decode_padded(content).map_err(TransferError::Malformed))
    }
}

#[cfg(test)]
mod tests {
    use super::super::message::{Body, Precision, StateBody, TimeBlock, WrenchBody};
    use super::*;

    fn state(p: Precision, cycle: u32) -> Message {
        Message {
            cycle,
            precision: p,
            fallback: false,
            body: Body::State(StateBody {
                time: TimeBlock { rx_ns: 0, tx_ns: 9 },
                position: [1.0, 2.0, 3.0],
                attitude: [1.0, 0.0, 0.0, 0.0],
                velocity: [0.5; 3],
                angular_velocity: [-0.25; 3],
                true_state: false,
            }),
        }
    }

    fn frames_of(m: &Message, kind: CanKind) -> ([[u8; 64]; 32], [usize; 32], usize, u32) {
        let mut frames = [[0u8; 64]; 32];
        let mut lens = [0usize; 32];
        let mut n = 0;
        let mut id = 0;
        split_message(m, kind, HOST_NODE, BOARD_NODE, |i, d| {
            frames[n][..d.len()].copy_from_slice(d);
            lens[n] = d.len();
            id = i;
            n += 1;
        })
        .expect("splits");
        (frames, lens, n, id)
    }

    #[test]
    fn frame_counts_are_the_documented_ones() {
        for (p, kind, expected) in [
            (Precision::F64, CanKind::Classic, 19),
            (Precision::F32, CanKind::Classic, 11),
            (Precision::F64, CanKind::Fd, 3),
            (Precision::F32, CanKind::Fd, 2),
        ] {
            let (_, lens, n, _) = frames_of(&state(p, 3), kind);
            assert_eq!(n, expected, "{p:?} {kind:?}");
            for &l in &lens[..n] {
                assert!(l <= 64 && (kind == CanKind::Fd || l <= 8));
                if kind == CanKind::Fd {
                    assert!(FD_LENGTHS.contains(&l), "{l} is not an FD length");
                }
            }
        }
    }

    #[test]
    fn ids_pack_and_unpack() {
        let id = CanId::for_message(Kind::Wrench, 37, BOARD_NODE, HOST_NODE);
        assert_eq!(id.transfer_id, 5);
        assert_eq!(CanId::unpack(id.pack()), id);
        assert!(id.pack() < 1 << 29);
    }

    #[test]
    fn transfers_reassemble_and_out_of_order_frames_are_refused() {
        for kind in [CanKind::Classic, CanKind::Fd] {
            let m = state(Precision::F64, 40);
            let (frames, lens, n, _) = frames_of(&m, kind);
            let mut r = Reassembler::new();
            for i in 0..n - 1 {
                assert_eq!(r.push(&frames[i][..lens[i]]), None);
            }
            assert_eq!(r.push(&frames[n - 1][..lens[n - 1]]), Some(Ok(m)));
            // A duplicated middle frame.
            let mut r = Reassembler::new();
            let mut last = None;
            for i in [0, 1, 1, 2] {
                if i < n {
                    last = r.push(&frames[i][..lens[i]]).or(last);
                }
            }
            assert!(matches!(last, Some(Err(_))), "{kind:?}: {last:?}");
            // A continuation without its start.
            let mut r = Reassembler::new();
            assert_eq!(
                r.push(&frames[1][..lens[1]]),
                Some(Err(TransferError::OutOfOrder))
            );
        }
        // A single-frame transfer (FD, f32 wrench).
        let w = Message {
            cycle: 2,
            precision: Precision::F32,
            fallback: true,
            body: Body::Wrench(WrenchBody {
                time: TimeBlock::default(),
                wrench: [1.0; 6],
                extended: None,
            }),
        };
        let (frames, lens, n, _) = frames_of(&w, CanKind::Fd);
        assert_eq!(n, 1);
        assert_eq!(Reassembler::new().push(&frames[0][..lens[0]]), Some(Ok(w)));
    }

    #[test]
    fn a_flipped_byte_in_a_multi_frame_transfer_fails_its_crc() {
        let m = state(Precision::F64, 7);
        let (mut frames, lens, n, _) = frames_of(&m, CanKind::Classic);
        frames[4][2] ^= 0x10;
        let mut r = Reassembler::new();
        let mut last = None;
        for i in 0..n {
            last = r.push(&frames[i][..lens[i]]).or(last);
        }
        assert_eq!(last, Some(Err(TransferError::Crc)));
    }
}
