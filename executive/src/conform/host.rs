//! The host's moves that `octohil conform` makes on a board: say `HELLO`
//! and read the ack (through the one host session, `io::link::host`, that
//! the run's bridge drives too), send one cycle's request and collect its
//! answers, wait and see that nothing comes. Each move is bounded by a
//! deadline on the clock it is given; none decides whether the board
//! passed.

use std::time::Duration;

use io::link::host::{Greeting, HelloError, HostSession, Mismatch, Plan};
use io::link::message::{Hello, HelloAck, VERSION};
use io::link::{Body, Message, Precision, Role, StateBody, TimeBlock, WrenchBody};
use io::serial::{greet, LinkError, MessageLink};

use crate::rt::Clock;

/// How long the board has to answer a request.
pub const ANSWER_WITHIN: Duration = Duration::from_secs(1);

pub(super) use io::clock::nanos as ns;

/// The host side of the conformance run.
pub struct Host<'a, C: Clock> {
    /// The link to the board.
    pub link: &'a mut dyn MessageLink,
    /// The clock every deadline is on.
    pub clock: &'a C,
    /// The role asked of the board.
    pub role: Role,
    /// The precision of the run.
    pub precision: Precision,
    /// The rate announced [mHz].
    pub rate_mhz: u32,
    /// Cycles announced.
    pub planned_cycles: u32,
    next_session: u32,
}

impl<'a, C: Clock> Host<'a, C> {
    /// A host for a board playing `role`.
    pub fn new(
        link: &'a mut dyn MessageLink,
        clock: &'a C,
        role: Role,
        precision: Precision,
        rate_mhz: u32,
        planned_cycles: u32,
    ) -> Self {
        let next_session = (clock.now_ns() as u32) | 1;
        Self {
            link,
            clock,
            role,
            precision,
            rate_mhz,
            planned_cycles,
            next_session,
        }
    }

    fn deadline(&self, d: Duration) -> u64 {
        self.clock.now_ns().saturating_add(ns(d))
    }

    /// Sends `m`.
    pub fn send(&mut self, m: &Message) -> Result<(), LinkError> {
        self.link.send(m, self.deadline(ANSWER_WITHIN))?;
        Ok(())
    }

    /// A host session that asks `role` in `version`, gives up after
    /// `within` and probes the clock (each probe awaited `probe_wait`) if
    /// asked to. It overlooks an acceptance whose echoes disagree: the
    /// `handshake` check reports those once, and the other checks go on.
    fn session(
        &mut self,
        role: Role,
        version: u16,
        within: Duration,
        probe_wait: Option<Duration>,
    ) -> HostSession {
        let session = self.next_session;
        self.next_session = self.next_session.wrapping_add(2);
        let hello = Hello {
            version,
            role,
            precision: self.precision,
            rate_mhz: self.rate_mhz,
            planned_cycles: self.planned_cycles,
            session,
        };
        let plan = Plan {
            give_up_after_ns: ns(within),
            probe_wait_ns: probe_wait.map(ns),
            mismatch: Mismatch::Overlook,
        };
        HostSession::new(hello, plan, self.clock.now_ns())
    }

    /// Says `HELLO` (this version unless `version` says another, this role
    /// unless `role` does), again every 200 ms for `within`, and returns
    /// the ack of its session whatever it says, or why none came.
    pub fn hello(
        &mut self,
        role: Role,
        version: u16,
        within: Duration,
    ) -> Result<Result<HelloAck, HelloError>, LinkError> {
        let mut session = self.session(role, version, within, None);
        let outcome = greet(self.link, self.clock, &mut session, ns(ANSWER_WITHIN))?;
        Ok(match (session.ack(), outcome) {
            (Some(ack), _) | (None, Ok(Greeting { ack, .. })) => Ok(ack),
            (None, Err(e)) => Err(e),
        })
    }

    /// A fresh session in this role and precision; an error message if
    /// the board does not accept it.
    pub fn fresh_session(&mut self) -> Result<(), String> {
        self.start(None).map(|_| ())
    }

    /// A fresh session and its clock probes, each awaited
    /// [`ANSWER_WITHIN`].
    pub fn synced_session(&mut self) -> Result<Greeting, String> {
        self.start(Some(ANSWER_WITHIN))
    }

    fn start(&mut self, probe_wait: Option<Duration>) -> Result<Greeting, String> {
        let mut session = self.session(self.role, VERSION, Duration::from_secs(2), probe_wait);
        match greet(self.link, self.clock, &mut session, ns(ANSWER_WITHIN)) {
            Ok(Ok(greeting)) => Ok(greeting),
            Ok(Err(HelloError::Refused(r))) => Err(format!(
                "the board refused a fresh session: {:?}",
                r.status()
            )),
            Ok(Err(e)) => Err(no_ack("no HELLO_ACK to a fresh session", &e)),
            Err(e) => Err(format!("link: {e}")),
        }
    }

    /// The request of `cycle` in this role: the measured state to a
    /// controller board, the applied wrench to a plant board.
    #[must_use]
    pub fn request(&self, cycle: u32, fallback: bool) -> Message {
        let time = TimeBlock {
            rx_ns: 0,
            tx_ns: self.clock.now_ns(),
        };
        let body = match self.role {
            Role::Controller => Body::State(StateBody {
                time,
                position: [0.1, -0.2, 1.0],
                attitude: [1.0, 0.0, 0.0, 0.0],
                velocity: [0.0; 3],
                angular_velocity: [0.0; 3],
                true_state: false,
            }),
            Role::Plant => Body::Wrench(WrenchBody {
                time,
                wrench: [0.0, 0.0, 12.5, 0.0, 0.0, 0.0],
                extended: None,
            }),
        };
        Message {
            cycle,
            precision: self.precision,
            fallback,
            body,
        }
    }

    /// Answers a board owes per request: a wrench, or two states.
    #[must_use]
    pub fn answers_per_request(&self) -> usize {
        match self.role {
            Role::Controller => 1,
            Role::Plant => 2,
        }
    }

    /// Every answer to `cycle` that comes within [`ANSWER_WITHIN`], up to
    /// the number a board owes; other cycles' answers and other kinds are
    /// left out (heartbeats) or counted in `strays`.
    pub fn collect(&mut self, cycle: u32, strays: &mut u32) -> Result<Vec<Message>, LinkError> {
        let want = self.answers_per_request();
        let give_up = self.deadline(ANSWER_WITHIN);
        let mut got = Vec::with_capacity(want);
        while got.len() < want {
            let Some(m) = self.link.receive_until(give_up)? else {
                break;
            };
            match m.body {
                Body::State(_) | Body::Wrench(_) if m.cycle == cycle => got.push(m),
                Body::State(_) | Body::Wrench(_) => *strays += 1,
                _ => {}
            }
        }
        Ok(got)
    }

    /// Sends the request of `cycle` and collects its answers.
    pub fn exchange(&mut self, cycle: u32, fallback: bool) -> Result<Vec<Message>, LinkError> {
        let request = self.request(cycle, fallback);
        self.send(&request)?;
        self.collect(cycle, &mut 0)
    }

    /// Every message that comes within `within`.
    pub fn listen(&mut self, within: Duration) -> Result<Vec<(u64, Message)>, LinkError> {
        let give_up = self.deadline(within);
        let mut got = Vec::new();
        while let Some(m) = self.link.receive_until(give_up)? {
            got.push((self.clock.now_ns(), m));
        }
        Ok(got)
    }

    /// Answers to `cycle` that come within `within`.
    pub fn collect_within(
        &mut self,
        cycle: u32,
        within: Duration,
    ) -> Result<Vec<Message>, LinkError> {
        let got = self.listen(within)?;
        Ok(got
            .into_iter()
            .map(|(_, m)| m)
            .filter(|m| m.cycle == cycle && matches!(m.body, Body::State(_) | Body::Wrench(_)))
            .collect())
    }
}

/// `what`, and what the host dropped meanwhile when `e` says it dropped
/// anything.
pub fn no_ack(what: &str, e: &HelloError) -> String {
    match e {
        HelloError::Unanswered { dropped, .. } if !dropped.is_empty() => {
            format!("{what} the host could take; it dropped {dropped}")
        }
        _ => what.to_string(),
    }
}
