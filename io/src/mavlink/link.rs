//! A MAVLink 2 link: messages out, messages in, on any [`ByteStream`], every
//! wait bounded, no allocation per message.
//!
//! It numbers what it sends (one sequence per link) and counts what it
//! receives and cannot use: bytes between frames, frames with a bad
//! checksum or unknown incompatibility flags, messages outside the common
//! dialect, payloads the dialect refuses. Every whole frame, known or not,
//! comes out with its bytes, so a caller can forward it untouched (to a
//! ground station, say).

use super::frame::{write_v2, Scanned, Scanner, MAX_FRAME};
use super::stream::ByteStream;
use crate::serial::LinkError;
use mavlink::dialects::common::MavMessage;
use mavlink::MavHeader;

/// What a link threw away, by cause, since it opened.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MavCounts {
    /// Whole frames received (known or not).
    pub frames: u64,
    /// Bytes that were not part of any frame.
    pub skipped_bytes: u64,
    /// Runs of such bytes (each stretch of noise between frames once).
    pub noise_runs: u32,
    /// Frames of a known message with a wrong checksum.
    pub crc: u32,
    /// MAVLink 2 frames with unknown incompatibility flags (signing aside).
    pub incompatible: u32,
    /// Frames of messages outside the common dialect.
    pub unknown: u32,
    /// Known frames whose payload the dialect refused.
    pub undecodable: u32,
    /// UDP datagrams from someone other than the peer.
    pub strangers: u32,
}

/// One frame received: its header, its message if known, and its bytes.
#[derive(Clone)]
pub struct Received {
    /// Sender and sequence.
    pub header: MavHeader,
    /// Message id.
    pub message_id: u32,
    /// The decoded message; `None` outside the dialect or undecodable.
    pub message: Option<MavMessage>,
    bytes: [u8; MAX_FRAME],
    len: usize,
}

impl Received {
    /// The whole frame as received.
    #[must_use]
    pub fn bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

/// A MAVLink link on a byte stream.
pub struct MavLink {
    stream: Box<dyn ByteStream>,
    scanner: Scanner,
    out: [u8; MAX_FRAME],
    /// Our system and component id.
    system_id: u8,
    component_id: u8,
    sequence: u8,
    counts: MavCounts,
}

impl MavLink {
    /// A link on `stream`, sending as `system_id`/`component_id`.
    #[must_use]
    pub fn on(stream: Box<dyn ByteStream>, system_id: u8, component_id: u8) -> Self {
        Self {
            stream,
            scanner: Scanner::new(),
            out: [0; MAX_FRAME],
            system_id,
            component_id,
            sequence: 0,
            counts: MavCounts::default(),
        }
    }

    /// Where the link goes.
    #[must_use]
    pub fn describe(&self) -> &str {
        self.stream.describe()
    }

    /// What was received and thrown away.
    #[must_use]
    pub fn counts(&self) -> MavCounts {
        MavCounts {
            strangers: self.stream.strangers(),
            ..self.counts
        }
    }

    /// Sends `message` as a MAVLink 2 frame by `deadline_ns`; returns its
    /// length in bytes.
    pub fn send(&mut self, message: &MavMessage, deadline_ns: u64) -> Result<usize, LinkError> {
        let header = MavHeader {
            system_id: u32::from(self.system_id),
            component_id: self.component_id,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        let n = write_v2(&mut self.out, header, message);
        self.stream.write_all(&self.out[..n], deadline_ns)?;
        Ok(n)
    }

    /// Sends a frame someone else made, as it is (forwarding).
    pub fn send_frame(&mut self, bytes: &[u8], deadline_ns: u64) -> Result<(), LinkError> {
        self.stream.write_all(bytes, deadline_ns)
    }

    /// The next whole frame, waiting no later than `deadline_ns`; what is
    /// damaged is counted and skipped.
    pub fn receive_until(&mut self, deadline_ns: u64) -> Result<Option<Received>, LinkError> {
        loop {
            if let Some(r) = self.take_frame() {
                return Ok(Some(r));
            }
            let spare = self.scanner.spare();
            if spare.is_empty() {
                // Only a frame longer than the buffer could leave it full;
                // none is, so this is unreachable, but never spin on it.
                self.scanner = Scanner::new();
                continue;
            }
            let n = self.stream.read_some(spare, deadline_ns)?;
            if n == 0 {
                return Ok(self.take_frame());
            }
            self.scanner.filled(n);
        }
    }

    /// The first whole frame in the buffer, counting what comes before it.
    fn take_frame(&mut self) -> Option<Received> {
        let c = &mut self.counts;
        while let Some(s) = self.scanner.next_frame() {
            match s {
                Scanned::Skipped(n) => {
                    c.skipped_bytes += n as u64;
                    c.noise_runs = c.noise_runs.saturating_add(1);
                }
                Scanned::BadCrc { .. } => c.crc += 1,
                Scanned::Incompatible => c.incompatible += 1,
                Scanned::Frame(f) => {
                    c.frames += 1;
                    let message = f.decode();
                    if !f.known {
                        c.unknown += 1;
                    } else if message.is_none() {
                        c.undecodable += 1;
                    }
                    let mut bytes = [0; MAX_FRAME];
                    bytes[..f.bytes.len()].copy_from_slice(f.bytes);
                    return Some(Received {
                        header: f.header,
                        message_id: f.message_id,
                        message,
                        bytes,
                        len: f.bytes.len(),
                    });
                }
            }
        }
        None
    }
}

impl MavCounts {
    /// Everything thrown away, each frame and each run of noise once.
    #[must_use]
    pub fn garbled(&self) -> u32 {
        self.noise_runs
            .saturating_add(self.crc)
            .saturating_add(self.incompatible)
            .saturating_add(self.undecodable)
    }
}
