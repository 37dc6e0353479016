//! The io layer: the messages of a cycle and the transports that carry them
//! between the executive and the two sides of the loop.
//!
//! - [`wire`] (`no_std`): the `#[repr(C)]` message layouts and status bits;
//! - [`link`] (`no_std`, no allocation): octolink, the framed protocol to
//!   flight boards over serial and CAN (`io/PROTOCOL.md`);
//! - [`clock`]: the [`clock::Clock`] trait (`no_std`), the one way the
//!   host's loops and a board's session read time, which a test can fake;
//!   with `std`, CLOCK_MONOTONIC nanoseconds, the one time base of every
//!   deadline;
//! - [`transport`] (`std`): the send / receive-with-deadline contract every
//!   backend keeps;
//! - [`ipc`] (feature `ipc`, default): iceoryx2 shared memory;
//! - [`serial`] (feature `serial`, default): octolink over serial ports and
//!   pseudo-terminals;
//! - [`link_error`]: [`LinkError`], why any of those links failed, with its
//!   kind;
//! - [`spec`]: the grammar that names a link (`serial:PATH[@BAUD]`, ...);
//! - [`can_link`] (feature `socketcan`, default): octolink over SocketCAN;
//! - [`over_link`] (`no_std`): the one mapping between the wire messages
//!   and octolink's, for the host's bridges and for boards;
//! - [`link_channel`]: any of those links as a transport of the executive's
//!   wire messages, under the same contract as [`ipc`];
//! - [`ardupilot`] (feature `mavlink`, default): ArduPilot SITL's JSON
//!   backend, binary servo packets in and one JSON line out over UDP.
//!
//! This crate knows nothing of the model or the control laws.
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(feature = "mavlink")]
pub mod ardupilot;
#[cfg(feature = "socketcan")]
pub mod can_link;
pub mod clock;
#[cfg(feature = "ipc")]
pub mod ipc;
pub mod link;
#[cfg(feature = "serial")]
pub mod link_channel;
#[cfg(feature = "serial")]
pub mod link_error;
#[cfg(feature = "mavlink")]
pub mod mavlink;
pub mod over_link;
#[cfg(feature = "serial")]
pub mod serial;
#[cfg(feature = "serial")]
pub mod spec;
#[cfg(feature = "std")]
pub mod transport;
pub mod wire;

#[cfg(feature = "serial")]
pub use link_error::LinkError;
