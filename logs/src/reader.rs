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

use serde::Deserialize;

use crate::foxglove::{self, FrameTransform};
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::record::{CycleLog, EventRecord, Level, RunInfo};
use crate::timing::{CycleStatus, CycleTiming, Misses, Timings};
use crate::writer::{topics, LogAttachment};

/// A log that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be read.
    #[error("log {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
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

/// The `/octohil/timing` message as read.
#[derive(Deserialize)]
struct TimingRead {
    cycle: u64,
    #[serde(flatten)]
    timing: CycleTiming,
    status: CycleStatus,
}

impl RunLog {
    /// Reads a log.
    pub fn read(path: &Path) -> Result<Self, ReadError> {
        let bytes = std::fs::read(path).map_err(|source| ReadError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes).map_err(|reason| ReadError::Format {
            path: path.to_path_buf(),
            reason,
        })
    }

    /// Reads a log held in memory; the error says why it is not one.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        let stream = mcap::MessageStream::new(bytes).map_err(|e| format!("not MCAP: {e}"))?;
        let mut info = None;
        let mut cycles: Vec<CycleLog> = Vec::new();
        let mut events = Vec::new();
        let mut complete = true;
        for message in stream {
            let Ok(m) = message else {
                complete = false;
                break;
            };
            let topic = m.channel.topic.as_str();
            let bad = |e: serde_json::Error| format!("bad {topic} message {}: {e}", m.sequence);
            match topic {
                topics::RUN => info = Some(serde_json::from_slice(&m.data).map_err(bad)?),
                topics::CYCLE => {
                    let c: CycleLog = serde_json::from_slice(&m.data).map_err(bad)?;
                    if c.cycle != cycles.len() as u64 {
                        return Err(format!(
                            "cycle record {} where {} was expected",
                            c.cycle,
                            cycles.len()
                        ));
                    }
                    cycles.push(c);
                }
                topics::TIMING => {
                    let t: TimingRead = serde_json::from_slice(&m.data).map_err(bad)?;
                    let c = part_of(&mut cycles, t.cycle, topic)?;
                    c.timing = t.timing;
                    c.status = t.status;
                }
                topics::TF_BODY | topics::TF_DESIRED => {
                    let t: FrameTransform = serde_json::from_slice(&m.data).map_err(bad)?;
                    let c = part_of(&mut cycles, u64::from(m.sequence), topic)?;
                    if t.child_frame_id == foxglove::BODY {
                        c.vehicle = t.pose();
                    } else {
                        c.desired = t.pose();
                    }
                }
                topics::EVENTS => {
                    let e: foxglove::Log = serde_json::from_slice(&m.data).map_err(bad)?;
                    let (kind, detail) = e.message.split_once(": ").unwrap_or((&e.message, ""));
                    events.push(EventRecord {
                        cycle: u64::from(m.sequence),
                        level: Level::from_foxglove(e.level),
                        kind: kind.to_string(),
                        detail: detail.to_string(),
                    });
                }
                _ => {}
            }
        }
        let info = info.ok_or_else(|| "no run record: not an octohil log".to_string())?;
        let (metadata, attachments, finished) = top_level_records(bytes);
        Ok(Self {
            info,
            cycles,
            events,
            metadata,
            attachments,
            complete: complete && finished,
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

/// Metadata and attachments (top-level records, so they are found in a file
/// cut short too), and whether the file reached its footer.
fn top_level_records(
    bytes: &[u8],
) -> (
    BTreeMap<String, BTreeMap<String, String>>,
    Vec<LogAttachment>,
    bool,
) {
    let mut metadata = BTreeMap::new();
    let mut attachments = Vec::new();
    let mut footer = false;
    let Ok(reader) = mcap::read::LinearReader::new(bytes) else {
        return (metadata, attachments, false);
    };
    for record in reader {
        match record {
            Ok(mcap::records::Record::Metadata(m)) => {
                metadata.insert(m.name, m.metadata);
            }
            Ok(mcap::records::Record::Attachment { header, data, .. }) => {
                attachments.push(LogAttachment {
                    name: header.name,
                    media_type: header.media_type,
                    data: data.into_owned(),
                });
            }
            Ok(mcap::records::Record::Footer(_)) => footer = true,
            Ok(_) => {}
            Err(_) => break,
        }
    }
    (metadata, attachments, footer)
}
