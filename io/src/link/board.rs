//! The board's side of octolink (`io/PROTOCOL.md`, "Sessions" and
//! "Cycles"), as a pure, `no_std`, allocation-free session a firmware
//! drives: it feeds in each message it receives with the time it came,
//! calls [`BoardSession::idle`] when a wait ends with nothing, and sends
//! whatever the session hands to its `send` callback. That callback may
//! fail with the link's own error type: the session stops sending there
//! and hands the error back to the firmware's loop as [`SendFailed`], with
//! what the message did to the session. The firmware's own part is a
//! [`Board`] (its start for a run) and the trait of the one role it plays,
//! [`ControllerBoard`] (the control law) or [`PlantBoard`] (the vehicle),
//! handed to each call as a [`BoardSide`], from which the session takes the
//! role.
//!
//! Owns: accepting or refusing a `HELLO` (with the reason), answering
//! `TIME_SYNC` at once, one answer per cycle (the same answer again when a
//! cycle is asked twice, so a plant never integrates twice), the liveness
//! rules (a `HEARTBEAT` after [`HEARTBEAT_PERIOD_NS`] of having sent
//! nothing, `BYE` reason 2 after [`SESSION_TIMEOUT_NS`] of hearing
//! nothing), and the count of what it refused, by cause. It reads no
//! clock itself (times come in as arguments, and the [`Clock`] it is
//! handed, the same trait the host's loops use, gives a send time),
//! touches no port and never allocates.
//!
//! [`SerialBoard`] adds serial framing (bytes in, frames out) and
//! [`CanBoard`] the CAN mapping (frames in, frames out), classic or FD.

use super::can::{split_message, CanId, CanKind, Reassembler, BOARD_NODE, HOST_NODE};
use super::message::{Body, Hello, HelloAck, HelloStatus, Message, Precision, Role, VERSION};
use super::message::{StateBody, TimeBlock, WrenchBody};
use super::serial::{encode_frame, FrameCounts, FrameDecoder, MAX_ENCODED_FRAME};
use crate::clock::Clock;

/// A board in a session sends a `HEARTBEAT` after this long without
/// sending anything [ns].
pub const HEARTBEAT_PERIOD_NS: u64 = 100_000_000;
/// A board that hears nothing from the host for this long ends the session
/// with `BYE` reason 2 [ns].
pub const SESSION_TIMEOUT_NS: u64 = 2_000_000_000;

/// What a state answer carries: the state without its time block.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateAnswer {
    /// Position, inertial [m].
    pub position: [f64; 3],
    /// Attitude `q_{B/I}` `[w, x, y, z]`.
    pub attitude: [f64; 4],
    /// Body velocity [m/s].
    pub velocity: [f64; 3],
    /// Body angular velocity [rad/s].
    pub angular_velocity: [f64; 3],
}

impl StateAnswer {
    /// This state as a `STATE` body with its time block.
    fn with(&self, time: TimeBlock, true_state: bool) -> StateBody {
        StateBody {
            time,
            position: self.position,
            attitude: self.attitude,
            velocity: self.velocity,
            angular_velocity: self.angular_velocity,
            true_state,
        }
    }
}

/// What a wrench answer carries: the wrench, and the unsaturated wrench
/// and sliding variable when the board sends them (`EXTENDED`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WrenchAnswer {
    /// `[f [N], τ [N·m]]`, body frame.
    pub wrench: [f64; 6],
    /// The unsaturated wrench and the sliding variable.
    pub extended: Option<([f64; 6], [f64; 6])>,
}

/// What every board does, whichever its role: take a run or refuse it.
pub trait Board {
    /// A host asks for a run: accept it (`Ok`) after resetting for a new
    /// run, or say why not (the rate, say). Version and role are the
    /// session's to check.
    fn start(&mut self, hello: &Hello) -> Result<(), HelloStatus>;
}

/// A controller board: its control law, cycle by cycle.
pub trait ControllerBoard: Board {
    /// The measured state of `cycle` (with `fallback`: the last cycle's
    /// wrench was the host's, not this board's) in, the wrench of `cycle`
    /// out.
    fn control(&mut self, cycle: u32, state: &StateBody, fallback: bool) -> WrenchAnswer;
}

/// A plant board: its vehicle, cycle by cycle.
pub trait PlantBoard: Board {
    /// The wrench applied over the cycle before `cycle` in (with
    /// `fallback`: it was the host's fallback), the true and the measured
    /// state at `t_cycle` out.
    fn advance(
        &mut self,
        cycle: u32,
        wrench: &WrenchBody,
        fallback: bool,
    ) -> (StateAnswer, StateAnswer);
}

/// The firmware's part in a session, by the role it plays: the session
/// takes the role from it (the role its `HELLO_ACK` says, and the requests
/// it answers), so a board implements only its own role's trait.
pub enum BoardSide<'a> {
    /// A controller board, answering each `STATE` with a `WRENCH`.
    Controller(&'a mut dyn ControllerBoard),
    /// A plant board, answering each `WRENCH` with two `STATE`s.
    Plant(&'a mut dyn PlantBoard),
}

impl BoardSide<'_> {
    /// The role this side plays.
    #[must_use]
    pub fn role(&self) -> Role {
        match self {
            Self::Controller(_) => Role::Controller,
            Self::Plant(_) => Role::Plant,
        }
    }

    fn start(&mut self, hello: &Hello) -> Result<(), HelloStatus> {
        match self {
            Self::Controller(b) => b.start(hello),
            Self::Plant(b) => b.start(hello),
        }
    }
}

/// What the session refused, by cause.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Refused {
    /// A `HELLO` refused (version, role, precision or rate).
    pub hello: u64,
    /// A cycle's request outside a session.
    pub outside_session: u64,
    /// A request in the other precision than the session's.
    pub precision: u64,
    /// A request for the other role (a `STATE` to a plant board, a `WRENCH`
    /// to a controller board), or a message a board never receives.
    pub kind: u64,
    /// A request for a cycle before the last one answered.
    pub stale: u64,
}

/// Something the firmware may want to log or act on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Happened {
    /// Nothing worth saying.
    Nothing,
    /// A run began.
    Started(Hello),
    /// A `HELLO` was refused.
    Refused(HelloStatus),
    /// The host ended the session (`BYE`, its reason).
    Ended(u8),
    /// The host went silent; the session is over (`BYE` 2 was sent).
    HostLost,
}

/// A send the link refused: its error, and what the message (or the wait)
/// did to the session all the same. The session stands as though the frame
/// had been lost on the wire, which the protocol recovers from (the host
/// asks again, or its timeouts end the run), so a firmware may count the
/// error and serve on, or stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the board's message could not be sent: {error}")]
pub struct SendFailed<E> {
    /// Why the link did not take it.
    pub error: E,
    /// What happened to the session, as when the send succeeds.
    pub happened: Happened,
}

/// A session's state while a run is on.
#[derive(Clone, Copy, Debug)]
struct Active {
    precision: Precision,
    last_heard_ns: u64,
    /// The last cycle answered and what was sent for it.
    answered: Option<(u32, [Option<Message>; 2])>,
}

/// The board's side of octolink, across runs.
#[derive(Clone, Copy, Debug, Default)]
pub struct BoardSession {
    active: Option<Active>,
    last_sent_ns: u64,
    refused: Refused,
    runs: u64,
}

impl BoardSession {
    /// A board waiting for a `HELLO`.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            active: None,
            last_sent_ns: 0,
            refused: Refused {
                hello: 0,
                outside_session: 0,
                precision: 0,
                kind: 0,
                stale: 0,
            },
            runs: 0,
        }
    }

    /// True while a run is on.
    #[must_use]
    pub fn in_session(&self) -> bool {
        self.active.is_some()
    }

    /// Runs accepted so far.
    #[must_use]
    pub fn runs(&self) -> u64 {
        self.runs
    }

    /// What was refused so far.
    #[must_use]
    pub fn refused(&self) -> Refused {
        self.refused
    }

    /// Hands `m` to the link; the time of the last send moves only when the
    /// link took it.
    fn emit<E>(
        &mut self,
        m: &Message,
        clock: &impl Clock,
        send: &mut impl FnMut(&Message) -> Result<(), E>,
    ) -> Result<(), E> {
        send(m)?;
        self.last_sent_ns = clock.now_ns();
        Ok(())
    }

    /// Takes one message that arrived at `rx_ns` and answers it through
    /// `send`. A send the link refuses stops the answer there and comes
    /// back as [`SendFailed`], with what the message did to the session.
    pub fn receive<E>(
        &mut self,
        m: &Message,
        rx_ns: u64,
        side: BoardSide<'_>,
        clock: &impl Clock,
        send: &mut impl FnMut(&Message) -> Result<(), E>,
    ) -> Result<Happened, SendFailed<E>> {
        // Any message is a sign of life, a HEARTBEAT too.
        if let Some(a) = self.active.as_mut() {
            a.last_heard_ns = rx_ns;
        }
        match m.body {
            Body::Hello(h) => self.hello(&h, rx_ns, side, clock, send),
            Body::TimeSync { t1 } => {
                let reply = Message {
                    cycle: m.cycle,
                    ..Message::outside_cycles(Body::TimeSyncReply {
                        t1,
                        t2: rx_ns,
                        t3: clock.now_ns(),
                    })
                };
                sent(self.emit(&reply, clock, send), Happened::Nothing)
            }
            Body::State(_) | Body::Wrench(_) => {
                sent(self.cycle(m, rx_ns, side, clock, send), Happened::Nothing)
            }
            Body::Bye { reason } => Ok(match self.active.take() {
                Some(_) => Happened::Ended(reason),
                None => Happened::Nothing,
            }),
            Body::Heartbeat { .. } => Ok(Happened::Nothing),
            Body::HelloAck(_) | Body::TimeSyncReply { .. } => {
                self.refused.kind += 1;
                Ok(Happened::Nothing)
            }
        }
    }

    /// A `HELLO`: the session starts (or is refused) first, then the ack
    /// goes out, so an ack the link refuses leaves the board as an ack lost
    /// on the wire would: the host asks again.
    fn hello<E>(
        &mut self,
        h: &Hello,
        rx_ns: u64,
        mut side: BoardSide<'_>,
        clock: &impl Clock,
        send: &mut impl FnMut(&Message) -> Result<(), E>,
    ) -> Result<Happened, SendFailed<E>> {
        let status = if h.version != VERSION {
            HelloStatus::Version
        } else if h.role != side.role() {
            HelloStatus::Role
        } else {
            match side.start(h) {
                Ok(()) => HelloStatus::Accepted,
                Err(why) => why,
            }
        };
        let happened = if status == HelloStatus::Accepted {
            self.runs += 1;
            self.active = Some(Active {
                precision: h.precision,
                last_heard_ns: rx_ns,
                answered: None,
            });
            Happened::Started(*h)
        } else {
            self.refused.hello += 1;
            Happened::Refused(status)
        };
        let ack = HelloAck::answering(h, side.role(), status);
        let acked = self.emit(&Message::outside_cycles(Body::HelloAck(ack)), clock, send);
        sent(acked, happened)
    }

    /// A cycle's request: the cached answer again, or a new one. The answer
    /// is kept before it is sent, so one the link refuses goes out unchanged
    /// when the host asks again.
    fn cycle<E>(
        &mut self,
        m: &Message,
        rx_ns: u64,
        side: BoardSide<'_>,
        clock: &impl Clock,
        send: &mut impl FnMut(&Message) -> Result<(), E>,
    ) -> Result<(), E> {
        let Some(active) = self.active else {
            self.refused.outside_session += 1;
            return Ok(());
        };
        if m.precision != active.precision {
            self.refused.precision += 1;
            return Ok(());
        }
        match active.answered {
            // Asked again (a lost frame): the same answer again.
            Some((cycle, answers)) if cycle == m.cycle => {
                return self.emit_all(&answers, clock, send)
            }
            Some((cycle, _)) if m.cycle < cycle => {
                self.refused.stale += 1;
                return Ok(());
            }
            _ => {}
        }
        let time = || TimeBlock {
            rx_ns,
            tx_ns: clock.now_ns(),
        };
        let answers = match (side, &m.body) {
            (BoardSide::Controller(board), Body::State(s)) => {
                let w = board.control(m.cycle, s, m.fallback);
                let body = Body::Wrench(WrenchBody {
                    time: time(),
                    wrench: w.wrench,
                    extended: w.extended,
                });
                [Some(answer(m, active.precision, body)), None]
            }
            (BoardSide::Plant(board), Body::Wrench(w)) => {
                let (truth, measured) = board.advance(m.cycle, w, m.fallback);
                let state = |s: &StateAnswer, true_state| {
                    let body = Body::State(s.with(time(), true_state));
                    Some(answer(m, active.precision, body))
                };
                [state(&truth, true), state(&measured, false)]
            }
            _ => {
                self.refused.kind += 1;
                return Ok(());
            }
        };
        if let Some(a) = self.active.as_mut() {
            a.answered = Some((m.cycle, answers));
        }
        self.emit_all(&answers, clock, send)
    }

    /// Sends a cycle's answers in order, stopping at the first the link
    /// refuses.
    fn emit_all<E>(
        &mut self,
        answers: &[Option<Message>; 2],
        clock: &impl Clock,
        send: &mut impl FnMut(&Message) -> Result<(), E>,
    ) -> Result<(), E> {
        for a in answers.iter().flatten() {
            self.emit(a, clock, send)?;
        }
        Ok(())
    }

    /// A wait that ended with nothing, at `now_ns`: in a session, a
    /// `HEARTBEAT` when the board has sent nothing for a period, or `BYE` 2
    /// and the end of the session when the host has been silent too long
    /// (over even when the link refuses the `BYE`).
    pub fn idle<E>(
        &mut self,
        now_ns: u64,
        clock: &impl Clock,
        send: &mut impl FnMut(&Message) -> Result<(), E>,
    ) -> Result<Happened, SendFailed<E>> {
        let Some(active) = self.active else {
            return Ok(Happened::Nothing);
        };
        if now_ns.saturating_sub(active.last_heard_ns) > SESSION_TIMEOUT_NS {
            self.active = None;
            let bye = Message::outside_cycles(Body::Bye { reason: 2 });
            return sent(self.emit(&bye, clock, send), Happened::HostLost);
        }
        if now_ns.saturating_sub(self.last_sent_ns) >= HEARTBEAT_PERIOD_NS {
            let beat = Body::Heartbeat {
                clock_ns: now_ns,
                status: 1,
            };
            let beaten = self.emit(&Message::outside_cycles(beat), clock, send);
            return sent(beaten, Happened::Nothing);
        }
        Ok(Happened::Nothing)
    }
}

/// `happened`, or, when a send on the way failed, the failure with it.
fn sent<E>(result: Result<(), E>, happened: Happened) -> Result<Happened, SendFailed<E>> {
    result
        .map(|()| happened)
        .map_err(|error| SendFailed { error, happened })
}

/// An answer to `request` in the session's precision.
fn answer(request: &Message, precision: Precision, body: Body) -> Message {
    Message {
        cycle: request.cycle,
        precision,
        fallback: false,
        body,
    }
}

/// A [`BoardSession`] over a serial line: bytes in, frames out.
pub struct SerialBoard {
    /// The session.
    pub session: BoardSession,
    decoder: FrameDecoder,
}

impl Default for SerialBoard {
    fn default() -> Self {
        Self::new()
    }
}

impl SerialBoard {
    /// A board on a serial line, waiting for a `HELLO`.
    #[must_use]
    pub fn new() -> Self {
        Self {
            session: BoardSession::new(),
            decoder: FrameDecoder::new(),
        }
    }

    /// Takes one received byte (at `rx_ns`); a frame that completes is
    /// answered through `write`, one whole frame per call. An error of
    /// `write` comes back as in [`BoardSession::receive`].
    pub fn feed<E>(
        &mut self,
        byte: u8,
        rx_ns: u64,
        side: BoardSide<'_>,
        clock: &impl Clock,
        write: &mut impl FnMut(&[u8]) -> Result<(), E>,
    ) -> Result<Happened, SendFailed<E>> {
        match self.decoder.push(byte) {
            Some(Ok(m)) => self
                .session
                .receive(&m, rx_ns, side, clock, &mut |a| frame(a, write)),
            _ => Ok(Happened::Nothing),
        }
    }

    /// [`BoardSession::idle`], with its frames through `write`.
    pub fn idle<E>(
        &mut self,
        now_ns: u64,
        clock: &impl Clock,
        write: &mut impl FnMut(&[u8]) -> Result<(), E>,
    ) -> Result<Happened, SendFailed<E>> {
        self.session.idle(now_ns, clock, &mut |a| frame(a, write))
    }

    /// The frames thrown away, by cause.
    #[must_use]
    pub fn frame_counts(&self) -> FrameCounts {
        self.decoder.counts()
    }
}

/// `m` as one serial frame through `write`.
fn frame<E>(m: &Message, write: &mut impl FnMut(&[u8]) -> Result<(), E>) -> Result<(), E> {
    let mut out = [0u8; MAX_ENCODED_FRAME];
    match encode_frame(m, &mut out) {
        Ok(n) => write(&out[..n]),
        // The buffer holds the longest frame, so a message the session
        // built always fits; one that did not would be dropped, as a frame
        // lost on the wire is.
        Err(_) => Ok(()),
    }
}

/// A [`BoardSession`] on a CAN bus (classic or FD): frames in, frames out.
/// The board is node 16 and answers node 1, the host.
pub struct CanBoard {
    /// The session.
    pub session: BoardSession,
    kind: CanKind,
    /// One reassembler per message kind, as transfers may interleave.
    transfers: [Reassembler; 9],
    /// Frames that continued no transfer or broke one.
    pub dropped_frames: u64,
}

impl CanBoard {
    /// A board on a bus of `kind` frames, waiting for a `HELLO`.
    #[must_use]
    pub fn new(kind: CanKind) -> Self {
        Self {
            session: BoardSession::new(),
            kind,
            transfers: core::array::from_fn(|_| Reassembler::new()),
            dropped_frames: 0,
        }
    }

    /// Takes one received frame (29-bit `id`, `data`, at `rx_ns`); frames
    /// for other nodes are ignored. A transfer that completes is answered
    /// through `send`, a frame per call. An error of `send` comes back as
    /// in [`BoardSession::receive`].
    pub fn feed<E>(
        &mut self,
        id: u32,
        data: &[u8],
        rx_ns: u64,
        side: BoardSide<'_>,
        clock: &impl Clock,
        send: &mut impl FnMut(u32, &[u8]) -> Result<(), E>,
    ) -> Result<Happened, SendFailed<E>> {
        let cid = CanId::unpack(id);
        if cid.destination != BOARD_NODE {
            return Ok(Happened::Nothing);
        }
        let Some(r) = self.transfers.get_mut(usize::from(cid.kind)) else {
            self.dropped_frames += 1;
            return Ok(Happened::Nothing);
        };
        match r.push(data) {
            Some(Ok(m)) => {
                let kind = self.kind;
                self.session
                    .receive(&m, rx_ns, side, clock, &mut |a| frames(a, kind, send))
            }
            Some(Err(_)) => {
                self.dropped_frames += 1;
                Ok(Happened::Nothing)
            }
            None => Ok(Happened::Nothing),
        }
    }

    /// [`BoardSession::idle`], with its frames through `send`.
    pub fn idle<E>(
        &mut self,
        now_ns: u64,
        clock: &impl Clock,
        send: &mut impl FnMut(u32, &[u8]) -> Result<(), E>,
    ) -> Result<Happened, SendFailed<E>> {
        let kind = self.kind;
        self.session
            .idle(now_ns, clock, &mut |a| frames(a, kind, send))
    }
}

/// `m` as one CAN transfer through `send`. Once the bus refuses a frame
/// the rest of the transfer is of no use to the host, so no more of it is
/// offered and the refusal is the answer.
fn frames<E>(
    m: &Message,
    kind: CanKind,
    send: &mut impl FnMut(u32, &[u8]) -> Result<(), E>,
) -> Result<(), E> {
    let mut result = Ok(());
    // As for a serial frame: a message the session built always splits, so
    // the codec's own error cannot come.
    let _ = split_message(m, kind, BOARD_NODE, HOST_NODE, |id, data| {
        if result.is_ok() {
            result = send(id, data);
        }
    });
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::cell::Cell;
    use core::convert::Infallible;

    /// A controller that answers fz = cycle, and a plant whose position
    /// moves one metre a cycle.
    struct Toy {
        starts: u32,
        steps: u32,
        controls: u32,
        refuse_rate: bool,
    }

    impl Board for Toy {
        fn start(&mut self, _: &Hello) -> Result<(), HelloStatus> {
            self.starts += 1;
            if self.refuse_rate {
                Err(HelloStatus::Rate)
            } else {
                Ok(())
            }
        }
    }

    impl ControllerBoard for Toy {
        fn control(&mut self, cycle: u32, _: &StateBody, _: bool) -> WrenchAnswer {
            self.controls += 1;
            WrenchAnswer {
                wrench: [0.0, 0.0, f64::from(cycle), 0.0, 0.0, 0.0],
                extended: None,
            }
        }
    }

    impl PlantBoard for Toy {
        fn advance(&mut self, _: u32, _: &WrenchBody, _: bool) -> (StateAnswer, StateAnswer) {
            self.steps += 1;
            let s = StateAnswer {
                position: [f64::from(self.steps), 0.0, 0.0],
                attitude: [1.0, 0.0, 0.0, 0.0],
                ..StateAnswer::default()
            };
            (s, s)
        }
    }

    /// The toy in `role`.
    fn playing(role: Role, toy: &mut Toy) -> BoardSide<'_> {
        match role {
            Role::Controller => BoardSide::Controller(toy),
            Role::Plant => BoardSide::Plant(toy),
        }
    }

    fn hello(role: Role, precision: Precision) -> Message {
        Message::outside_cycles(Body::Hello(Hello {
            version: VERSION,
            role,
            precision,
            rate_mhz: 1_000_000,
            planned_cycles: 10,
            session: 5,
        }))
    }

    fn state(cycle: u32, precision: Precision) -> Message {
        Message {
            cycle,
            precision,
            fallback: false,
            body: Body::State(StateBody::default()),
        }
    }

    fn toy() -> Toy {
        Toy {
            starts: 0,
            steps: 0,
            controls: 0,
            refuse_rate: false,
        }
    }

    /// A session with the toy in `role`, and the first answers of the
    /// last script fed to it.
    struct Rig {
        s: BoardSession,
        role: Role,
        side: Toy,
        sent: [Option<Message>; 16],
    }

    impl Rig {
        fn new(role: Role) -> Self {
            Self {
                s: BoardSession::new(),
                role,
                side: toy(),
                sent: [None; 16],
            }
        }

        /// Feeds `script` (message, arrival time) to the toy and returns
        /// how many answers were sent.
        fn feed(&mut self, script: &[(Message, u64)]) -> usize {
            let Self {
                s,
                role,
                side,
                sent,
            } = self;
            let now = Cell::new(0u64);
            let clock = || now.get();
            let mut n = 0;
            for (m, at) in script {
                now.set(*at);
                let step = s.receive(m, *at, playing(*role, side), &clock, &mut |a| {
                    if n < sent.len() {
                        sent[n] = Some(*a);
                    }
                    n += 1;
                    Ok::<(), Infallible>(())
                });
                assert!(step.is_ok());
            }
            n
        }
    }

    /// The `HELLO_ACK` in `m`; a test failure naming what came instead.
    fn ack_in(m: Option<Message>) -> HelloAck {
        match m {
            Some(Message {
                body: Body::HelloAck(a),
                ..
            }) => a,
            other => panic!("expected a HELLO_ACK, got {other:?}"),
        }
    }

    #[test]
    fn a_hello_is_accepted_or_refused_with_its_reason() {
        let mut rig = Rig::new(Role::Controller);
        rig.feed(&[(hello(Role::Plant, Precision::F64), 1)]);
        let a = ack_in(rig.sent[0]);
        assert_eq!(a.status, HelloStatus::Role);
        assert!(!rig.s.in_session());
        rig.side.refuse_rate = true;
        rig.feed(&[(hello(Role::Controller, Precision::F32), 2)]);
        let a = ack_in(rig.sent[0]);
        assert_eq!(
            (a.status, a.precision, a.session),
            (HelloStatus::Rate, Precision::F32, 5)
        );
        assert_eq!(rig.s.refused().hello, 2);
        rig.side.refuse_rate = false;
        rig.feed(&[(hello(Role::Controller, Precision::F32), 3)]);
        let a = ack_in(rig.sent[0]);
        assert_eq!(a.status, HelloStatus::Accepted);
        assert!(rig.s.in_session());
        assert_eq!(rig.s.runs(), 1);
    }

    #[test]
    fn each_cycle_is_answered_once_asked_again_the_same_and_strays_are_counted() {
        let mut rig = Rig::new(Role::Controller);
        let p = Precision::F64;
        let n = rig.feed(&[
            (state(0, p), 1),
            (hello(Role::Controller, p), 2),
            (state(0, p), 3),
            (state(1, p), 4),
            (state(1, p), 5),
            (state(0, p), 6),
            (state(2, Precision::F32), 7),
        ]);
        // The ack, then cycles 0, 1 and 1 again.
        assert_eq!(n, 4);
        let sent = rig.sent;
        let cycles: [u32; 3] = core::array::from_fn(|i| sent[i + 1].map_or(99, |m| m.cycle));
        assert_eq!(cycles, [0, 1, 1]);
        assert_eq!(sent[2], sent[3], "the same answer, time block and all");
        assert_eq!(rig.side.controls, 2, "cycle 1's law ran once");
        let r = rig.s.refused();
        assert_eq!((r.outside_session, r.stale, r.precision), (1, 1, 1));
    }

    #[test]
    fn a_plant_asked_twice_for_a_cycle_integrates_once() {
        let mut rig = Rig::new(Role::Plant);
        let p = Precision::F64;
        let w = |cycle| Message {
            cycle,
            precision: p,
            fallback: false,
            body: Body::Wrench(WrenchBody::default()),
        };
        let n = rig.feed(&[(hello(Role::Plant, p), 1), (w(0), 2), (w(1), 3), (w(1), 4)]);
        assert_eq!(n, 1 + 2 + 2 + 2);
        assert_eq!(rig.side.steps, 2, "cycle 1 integrated once");
        assert_eq!(rig.sent[3], rig.sent[5]);
        assert_eq!(rig.sent[4], rig.sent[6]);
    }

    #[test]
    fn idle_beats_every_period_then_says_bye_when_the_host_is_lost() {
        let mut rig = Rig::new(Role::Controller);
        rig.feed(&[(hello(Role::Controller, Precision::F64), 0)]);
        let s = &mut rig.s;
        let now = Cell::new(0u64);
        let clock = || now.get();
        let (mut beats, mut byes, mut lost_at) = (0, 0, 0);
        for i in 1..=25u64 {
            now.set(i * HEARTBEAT_PERIOD_NS);
            let h = s.idle(now.get(), &clock, &mut |m| {
                match m.body {
                    Body::Heartbeat { .. } => beats += 1,
                    Body::Bye { reason: 2 } => byes += 1,
                    _ => {}
                }
                Ok::<(), Infallible>(())
            });
            if h == Ok(Happened::HostLost) {
                lost_at = i;
            }
        }
        assert_eq!(lost_at, 21, "just past 2 s of silence");
        assert_eq!((beats, byes), (20, 1));
        assert!(!s.in_session());
    }

    #[test]
    fn a_serial_board_answers_a_frame_with_a_frame() {
        let mut board = SerialBoard::new();
        let mut side = toy();
        let mut bytes = [0u8; MAX_ENCODED_FRAME];
        let n = encode_frame(&hello(Role::Controller, Precision::F64), &mut bytes).expect("frame");
        let clock = || 7u64;
        let mut decoder = FrameDecoder::new();
        let mut got = None;
        for &b in &bytes[..n] {
            let step = board.feed(
                b,
                7,
                BoardSide::Controller(&mut side),
                &clock,
                &mut |frame| {
                    for &x in frame {
                        if let Some(Ok(m)) = decoder.push(x) {
                            got = Some(m);
                        }
                    }
                    Ok::<(), Infallible>(())
                },
            );
            assert!(step.is_ok());
        }
        let a = ack_in(got);
        assert_eq!(a.status, HelloStatus::Accepted);
    }

    #[test]
    fn a_can_board_answers_a_transfer_with_a_transfer_in_both_kinds() {
        for kind in [CanKind::Classic, CanKind::Fd] {
            let mut board = CanBoard::new(kind);
            let mut side = toy();
            let clock = || 7u64;
            let mut host_frames = [[0u8; 64]; 32];
            let mut lens = [0usize; 32];
            let mut ids = [0u32; 32];
            let mut n = 0;
            for m in [
                hello(Role::Controller, Precision::F64),
                state(0, Precision::F64),
            ] {
                split_message(&m, kind, HOST_NODE, BOARD_NODE, |id, data| {
                    ids[n] = id;
                    host_frames[n][..data.len()].copy_from_slice(data);
                    lens[n] = data.len();
                    n += 1;
                })
                .expect("split");
            }
            let mut back = Reassembler::new();
            let mut wrench_back = Reassembler::new();
            let mut got = [None; 2];
            for i in 0..n {
                let step = board.feed(
                    ids[i],
                    &host_frames[i][..lens[i]],
                    7,
                    BoardSide::Controller(&mut side),
                    &clock,
                    &mut |id, data| {
                        let cid = CanId::unpack(id);
                        assert_eq!((cid.source, cid.destination), (BOARD_NODE, HOST_NODE));
                        let r = if cid.kind == 2 {
                            &mut back
                        } else {
                            &mut wrench_back
                        };
                        if let Some(Ok(m)) = r.push(data) {
                            got[usize::from(cid.kind != 2)] = Some(m);
                        }
                        Ok::<(), Infallible>(())
                    },
                );
                assert!(step.is_ok());
            }
            let a = ack_in(got[0]);
            assert_eq!(a.status, HelloStatus::Accepted);
            let Some(Message {
                cycle: 0,
                body: Body::Wrench(w),
                ..
            }) = got[1]
            else {
                panic!("{kind:?}: {got:?}")
            };
            assert_eq!(w.wrench[2], 0.0, "the toy's fz is the cycle");
            assert_eq!(board.dropped_frames, 0);
        }
    }

    #[test]
    fn a_refused_send_comes_back_with_what_happened_and_the_answer_is_kept() {
        let (mut s, role) = (BoardSession::new(), Role::Controller);
        let mut side = toy();
        let clock = || 1u64;
        let mut refuse = |_: &Message| Err("uart busy");
        let p = Precision::F64;
        let h = s.receive(
            &hello(Role::Controller, p),
            1,
            playing(role, &mut side),
            &clock,
            &mut refuse,
        );
        assert!(
            matches!(
                h,
                Err(SendFailed {
                    error: "uart busy",
                    happened: Happened::Started(_)
                })
            ),
            "{h:?}"
        );
        assert!(s.in_session(), "the session stands, as after a lost ack");
        let h = s.receive(
            &state(0, p),
            2,
            playing(role, &mut side),
            &clock,
            &mut refuse,
        );
        assert_eq!(h.map_err(|f| f.happened), Err(Happened::Nothing));
        // Asked again, the kept answer goes out; the law does not run twice.
        let mut got = None;
        let h = s.receive(
            &state(0, p),
            3,
            playing(role, &mut side),
            &clock,
            &mut |m| {
                got = Some(*m);
                Ok::<(), &str>(())
            },
        );
        assert_eq!(h, Ok(Happened::Nothing));
        assert_eq!(side.controls, 1);
        assert!(
            matches!(
                got,
                Some(Message {
                    cycle: 0,
                    body: Body::Wrench(_),
                    ..
                })
            ),
            "{got:?}"
        );
    }

    #[test]
    fn a_can_transfer_stops_at_the_first_frame_the_bus_refuses() {
        let mut board = CanBoard::new(CanKind::Classic);
        let mut side = toy();
        let clock = || 7u64;
        let offered = Cell::new(0);
        let mut bus = |_: u32, _: &[u8]| {
            offered.set(offered.get() + 1);
            if offered.get() >= 2 {
                Err("bus off")
            } else {
                Ok(())
            }
        };
        let mut failed = None;
        for m in [
            hello(Role::Controller, Precision::F64),
            state(0, Precision::F64),
        ] {
            offered.set(0);
            let mut frames_in = [(0u32, [0u8; 8], 0usize); 32];
            let mut n = 0;
            split_message(&m, CanKind::Classic, HOST_NODE, BOARD_NODE, |id, data| {
                frames_in[n].0 = id;
                frames_in[n].1[..data.len()].copy_from_slice(data);
                frames_in[n].2 = data.len();
                n += 1;
            })
            .expect("split");
            for (id, data, len) in &frames_in[..n] {
                if let Err(f) = board.feed(
                    *id,
                    &data[..*len],
                    7,
                    BoardSide::Controller(&mut side),
                    &clock,
                    &mut bus,
                ) {
                    failed = Some(f);
                }
            }
        }
        // The wrench takes several classic frames: the second was refused,
        // and no third was offered.
        assert_eq!(offered.get(), 2);
        assert_eq!(failed.map(|f| f.error), Some("bus off"));
    }
}
