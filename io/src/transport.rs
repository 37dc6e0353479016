//! The transport contract: how a role sends a message and waits for one.
//!
//! One contract for every backend (iceoryx2 shared memory; serial, SLCAN
//! and SocketCAN links through the link channel, `link_channel`), true of each of
//! them, so the executive never needs to know which it talks to:
//!
//! - `send` never blocks for long: a backend with no room overwrites what
//!   the receiver has not taken, or fails with [`ErrorKind::Overflow`]; it
//!   never waits on the receiver;
//! - a receive never returns a message older than the last one it returned
//!   from the same sender, and never the same message twice;
//! - the newest message sent is always delivered: a receiver that keeps
//!   receiving gets it, whatever came before it;
//! - older unread messages are either kept, in order, or skipped in favour
//!   of newer ones: each backend says which ([`Receiver::delivery`]). The
//!   iceoryx2 channel keeps only the newest ([`Delivery::Newest`]); serial,
//!   SLCAN and CAN queue in order ([`Delivery::Queue`]);
//! - `receive_until` waits no later than its deadline, in nanoseconds of
//!   CLOCK_MONOTONIC ([`crate::clock`]), and returns `Ok(None)` then: a
//!   silent peer never hangs the caller;
//! - messages carry their cycle number ([`crate::wire::CycleMessage`]); the
//!   transport does not filter by cycle: stale and duplicate detection is
//!   the caller's, who knows which cycle is current;
//! - errors carry an [`ErrorKind`] every backend maps to, so callers act on
//!   the kind and print the backend's own details.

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

/// What a backend does with messages the receiver has not taken yet when
/// a newer one is sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Delivery {
    /// Keeps only the newest: an unread message is overwritten.
    Newest,
    /// Keeps them all, in the order sent (up to the backend's buffer).
    Queue,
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
    /// What this backend does with messages sent faster than they are
    /// taken.
    fn delivery(&self) -> Delivery;
    /// The next message under [`Self::delivery`], waiting no later than
    /// `deadline_ns` (CLOCK_MONOTONIC).
    fn receive_until(&mut self, deadline_ns: u64) -> Result<Option<T>, Self::Error>;
    /// The next message under [`Self::delivery`], without waiting.
    fn try_receive(&mut self) -> Result<Option<T>, Self::Error>;
}
