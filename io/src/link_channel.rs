//! The io transport contract ([`crate::transport`]) over a flight-board
//! link: the executive's wire messages carried as octolink messages (by
//! [`crate::over_link`]'s mapping), so a serial, SLCAN or CAN link is a
//! [`Sender`] and a [`Receiver`] like the iceoryx2 channels, and passes the
//! same conformance tests. The host's bridges carry every cycle through
//! it; the handshake and the clock probes go through [`LinkChannel::link`].
//! It counts what it hears, for the bridge's silence watch, and reports a
//! peer's `BYE` as the end of the session ([`LinkError::SessionEnded`]).

use std::time::Duration;

use crate::link::{Body, Precision, TimeBlock};
use crate::over_link::OverLink;
use crate::serial::{LinkError, MessageLink};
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
    /// Messages of any kind received so far: the peer's signs of life.
    heard: u64,
    /// `STATE`s and `WRENCH`es refused for an `F32` flag that disagreed
    /// with the session's precision (io/PROTOCOL.md: counted `malformed`).
    wrong_precision: u64,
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
            heard: 0,
            wrong_precision: 0,
        }
    }

    /// `STATE`s and `WRENCH`es refused so far because their `F32` flag
    /// disagreed with the session's precision: never delivered, and part
    /// of the link's `malformed` count.
    #[must_use]
    pub fn wrong_precision(&self) -> u64 {
        self.wrong_precision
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
    ) -> Result<usize, LinkError> {
        self.link
            .send(&message.to_message(self.precision), deadline_ns)
    }

    /// How many messages of any kind have been received (a heartbeat and
    /// an answer for another cycle too): fed with the time to a
    /// [`crate::link::session::Liveness`], it says how long the peer has
    /// been silent.
    #[must_use]
    pub fn heard(&self) -> u64 {
        self.heard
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
    type Error = LinkError;

    fn send(&mut self, message: &T) -> Result<(), LinkError> {
        let m = message.to_message(self.precision);
        self.link.send(&m, crate::clock::after(self.send_within))?;
        Ok(())
    }
}

impl<T: OverLink> Receiver<T> for LinkChannel {
    type Error = LinkError;

    fn delivery(&self) -> Delivery {
        Delivery::Queue
    }

    fn receive_until(&mut self, deadline_ns: u64) -> Result<Option<T>, LinkError> {
        // Messages of other kinds (a handshake, a heartbeat) are not this
        // channel's: skipped, but heard. A `BYE` ends the session, and with
        // it everything this channel was waiting for.
        while let Some(m) = self.link.receive_until(deadline_ns)? {
            self.heard += 1;
            if let Body::Bye { reason } = m.body {
                return Err(LinkError::SessionEnded {
                    path: self.link.path().to_string(),
                    reason,
                });
            }
            let numbers = matches!(m.body, Body::State(_) | Body::Wrench(_));
            if numbers && m.precision != self.precision {
                // Read in its own precision it would be a different number
                // from the one the session agreed on: refused, not applied.
                self.wrong_precision += 1;
                continue;
            }
            if let Some(t) = T::from_message(&m) {
                self.last_time = m.body.time();
                return Ok(Some(t));
            }
        }
        Ok(None)
    }

    fn try_receive(&mut self) -> Result<Option<T>, LinkError> {
        <Self as Receiver<T>>::receive_until(self, crate::clock::monotonic_ns())
    }
}

#[cfg(test)]
mod tests {
    use std::collections::VecDeque;

    use super::*;
    use crate::link::serial::FrameCounts;
    use crate::link::Message;
    use crate::wire::WrenchMessage;

    /// A link that hands out a script, then nothing.
    struct Scripted(VecDeque<Message>);

    impl MessageLink for Scripted {
        fn send(&mut self, _: &Message, _: u64) -> Result<usize, LinkError> {
            Ok(0)
        }
        fn receive_until(&mut self, _: u64) -> Result<Option<Message>, LinkError> {
            Ok(self.0.pop_front())
        }
        fn path(&self) -> &str {
            "scripted"
        }
        fn counts(&self) -> FrameCounts {
            FrameCounts::default()
        }
        fn set_pace(&mut self, _: Option<u32>) {}
        fn damage_next(&mut self) {}
    }

    fn channel(script: Vec<Message>) -> LinkChannel {
        LinkChannel::new(
            Box::new(Scripted(script.into())),
            Precision::F64,
            Duration::from_millis(1),
        )
    }

    fn beat() -> Message {
        Message::outside_cycles(Body::Heartbeat {
            clock_ns: 7,
            status: 1,
        })
    }

    #[test]
    fn what_is_skipped_is_still_heard() {
        let mut c = channel(vec![beat(), beat()]);
        assert_eq!(c.heard(), 0);
        let got: Option<WrenchMessage> = c.receive_until(0).expect("no error");
        assert!(got.is_none());
        assert_eq!(c.heard(), 2);
    }

    #[test]
    fn a_wrench_in_the_other_precision_is_refused_and_counted() {
        let wrench = |precision| Message {
            cycle: 3,
            precision,
            fallback: false,
            body: Body::Wrench(crate::link::WrenchBody::default()),
        };
        let mut c = channel(vec![wrench(Precision::F32), wrench(Precision::F64)]);
        let got: Option<WrenchMessage> = c.receive_until(0).expect("no error");
        assert_eq!(got.map(|w| w.cycle), Some(3), "the f64 one only");
        assert_eq!((c.wrong_precision(), c.heard()), (1, 2));
    }

    #[test]
    fn a_bye_ends_the_wait_with_its_reason() {
        let mut c = channel(vec![
            beat(),
            Message::outside_cycles(Body::Bye { reason: 2 }),
            beat(),
        ]);
        let e = <LinkChannel as Receiver<WrenchMessage>>::receive_until(&mut c, 0)
            .expect_err("a BYE is the end of the session");
        assert!(
            matches!(e, LinkError::SessionEnded { reason: 2, .. }),
            "{e}"
        );
        assert!(e.to_string().contains("stopped hearing its peer"), "{e}");
        assert_eq!(c.heard(), 2, "the beat after the BYE is not read");
    }
}
