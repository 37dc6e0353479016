//! ArduPilot SITL's JSON backend (`libraries/SITL/SIM_JSON.cpp`), the
//! physics engine's end and, for stand-ins and tests, ArduPilot's.
//!
//! ArduPilot sends one binary servo packet per physics frame over UDP, from
//! an ephemeral port, to the engine's port (9002, plus 10 per `-I`
//! instance), and waits for one JSON line back, sent to where the packet
//! came from.
//!
//! - [`packet`]: the servo packet, 16 or 32 channels, little-endian;
//! - [`reply`]: the physics state as the one JSON line every generation of
//!   SIM_JSON's parser accepts, written into a fixed buffer, and a strict
//!   reader of exactly that line;
//! - [`link`]: the engine's UDP socket, which learns its peer from each valid
//!   packet and counts what it cannot use, and ArduPilot's end;
//! - [`spec`]: the name `ardupilot+udp:[HOST:]PORT`.
//!
//! This module owns the formats and the socket, not the loop: what a
//! repeated or a decreasing `frame_count` means for the physics, and which
//! channel drives which motor, are the executive's to decide. Nothing on the
//! per-packet path allocates or panics on what arrives.

pub mod link;
pub mod packet;
pub mod reply;
pub mod spec;

pub use link::{ArdupilotClient, ArdupilotError, ArdupilotLink};
pub use packet::{PacketError, ServoPacket, MAX_CHANNELS, SERVO_MAGIC_16, SERVO_MAGIC_32};
pub use reply::{NonFinite, PhysicsState, ReplyBuffer, ReplyError, MAX_REPLY};
pub use spec::{ArdupilotSpec, BadArdupilotSpec, DEFAULT_PORT};
