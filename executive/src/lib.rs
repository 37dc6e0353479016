//! The `octohil` runtime, in layers (each may use the ones above it in this
//! list, never one below):
//!
//! - [`config`]: the TOML schema, its defaults, validation, the command
//!   line's overrides;
//! - [`cycle`]: the pure pieces of one cycle (cores, arbiter, outcome,
//!   events), shared by every way of running it;
//! - [`px4`]: what PX4's MAVLink HIL messages say, both ways, and which
//!   command answers a cycle (pure);
//! - [`ardupilot`]: ArduPilot SITL's JSON backend: which frame is new, the
//!   state it is answered with, the motor commands, its parameters (pure);
//! - [`rt`]: the clock, real-time set-up, host facts, the allocation
//!   counter;
//! - [`sim`]: the closed loop in one process, as fast as possible;
//! - [`run`]: the real-time executive, with plant and controller as
//!   separate processes over iceoryx2, and the role processes;
//! - [`board`]: `octohil board`, the flight-board emulator;
//! - [`autopilot`]: `octohil board --role autopilot`, a PX4 stand-in on
//!   MAVLink;
//! - [`logging`], [`observe`]: a run's cycles into its MCAP log and trace;
//! - [`live`]: the live view (the Foxglove WebSocket protocol), fed by the
//!   same records as the log;
//! - [`progress`]: the status line a run keeps on a terminal;
//! - [`replay`]: a logged run flown again, and the first cycle that
//!   differs;
//! - [`conform`]: `octohil conform`, the host's moves against a board and
//!   the named checks;
//! - [`table`]: a table drawn as aligned text and as markdown (pure;
//!   it knows nothing of what its cells hold);
//! - [`report`]: the JSON object and the table a run prints, the trace
//!   file;
//! - [`batch`], [`paper`]: `sweep` and `compare`, and the paper's tables;
//! - [`campaign`]: `octohil campaign`, a grid of `sim` runs in shards and
//!   their exact merge;
//! - [`bench`]: `octohil bench`, the executive against the host's own
//!   limits.
//!
//! The command line itself (`src/main.rs`, `src/cli/`) only parses,
//! dispatches and prints.

pub mod ardupilot;
pub mod autopilot;
pub mod batch;
pub mod bench;
pub mod board;
pub mod campaign;
pub mod config;
pub mod conform;
pub mod cycle;
pub use live;
pub mod logging;
pub mod observe;
pub mod paper;
pub mod progress;
pub mod px4;
pub mod replay;
pub mod report;
pub mod rt;
pub mod run;
pub mod sim;
pub mod table;
