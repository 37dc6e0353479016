//! Reading a log back: the run's description, its cycle records, and the
//! tracking metrics recomputed from them with the same accumulator the run
//! used, so the figures match the run's to the last bit.
//!
//! A file cut short (a killed process) is read up to its last complete
//! chunk: the reader stops at the first record it cannot parse.

use std::path::{Path, PathBuf};

use crate::metrics::{Metrics, MetricsAccumulator};
use crate::record::{CycleLog, RunInfo};
use crate::writer::topics;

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
    /// Every cycle record, in order.
    pub cycles: Vec<CycleLog>,
    /// False when the file ended early (unreadable tail).
    pub complete: bool,
}

impl RunLog {
    /// Reads a log.
    pub fn read(path: &Path) -> Result<Self, ReadError> {
        let bytes = std::fs::read(path).map_err(|source| ReadError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let format = |reason: String| ReadError::Format {
            path: path.to_path_buf(),
            reason,
        };
        let stream =
            mcap::MessageStream::new(&bytes).map_err(|e| format(format!("not MCAP: {e}")))?;
        let mut info = None;
        let mut cycles = Vec::new();
        let mut complete = true;
        for message in stream {
            let Ok(m) = message else {
                complete = false;
                break;
            };
            match m.channel.topic.as_str() {
                topics::RUN => {
                    info = Some(
                        serde_json::from_slice(&m.data)
                            .map_err(|e| format(format!("bad run record: {e}")))?,
                    );
                }
                topics::CYCLE => cycles.push(
                    serde_json::from_slice(&m.data)
                        .map_err(|e| format(format!("bad cycle record: {e}")))?,
                ),
                _ => {}
            }
        }
        let info = info.ok_or_else(|| format("no run record: not an octohil log".to_string()))?;
        Ok(Self {
            info,
            cycles,
            complete,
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
}
