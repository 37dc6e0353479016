//! The executive's wire messages ([`crate::wire`]) carried as octolink
//! messages ([`crate::link`]): the one mapping between the two, used by
//! the link transport (`link_channel`), the host's bridges and the
//! board emulator alike. `no_std`, no allocation.
//!
//! Carried: the cycle, the time block, the state and the wrench (with the
//! unsaturated wrench and the sliding variable when `EXTENDED`), the
//! `TRUTH` and `FALLBACK` bits. Not carried: the other status bits and the
//! allocation counts, which stay on the host.

use crate::link::{Body, Message, Precision, StateBody, TimeBlock, WrenchBody};
use crate::wire::{status, StateMessage, VehicleState, WrenchMessage};

/// A state as an octolink `STATE` body, with its time block.
#[must_use]
pub fn state_body(v: &VehicleState, time: TimeBlock, true_state: bool) -> StateBody {
    StateBody {
        time,
        position: v.position_m,
        attitude: v.attitude_wxyz,
        velocity: v.velocity_mps,
        angular_velocity: v.angular_velocity_radps,
        true_state,
    }
}

/// The state an octolink `STATE` body carries.
#[must_use]
pub fn vehicle_state(s: &StateBody) -> VehicleState {
    VehicleState {
        position_m: s.position,
        attitude_wxyz: s.attitude,
        velocity_mps: s.velocity,
        angular_velocity_radps: s.angular_velocity,
    }
}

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
        Message {
            cycle: cycle32(self.cycle),
            precision,
            fallback: self.status & status::FALLBACK != 0,
            body: Body::State(state_body(
                &self.state,
                TimeBlock {
                    rx_ns: 0,
                    tx_ns: self.sent_ns,
                },
                self.status & status::TRUTH != 0,
            )),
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
            state: vehicle_state(s),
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
                extended: (self.status & status::EXTENDED != 0)
                    .then_some((self.unsaturated, self.surface)),
            }),
        }
    }

    fn from_message(m: &Message) -> Option<Self> {
        let Body::Wrench(w) = &m.body else {
            return None;
        };
        let (unsaturated, surface) = w.extended.unwrap_or((w.wrench, [0.0; 6]));
        let mut bits = status::OK;
        if m.fallback {
            bits |= status::FALLBACK;
        }
        if w.extended.is_some() {
            bits |= status::EXTENDED;
        }
        Some(Self {
            cycle: u64::from(m.cycle),
            status: bits,
            state_received_ns: w.time.rx_ns,
            sent_ns: w.time.tx_ns,
            wrench: w.wrench,
            unsaturated,
            surface,
            ..Self::default()
        })
    }
}
