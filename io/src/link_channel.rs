//! The io transport contract ([`crate::transport`]) over a flight-board
//! link: the executive's wire messages carried as octolink messages (by
//! [`crate::over_link`]'s mapping), so a serial, SLCAN or CAN link is a
//! [`Sender`] and a [`Receiver`] like the iceoryx2 channels, and passes the
//! same conformance tests. The host's bridges carry every cycle through
//! it; the handshake and the clock probes go through [`LinkChannel::link`].

use std::time::Duration;

use crate::link::{Precision, TimeBlock};
use crate::over_link::OverLink;
use crate::serial::{MessageLink, SerialError};
use crate::transport::{Delivery, Receiver, Sender};

/// A link used through the transport contract.
pub struct LinkChannel {
    link: Box<dyn MessageLink>,
    precision: Precision,
    /// The longest a send may take before it fails (the contract's "never
    /// blocks for long").
    send_within: Duration,
    /// The time block of the last message received.
    last_time: Option<TimeBlock>,
}

impl LinkChannel {
    /// `link` carrying `precision` numbers; sends give up after
    /// `send_within`.
    #[must_use]
    pub fn new(link: Box<dyn MessageLink>, precision: Precision, send_within: Duration) -> Self {
        Self {
            link,
            precision,
            send_within,
            last_time: None,
        }
    }

    /// The link underneath, for the messages that are not a cycle's (the
    /// handshake, the clock probes, the end of a session).
    pub fn link(&mut self) -> &mut dyn MessageLink {
        self.link.as_mut()
    }

    /// The link underneath, to read its path and counts.
    #[must_use]
    pub fn link_ref(&self) -> &dyn MessageLink {
        self.link.as_ref()
    }

    /// Sends `message`, giving up at `deadline_ns` (CLOCK_MONOTONIC)
    /// rather than after the channel's own send time.
    pub fn send_by<T: OverLink>(
        &mut self,
        message: &T,
        deadline_ns: u64,
    ) -> Result<usize, SerialError> {
        self.link
            .send(&message.to_message(self.precision), deadline_ns)
    }

    /// The peer's time block on the last message received: its clock when it
    /// received this side's message of that cycle, and when it sent its own
    /// (the `t2`, `t3` of a round-trip measurement).
    #[must_use]
    pub fn last_time(&self) -> Option<TimeBlock> {
        self.last_time
    }
}

impl<T: OverLink> Sender<T> for LinkChannel {
    type Error = SerialError;

    fn send(&mut self, message: &T) -> Result<(), SerialError> {
        let m = message.to_message(self.precision);
        self.link.send(&m, crate::clock::after(self.send_within))?;
        Ok(())
    }
}

impl<T: OverLink> Receiver<T> for LinkChannel {
    type Error = SerialError;

    fn delivery(&self) -> Delivery {
        Delivery::Queue
    }

    fn receive_until(&mut self, deadline_ns: u64) -> Result<Option<T>, SerialError> {
        // Messages of other kinds (a handshake, a heartbeat) are not this
        // channel's: skipped.
        while let Some(m) = self.link.receive_until(deadline_ns)? {
            if let Some(t) = T::from_message(&m) {
                self.last_time = m.body.time();
                return Ok(Some(t));
            }
        }
        Ok(None)
    }

    fn try_receive(&mut self) -> Result<Option<T>, SerialError> {
        <Self as Receiver<T>>::receive_until(self, crate::clock::monotonic_ns())
    }
}
