//! The io transport contract ([`crate::transport`]) over a flight-board
//! link: the executive's wire messages carried as octolink messages, so a
//! serial, SLCAN or CAN link is a [`Sender`] and a [`Receiver`] like the
//! iceoryx2 channels, and passes the same conformance tests.
//!
//! Owns the mapping between the two message sets. Carried: cycle, times,
//! the state and the wrench (with the unsaturated wrench and the sliding
//! variable as `EXTENDED`), the `TRUTH` and `FALLBACK` bits. Not carried:
//! the other status bits and the allocation counts, which stay on the host.

use std::time::Duration;

use crate::link::{Body, Message, Precision, StateBody, TimeBlock, WrenchBody};
use crate::serial::{MessageLink, SerialError};
use crate::transport::{Delivery, Receiver, Sender};
use crate::wire::{status, StateMessage, VehicleState, WrenchMessage};

/// A wire message that travels as an octolink message.
pub trait OverLink: Copy {
    /// As an octolink message with `precision` numbers.
    fn to_message(&self, precision: Precision) -> Message;
    /// Back from an octolink message of the right kind.
    fn from_message(m: &Message) -> Option<Self>;
}

fn cycle32(cycle: u64) -> u32 {
    u32::try_from(cycle).unwrap_or(u32::MAX)
}

impl OverLink for StateMessage {
    fn to_message(&self, precision: Precision) -> Message {
        let s = &self.state;
        Message {
            cycle: cycle32(self.cycle),
            precision,
            fallback: self.status & status::FALLBACK != 0,
            body: Body::State(StateBody {
                time: TimeBlock {
                    rx_ns: 0,
                    tx_ns: self.sent_ns,
                },
                position: s.position_m,
                attitude: s.attitude_wxyz,
                velocity: s.velocity_mps,
                angular_velocity: s.angular_velocity_radps,
                true_state: self.status & status::TRUTH != 0,
            }),
        }
    }

    fn from_message(m: &Message) -> Option<Self> {
        let Body::State(s) = &m.body else {
            return None;
        };
        let mut bits = status::OK;
        if s.true_state {
            bits |= status::TRUTH;
        }
        if m.fallback {
            bits |= status::FALLBACK;
        }
        Some(Self {
            cycle: u64::from(m.cycle),
            status: bits,
            allocations: 0,
            sent_ns: s.time.tx_ns,
            state: VehicleState {
                position_m: s.position,
                attitude_wxyz: s.attitude,
                velocity_mps: s.velocity,
                angular_velocity_radps: s.angular_velocity,
            },
            ..Self::default()
        })
    }
}

impl OverLink for WrenchMessage {
    fn to_message(&self, precision: Precision) -> Message {
        Message {
            cycle: cycle32(self.cycle),
            precision,
            fallback: self.status & status::FALLBACK != 0,
            body: Body::Wrench(WrenchBody {
                time: TimeBlock {
                    rx_ns: self.state_received_ns,
                    tx_ns: self.sent_ns,
                },
                wrench: self.wrench,
                extended: Some((self.unsaturated, self.surface)),
            }),
        }
    }

    fn from_message(m: &Message) -> Option<Self> {
        let Body::Wrench(w) = &m.body else {
            return None;
        };
        let (unsaturated, surface) = w.extended.unwrap_or((w.wrench, [0.0; 6]));
        Some(Self {
            cycle: u64::from(m.cycle),
            status: if m.fallback {
                status::FALLBACK
            } else {
                status::OK
            },
            state_received_ns: w.time.rx_ns,
            sent_ns: w.time.tx_ns,
            wrench: w.wrench,
            unsaturated,
            surface,
            ..Self::default()
        })
    }
}

/// A link used through the transport contract.
pub struct LinkChannel {
    link: Box<dyn MessageLink>,
    precision: Precision,
    /// The longest a send may take before it fails (the contract's "never
    /// blocks for long").
    send_within: Duration,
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
        }
    }

    /// The link underneath.
    pub fn link(&mut self) -> &mut dyn MessageLink {
        self.link.as_mut()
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
                return Ok(Some(t));
            }
        }
        Ok(None)
    }

    fn try_receive(&mut self) -> Result<Option<T>, SerialError> {
        <Self as Receiver<T>>::receive_until(self, crate::clock::monotonic_ns())
    }
}
