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
use crate::framing::{ChunkHead, Records, Stop, CHUNK_FIXED, HEAD, MAGIC};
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
        let records = at + HEAD + head.records_at;
        let records_end = usize::try_from(head.records_len)
            .ok()
            .and_then(|len| records.checked_add(len))
            .filter(|&e| e <= end)?;
        Some(!head.compression.is_empty() || records_fit(bytes, records, records_end))
    });
    // A chunk head cut short within its fixed fields is left to the
    // reader, which stops at the end of the file. Once those are in the
    // file the whole head must be: a file cut inside the compression's
    // name or the records' length counts as damaged at this chunk.
    let head_in_file = bytes.len() >= at + HEAD + CHUNK_FIXED;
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
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn record(b: &mut Vec<u8>, opcode: u8, body: &[u8]) {
        b.extend(crate::framing::build::record(
            opcode,
            body.len() as u64,
            body,
        ));
    }

    fn chunk(compression: &str, records: &[u8]) -> Vec<u8> {
        crate::framing::build::chunk(0, compression, records)
    }

    /// Magic, a header at 8, an uncompressed chunk at 21 (its records from
    /// 70), a chunk named zstd at 93, a footer, magic. `overrun`: the
    /// uncompressed chunk ends in a record (at 93) whose length runs 5
    /// bytes past it.
    fn file(overrun: bool) -> Vec<u8> {
        let mut inner = Vec::new();
        record(&mut inner, 0x05, b"xyz");
        record(&mut inner, 0x05, b"pq");
        if overrun {
            inner.extend(crate::framing::build::record(0x05, 9, b"abcd"));
        }
        let mut b = MAGIC.to_vec();
        record(&mut b, 0x01, b"head");
        record(&mut b, op::CHUNK, &chunk("", &inner));
        record(&mut b, op::CHUNK, &chunk("zstd", b"not zstd at all"));
        record(&mut b, 0x02, &[0; 20]);
        b.extend_from_slice(MAGIC);
        b
    }

    /// `sane_prefix` of every prefix of `bytes`, as runs of prefix lengths
    /// (first, last) with one answer: `None` for the whole prefix and
    /// nothing cut, else where it stops (damaged).
    fn runs(bytes: &[u8]) -> Vec<(usize, usize, Option<usize>)> {
        let mut runs: Vec<(usize, usize, Option<usize>)> = Vec::new();
        for n in 0..=bytes.len() {
            let answer = match sane_prefix(&bytes[..n]) {
                (at, false) if at == n => None,
                (at, true) if at < n => Some(at),
                other => panic!("prefix {n}: {other:?}"),
            };
            match runs.last_mut() {
                Some(run) if run.2 == answer => run.1 = n,
                _ => runs.push((n, n, answer)),
            }
        }
        runs
    }

    #[test]
    fn a_cut_file_is_sane_up_to_its_cut_but_inside_a_chunk_head() {
        // Recorded from the walk before it moved to `framing`. A chunk
        // whose fixed 32 bytes are in the file but whose compression name
        // or records length is not counts as damaged there (62-69 and
        // 134-145); cut anywhere else, the file is sane as far as it goes.
        let good = file(false);
        assert_eq!(good.len(), 198);
        assert_eq!(
            runs(&good),
            [
                (0, 61, None),
                (62, 69, Some(21)),
                (70, 133, None),
                (134, 145, Some(93)),
                (146, 198, None),
            ]
        );
    }

    #[test]
    fn a_chunk_record_that_overruns_its_chunk_stops_the_file_there() {
        // Its head cut off by the end of the file (up to 101) passes: what
        // is there fits. Once its length is there (102 on), the chunk is
        // damaged, whatever follows.
        let bad = file(true);
        assert_eq!(
            runs(&bad),
            [
                (0, 61, None),
                (62, 69, Some(21)),
                (70, 101, None),
                (102, 211, Some(21)),
            ]
        );
    }

    #[test]
    fn every_prefix_of_a_real_uncompressed_log_is_sane_but_inside_a_chunk_head() {
        let dir = std::env::temp_dir().join(format!("octohil-reader-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("prefixes.mcap");
        let info = RunInfo {
            controller: "fdsm".into(),
            noise: "off".into(),
            seed: 1,
            formulation: "twistor".into(),
            rate_hz: 1000.0,
            planned_cycles: 40,
            mode: "sim".into(),
            arm_length_m: 0.225,
            motor_level: false,
            faults: false,
            scenario: "paper".into(),
        };
        let options = crate::LogOptions {
            compression: crate::Compression::None,
            chunk_size: 2000,
            ..crate::LogOptions::default()
        };
        let sink = crate::LogSink::create(&path, &info, BTreeMap::new(), &options).expect("log");
        for k in 0..40 {
            sink.push_waiting(&CycleLog {
                cycle: k,
                log_time_ns: k * 1_000_000,
                ..CycleLog::default()
            });
        }
        sink.finish(Vec::new()).expect("finish");
        let bytes = std::fs::read(&path).expect("read");
        let _ = std::fs::remove_dir_all(&dir);
        // Where each chunk's head is in the file but not yet whole.
        let heads: Vec<(usize, std::ops::Range<usize>)> = Records::new(&bytes, MAGIC.len())
            .filter(|r| r.opcode == op::CHUNK)
            .filter_map(|r| {
                let head = ChunkHead::parse(r.body)?;
                Some((
                    r.at,
                    r.at + HEAD + CHUNK_FIXED..r.at + HEAD + head.records_at,
                ))
            })
            .collect();
        assert!(heads.len() > 3, "{} chunks", heads.len());
        assert_eq!(sane_prefix(&bytes), (bytes.len(), false));
        for n in 0..=bytes.len() {
            let expected = heads
                .iter()
                .find(|(_, cut)| cut.contains(&n))
                .map_or((n, false), |&(at, _)| (at, true));
            assert_eq!(sane_prefix(&bytes[..n]), expected, "prefix {n}");
        }
    }

    proptest! {
        #[test]
        fn any_bytes_give_a_prefix_damaged_only_before_its_end(
            tail in proptest::collection::vec(any::<u8>(), 0..300),
        ) {
            let mut b = MAGIC.to_vec();
            b.extend(tail);
            let (sane, damaged) = sane_prefix(&b);
            prop_assert!(sane <= b.len());
            prop_assert_eq!(damaged, sane < b.len());
        }
    }
}
