//! Run records.
//!
//! Owns what a run leaves behind and how it is read back: for now the
//! tracking metrics ([`metrics`]), shared by `octohil sim` and (next) the MCAP
//! log reader so that both give the same numbers. The MCAP writer, its
//! lock-free queue and the jitter histograms come with the logging issue.
//! Nothing here runs a model or a controller.

pub mod metrics;

pub use metrics::{AttitudeMetrics, Metrics, MetricsAccumulator, PositionMetrics};
