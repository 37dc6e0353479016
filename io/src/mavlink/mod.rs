//! MAVLink 2 to a PX4 board: frames, the byte transports PX4 uses, and the
//! link that counts everything it cannot use.
//!
//! - [`frame`]: whole frames from this module's own buffer, and frames
//!   written on the stack (no allocation on the cycle path);
//! - [`stream`]: serial ports and pseudo-terminals, TCP, UDP, every wait
//!   bounded by a CLOCK_MONOTONIC deadline;
//! - [`link`]: messages out and in over a stream, with counts;
//! - [`spec`]: the names `mavlink+serial:`, `mavlink+tcp:`, `mavlink+udp:`
//!   and how each end opens them.
//!
//! This module knows MAVLink, not the model: what the messages say about the
//! vehicle is the executive's to decide.

pub mod frame;
pub mod link;
pub mod spec;
pub mod stream;

pub use link::{MavCounts, MavLink, Received};
pub use mavlink::dialects::common;
pub use mavlink::dialects::common::MavMessage;
pub use mavlink::{MavHeader, MessageData};
pub use spec::MavlinkSpec;
