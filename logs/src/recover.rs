//! Salvaging a log cut short (`octohil log recover IN OUT`): every record
//! the file holds up to where it stops, written again as a complete,
//! indexed MCAP file.
//!
//! Owns the salvage of a damaged or truncated file over the record walk of
//! `framing` (chunks decompressed, and a chunk cut short decompressed as
//! far as its bytes go, its whole records kept) and the writing of what was
//! found. It knows
//! nothing of octohil's messages: any MCAP file is taken, and what is kept
//! is schemas, channels, messages (with their times and sequence numbers),
//! metadata and attachments. The walk stops at the first record that does
//! not parse; it never fails on a damaged input, only on one that is not
//! MCAP at all, or on an output it cannot write.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{op, MessageHeader, Record};

use crate::framing::{ChunkHead, Records, Stop, MAGIC};

/// A file that cannot be recovered.
#[derive(Debug, thiserror::Error)]
pub enum RecoverError {
    /// The input is not MCAP (no magic at its start).
    #[error("{0}: not an MCAP file (no MCAP magic at its start)")]
    NotMcap(PathBuf),
    /// The output could not be written.
    #[error("{path}: {error}")]
    Write {
        /// The output file.
        path: PathBuf,
        /// Why.
        error: String,
    },
}

/// What a recovery found and wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Recovered {
    /// Messages written.
    pub messages: u64,
    /// Of those, taken from a chunk the file cut short.
    pub from_partial_chunk: u64,
    /// Messages dropped: their channel was in no readable record.
    pub orphaned: u64,
    /// Channels written.
    pub channels: u64,
    /// Attachments written.
    pub attachments: u64,
    /// Metadata records written.
    pub metadata: u64,
    /// The input had its footer: nothing was missing.
    pub input_complete: bool,
    /// Bytes of the input read as whole records; the rest was cut or damaged.
    pub readable_bytes: u64,
    /// One-off messages of an octohil log stamped at time 0 (as logs before
    /// issue 22 stamped them), stamped here at the log's first time instead,
    /// so a viewer's timeline is the run's and not 56 years.
    pub restamped: u64,
}

/// The records found, in file order, schemas and channels once each.
#[derive(Default)]
struct Found {
    schemas: BTreeMap<u16, (String, String, Vec<u8>)>,
    channels: BTreeMap<u16, (u16, String, String, BTreeMap<String, String>)>,
    /// (header, data, from a chunk cut short).
    messages: Vec<(MessageHeader, Vec<u8>, bool)>,
    metadata: Vec<mcap::records::Metadata>,
    attachments: Vec<mcap::Attachment<'static>>,
    footer: bool,
}

/// The whole records of a chunk's decompressed bytes, opcode and body.
fn chunk_records(decompressed: &[u8]) -> impl Iterator<Item = (u8, &[u8])> {
    Records::new(decompressed, 0).map(|r| (r.opcode, r.body))
}

/// The most a chunk may decompress to here [bytes]: a damaged size field
/// or a crafted stream must not take the memory of the host.
const MAX_CHUNK_BYTES: u64 = 256 << 20;

/// Decompresses as much of `data` as it holds, up to the `size` its chunk
/// declares: all of it for a whole chunk, a prefix for one cut short.
fn decompress(compression: &str, data: &[u8], size: u64) -> Option<Vec<u8>> {
    let limit = usize::try_from(size.min(MAX_CHUNK_BYTES)).ok()?;
    let mut out = Vec::with_capacity(limit.min(64 << 20));
    let read_all = |r: &mut dyn std::io::Read, out: &mut Vec<u8>| {
        // A truncated stream ends in an error: what came before it stays.
        let mut buf = [0u8; 16 * 1024];
        while out.len() < limit {
            match r.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => out.extend_from_slice(&buf[..n.min(limit - out.len())]),
            }
        }
    };
    match compression {
        "" => out.extend_from_slice(&data[..data.len().min(limit)]),
        "zstd" => {
            let mut d = zstd::stream::read::Decoder::new(data).ok()?;
            read_all(&mut d, &mut out);
        }
        "lz4" => {
            let mut d = lz4::Decoder::new(data).ok()?;
            read_all(&mut d, &mut out);
        }
        _ => return None,
    }
    Some(out)
}

/// The head of a chunk cut short: its compression, the compressed bytes
/// that made it into the file, and the size it declares.
fn partial_chunk(body: &[u8]) -> Option<(String, &[u8], u64)> {
    let head = ChunkHead::parse(body)?;
    let name = std::str::from_utf8(head.compression).ok()?;
    Some((
        name.to_string(),
        body.get(head.records_at..)?,
        head.uncompressed_size,
    ))
}

impl Found {
    /// Takes one record; false when it does not parse (the walk stops).
    fn take(&mut self, opcode: u8, body: &[u8], partial: bool) -> bool {
        let Ok(record) = std::panic::catch_unwind(|| mcap::parse_record(opcode, body)) else {
            return false;
        };
        let Ok(record) = record else {
            return false;
        };
        match record {
            Record::Schema { header, data } => {
                self.schemas.entry(header.id).or_insert((
                    header.name,
                    header.encoding,
                    data.into_owned(),
                ));
            }
            Record::Channel(c) => {
                self.channels.entry(c.id).or_insert((
                    c.schema_id,
                    c.topic,
                    c.message_encoding,
                    c.metadata,
                ));
            }
            Record::Message { header, data } => {
                self.messages.push((header, data.into_owned(), partial));
            }
            Record::Chunk { header, data } => {
                let Some(inner) = decompress(&header.compression, &data, header.uncompressed_size)
                else {
                    return false;
                };
                for (op, b) in chunk_records(&inner) {
                    if !self.take(op, b, partial) {
                        return false;
                    }
                }
            }
            Record::Metadata(m) => self.metadata.push(m),
            Record::Attachment { header, data, .. } => self.attachments.push(mcap::Attachment {
                log_time: header.log_time,
                create_time: header.create_time,
                name: header.name,
                media_type: header.media_type,
                data: Cow::Owned(data.into_owned()),
            }),
            Record::Footer(_) => self.footer = true,
            _ => {}
        }
        true
    }

    /// Whole records of a chunk cut short; how many messages they held.
    fn salvage(&mut self, body: &[u8]) -> u64 {
        let Some((compression, data, size)) = partial_chunk(body) else {
            return 0;
        };
        let Some(inner) = decompress(&compression, data, size) else {
            return 0;
        };
        let before = self.messages.len();
        for (op, b) in chunk_records(&inner) {
            if !self.take(op, b, true) {
                break;
            }
        }
        (self.messages.len() - before) as u64
    }
}

/// Reads `input` as far as it goes and writes what it holds to `output`.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, RecoverError> {
    let bytes = std::fs::read(input).map_err(|e| RecoverError::Write {
        path: input.to_path_buf(),
        error: e.to_string(),
    })?;
    recover_bytes(&bytes, input, output)
}

/// [`recover`] of bytes already read (`input` names them in errors).
pub fn recover_bytes(bytes: &[u8], input: &Path, output: &Path) -> Result<Recovered, RecoverError> {
    if !bytes.starts_with(MAGIC) {
        return Err(RecoverError::NotMcap(input.to_path_buf()));
    }
    let mut walk = Records::new(bytes, MAGIC.len());
    let mut found = Found::default();
    let mut readable = MAGIC.len();
    let mut stopped = false;
    for r in walk.by_ref() {
        // Record boundaries are where the walk may stop.
        if !found.take(r.opcode, r.body, false) {
            stopped = true;
            break;
        }
        readable = r.end();
    }
    let mut from_partial = 0;
    if !stopped {
        if let Stop::CutBody {
            opcode: op::CHUNK,
            body,
            ..
        } = walk.finish()
        {
            from_partial = found.salvage(body);
        }
    }
    write(&found, output, readable as u64, from_partial)
}

/// Writes what was found as a complete, indexed file.
fn write(
    found: &Found,
    output: &Path,
    readable: u64,
    from_partial_chunk: u64,
) -> Result<Recovered, RecoverError> {
    let fail = |e: &dyn std::fmt::Display| RecoverError::Write {
        path: output.to_path_buf(),
        error: e.to_string(),
    };
    let file = std::fs::File::create(output).map_err(|e| fail(&e))?;
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile("")
        .library(concat!("octohil-logs recover ", env!("CARGO_PKG_VERSION")))
        .create(BufWriter::new(file))
        .map_err(|e| fail(&e))?;
    for (id, (name, encoding, data)) in &found.schemas {
        w.add_schema_with_id(*id, name, encoding, data)
            .map_err(|e| fail(&e))?;
    }
    let mut out = Recovered {
        from_partial_chunk,
        input_complete: found.footer,
        readable_bytes: readable,
        ..Recovered::default()
    };
    for (id, (schema, topic, encoding, metadata)) in &found.channels {
        // A channel whose schema was lost keeps its messages, schemaless.
        let schema = if found.schemas.contains_key(schema) {
            *schema
        } else {
            0
        };
        w.add_channel_with_id(*id, schema, topic, encoding, metadata)
            .map_err(|e| fail(&e))?;
        out.channels += 1;
    }
    let start = found
        .messages
        .iter()
        .map(|m| m.0.log_time)
        .filter(|&t| t > 0)
        .min();
    for (header, data, _) in &found.messages {
        let Some((_, topic, encoding, _)) = found.channels.get(&header.channel_id) else {
            out.orphaned += 1;
            continue;
        };
        let mut header = *header;
        // Only the JSON build's (encoding `json`) one-offs: a log of today
        // whose run began at time 0 keeps its times.
        if let (0, Some(t), "json") = (header.log_time, start, encoding.as_str()) {
            if crate::writer::topics::ONE_OFFS.contains(&topic.as_str()) {
                (header.log_time, header.publish_time) = (t, t);
                out.restamped += 1;
            }
        }
        w.write_to_known_channel(&header, data)
            .map_err(|e| fail(&e))?;
        out.messages += 1;
    }
    for m in &found.metadata {
        w.write_metadata(m).map_err(|e| fail(&e))?;
        out.metadata += 1;
    }
    for a in &found.attachments {
        w.attach(a).map_err(|e| fail(&e))?;
        out.attachments += 1;
    }
    w.finish().map_err(|e| fail(&e))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_truncated_zstd_stream_gives_its_prefix() {
        // Little to compress, so the stream holds many blocks to cut between.
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let data: Vec<u8> = (0..400_000)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x % 7) as u8
            })
            .collect();
        let z = zstd::stream::encode_all(&data[..], 1).expect("compress");
        let size = data.len() as u64;
        let half = decompress("zstd", &z[..z.len() / 2], size).expect("zstd");
        assert!(!half.is_empty() && half.len() < data.len());
        assert_eq!(&data[..half.len()], &half[..]);
        assert_eq!(decompress("zstd", &z, size).expect("zstd"), data);
        // No more than the chunk declares, whatever the stream holds.
        assert_eq!(decompress("zstd", &z, 1000).expect("zstd"), data[..1000]);
        assert!(decompress("brotli", &z, size).is_none());
    }

    #[test]
    fn a_chunk_cut_short_gives_its_compression_size_and_bytes() {
        let mut body = crate::framing::build::chunk(500, "lz4", b"frame");
        assert_eq!(
            partial_chunk(&body),
            Some(("lz4".to_string(), &b"frame"[..], 500))
        );
        // Cut before its records' length: nothing to salvage.
        assert_eq!(partial_chunk(&body[..40]), None);
        // A name that is not UTF-8: not a chunk this can decompress.
        body[32] = 0xff;
        assert_eq!(partial_chunk(&body), None);
    }
}
