//! The MCAP log writer, on a thread of its own.
//!
//! Owns the file. The cycle thread hands each cycle's [`CycleLog`] to a
//! preallocated lock-free queue and never waits on the logger: in real time a
//! full queue drops the record and counts it ([`LogSink::push`]); where
//! nothing runs against a clock the caller waits for room instead
//! ([`LogSink::push_waiting`]), so nothing is lost. The writer thread encodes
//! (JSON with a JSON Schema, which Foxglove decodes with no set-up and which
//! round-trips f64 exactly with serde_json's `float_roundtrip`), compresses
//! (zstd chunks) and writes; the summary and the indexes go at the end, and a
//! killed process leaves every complete chunk readable.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use crossbeam::queue::ArrayQueue;
use mcap::records::MessageHeader;
use serde::Serialize;

use crate::record::{CycleLog, RunInfo};

/// A log that cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be created or written.
    #[error("log {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("log {path}: MCAP: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Why.
        source: mcap::McapError,
    },
    /// A record could not be encoded.
    #[error("log {path}: encoding: {source}")]
    Encode {
        /// The file.
        path: PathBuf,
        /// Why.
        source: serde_json::Error,
    },
    /// The writer thread panicked.
    #[error("log {0}: the writer thread stopped unexpectedly")]
    Thread(PathBuf),
}

/// Topics of the log.
pub mod topics {
    /// What the run is (one message at the start).
    pub const RUN: &str = "/octohil/run";
    /// The per-cycle record.
    pub const CYCLE: &str = "/octohil/cycle";
}

/// Records in the queue between the cycle thread and the writer: 2 s at
/// 10 kHz, so a writer stall of that long loses nothing.
pub const QUEUE_CAPACITY: usize = 20_000;

/// What the writer reports when it is done.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct LogStats {
    /// Cycle records written.
    pub records: u64,
    /// Cycle records dropped because the queue was full (real time only).
    pub dropped: u64,
    /// Bytes in the file.
    pub bytes: u64,
}

/// The cycle thread's end of the log.
pub struct LogSink {
    queue: Arc<ArrayQueue<CycleLog>>,
    done: Arc<AtomicBool>,
    dropped: AtomicU64,
    path: PathBuf,
    thread: Option<JoinHandle<Result<u64, LogError>>>,
    summary: Arc<std::sync::Mutex<Option<String>>>,
}

fn schema_of(title: &str) -> Vec<u8> {
    // A permissive schema: Foxglove needs one to decode JSON channels; the
    // field list itself is documented on `CycleLog` and `RunInfo`.
    format!(r#"{{"title":"{title}","type":"object"}}"#).into_bytes()
}

impl LogSink {
    /// Creates the file and starts the writer thread. `metadata` goes into an
    /// MCAP metadata record named `octohil` (the resolved configuration, the
    /// host's real-time facts, versions).
    pub fn create(
        path: &Path,
        info: &RunInfo,
        metadata: BTreeMap<String, String>,
    ) -> Result<Self, LogError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| LogError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        }
        let file = File::create(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mcap_err = |source| LogError::Mcap {
            path: path.to_path_buf(),
            source,
        };
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(1 << 20))
            .profile("")
            .create(BufWriter::new(file))
            .map_err(mcap_err)?;
        let no_meta = BTreeMap::new();
        let run_schema = writer
            .add_schema(
                "octohil.RunInfo",
                "jsonschema",
                &schema_of("octohil.RunInfo"),
            )
            .map_err(mcap_err)?;
        let cycle_schema = writer
            .add_schema(
                "octohil.CycleLog",
                "jsonschema",
                &schema_of("octohil.CycleLog"),
            )
            .map_err(mcap_err)?;
        let run_channel = writer
            .add_channel(run_schema, topics::RUN, "json", &no_meta)
            .map_err(mcap_err)?;
        let cycle_channel = writer
            .add_channel(cycle_schema, topics::CYCLE, "json", &no_meta)
            .map_err(mcap_err)?;
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "octohil".to_string(),
                metadata,
            })
            .map_err(mcap_err)?;
        let info_json = serde_json::to_vec(info).map_err(|source| LogError::Encode {
            path: path.to_path_buf(),
            source,
        })?;
        writer
            .write_to_known_channel(
                &MessageHeader {
                    channel_id: run_channel,
                    sequence: 0,
                    log_time: 0,
                    publish_time: 0,
                },
                &info_json,
            )
            .map_err(mcap_err)?;

        let queue = Arc::new(ArrayQueue::<CycleLog>::new(QUEUE_CAPACITY));
        let done = Arc::new(AtomicBool::new(false));
        let summary = Arc::new(std::sync::Mutex::new(None::<String>));
        let thread = {
            let (queue, done, summary) =
                (Arc::clone(&queue), Arc::clone(&done), Arc::clone(&summary));
            let file_path = path.to_path_buf();
            std::thread::Builder::new()
                .name("mcap-writer".to_string())
                .spawn(move || {
                    let path = file_path;
                    let mut buf = Vec::with_capacity(2048);
                    let mut written = 0u64;
                    let fail_mcap = |source| LogError::Mcap {
                        path: path.clone(),
                        source,
                    };
                    loop {
                        match queue.pop() {
                            Some(rec) => {
                                buf.clear();
                                serde_json::to_writer(&mut buf, &rec).map_err(|source| {
                                    LogError::Encode {
                                        path: path.clone(),
                                        source,
                                    }
                                })?;
                                writer
                                    .write_to_known_channel(
                                        &MessageHeader {
                                            channel_id: cycle_channel,
                                            sequence: u32::try_from(rec.cycle).unwrap_or(u32::MAX),
                                            log_time: rec.log_time_ns,
                                            publish_time: rec.publish_time_ns,
                                        },
                                        &buf,
                                    )
                                    .map_err(fail_mcap)?;
                                written += 1;
                            }
                            None if done.load(Ordering::Acquire) && queue.is_empty() => break,
                            None => std::thread::sleep(std::time::Duration::from_micros(500)),
                        }
                    }
                    let summary = summary.lock().ok().and_then(|mut s| s.take());
                    if let Some(json) = summary {
                        writer
                            .attach(&mcap::Attachment {
                                log_time: 0,
                                create_time: 0,
                                name: "summary.json".to_string(),
                                media_type: "application/json".to_string(),
                                data: std::borrow::Cow::Owned(json.into_bytes()),
                            })
                            .map_err(fail_mcap)?;
                    }
                    writer.finish().map_err(fail_mcap)?;
                    Ok(written)
                })
                .map_err(|source| LogError::Io {
                    path: path.to_path_buf(),
                    source,
                })?
        };
        Ok(Self {
            queue,
            done,
            dropped: AtomicU64::new(0),
            path: path.to_path_buf(),
            thread: Some(thread),
            summary,
        })
    }

    /// Hands a record to the logger without waiting; false (and counted)
    /// when the queue is full. For the real-time cycle thread.
    #[inline]
    pub fn push(&self, record: &CycleLog) -> bool {
        if self.queue.push(*record).is_ok() {
            true
        } else {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            false
        }
    }

    /// Hands a record to the logger, waiting for room: for loops that run
    /// against no clock (`sim`, `run --afap`), where nothing may be lost.
    pub fn push_waiting(&self, record: &CycleLog) {
        let mut r = *record;
        while let Err(back) = self.queue.push(r) {
            r = back;
            std::thread::yield_now();
        }
    }

    /// The file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the remaining records, the summary JSON (as an attachment), the
    /// indexes, and closes the file.
    pub fn finish(mut self, summary_json: Option<String>) -> Result<LogStats, LogError> {
        if let Ok(mut s) = self.summary.lock() {
            *s = summary_json;
        }
        self.done.store(true, Ordering::Release);
        let written = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result?,
            _ => return Err(LogError::Thread(self.path.clone())),
        };
        let bytes = std::fs::metadata(&self.path).map(|m| m.len()).unwrap_or(0);
        Ok(LogStats {
            records: written,
            dropped: self.dropped.load(Ordering::Relaxed),
            bytes,
        })
    }
}

impl Drop for LogSink {
    fn drop(&mut self) {
        // A sink dropped without finish (an error path): still close the
        // file properly.
        self.done.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
