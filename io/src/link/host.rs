//! The host's side of an octolink session's start (`io/PROTOCOL.md`,
//! "Sessions", steps 1 and 2), as a pure, `no_std`, allocation-free state
//! machine: the `HELLO` and its repeats, the verdict on the `HELLO_ACK`,
//! and the `TIME_SYNC` probes that follow an accepted one. Both hosts drive
//! it: the run's bridge to a flight board, and `octohil conform`.
//!
//! Owns: when a `HELLO` goes out (at once, then every
//! [`HELLO_REPEAT_NS`]) and when the host gives up; which acks it takes
//! (its own session id, an `F32` flag clear or agreeing with the precision
//! asked) and the count of those it drops, by cause; what an ack it takes
//! means (a session, a refusal by the board with its reason, or an
//! acceptance whose echoes disagree with what was asked, which the host
//! refuses and ends with `BYE` 2); and the [`PROBES`] clock probes, one at
//! a time, each awaited for the plan's wait.
//!
//! Must not: read a clock (every time comes in as an argument), touch a
//! link (it says what to send and until when to wait; the caller sends and
//! receives), allocate, or decide what a caller makes of the probes beyond
//! keeping them (the bridge takes the best offset, `conform` judges them).
//! Cycles are not its business: [`super::session`] has their arithmetic.

use core::fmt;

use super::message::{Body, Hello, HelloAck, HelloStatus, Message, Precision, Role, VERSION};
use super::session::Exchange;

/// How often the host says `HELLO` again while no ack it takes has come
/// [ns].
pub const HELLO_REPEAT_NS: u64 = 200_000_000;
/// Clock probes after an accepted `HELLO`.
pub const PROBES: usize = 3;
/// How long the run's host waits for each probe's reply [ns].
pub const PROBE_WAIT_NS: u64 = 100_000_000;

/// What the host makes of an ack that accepts the run but echoes another
/// precision, role or version than the `HELLO` asked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mismatch {
    /// Refuse the session and tell the board with `BYE` 2: a run cannot go
    /// on with a board that believes something else.
    Refuse,
    /// Take the session anyway, for a caller that reports the echoes
    /// itself and goes on testing (`conform`).
    Overlook,
}

/// How a handshake is to go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    /// How long the host keeps saying `HELLO` before it gives up [ns].
    pub give_up_after_ns: u64,
    /// How long each clock probe waits for its reply [ns]; `None`: no time
    /// sync, the session is ready with the ack.
    pub probe_wait_ns: Option<u64>,
    /// What an accepting ack with disagreeing echoes means.
    pub mismatch: Mismatch,
}

/// What the host threw away while it waited for an ack it could take.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Dropped {
    /// Messages that were not a `HELLO_ACK`.
    pub other_kind: u32,
    /// `HELLO_ACK`s for another session id.
    pub other_session: u32,
    /// `HELLO_ACK`s with the `F32` flag set where `f64` was asked.
    pub precision_flag: u32,
}

impl Dropped {
    /// Nothing was dropped.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

/// The causes, most telling first, joined with `; ` (nothing when empty).
impl fmt::Display for Dropped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let causes: [(u32, &str); 3] = [
            (
                self.precision_flag,
                "HELLO_ACK with the F32 flag set where f64 was asked",
            ),
            (self.other_session, "HELLO_ACK for another session id"),
            (self.other_kind, "messages that were not HELLO_ACK"),
        ];
        let mut first = true;
        for (n, what) in causes {
            if n == 0 {
                continue;
            }
            if !first {
                f.write_str("; ")?;
            }
            write!(f, "{n} {what}")?;
            first = false;
        }
        Ok(())
    }
}

/// Why there is no session, though an ack the host takes came: the
/// board's refusal, by its status, or the host's of a board that accepted
/// something other than what was asked. Its text is what the board did,
/// read after "the board" (or "the board on PATH").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refusal {
    /// Accepted, but the ack echoes another precision.
    AcceptedOtherPrecision {
        /// Asked.
        asked: Precision,
        /// Echoed.
        echoed: Precision,
    },
    /// Accepted, but as the other role.
    AcceptedOtherRole {
        /// Asked.
        asked: Role,
        /// The board's.
        theirs: Role,
    },
    /// Accepted, but in another protocol version.
    AcceptedOtherVersion {
        /// Asked.
        asked: u16,
        /// The board's.
        theirs: u16,
    },
    /// Status 1: not the board's protocol version.
    Version {
        /// Asked.
        asked: u16,
        /// The one the board says it speaks.
        theirs: u16,
    },
    /// Status 2: not the board's role.
    Role {
        /// Asked.
        asked: Role,
        /// The one the board says it plays.
        theirs: Role,
    },
    /// Status 3: not a precision the board takes.
    Precision {
        /// Asked.
        asked: Precision,
    },
    /// Status 4: not the board's rate.
    Rate {
        /// Asked [mHz].
        asked_mhz: u32,
    },
    /// A status this version does not name.
    Unnamed {
        /// The status byte.
        status: u8,
    },
}

impl Refusal {
    /// The ack's status: `Accepted` for the host's refusals.
    #[must_use]
    pub fn status(&self) -> HelloStatus {
        match *self {
            Self::AcceptedOtherPrecision { .. }
            | Self::AcceptedOtherRole { .. }
            | Self::AcceptedOtherVersion { .. } => HelloStatus::Accepted,
            Self::Version { .. } => HelloStatus::Version,
            Self::Role { .. } => HelloStatus::Role,
            Self::Precision { .. } => HelloStatus::Precision,
            Self::Rate { .. } => HelloStatus::Rate,
            Self::Unnamed { status } => HelloStatus::Other(status),
        }
    }

    /// The board accepted and the host refuses: the board believes a
    /// session is on, so the host ends it with `BYE` 2.
    #[must_use]
    pub fn by_host(&self) -> bool {
        matches!(
            self,
            Self::AcceptedOtherPrecision { .. }
                | Self::AcceptedOtherRole { .. }
                | Self::AcceptedOtherVersion { .. }
        )
    }
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const HOST_REFUSES: &str = "the host refuses the session";
        match *self {
            Self::AcceptedOtherPrecision { asked, echoed } => write!(
                f,
                "accepted the run but its HELLO_ACK echoes {} numbers where {} was asked: {HOST_REFUSES}",
                echoed.as_str(),
                asked.as_str()
            ),
            Self::AcceptedOtherRole { asked, theirs } => write!(
                f,
                "accepted the run as the {} where the {} was asked: {HOST_REFUSES}",
                theirs.as_str(),
                asked.as_str()
            ),
            Self::AcceptedOtherVersion { asked, theirs } => write!(
                f,
                "accepted the run in protocol version {theirs} where {asked} was asked: {HOST_REFUSES}"
            ),
            Self::Version { asked, theirs } if theirs != asked => write!(
                f,
                "refuses protocol version {asked}: it speaks version {theirs}"
            ),
            Self::Version { asked, .. } => write!(
                f,
                "refuses protocol version {asked} (status 1), though its HELLO_ACK says it speaks it"
            ),
            Self::Role { asked, theirs } if theirs != asked => write!(
                f,
                "refuses the {} role: it plays the {}",
                asked.as_str(),
                theirs.as_str()
            ),
            Self::Role { asked, .. } => write!(f, "refuses the {} role", asked.as_str()),
            Self::Precision { asked } => write!(f, "refuses {} numbers", asked.as_str()),
            Self::Rate { asked_mhz } => write!(
                f,
                "refuses the rate {} Hz (its configuration has another)",
                f64::from(asked_mhz) / 1000.0
            ),
            Self::Unnamed { status } => write!(
                f,
                "refused the run with status {status}, which protocol version {VERSION} does not name"
            ),
        }
    }
}

/// Why a handshake gave no session.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum HelloError {
    /// An ack came and says no, or says yes to something else.
    #[error("the board {0}")]
    Refused(Refusal),
    /// No ack the host takes came in time.
    #[error(fmt = unanswered)]
    Unanswered {
        /// How long the host waited [ns].
        within_ns: u64,
        /// What it threw away meanwhile.
        dropped: Dropped,
    },
}

/// [`HelloError::Unanswered`]'s text: nothing came, or what was dropped.
fn unanswered(within_ns: &u64, dropped: &Dropped, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let s = *within_ns as f64 / 1e9;
    if dropped.is_empty() {
        write!(f, "no board answered within {s:.1} s")
    } else {
        write!(
            f,
            "no board accepted the run within {s:.1} s; the host dropped what it got: {dropped}"
        )
    }
}

/// The verdict on an ack to `asked` (io/PROTOCOL.md, "Handshake"): `Ok`
/// for a session the host can run. A refusal is read from its status, the
/// ack's version and role (the board's own) adding to it; an acceptance
/// is checked for the precision, role and version asked, in that order,
/// unless `mismatch` says to overlook them.
pub fn judge(asked: &Hello, ack: &HelloAck, mismatch: Mismatch) -> Result<(), Refusal> {
    let refusal = match ack.status {
        HelloStatus::Accepted if mismatch == Mismatch::Overlook => return Ok(()),
        HelloStatus::Accepted if ack.precision != asked.precision => {
            Refusal::AcceptedOtherPrecision {
                asked: asked.precision,
                echoed: ack.precision,
            }
        }
        HelloStatus::Accepted if ack.role != asked.role => Refusal::AcceptedOtherRole {
            asked: asked.role,
            theirs: ack.role,
        },
        HelloStatus::Accepted if ack.version != asked.version => Refusal::AcceptedOtherVersion {
            asked: asked.version,
            theirs: ack.version,
        },
        HelloStatus::Accepted => return Ok(()),
        HelloStatus::Version => Refusal::Version {
            asked: asked.version,
            theirs: ack.version,
        },
        HelloStatus::Role => Refusal::Role {
            asked: asked.role,
            theirs: ack.role,
        },
        HelloStatus::Precision => Refusal::Precision {
            asked: asked.precision,
        },
        HelloStatus::Rate => Refusal::Rate {
            asked_mhz: asked.rate_mhz,
        },
        HelloStatus::Other(status) => Refusal::Unnamed { status },
    };
    Err(refusal)
}

/// A `TIME_SYNC_REPLY` that echoed its probe's `t1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reply {
    /// The cycle it carries (the probe's number, if the board echoed it).
    pub cycle: u32,
    /// When the board received the probe [ns, board clock].
    pub t2: u64,
    /// When the board answered [ns, board clock].
    pub t3: u64,
    /// When the host received the reply [ns, host clock].
    pub t4: u64,
}

/// One clock probe and what came of it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Probe {
    /// When it was sent [ns, host clock]; its `t1`.
    pub t1: u64,
    /// Its reply, if one came within the wait.
    pub reply: Option<Reply>,
    /// Replies that came while it was awaited and did not echo its `t1`.
    pub unechoed: u32,
}

impl Probe {
    /// Its round trip and offset; `None` without a reply, or with times
    /// that cannot be one exchange.
    #[must_use]
    pub fn exchange(&self) -> Option<Exchange> {
        let r = self.reply?;
        Exchange::measure(self.t1, r.t2, r.t3, r.t4)
    }
}

/// A session the host can run: the ack, and the clock probes (left at
/// their default, unanswered, when the plan had no time sync).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Greeting {
    /// The ack taken.
    pub ack: HelloAck,
    /// The probes, in order; their number is their `cycle`.
    pub probes: [Probe; PROBES],
}

impl Greeting {
    /// The exchange of the probe with the shortest round trip (the least
    /// queueing, so the most symmetric), the first of equals; `None` when
    /// no probe gave one.
    #[must_use]
    pub fn offset(&self) -> Option<Exchange> {
        let mut best: Option<Exchange> = None;
        for e in self.probes.iter().filter_map(Probe::exchange) {
            if best.is_none_or(|b| e.round_trip_ns < b.round_trip_ns) {
                best = Some(e);
            }
        }
        best
    }
}

/// What the caller does next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Next {
    /// Send this now, then poll again.
    Send(Message),
    /// Wait for a message until this time [ns, host clock]: hand what
    /// comes to [`HostSession::receive`], and poll again either way.
    Wait {
        /// The end of the wait.
        until_ns: u64,
    },
    /// The session is on.
    Ready(Greeting),
    /// No session. `bye`, on the first poll that says so, is a `BYE` 2 to
    /// send first, best effort: the board accepted and believes a session
    /// is on.
    Failed {
        /// Why.
        error: HelloError,
        /// The `BYE` owed to the board, if any.
        bye: Option<Message>,
    },
}

/// Where the handshake is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Saying `HELLO`: the next one is due at this time (0: at once).
    Greeting { next_hello_ns: u64 },
    /// Probing the clock: probe `index`, awaited until `until_ns` once
    /// sent.
    Syncing { index: usize, until_ns: Option<u64> },
    /// Done.
    Ready,
    /// Failed; `bye_owed` until the first poll that says so.
    Failed { error: HelloError, bye_owed: bool },
}

/// The host's side of one handshake and its time sync.
#[derive(Clone, Copy, Debug)]
pub struct HostSession {
    asked: Hello,
    plan: Plan,
    give_up_ns: u64,
    phase: Phase,
    dropped: Dropped,
    ack: Option<HelloAck>,
    probes: [Probe; PROBES],
}

impl HostSession {
    /// A handshake that asks `hello`, begun at `now_ns`: the first poll
    /// sends it.
    #[must_use]
    pub fn new(hello: Hello, plan: Plan, now_ns: u64) -> Self {
        Self {
            asked: hello,
            plan,
            give_up_ns: now_ns.saturating_add(plan.give_up_after_ns),
            phase: Phase::Greeting { next_hello_ns: 0 },
            dropped: Dropped {
                other_kind: 0,
                other_session: 0,
                precision_flag: 0,
            },
            ack: None,
            probes: [Probe {
                t1: 0,
                reply: None,
                unechoed: 0,
            }; PROBES],
        }
    }

    /// The `HELLO` it says.
    #[must_use]
    pub fn hello(&self) -> &Hello {
        &self.asked
    }

    /// The ack it took, whatever it said; `None` while none has come.
    #[must_use]
    pub fn ack(&self) -> Option<HelloAck> {
        self.ack
    }

    /// What it has dropped so far.
    #[must_use]
    pub fn dropped(&self) -> Dropped {
        self.dropped
    }

    /// What to do at `now_ns`.
    pub fn poll(&mut self, now_ns: u64) -> Next {
        match self.phase {
            Phase::Greeting { next_hello_ns } => self.greet(now_ns, next_hello_ns),
            Phase::Syncing { index, until_ns } => self.sync(now_ns, index, until_ns),
            Phase::Ready => self.ready(),
            Phase::Failed { error, bye_owed } => {
                self.phase = Phase::Failed {
                    error,
                    bye_owed: false,
                };
                let bye = bye_owed.then(|| Message::outside_cycles(Body::Bye { reason: 2 }));
                Next::Failed { error, bye }
            }
        }
    }

    fn greet(&mut self, now_ns: u64, next_hello_ns: u64) -> Next {
        if now_ns >= self.give_up_ns {
            self.phase = Phase::Failed {
                error: HelloError::Unanswered {
                    within_ns: self.plan.give_up_after_ns,
                    dropped: self.dropped,
                },
                bye_owed: false,
            };
            return self.poll(now_ns);
        }
        if now_ns >= next_hello_ns {
            self.phase = Phase::Greeting {
                next_hello_ns: now_ns.saturating_add(HELLO_REPEAT_NS),
            };
            return Next::Send(Message::outside_cycles(Body::Hello(self.asked)));
        }
        Next::Wait {
            until_ns: next_hello_ns.min(self.give_up_ns),
        }
    }

    fn sync(&mut self, now_ns: u64, index: usize, until_ns: Option<u64>) -> Next {
        let (Some(wait), Some(probe)) = (self.plan.probe_wait_ns, self.probes.get_mut(index))
        else {
            self.phase = Phase::Ready;
            return self.ready();
        };
        match until_ns {
            None => {
                probe.t1 = now_ns;
                self.phase = Phase::Syncing {
                    index,
                    until_ns: Some(now_ns.saturating_add(wait)),
                };
                Next::Send(Message {
                    // The probe's number; it fits, PROBES being small.
                    cycle: u32::try_from(index).unwrap_or(u32::MAX),
                    ..Message::outside_cycles(Body::TimeSync { t1: now_ns })
                })
            }
            Some(until) if now_ns >= until => {
                // Unanswered: on to the next probe.
                self.phase = Phase::Syncing {
                    index: index + 1,
                    until_ns: None,
                };
                self.poll(now_ns)
            }
            Some(until) => Next::Wait { until_ns: until },
        }
    }

    fn ready(&self) -> Next {
        match self.ack {
            Some(ack) => Next::Ready(Greeting {
                ack,
                probes: self.probes,
            }),
            // Not reached: the sync begins only once an ack is taken.
            None => Next::Failed {
                error: HelloError::Unanswered {
                    within_ns: self.plan.give_up_after_ns,
                    dropped: self.dropped,
                },
                bye: None,
            },
        }
    }

    /// Takes a message that came at `rx_ns` [host clock].
    pub fn receive(&mut self, m: &Message, rx_ns: u64) {
        match self.phase {
            Phase::Greeting { .. } => self.take_ack(m),
            Phase::Syncing {
                index,
                until_ns: Some(_),
            } => self.take_reply(m, index, rx_ns),
            // Late acks to repeated HELLOs, heartbeats: nothing to do.
            _ => {}
        }
    }

    /// During the greeting: an ack to take, or something to drop.
    fn take_ack(&mut self, m: &Message) {
        let Body::HelloAck(ack) = m.body else {
            self.dropped.other_kind += 1;
            return;
        };
        if ack.session != self.asked.session {
            self.dropped.other_session += 1;
            return;
        }
        if m.precision != Precision::F64 && m.precision != self.asked.precision {
            self.dropped.precision_flag += 1;
            return;
        }
        self.ack = Some(ack);
        self.phase = match judge(&self.asked, &ack, self.plan.mismatch) {
            Ok(()) => Phase::Syncing {
                index: 0,
                until_ns: None,
            },
            Err(r) => Phase::Failed {
                error: HelloError::Refused(r),
                bye_owed: r.by_host(),
            },
        };
    }

    /// While probe `index` is awaited: its reply, or one that is not.
    fn take_reply(&mut self, m: &Message, index: usize, rx_ns: u64) {
        let Body::TimeSyncReply { t1, t2, t3 } = m.body else {
            return;
        };
        let Some(probe) = self.probes.get_mut(index) else {
            return;
        };
        if t1 != probe.t1 {
            probe.unechoed += 1;
            return;
        }
        probe.reply = Some(Reply {
            cycle: m.cycle,
            t2,
            t3,
            t4: rx_ns,
        });
        self.phase = Phase::Syncing {
            index: index + 1,
            until_ns: None,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn asked(precision: Precision) -> Hello {
        Hello {
            version: VERSION,
            role: Role::Controller,
            precision,
            rate_mhz: 250_000,
            planned_cycles: 10,
            session: 7,
        }
    }

    fn plan(probe_wait_ns: Option<u64>, mismatch: Mismatch) -> Plan {
        Plan {
            give_up_after_ns: 1_000 * MS,
            probe_wait_ns,
            mismatch,
        }
    }

    /// What the host sent, with when: the first 32.
    #[derive(Default)]
    struct Sent {
        at: [u64; 32],
        what: [Option<Message>; 32],
        n: usize,
    }

    impl Sent {
        fn push(&mut self, at: u64, m: Message) {
            if let (Some(t), Some(w)) = (self.at.get_mut(self.n), self.what.get_mut(self.n)) {
                (*t, *w) = (at, Some(m));
            }
            self.n += 1;
        }
        fn kinds(&self, pick: fn(&Message) -> bool) -> impl Iterator<Item = (u64, Message)> + '_ {
            self.at
                .iter()
                .zip(&self.what)
                .take(self.n)
                .filter_map(move |(&t, m)| m.filter(pick).map(|m| (t, m)))
        }
    }

    /// A board's answer: the message and when it reaches the host.
    type Answer = Option<(u64, Message)>;

    /// Runs `s` from `start` on a fake line and clock: `board` hears each
    /// message the host sends (with the time) and may answer it; time jumps
    /// to the next arrival or to the end of the host's wait, whichever is
    /// first. Returns how it ended and what was sent.
    fn drive(
        s: &mut HostSession,
        start: u64,
        mut board: impl FnMut(u64, &Message) -> Answer,
    ) -> (Next, Sent) {
        let mut now = start;
        let mut sent = Sent::default();
        let mut line: [Answer; 8] = [None; 8];
        for _ in 0..1_000 {
            match s.poll(now) {
                Next::Send(m) => {
                    sent.push(now, m);
                    if let (Some(a), Some(slot)) =
                        (board(now, &m), line.iter_mut().find(|x| x.is_none()))
                    {
                        *slot = Some(a);
                    }
                }
                Next::Wait { until_ns } => {
                    assert!(until_ns > now, "a wait that has already ended");
                    let first = line
                        .iter_mut()
                        .filter(|x| x.is_some_and(|(at, _)| at <= until_ns))
                        .min_by_key(|x| x.map_or(u64::MAX, |(at, _)| at));
                    match first.and_then(Option::take) {
                        Some((at, m)) => {
                            now = now.max(at);
                            s.receive(&m, now);
                        }
                        None => now = until_ns,
                    }
                }
                end => return (end, sent),
            }
        }
        panic!("the handshake never ended")
    }

    /// A board that acks each `HELLO` 5 ms later with `ack` made of it.
    fn acking(ack: impl Fn(&Hello) -> HelloAck) -> impl FnMut(u64, &Message) -> Answer {
        move |t, m| match m.body {
            Body::Hello(h) => Some((t + 5 * MS, Message::outside_cycles(Body::HelloAck(ack(&h))))),
            _ => None,
        }
    }

    fn accepted(h: &Hello) -> HelloAck {
        HelloAck::answering(h, h.role, HelloStatus::Accepted)
    }

    fn is_hello(m: &Message) -> bool {
        matches!(m.body, Body::Hello(_))
    }

    fn failure(next: Next) -> (HelloError, Option<Message>) {
        match next {
            Next::Failed { error, bye } => (error, bye),
            other => panic!("not a failure: {other:?}"),
        }
    }

    fn greeting(next: Next) -> Greeting {
        match next {
            Next::Ready(g) => g,
            other => panic!("not ready: {other:?}"),
        }
    }

    #[test]
    fn hello_goes_out_at_once_and_every_200_ms_until_the_host_gives_up() {
        let start = 5_000;
        let mut s = HostSession::new(asked(Precision::F64), plan(None, Mismatch::Refuse), start);
        let (end, sent) = drive(&mut s, start, |_, _| None);
        let times: [u64; 5] = core::array::from_fn(|i| start + i as u64 * HELLO_REPEAT_NS);
        assert_eq!(sent.n, 5);
        assert!(sent.kinds(is_hello).map(|(t, _)| t).eq(times));
        let (error, bye) = failure(end);
        assert_eq!(
            error,
            HelloError::Unanswered {
                within_ns: 1_000 * MS,
                dropped: Dropped::default()
            }
        );
        assert_eq!(bye, None);
        let mut text = [0u8; 64];
        assert_eq!(said(&error, &mut text), "no board answered within 1.0 s");
        // It stays failed, and says nothing more.
        assert_eq!(
            s.poll(start + 2_000 * MS),
            Next::Failed { error, bye: None }
        );
    }

    #[test]
    fn an_ack_to_a_repeated_hello_after_a_lost_one_makes_the_session() {
        let mut hellos = 0;
        let mut s = HostSession::new(asked(Precision::F64), plan(None, Mismatch::Refuse), 0);
        let mut board = acking(accepted);
        let (end, sent) = drive(&mut s, 0, |t, m| {
            hellos += 1;
            (hellos > 1).then(|| board(t, m)).flatten()
        });
        assert_eq!(greeting(end).ack.status, HelloStatus::Accepted);
        assert!(sent
            .kinds(is_hello)
            .map(|(t, _)| t)
            .eq([0, HELLO_REPEAT_NS]));
    }

    #[test]
    fn each_refusal_by_the_board_gives_its_reason_and_no_bye() {
        let (c, p) = (Role::Controller, Role::Plant);
        let cases: [(HelloStatus, u16, Role, Refusal, &str); 7] = [
            (HelloStatus::Version, 2, c, Refusal::Version { asked: 1, theirs: 2 }, "the board refuses protocol version 1: it speaks version 2"),
            (HelloStatus::Version, 1, c, Refusal::Version { asked: 1, theirs: 1 }, "the board refuses protocol version 1 (status 1), though its HELLO_ACK says it speaks it"),
            (HelloStatus::Role, 1, p, Refusal::Role { asked: c, theirs: p }, "the board refuses the controller role: it plays the plant"),
            (HelloStatus::Role, 1, c, Refusal::Role { asked: c, theirs: c }, "the board refuses the controller role"),
            (HelloStatus::Precision, 1, c, Refusal::Precision { asked: Precision::F64 }, "the board refuses f64 numbers"),
            (HelloStatus::Rate, 1, c, Refusal::Rate { asked_mhz: 250_000 }, "the board refuses the rate 250 Hz (its configuration has another)"),
            (HelloStatus::Other(9), 1, c, Refusal::Unnamed { status: 9 }, "the board refused the run with status 9, which protocol version 1 does not name"),
        ];
        for (status, version, role, refusal, text) in cases {
            let mut s = HostSession::new(
                asked(Precision::F64),
                plan(Some(PROBE_WAIT_NS), Mismatch::Refuse),
                0,
            );
            let (end, sent) = drive(
                &mut s,
                0,
                acking(|h| HelloAck {
                    version,
                    role,
                    ..HelloAck::answering(h, role, status)
                }),
            );
            let (error, bye) = failure(end);
            assert_eq!(error, HelloError::Refused(refusal), "{status:?}");
            assert_eq!(bye, None, "{status:?}: the board has no session to end");
            assert!(!refusal.by_host());
            assert_eq!(refusal.status(), status);
            let mut buf = [0u8; 128];
            assert_eq!(said(&error, &mut buf), text);
            assert_eq!(sent.n, 1, "{status:?}: one HELLO, no probe");
            assert_eq!(s.ack().map(|a| a.status), Some(status));
        }
    }

    /// What a faulty board changes in its accepting ack.
    type Spoil = fn(&mut HelloAck);

    #[test]
    fn an_acceptance_of_something_else_than_asked_is_refused_with_bye_2() {
        let cases: [(Spoil, Refusal, &str); 3] = [
            (
                |a| a.precision = Precision::F32,
                Refusal::AcceptedOtherPrecision { asked: Precision::F64, echoed: Precision::F32 },
                "echoes f32 numbers where f64 was asked: the host refuses the session",
            ),
            (
                |a| a.role = Role::Plant,
                Refusal::AcceptedOtherRole { asked: Role::Controller, theirs: Role::Plant },
                "accepted the run as the plant where the controller was asked: the host refuses the session",
            ),
            (
                |a| a.version = 2,
                Refusal::AcceptedOtherVersion { asked: 1, theirs: 2 },
                "accepted the run in protocol version 2 where 1 was asked: the host refuses the session",
            ),
        ];
        for (spoil, refusal, text) in cases {
            let board = || {
                acking(move |h| {
                    let mut a = accepted(h);
                    spoil(&mut a);
                    a
                })
            };
            let mut s = HostSession::new(
                asked(Precision::F64),
                plan(Some(PROBE_WAIT_NS), Mismatch::Refuse),
                0,
            );
            let (end, _) = drive(&mut s, 0, board());
            let (error, bye) = failure(end);
            assert_eq!(error, HelloError::Refused(refusal));
            assert!(refusal.by_host());
            assert_eq!(bye, Some(Message::outside_cycles(Body::Bye { reason: 2 })));
            let mut buf = [0u8; 128];
            assert!(
                said(&error, &mut buf).ends_with(text),
                "{}",
                said(&error, &mut buf)
            );
            // The BYE is owed once.
            assert_eq!(failure(s.poll(10_000 * MS)).1, None);
            // A caller that reports the echoes itself takes the session.
            let mut s = HostSession::new(asked(Precision::F64), plan(None, Mismatch::Overlook), 0);
            let (end, _) = drive(&mut s, 0, board());
            assert_eq!(greeting(end).ack.status, HelloStatus::Accepted);
        }
    }

    #[test]
    fn what_the_host_cannot_take_is_dropped_counted_and_said() {
        let mut hellos = 0;
        let mut s = HostSession::new(asked(Precision::F64), plan(None, Mismatch::Refuse), 0);
        let (end, _) = drive(&mut s, 0, |t, m| {
            let Body::Hello(h) = m.body else { return None };
            hellos += 1;
            let ack = accepted(&h);
            let answer = match hellos {
                1 => Message::outside_cycles(Body::Heartbeat {
                    clock_ns: 1,
                    status: 0,
                }),
                2 => Message::outside_cycles(Body::HelloAck(HelloAck { session: 8, ..ack })),
                3 => Message {
                    precision: Precision::F32,
                    ..Message::outside_cycles(Body::HelloAck(ack))
                },
                _ => return None,
            };
            Some((t + MS, answer))
        });
        let (error, _) = failure(end);
        let dropped = Dropped {
            other_kind: 1,
            other_session: 1,
            precision_flag: 1,
        };
        assert_eq!(
            error,
            HelloError::Unanswered {
                within_ns: 1_000 * MS,
                dropped
            }
        );
        assert_eq!(s.dropped(), dropped);
        let mut buf = [0u8; 256];
        assert_eq!(
            said(&error, &mut buf),
            "no board accepted the run within 1.0 s; the host dropped what it got: 1 HELLO_ACK with the F32 flag set where f64 was asked; 1 HELLO_ACK for another session id; 1 messages that were not HELLO_ACK"
        );
        // The F32 flag is taken when f32 was asked.
        let mut s = HostSession::new(asked(Precision::F32), plan(None, Mismatch::Refuse), 0);
        let (end, _) = drive(&mut s, 0, |t, m| {
            let Body::Hello(h) = m.body else { return None };
            let ack = Body::HelloAck(accepted(&h));
            Some((
                t + MS,
                Message {
                    precision: Precision::F32,
                    ..Message::outside_cycles(ack)
                },
            ))
        });
        assert_eq!(greeting(end).ack.precision, Precision::F32);
    }

    /// A board whose clock is `ahead` of the host's, that acks at once and
    /// answers probe `i` with a reply `one_way[i]` each way (none for 0),
    /// 100 us after it came; `spoil` may change the reply's `t1`.
    fn clock_board(
        ahead: u64,
        one_way: [u64; PROBES],
        spoil: impl Fn(u32, u64) -> u64,
    ) -> impl FnMut(u64, &Message) -> Answer {
        let mut ack = acking(accepted);
        move |t, m| match m.body {
            Body::TimeSync { t1 } => {
                let way = *one_way.get(usize::try_from(m.cycle).ok()?)?;
                if way == 0 {
                    return None;
                }
                let t2 = t + way + ahead;
                let t3 = t2 + MS / 10;
                let reply = Body::TimeSyncReply {
                    t1: spoil(m.cycle, t1),
                    t2,
                    t3,
                };
                Some((
                    t3 - ahead + way,
                    Message {
                        cycle: m.cycle,
                        ..Message::outside_cycles(reply)
                    },
                ))
            }
            _ => ack(t, m),
        }
    }

    fn probes_sent(sent: &Sent) -> impl Iterator<Item = (u64, u32, u64)> + '_ {
        sent.kinds(|m| matches!(m.body, Body::TimeSync { .. }))
            .map(|(t, m)| match m.body {
                Body::TimeSync { t1 } => (t, m.cycle, t1),
                _ => (t, u32::MAX, 0),
            })
    }

    #[test]
    fn the_probes_go_one_at_a_time_and_the_shortest_round_trip_gives_the_offset() {
        let mut s = HostSession::new(
            asked(Precision::F64),
            plan(Some(PROBE_WAIT_NS), Mismatch::Refuse),
            0,
        );
        let (end, sent) = drive(
            &mut s,
            0,
            clock_board(7 * MS, [3 * MS, MS, 2 * MS], |_, t1| t1),
        );
        let g = greeting(end);
        // Sent when the ack came, then each when the last reply came.
        let ack_at = 5 * MS;
        let expect = [
            (ack_at, 0, ack_at),
            (ack_at + 6_100_000, 1, ack_at + 6_100_000),
            (ack_at + 8_200_000, 2, ack_at + 8_200_000),
        ];
        assert!(probes_sent(&sent).eq(expect), "{:?}", g.probes);
        assert!(g
            .probes
            .iter()
            .all(|p| p.reply.is_some() && p.unechoed == 0));
        let best = g.offset().expect("an offset");
        assert_eq!(best.round_trip_ns, 2 * MS, "probe 1's, the shortest");
        assert_eq!(best.offset_ns, 7_000_000);
        assert_eq!(g.probes.map(|p| p.reply.map_or(99, |r| r.cycle)), [0, 1, 2]);
    }

    #[test]
    fn a_probe_without_its_reply_is_waited_for_then_the_host_goes_on() {
        let wait = 100 * MS;
        let mut s = HostSession::new(asked(Precision::F64), plan(Some(wait), Mismatch::Refuse), 0);
        // Probe 0's reply echoes another t1; probe 2 gets none.
        let spoil = |cycle, t1| if cycle == 0 { t1 + 1 } else { t1 };
        let (end, sent) = drive(&mut s, 0, clock_board(0, [MS, MS, 0], spoil));
        let g = greeting(end);
        let [p0, p1, p2] = g.probes;
        assert_eq!((p0.reply, p0.unechoed), (None, 1));
        assert!(p1.reply.is_some());
        assert_eq!((p2.reply, p2.unechoed), (None, 0));
        let times: [u64; 3] =
            core::array::from_fn(|i| probes_sent(&sent).nth(i).map_or(0, |p| p.0));
        let ack_at = 5 * MS;
        assert_eq!(times, [ack_at, ack_at + wait, ack_at + wait + 2_100_000]);
        assert_eq!(g.offset().map(|e| e.offset_ns), Some(0));
        assert_eq!(g.probes[2].t1, times[2], "t1 is the time it was sent");
    }

    #[test]
    fn a_board_that_never_replies_leaves_the_session_ready_without_an_offset() {
        let mut s = HostSession::new(
            asked(Precision::F64),
            plan(Some(PROBE_WAIT_NS), Mismatch::Refuse),
            0,
        );
        let (end, sent) = drive(&mut s, 0, clock_board(0, [0; PROBES], |_, t1| t1));
        let g = greeting(end);
        assert_eq!(g.offset(), None);
        assert_eq!(probes_sent(&sent).count(), PROBES);
    }

    #[test]
    fn without_a_time_sync_the_ack_alone_makes_the_session() {
        let mut s = HostSession::new(asked(Precision::F64), plan(None, Mismatch::Refuse), 0);
        let (end, sent) = drive(&mut s, 0, clock_board(0, [MS; PROBES], |_, t1| t1));
        let g = greeting(end);
        assert_eq!(sent.n, 1, "the HELLO only");
        assert_eq!(g.offset(), None);
        assert_eq!(g.ack.session, 7);
    }

    /// `e`'s text, written into `buf`.
    fn said<'a>(e: &impl fmt::Display, buf: &'a mut [u8]) -> &'a str {
        struct Buf<'b>(&'b mut [u8], usize);
        impl fmt::Write for Buf<'_> {
            fn write_str(&mut self, s: &str) -> fmt::Result {
                let end = self.1 + s.len();
                self.0
                    .get_mut(self.1..end)
                    .ok_or(fmt::Error)?
                    .copy_from_slice(s.as_bytes());
                self.1 = end;
                Ok(())
            }
        }
        let mut w = Buf(buf, 0);
        fmt::write(&mut w, format_args!("{e}")).expect("room for the text");
        let n = w.1;
        core::str::from_utf8(&buf[..n]).expect("utf-8")
    }
}
