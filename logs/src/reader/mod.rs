//! Reading a log back: the run's description, its cycle records with their
//! poses and timings, its events, metadata and attachments, and the figures
//! recomputed from them with the same accumulators the run used, so they
//! match the run's to the last bit.
//!
//! A file cut short (a killed process) is read up to its last complete
//! chunk: the reader stops at the first record it cannot parse and says the
//! file is incomplete. A readable message that does not decode is an error:
//! that file was not written by this project.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod decoded;
mod json;

use mcap::records::op;

use self::decoded::Decoded;
use crate::foxglove::Frame;
use crate::framing::{ChunkHead, Records, Stop, MAGIC};
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::record::{CycleLog, EventRecord, RunInfo};
use crate::timing::{Misses, Timings};
use crate::writer::LogAttachment;

/// A log that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be read.
    #[error("log {path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why (in the message, so not also a `source`: `{:#}` would say it twice).
        error: std::io::Error,
    },
    /// The file is not an octohil MCAP log.
    #[error("log {path}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// A log's content.
#[derive(Clone, Debug)]
pub struct RunLog {
    /// What the run was.
    pub info: RunInfo,
    /// Every cycle record, in order, with its poses, timing and status.
    pub cycles: Vec<CycleLog>,
    /// The executive's events, in order.
    pub events: Vec<EventRecord>,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Attachments (the summary, the histograms), in file order.
    pub attachments: Vec<LogAttachment>,
    /// False when the file ended early (unreadable tail, no summary).
    pub complete: bool,
}

/// How a channel's messages are encoded: protobuf since issue 22, JSON
/// before.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Protobuf,
    Json,
}

impl RunLog {
    /// Reads a log.
    pub fn read(path: &Path) -> Result<Self, ReadError> {
        let bytes = std::fs::read(path).map_err(|error| ReadError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_bytes(&bytes).map_err(|reason| ReadError::Format {
            path: path.to_path_buf(),
            reason,
        })
    }

    /// Reads a log held in memory; the error says why it is not one.
    ///
    /// One pass over the file's records (see [`walk`]).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        let mut channels: BTreeMap<u16, (String, Encoding)> = BTreeMap::new();
        let mut parts = Parts::default();
        let mut metadata = BTreeMap::new();
        let mut attachments = Vec::new();
        let mut footer = false;
        let whole = walk(bytes, |record| {
            match record {
                mcap::records::Record::Channel(c) => {
                    let encoding = match c.message_encoding.as_str() {
                        "protobuf" => Encoding::Protobuf,
                        "json" => Encoding::Json,
                        other => {
                            return Err(format!(
                                "channel {} ({}) is encoded as {other:?}: not an octohil log",
                                c.id, c.topic
                            ))
                        }
                    };
                    channels.insert(c.id, (c.topic, encoding));
                }
                mcap::records::Record::Message { header, data } => {
                    let (topic, encoding) = channels.get(&header.channel_id).ok_or_else(|| {
                        format!("message on unknown channel {}", header.channel_id)
                    })?;
                    parts.message(topic, *encoding, &header, &data)?;
                }
                mcap::records::Record::Metadata(m) => {
                    metadata.insert(m.name, m.metadata);
                }
                mcap::records::Record::Attachment { header, data, .. } => {
                    attachments.push(LogAttachment {
                        name: header.name,
                        media_type: header.media_type,
                        data: data.into_owned(),
                    });
                }
                mcap::records::Record::Footer(_) => footer = true,
                _ => {}
            }
            Ok(())
        })?;
        let info = parts
            .info
            .ok_or_else(|| "no run record: not an octohil log".to_string())?;
        Ok(Self {
            info,
            cycles: parts.cycles,
            events: parts.events,
            metadata,
            attachments,
            complete: whole && footer,
        })
    }

    /// The tracking metrics, computed as the run computed them.
    #[must_use]
    pub fn metrics(&self, completed: bool) -> Metrics {
        let mut m = MetricsAccumulator::new(self.info.rate_hz, self.info.planned_cycles);
        for c in &self.cycles {
            m.push(c.cycle, c.position_error, c.attitude_error, c.wrench);
        }
        m.finish(completed)
    }

    /// The latency histograms, refilled from the per-cycle timings.
    #[must_use]
    pub fn timings(&self) -> Timings {
        let mut t = Timings::new();
        for c in &self.cycles {
            t.record(&c.timing);
        }
        t
    }

    /// Miss counts, added up from the per-cycle status.
    #[must_use]
    pub fn misses(&self) -> Misses {
        let mut m = Misses::default();
        for c in &self.cycles {
            m.add(&c.status);
        }
        m
    }

    /// An attachment by name.
    #[must_use]
    pub fn attachment(&self, name: &str) -> Option<&LogAttachment> {
        self.attachments.iter().find(|a| a.name == name)
    }
}

/// Hands `each` the schema, channel, message, attachment, metadata and
/// footer records of an MCAP file in file order, chunks opened, and says
/// whether the file was read to its end (false: it was cut short or is
/// damaged from some record on, and `each` had what came before). An error
/// from `each` ends the walk with that error.
///
/// Every record length is bounded by [`MAX_RECORD_BYTES`] and every length
/// prefix checked before mcap's parser sees the record: the mcap crate's
/// `MessageStream` trusts the lengths inside a chunk and allocates what
/// they say, so one damaged byte could abort the process.
pub fn walk(
    bytes: &[u8],
    mut each: impl FnMut(mcap::records::Record<'_>) -> Result<(), String>,
) -> Result<bool, String> {
    // mcap 0.26's sans-io reader can panic on a damaged uncompressed
    // chunk (an unchecked subtraction, found by the `read_log` fuzz
    // target): a damaged file is an error here, not a crash.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        walk_records(bytes, &mut each)
    }))
    .unwrap_or_else(|_| Err("the MCAP reader failed on a damaged record".to_string()))
}

fn walk_records(
    bytes: &[u8],
    each: &mut impl FnMut(mcap::records::Record<'_>) -> Result<(), String>,
) -> Result<bool, String> {
    if bytes.is_empty() {
        return Err("the file is empty: its run ended before it logged anything".to_string());
    }
    if !bytes.starts_with(MAGIC) {
        return Err("not MCAP: no MCAP magic at the start".to_string());
    }
    // Read no further than the first uncompressed chunk whose records
    // overrun it: the one thing mcap's reader does not survive.
    let (sane, damaged) = sane_prefix(bytes);
    let bytes = &bytes[..sane];
    let limit = usize::try_from(MAX_RECORD_BYTES)
        .unwrap_or(usize::MAX)
        .min(bytes.len().saturating_mul(256).max(1 << 20));
    let mut reader = mcap::sans_io::LinearReader::new_with_options(
        mcap::sans_io::LinearReaderOptions::default()
            .with_record_length_limit(limit)
            .with_validate_chunk_crcs(true),
    );
    let mut at = 0usize;
    while let Some(event) = reader.next_event() {
        let record = match event {
            Ok(mcap::sans_io::LinearReadEvent::ReadRequest(n)) => {
                let n = n.min(bytes.len() - at);
                reader.insert(n).copy_from_slice(&bytes[at..at + n]);
                reader.notify_read(n);
                at += n;
                continue;
            }
            Ok(mcap::sans_io::LinearReadEvent::Record { data, opcode }) => {
                if !WANTED.contains(&opcode) {
                    continue;
                }
                // mcap's parser reserves what a length prefix says
                // before it reads: check every prefix fits first.
                if !lengths_fit(opcode, data) {
                    return Ok(false);
                }
                mcap::parse_record(opcode, data)
            }
            Err(e) => Err(e),
        };
        // A record that does not parse ends the readable part: a file
        // cut short, or damaged from here on.
        let Ok(record) = record else {
            return Ok(false);
        };
        each(record)?;
    }
    Ok(!damaged)
}

/// The longest record the reader accepts [bytes]: far above anything this
/// project writes (chunks of 4 MiB, messages of a few kB), far below what
/// would exhaust memory.
pub const MAX_RECORD_BYTES: u64 = 256 << 20;

/// How many leading bytes of `bytes` hold only uncompressed chunks whose
/// records fit inside them, and whether anything was cut. Compressed
/// chunks are left to the decompressor and the reader, which bound them.
fn sane_prefix(bytes: &[u8]) -> (usize, bool) {
    let mut walk = Records::new(bytes, MAGIC.len());
    for r in walk.by_ref() {
        if r.opcode == op::CHUNK && !chunk_sane(bytes, r.at, r.body, r.end()) {
            return (r.at, true);
        }
    }
    match walk.finish() {
        Stop::End | Stop::CutHead { .. } => (bytes.len(), false),
        // A length past any address: damaged, not cut.
        Stop::CutBody { at, end: None, .. } => (at, true),
        Stop::CutBody {
            at,
            opcode,
            body,
            end: Some(end),
        } => {
            if opcode == op::CHUNK && !chunk_sane(bytes, at, body, end) {
                (at, true)
            } else {
                // Cut short: the reader stops there by itself.
                (bytes.len(), false)
            }
        }
    }
}

/// Whether the chunk record at `at` of the file `bytes`, with `body` (as
/// much as the file holds) and ending at `end` (where its length says),
/// may go to mcap's reader: compressed, or its records inside it.
fn chunk_sane(bytes: &[u8], at: usize, body: &[u8], end: usize) -> bool {
    let ok = ChunkHead::parse(body).and_then(|head| {
        let records = at + 9 + head.records_at;
        let records_end = usize::try_from(head.records_len)
            .ok()
            .and_then(|len| records.checked_add(len))
            .filter(|&e| e <= end)?;
        Some(!head.compression.is_empty() || records_fit(bytes, records, records_end))
    });
    // A chunk head cut short by the end of the file (its fixed 32 bytes
    // not all there) is left to the reader, which stops at the end of the
    // file; one that is there must be readable.
    let head_in_file = bytes.len() >= at + 9 + 32;
    ok.unwrap_or(!head_in_file)
}

/// Whether the records of an uncompressed chunk, from `start` to `end` of
/// the file `bytes`, each end inside the chunk. A file cut short is
/// checked as far as it goes: a record whose head or body the file cuts
/// off passes if what is there fits.
fn records_fit(bytes: &[u8], start: usize, end: usize) -> bool {
    if start >= end {
        return true;
    }
    let mut walk = Records::new(bytes, start);
    for r in walk.by_ref() {
        match r.end().cmp(&end) {
            std::cmp::Ordering::Less => {}
            std::cmp::Ordering::Equal => return true,
            std::cmp::Ordering::Greater => return false,
        }
    }
    match walk.finish() {
        Stop::End | Stop::CutHead { .. } => true,
        Stop::CutBody { end: cut_end, .. } => cut_end.is_some_and(|e| e <= end),
    }
}

/// The records the reader uses: footer, schema, channel, message,
/// attachment, metadata. The others are skipped unparsed.
const WANTED: [u8; 6] = [0x02, 0x03, 0x04, 0x05, 0x09, 0x0C];

/// True when every length prefix in a record of `opcode` fits in its body
/// (channel, attachment and metadata records hold strings and maps; the
/// footer and message records hold none).
fn lengths_fit(opcode: u8, body: &[u8]) -> bool {
    /// Reads a u32 length at `*at` and skips that many bytes, within `end`.
    fn skip_prefixed(body: &[u8], at: &mut usize, end: usize) -> Option<(usize, usize)> {
        let len = u32::from_le_bytes(body.get(*at..*at + 4)?.try_into().ok()?) as usize;
        let start = *at + 4;
        let stop = start.checked_add(len).filter(|&e| e <= end)?;
        *at = stop;
        Some((start, stop))
    }
    /// A map: a u32 byte length, then string pairs filling it exactly.
    fn map_fits(body: &[u8], at: &mut usize) -> Option<()> {
        let (mut pos, stop) = skip_prefixed(body, at, body.len())?;
        while pos < stop {
            skip_prefixed(body, &mut pos, stop)?;
            skip_prefixed(body, &mut pos, stop)?;
        }
        (pos == stop).then_some(())
    }
    let fits = || -> Option<()> {
        let mut at = 0;
        match opcode {
            // Schema: u16 id, name, encoding, data.
            0x03 => {
                at = 2;
                for _ in 0..3 {
                    skip_prefixed(body, &mut at, body.len())?;
                }
            }
            // Channel: u16 id, u16 schema id, topic, encoding, metadata.
            0x04 => {
                at = 4;
                skip_prefixed(body, &mut at, body.len())?;
                skip_prefixed(body, &mut at, body.len())?;
                map_fits(body, &mut at)?;
            }
            // Attachment: two u64 times, name, media type, u64 data length.
            0x09 => {
                at = 16;
                skip_prefixed(body, &mut at, body.len())?;
                skip_prefixed(body, &mut at, body.len())?;
                let len = u64::from_le_bytes(body.get(at..at + 8)?.try_into().ok()?);
                let len = usize::try_from(len).ok()?;
                (at + 8)
                    .checked_add(len)
                    .and_then(|e| e.checked_add(4))
                    .filter(|&e| e <= body.len())?;
            }
            // Metadata: name, map.
            0x0C => {
                skip_prefixed(body, &mut at, body.len())?;
                map_fits(body, &mut at)?;
            }
            _ => {}
        }
        Some(())
    };
    fits().is_some()
}

/// The messages of a log, gathered by topic.
#[derive(Default)]
struct Parts {
    info: Option<RunInfo>,
    cycles: Vec<CycleLog>,
    events: Vec<EventRecord>,
}

impl Parts {
    fn message(
        &mut self,
        topic: &str,
        encoding: Encoding,
        header: &mcap::records::MessageHeader,
        data: &[u8],
    ) -> Result<(), String> {
        let sequence = header.sequence;
        let decoded = match encoding {
            Encoding::Protobuf => decoded::protobuf(topic, data),
            Encoding::Json => json::decode(topic, data),
        }
        .map_err(|e| format!("bad {topic} message {sequence}: {e}"))?;
        match decoded {
            Decoded::Run(info) => self.info = Some(info),
            Decoded::Cycle(c) => {
                if c.cycle != self.cycles.len() as u64 {
                    return Err(format!(
                        "cycle record {} where {} was expected",
                        c.cycle,
                        self.cycles.len()
                    ));
                }
                self.cycles.push(CycleLog {
                    log_time_ns: header.log_time,
                    publish_time_ns: header.publish_time,
                    ..*c
                });
            }
            Decoded::Timing(k, timing, status) => {
                let c = part_of(&mut self.cycles, k, topic)?;
                c.timing = timing;
                c.status = status;
            }
            Decoded::Actuators(k, a) => {
                part_of(&mut self.cycles, k, topic)?.actuators = Some(*a);
            }
            Decoded::Environment(k, e) => {
                part_of(&mut self.cycles, k, topic)?.environment = Some(e);
            }
            Decoded::Poses(poses) => {
                let c = part_of(&mut self.cycles, u64::from(sequence), topic)?;
                for (frame, pose) in poses {
                    match frame {
                        Frame::Body => c.vehicle = pose,
                        Frame::Desired => c.desired = pose,
                        Frame::Other => {}
                    }
                }
            }
            Decoded::Event(level, message) => {
                let (kind, detail) = message.split_once(": ").unwrap_or((&message, ""));
                self.events.push(EventRecord {
                    cycle: u64::from(sequence),
                    level,
                    kind: kind.to_string(),
                    detail: detail.to_string(),
                });
            }
            Decoded::Other => {}
        }
        Ok(())
    }
}

/// The record of cycle `k`, which its other parts follow.
fn part_of<'c>(
    cycles: &'c mut [CycleLog],
    k: u64,
    topic: &str,
) -> Result<&'c mut CycleLog, String> {
    usize::try_from(k)
        .ok()
        .and_then(|i| cycles.get_mut(i))
        .ok_or_else(|| format!("{topic} message for cycle {k} before its record"))
}

#[cfg(test)]
mod equivalence {
    //! Temporary: the walk on `framing::Records` against the code it
    //! replaced.
    #![allow(clippy::unwrap_used, clippy::too_many_lines, clippy::type_complexity)]
    use super::*;
    use proptest::prelude::*;

    fn old_sane_prefix(bytes: &[u8]) -> (usize, bool) {
        let u64_at = |at: usize| -> Option<u64> {
            Some(u64::from_le_bytes(bytes.get(at..at + 8)?.try_into().ok()?))
        };
        let u32_at = |at: usize| -> Option<u32> {
            Some(u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?))
        };
        // The records of an uncompressed chunk, from `at` to `end`, each
        // inside the chunk; a file cut short is checked as far as it goes.
        let records_fit = |mut at: usize, end: usize| -> bool {
            while at < end {
                let Some(len) = u64_at(at + 1).and_then(|l| usize::try_from(l).ok()) else {
                    return at + 9 > bytes.len();
                };
                match (at + 9).checked_add(len) {
                    Some(next) if next <= end => at = next,
                    _ => return false,
                }
            }
            at == end
        };
        let mut at = MAGIC.len();
        while at + 9 <= bytes.len() {
            let Some(length) = u64_at(at + 1).and_then(|l| usize::try_from(l).ok()) else {
                return (at, true);
            };
            let body = at + 9;
            let Some(end) = body.checked_add(length) else {
                return (at, true);
            };
            if bytes[at] == 0x06 {
                // start, end, uncompressed size, crc, compression, records.
                let ok = (|| {
                    let name_len = u32_at(body + 28)? as usize;
                    let name_end = (body + 32).checked_add(name_len)?;
                    let compression = bytes.get(body + 32..name_end)?;
                    let records_len = usize::try_from(u64_at(name_end)?).ok()?;
                    let records = name_end + 8;
                    let records_end = records.checked_add(records_len).filter(|&e| e <= end)?;
                    Some(!compression.is_empty() || records_fit(records, records_end))
                })();
                // A chunk header cut short is left to the reader (it stops at
                // the end of the file); one that is readable must be sane.
                let header_readable = bytes.len() >= body + 32;
                if ok == Some(false) || (ok.is_none() && header_readable && end <= bytes.len()) {
                    return (at, true);
                }
                if ok.is_none() && header_readable {
                    return (at, true);
                }
            }
            if end > bytes.len() {
                // Cut short: the reader stops there by itself.
                return (bytes.len(), false);
            }
            at = end;
        }
        (bytes.len(), false)
    }

    fn old_records(bytes: &[u8]) -> (Vec<(u8, &[u8])>, usize, Option<(u8, &[u8])>) {
        let mut out = Vec::new();
        let mut at = 0usize;
        while at < bytes.len() {
            let opcode = bytes[at];
            let Some(len) = bytes
                .get(at + 1..at + 9)
                .and_then(|b| b.try_into().ok())
                .map(u64::from_le_bytes)
                .and_then(|l| usize::try_from(l).ok())
            else {
                return (out, at, None);
            };
            let body = at + 9;
            match body.checked_add(len) {
                Some(end) if end <= bytes.len() => {
                    out.push((opcode, &bytes[body..end]));
                    at = end;
                }
                _ => return (out, at, Some((opcode, &bytes[body..]))),
            }
        }
        (out, at, None)
    }

    fn new_records(bytes: &[u8]) -> (Vec<(u8, &[u8])>, usize, Option<(u8, &[u8])>) {
        let mut walk = Records::new(bytes, 0);
        let mut out = Vec::new();
        let mut end = 0;
        for r in walk.by_ref() {
            out.push((r.opcode, r.body));
            end = r.end();
        }
        let cut = match walk.finish() {
            Stop::CutBody { opcode, body, .. } => Some((opcode, body)),
            _ => None,
        };
        (out, end, cut)
    }

    fn log(compression: crate::Compression, chunk_size: u64, cycles: u64) -> Vec<u8> {
        let dir = std::env::temp_dir().join(format!("octohil-logs-eq-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{compression:?}-{chunk_size}.mcap"));
        let info = RunInfo {
            controller: "fdsm".into(),
            noise: "off".into(),
            seed: 1,
            formulation: "twistor".into(),
            rate_hz: 1000.0,
            planned_cycles: cycles,
            mode: "sim".into(),
            arm_length_m: 0.225,
            motor_level: false,
            faults: false,
            scenario: "paper".into(),
        };
        let options = crate::LogOptions {
            compression,
            chunk_size,
            ..crate::LogOptions::default()
        };
        let sink = crate::LogSink::create(&path, &info, BTreeMap::new(), &options).unwrap();
        for k in 0..cycles {
            sink.push_waiting(&CycleLog {
                cycle: k,
                log_time_ns: k * 1_000_000,
                ..CycleLog::default()
            });
        }
        sink.finish(Vec::new()).unwrap();
        std::fs::read(&path).unwrap()
    }

    fn same(bytes: &[u8]) {
        assert_eq!(
            sane_prefix(bytes),
            old_sane_prefix(bytes),
            "{}",
            bytes.len()
        );
        let body = bytes.get(8..).unwrap_or(&[]);
        assert_eq!(new_records(body), old_records(body), "{}", bytes.len());
    }

    #[test]
    fn every_prefix_of_real_logs() {
        for (c, size) in [
            (crate::Compression::None, 2000),
            (crate::Compression::Zstd, 2000),
            (crate::Compression::None, 1 << 20),
        ] {
            let b = log(c, size, 60);
            for n in 0..=b.len() {
                same(&b[..n]);
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]
        #[test]
        fn damaged_logs(edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..6), cut in any::<usize>()) {
            static LOG: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
            let base = LOG.get_or_init(|| log(crate::Compression::None, 600, 30));
            let mut b = base.clone();
            for (at, v) in edits {
                let i = 8 + at % (b.len() - 8);
                b[i] = v;
            }
            let n = cut % (b.len() + 1);
            same(&b[..n]);
            same(&b);
        }

        #[test]
        fn random_bytes(tail in proptest::collection::vec(any::<u8>(), 0..200)) {
            let mut b = MAGIC.to_vec();
            b.extend(tail);
            same(&b);
        }

        #[test]
        fn crafted_chunks(parts in proptest::collection::vec((0u8..8, 0u64..80, proptest::collection::vec(any::<u8>(), 0..60)), 0..6)) {
            // Records with small, often wrong lengths, mostly chunks.
            let mut b = MAGIC.to_vec();
            for (op, len, body) in parts {
                b.push(if op < 5 { 0x06 } else { op });
                b.extend_from_slice(&len.to_le_bytes());
                b.extend(body);
            }
            for n in 0..=b.len() {
                same(&b[..n]);
            }
        }
    }
}
