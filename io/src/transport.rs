//! The transport contract: how a role sends a message and waits for one.
//!
//! One contract for every backend (iceoryx2 shared memory now; serial, SLCAN
//! and SocketCAN next), so the executive never knows which it talks to:
//!
//! - `send` never blocks for long: a transport with no room drops the oldest
//!   message or fails with [`ErrorKind::Overflow`], it never waits;
//! - `receive_until` returns the oldest unread message, or waits until the
//!   deadline and returns `Ok(None)`; every wait is bounded by the deadline,
//!   so a silent peer can never hang the caller;
//! - messages carry their cycle number ([`crate::wire::CycleMessage`]); the
//!   transport delivers them in order and does not filter by cycle: stale and
//!   duplicate detection is the caller's, who knows which cycle is current;
//! - errors carry an [`ErrorKind`] every backend maps to, so callers act on
//!   the kind and print the backend's own details.

use std::time::Instant;

/// What went wrong, in terms a caller can act on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The transport could not be set up (name, permissions, resources).
    Setup,
    /// The peer is gone or the link is down.
    Disconnected,
    /// No room for the message.
    Overflow,
    /// A message arrived that cannot be decoded.
    Malformed,
    /// Anything else the backend reports.
    Other,
}

/// A transport error with a kind.
pub trait TransportError: std::error::Error + Send + Sync + 'static {
    /// The kind of failure.
    fn kind(&self) -> ErrorKind;
}

/// The sending half of a channel of `T`.
pub trait Sender<T> {
    /// The backend's error.
    type Error: TransportError;
    /// Sends one message and wakes the receiver.
    fn send(&mut self, message: &T) -> Result<(), Self::Error>;
}

/// The receiving half of a channel of `T`.
pub trait Receiver<T> {
    /// The backend's error.
    type Error: TransportError;
    /// The oldest unread message, waiting no later than `deadline`.
    fn receive_until(&mut self, deadline: Instant) -> Result<Option<T>, Self::Error>;
    /// The oldest unread message, without waiting.
    fn try_receive(&mut self) -> Result<Option<T>, Self::Error>;
}
