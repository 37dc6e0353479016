//! MAVLink 2 to a PX4 board: frames, the byte transports PX4 uses, and the
//! link that counts everything it cannot use.
//!
//! - [`frame`]: whole frames from this module's own buffer, and frames
//!   written on the stack (no allocation on the cycle path);
//!
//! This module knows MAVLink, not the model: what the messages say about the
//! vehicle is the executive's to decide.

pub mod frame;

pub use mavlink::dialects::common::MavMessage;
pub use mavlink::MavHeader;
