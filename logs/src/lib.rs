//! Run records.
//!
//! Owns what a run leaves behind and how it is read back:
//!
//! - [`metrics`]: the tracking metrics, one accumulator for the runs and the
//!   log reader, so both give the same numbers;
//! - [`record`]: the fixed-size record of one cycle;
//! - [`writer`]: the MCAP writer thread and the lock-free queue that feeds it;
//! - [`reader`]: a log back into records and metrics.
//!
//! Nothing here runs a model or a controller.

pub mod metrics;
pub mod reader;
pub mod record;
pub mod writer;

pub use metrics::{AttitudeMetrics, Metrics, MetricsAccumulator, PositionMetrics};
pub use reader::RunLog;
pub use record::{CycleLog, RunInfo};
pub use writer::{LogError, LogSink, LogStats};
