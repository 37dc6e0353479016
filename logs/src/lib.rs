//! Run records.
//!
//! Owns what a run leaves behind and how it is read back:
//!
//! - [`metrics`]: the tracking metrics, one accumulator for the runs and the
//!   log reader, so both give the same numbers;
//! - [`timing`]: per-cycle timings and miss causes, and the histograms and
//!   counts they add up to (shared with the reader for the same reason);
//! - [`record`]: the fixed-size records of a cycle and of an event;
//! - [`foxglove`]: Foxglove's well-known messages and the vehicle drawing;
//! - [`writer`]: the MCAP writer thread and the lock-free queues that feed it;
//! - [`reader`]: a log back into records, metrics and timings;
//! - [`schema`]: the published `octohil.*` protobuf messages, their
//!   descriptors and the conversions to and from the records;
//! - [`text`]: a log's messages as JSON text, decoded with the file's own
//!   descriptors;
//! - [`recover`]: a log cut short, salvaged into a complete file;
//! - `framing` (private): MCAP's magic and its record-by-record walk over
//!   raw bytes, which the reader's checks and `recover` share;
//! - [`plots`]: the paper's figures and the latency plot from logs.
//!
//! Nothing here runs a model or a controller, or reads a clock.

pub mod foxglove;
mod framing;
pub mod metrics;
pub mod plots;
pub mod reader;
pub mod record;
pub mod recover;
pub mod schema;
pub mod text;
pub mod timing;
pub mod writer;

pub use metrics::{AttitudeMetrics, Metrics, MetricsAccumulator, PositionMetrics};
pub use reader::RunLog;
pub use record::{
    Actuators, CycleLog, Environment, EventLog, EventRecord, Level, MeasuredState, Pose, RunInfo,
    SensorSample,
};
pub use timing::{
    CycleStatus, CycleTiming, Latency, LatencySummary, Misses, TimingSummary, Timings,
};
pub use writer::{Compression, LogAttachment, LogError, LogOptions, LogSink, LogStats, MessageTap};
