//! The `octohil` runtime: configuration, the scenario runner and the
//! command-line tool's pieces.
//!
//! - [`alloc_count`]: the allocation counter of the cycle threads;
//! - [`config`]: the TOML schema, its defaults and validation;
//! - [`cycle`]: the plant, controller and record parts of one cycle, shared
//!   by every way of running them;
//! - [`sim`]: the closed loop in one process, as fast as possible;
//! - [`logging`]: a run's cycles into its MCAP log;
//! - [`report`]: the JSON object and the table a run prints, and the trace;
//! - [`batch`]: `sweep` and `compare`, many runs spread over the cores;
//! - [`paper`]: the paper's tables, embedded, for side-by-side reports.
//!
//! - [`rt`]: clock, absolute sleeps, real-time thread set-up;
//! - [`run`]: the real-time executive, with plant and controller as separate
//!   processes over iceoryx2;
//! - [`bench`]: `octohil bench`, the executive against the host's own limits
//!   (cyclictest, a raw iceoryx2 round trip, the logger).

pub mod batch;
pub mod bench;
pub mod board;
pub mod config;
pub mod cycle;
pub mod logging;
pub mod paper;
pub mod report;
pub mod rt;
pub mod run;
pub mod sim;
