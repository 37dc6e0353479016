//! `octohil board`: a flight board, emulated. It runs one side of the loop
//! behind octolink on `io::link::board::BoardSession`, the same `no_std`
//! session a firmware would use, and serves runs one after another until
//! it is stopped.
//!
//! Owns only what is the emulator's: the link it opens, the paper's
//! controller (a [`ControllerBoard`]) or the simulated vehicle (a
//! [`PlantBoard`]), handed to the session as its [`BoardSide`], and what it
//! prints. The protocol's rules (handshake, time sync, one answer per
//! cycle, heartbeats, the end of a session) are the session's. The host
//! side (the link bridge in the controller or plant process) is
//! `run::role::bridge`'s. Time comes through the [`Clock`] it is given.

use std::io::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context as _;
use io::link::board::{
    BoardSession, BoardSide, ControllerBoard, Happened, PlantBoard, SendFailed, StateAnswer,
    WrenchAnswer, HEARTBEAT_PERIOD_NS,
};
use io::link::message::{Hello, HelloStatus};
use io::link::{Body, Message, Role, StateBody, WrenchBody};
use io::over_link::vehicle_state;
use io::serial::{End, LinkError, MessageLink};
use io::spec::LinkSpec;

use crate::config::Scenario;
use crate::cycle::convert::{from_wire, to_wire};
use crate::cycle::{ControllerCore, PlantCore};
use crate::rt::{Clock, MonotonicClock};

mod live_view;
pub use live_view::BoardView;

/// Options of `octohil board`.
#[derive(Clone, Debug)]
pub struct BoardOptions {
    /// The role the board plays.
    pub role: Role,
    /// The link.
    pub link: LinkSpec,
    /// Also send the unsaturated wrench and the sliding variable.
    pub extended: bool,
    /// Hold writes to the link's nominal baud.
    pub pace: bool,
    /// A fault to show on purpose (testing `octohil conform`).
    pub fault: Option<BoardFault>,
    /// No status line on a terminal.
    pub quiet: bool,
    /// Serve each run live on this address (`--live`), at most this many
    /// messages a second on each per-cycle topic (`None`: every cycle).
    pub live: Option<(std::net::SocketAddr, Option<f64>)>,
}

/// A board broken on purpose, to prove that `octohil conform` catches
/// each fault with the check named for it, and only that one, and that a
/// run stops on a board that hangs or leaves. The answer faults hit one
/// cycle, 50, which only the lockstep check reaches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BoardFault {
    /// The answer to cycle 50 goes out with a wrong CRC.
    Crc,
    /// The answer to cycle 50 says it answers cycle 51.
    Cycle,
    /// The answer to cycle 50 is in the other precision.
    Precision,
    /// No TIME_SYNC is ever answered.
    NoTimeSync,
    /// A silent host is never noticed: no heartbeat, no BYE.
    IgnoreSilence,
    /// From the answer to cycle 50 on, nothing at all goes out: a board
    /// that hangs where the line cannot tell (for a run's tests).
    Hang,
    /// `BYE` 2 goes out in place of the answer to cycle 50 (for a run's
    /// tests).
    Bye,
    /// The `HELLO_ACK` accepts but echoes the other precision than the one
    /// asked (for a run's tests: the host refuses the session).
    AckPrecision,
    /// The first answer to cycle 50 is lost on the way, as on a noisy line;
    /// asked again, the board answers (for a run's tests: the host's repeat
    /// recovers it).
    LoseOnce,
    /// Every answer to cycle 50, however often asked, goes out as a
    /// `HEARTBEAT` instead (for a run's tests: the host waits out its whole
    /// supervision timeout on it, and the board must not give the session
    /// up meanwhile).
    Withhold,
}

/// The cycle whose answer the answer faults break.
const FAULTY_CYCLE: u32 = 50;

/// The emulator's part of the session in one role: the paper's controller
/// or the simulated vehicle (its `Core`), new for each run.
struct Emulated<'a, Core> {
    scenario: &'a Scenario,
    extended: bool,
    core: Option<Core>,
    /// The live view, with `--live`.
    view: Option<BoardView<'a>>,
}

/// A side of the loop the emulator can play: the role it is, and its start
/// for a run.
trait RunCore {
    /// The role of a board running this core.
    const ROLE: Role;
    /// The core at the start of a run of `scenario`.
    fn for_run(scenario: &Scenario) -> Self;
}

impl RunCore for ControllerCore {
    const ROLE: Role = Role::Controller;
    fn for_run(scenario: &Scenario) -> Self {
        Self::new(scenario)
    }
}

impl RunCore for PlantCore {
    const ROLE: Role = Role::Plant;
    fn for_run(scenario: &Scenario) -> Self {
        Self::new(scenario)
    }
}

impl<C: RunCore> io::link::board::Board for Emulated<'_, C> {
    fn start(&mut self, hello: &Hello) -> Result<(), HelloStatus> {
        let rate_mhz = (self.scenario.rate_hz * 1000.0).round() as u32;
        if hello.rate_mhz != rate_mhz {
            return Err(HelloStatus::Rate);
        }
        self.core = Some(C::for_run(self.scenario));
        if let Some(v) = self.view.as_mut() {
            v.start_run(self.scenario, C::ROLE, hello);
        }
        Ok(())
    }
}

impl ControllerBoard for Emulated<'_, ControllerCore> {
    fn control(&mut self, cycle: u32, state: &StateBody, fallback: bool) -> WrenchAnswer {
        // The session asks only once a run has started, so the core is there.
        let Some(core) = self.core.as_mut() else {
            return WrenchAnswer::default();
        };
        let measured = from_wire(&vehicle_state(state));
        let command = core.update(u64::from(cycle), &measured);
        if let Some(v) = self.view.as_mut() {
            v.controller_cycle(u64::from(cycle), &measured, &command, fallback);
        }
        WrenchAnswer {
            wrench: command.wrench.to_array(),
            extended: self
                .extended
                .then(|| (command.unsaturated.to_array(), command.surface.to_array())),
        }
    }
}

impl PlantBoard for Emulated<'_, PlantCore> {
    fn advance(
        &mut self,
        cycle: u32,
        w: &WrenchBody,
        fallback: bool,
    ) -> (StateAnswer, StateAnswer) {
        // As for the controller: no request before a run's start.
        let Some(core) = self.core.as_mut() else {
            return (StateAnswer::default(), StateAnswer::default());
        };
        // The wrench of cycle k was applied over [t_{k-1}, t_k].
        let wrench = plant::DualVector::from_array(w.wrench);
        core.integrate_to(u64::from(cycle), false, &wrench);
        let truth = core.truth();
        let measured = core.measure(u64::from(cycle), &truth);
        if let Some(v) = self.view.as_mut() {
            v.plant_cycle(u64::from(cycle), (&truth, &measured), &wrench, fallback);
        }
        let answer = |m: &plant::Measurement| {
            let v = to_wire(m);
            StateAnswer {
                position: v.position_m,
                attitude: v.attitude_wxyz,
                velocity: v.velocity_mps,
                angular_velocity: v.angular_velocity_radps,
            }
        };
        (answer(&truth), answer(&measured))
    }
}

/// The emulator in the role it was asked to play (one per board: its size
/// does not matter).
#[allow(clippy::large_enum_variant)]
enum Side<'a> {
    Controller(Emulated<'a, ControllerCore>),
    Plant(Emulated<'a, PlantCore>),
}

impl<'a> Side<'a> {
    fn new(role: Role, scenario: &'a Scenario, extended: bool) -> Self {
        fn idle<C>(scenario: &Scenario, extended: bool) -> Emulated<'_, C> {
            Emulated {
                scenario,
                extended,
                core: None,
                view: None,
            }
        }
        match role {
            Role::Controller => Self::Controller(idle(scenario, extended)),
            Role::Plant => Self::Plant(idle(scenario, extended)),
        }
    }

    /// This side as the session takes it.
    fn board(&mut self) -> BoardSide<'_> {
        match self {
            Self::Controller(e) => BoardSide::Controller(e),
            Self::Plant(e) => BoardSide::Plant(e),
        }
    }

    /// The live view, whichever the role.
    fn view(&mut self) -> &mut Option<BoardView<'a>> {
        match self {
            Self::Controller(e) => &mut e.view,
            Self::Plant(e) => &mut e.view,
        }
    }
}

/// Serves runs until SIGINT or SIGTERM. Prints the link's path as the first
/// line of stdout.
pub fn board_main(options: &BoardOptions, scenario: &Scenario) -> anyhow::Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&stop))?;
    signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&stop))?;
    // The live view first: its threads stay at this thread's priority.
    let live = match options.live {
        Some((address, _)) => {
            let (live, _) = crate::live::Live::start(address, crate::live::Thinning::default())?;
            eprintln!("octohil board: live view on ws://{}", live.address);
            Some(live)
        }
        None => None,
    };
    let mut link = options.link.open(End::Board)?;
    if options.pace {
        link.set_pace(options.link.baud());
    }
    {
        let mut out = std::io::stdout().lock();
        writeln!(out, "{}", link.path()).context("printing the link's path")?;
        out.flush().context("printing the link's path")?;
    }
    eprintln!(
        "octohil board: {} on {}, waiting for a run",
        options.role.as_str(),
        link.path()
    );
    let progress = Arc::new(crate::progress::Progress::default());
    let status = {
        let (role, path) = (options.role.as_str(), link.path().to_string());
        crate::progress::StatusLine::start(
            Arc::clone(&progress),
            Box::new(move |c, t| crate::progress::board_line(role, &path, c, t)),
            options.quiet,
        )
    };
    let mut board = Board::new(options, scenario, &MonotonicClock, link.as_mut());
    board.progress = Some(&progress);
    *board.side.view() = live.as_ref().map(|l| {
        let hz = options.live.and_then(|(_, hz)| hz);
        BoardView::new(l, crate::live::Thinning::at_hz(hz))
    });
    let served = board.serve(&stop);
    drop(status);
    served?;
    let (runs, r, unwritten) = (
        board.session.runs(),
        board.session.refused(),
        board.unwritten,
    );
    // Ends a run still streaming, and the board's hold on the link.
    drop(board);
    let c = link.counts();
    eprintln!(
        "octohil board: stopped after {runs} runs; frames ok {}, rejected {} (crc {}, framing {}, oversize {}, malformed {}), unwritten {unwritten}; requests refused: {} outside a session, {} in the wrong precision, {} of the wrong kind, {} stale",
        c.ok,
        c.rejected(),
        c.crc,
        c.framing,
        c.oversize,
        c.malformed,
        r.outside_session,
        r.precision,
        r.kind,
        r.stale
    );
    Ok(())
}

/// `m` as a board with `fault` sends it.
fn broken(fault: Option<BoardFault>, mut m: Message, link: &mut dyn MessageLink) -> Message {
    let answer = matches!(m.body, Body::State(_) | Body::Wrench(_)) && m.cycle == FAULTY_CYCLE;
    match fault {
        Some(BoardFault::Crc) if answer => link.damage_next(),
        Some(BoardFault::Cycle) if answer => m.cycle += 1,
        Some(BoardFault::Precision) if answer => m.precision = other_precision(m.precision),
        Some(BoardFault::Bye) if answer => m = Message::outside_cycles(Body::Bye { reason: 2 }),
        Some(BoardFault::Withhold) if answer => {
            let beat = Body::Heartbeat {
                clock_ns: m.body.time().map_or(0, |t| t.tx_ns),
                status: 1,
            };
            m = Message::outside_cycles(beat);
        }
        Some(BoardFault::AckPrecision) => {
            if let Body::HelloAck(a) = &mut m.body {
                if a.status == HelloStatus::Accepted {
                    a.precision = other_precision(a.precision);
                }
            }
        }
        _ => {}
    }
    m
}

fn other_precision(p: io::link::Precision) -> io::link::Precision {
    match p {
        io::link::Precision::F64 => io::link::Precision::F32,
        io::link::Precision::F32 => io::link::Precision::F64,
    }
}

/// The emulator: a link, the session, and its side.
struct Board<'a, C: Clock> {
    options: &'a BoardOptions,
    clock: &'a C,
    link: &'a mut dyn MessageLink,
    session: BoardSession,
    side: Side<'a>,
    /// The status line's counts, when there is one.
    progress: Option<&'a crate::progress::Progress>,
    /// Frames dropped because the line did not take them in time.
    unwritten: u64,
    /// With `--fault hang`: the board has stopped sending.
    hung: bool,
    /// With `--fault lose-once`: the answer has been lost once.
    lost_once: bool,
}

impl<'a, C: Clock> Board<'a, C> {
    fn new(
        options: &'a BoardOptions,
        scenario: &'a Scenario,
        clock: &'a C,
        link: &'a mut dyn MessageLink,
    ) -> Self {
        Self {
            options,
            clock,
            link,
            session: BoardSession::new(),
            side: Side::new(options.role, scenario, options.extended),
            progress: None,
            unwritten: 0,
            hung: false,
            lost_once: false,
        }
    }

    /// Answers messages until `stop` is set.
    fn serve(&mut self, stop: &AtomicBool) -> anyhow::Result<()> {
        while !stop.load(Ordering::Relaxed) {
            self.poll()?;
        }
        Ok(())
    }

    /// One wait for a message (up to a heartbeat period) and what the
    /// session makes of it, or of the silence.
    fn poll(&mut self) -> anyhow::Result<()> {
        let wait_until = self.clock.now_ns() + HEARTBEAT_PERIOD_NS;
        let message = match self.link.receive_until(wait_until) {
            Ok(m) => m,
            // The host closed its end between runs: wait for the next one.
            Err(LinkError::Disconnected { .. }) if self.options.link.is_pty() => {
                std::thread::sleep(Duration::from_millis(50));
                return Ok(());
            }
            Err(e) => return Err(e.into()),
        };
        let now = self.clock.now_ns();
        let clock = self.clock;
        let fault = self.options.fault;
        let (link, mut answered) = (&mut *self.link, 0);
        let (hung, lost_once) = (&mut self.hung, &mut self.lost_once);
        // Answers count once written; a failed write ends what the session
        // sends this poll and comes back from it.
        let mut send = |m: &Message| -> Result<(), LinkError> {
            let answer = u64::from(matches!(m.body, Body::State(_) | Body::Wrench(_)));
            *hung |= fault == Some(BoardFault::Hang) && answer == 1 && m.cycle >= FAULTY_CYCLE;
            if *hung {
                return Ok(());
            }
            let lose = fault == Some(BoardFault::LoseOnce) && answer == 1 && !*lost_once;
            if lose && m.cycle == FAULTY_CYCLE {
                *lost_once = true;
                return Ok(());
            }
            let m = broken(fault, *m, link);
            link.send(&m, clock.now_ns() + HEARTBEAT_PERIOD_NS)?;
            answered += answer;
            Ok(())
        };
        let no_sync = fault == Some(BoardFault::NoTimeSync);
        let step = match message {
            Some(m) if no_sync && matches!(m.body, Body::TimeSync { .. }) => Ok(Happened::Nothing),
            Some(m) => self
                .session
                .receive(&m, now, self.side.board(), clock, &mut send),
            None if fault == Some(BoardFault::IgnoreSilence) => Ok(Happened::Nothing),
            None => self.session.idle(now, clock, &mut send),
        };
        let happened = match step {
            Ok(happened) => happened,
            Err(SendFailed { error, happened }) => {
                self.unsent(error)?;
                happened
            }
        };
        if let Some(p) = self.progress {
            p.add_cycles(answered);
            p.set_rejected(self.link.counts().rejected());
            p.set_runs(self.session.runs());
        }
        if matches!(happened, Happened::Ended(_) | Happened::HostLost) {
            if let Some(v) = self.side.view().as_mut() {
                v.end_run();
            }
        }
        self.say(happened);
        Ok(())
    }

    /// A write the line refused: the end of the board, or a frame lost.
    fn unsent(&mut self, error: LinkError) -> anyhow::Result<()> {
        match error {
            // A frame the line could not take by its deadline is lost, as
            // on a real line (a board starved of its CPU, or a host gone
            // after a run): the host sees the gap and its rules cover it
            // (a cycle falls back, a heartbeat goes unanswered). A board
            // serves on; it does not end over one frame.
            LinkError::WriteTimeout { .. } => {
                self.unwritten += 1;
                if self.unwritten == 1 {
                    eprintln!(
                        "octohil board: a frame could not be written in time and was dropped (counted from here on)"
                    );
                }
                Ok(())
            }
            // The host closed its end between runs: as for a read.
            LinkError::Disconnected { .. } if self.options.link.is_pty() => Ok(()),
            e => Err(e.into()),
        }
    }

    /// What the session did that a person watching wants to know.
    fn say(&self, happened: Happened) {
        let runs = self.session.runs();
        match happened {
            Happened::Started(h) => eprintln!(
                "octohil board: run {runs}: {} cycles at {} Hz, {:?} numbers",
                h.planned_cycles,
                f64::from(h.rate_mhz) / 1000.0,
                h.precision
            ),
            Happened::Refused(status) => eprintln!("octohil board: refused a run ({status:?})"),
            Happened::Ended(_) => eprintln!("octohil board: run {runs} over"),
            Happened::HostLost => {
                eprintln!("octohil board: the host went silent; the session is over");
            }
            Happened::Nothing => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use io::link::message::VERSION;
    use io::link::serial::FrameCounts;
    use io::link::{Precision, TimeBlock};
    use std::collections::VecDeque;
    use std::sync::atomic::AtomicU64;

    /// Time that moves only when the fake link waits.
    struct FakeClock(Arc<AtomicU64>);

    impl Clock for FakeClock {
        fn now_ns(&self) -> u64 {
            self.0.load(Ordering::Relaxed)
        }
        fn sleep_until(&self, t_ns: u64) {
            self.0.fetch_max(t_ns, Ordering::Relaxed);
        }
    }

    /// A link whose host side is a script: what arrives, and what the board
    /// sent.
    struct FakeLink {
        now: Arc<AtomicU64>,
        /// Each message with the time it arrives.
        inbox: VecDeque<(u64, Message)>,
        sent: Vec<Message>,
        /// The sends (counted from 0) the line does not take in time.
        timed_out: Vec<usize>,
        sends: usize,
    }

    impl MessageLink for FakeLink {
        fn send(&mut self, m: &Message, _: u64) -> Result<usize, LinkError> {
            self.sends += 1;
            if self.timed_out.contains(&(self.sends - 1)) {
                return Err(LinkError::WriteTimeout {
                    path: "/dev/fake".to_string(),
                });
            }
            self.sent.push(*m);
            Ok(1)
        }
        fn receive_until(&mut self, deadline_ns: u64) -> Result<Option<Message>, LinkError> {
            match self.inbox.front() {
                Some(&(at, m)) if at <= deadline_ns => {
                    self.inbox.pop_front();
                    self.now.fetch_max(at, Ordering::Relaxed);
                    Ok(Some(m))
                }
                _ => {
                    self.now.fetch_max(deadline_ns, Ordering::Relaxed);
                    Ok(None)
                }
            }
        }
        fn path(&self) -> &str {
            "fake"
        }
        fn counts(&self) -> FrameCounts {
            FrameCounts::default()
        }
        fn set_pace(&mut self, _: Option<u32>) {}
        fn damage_next(&mut self) {}
    }

    fn hello(role: Role) -> Message {
        let s = Config::default().scenario("<test>").expect("scenario");
        Message::outside_cycles(Body::Hello(Hello {
            version: VERSION,
            role,
            precision: Precision::F64,
            rate_mhz: (s.rate_hz * 1000.0) as u32,
            planned_cycles: 10,
            session: 9,
        }))
    }

    fn state(cycle: u32) -> Message {
        Message {
            cycle,
            precision: Precision::F64,
            fallback: cycle == 2,
            body: Body::State(io::link::StateBody {
                time: TimeBlock { rx_ns: 0, tx_ns: 5 },
                position: [0.0, 0.0, 1.0],
                attitude: [1.0, 0.0, 0.0, 0.0],
                velocity: [0.0; 3],
                angular_velocity: [0.0; 3],
                true_state: false,
            }),
        }
    }

    fn wrench(cycle: u32, fz: f64) -> Message {
        Message {
            cycle,
            precision: Precision::F64,
            fallback: false,
            body: Body::Wrench(WrenchBody {
                time: TimeBlock { rx_ns: 0, tx_ns: 5 },
                wrench: [0.0, 0.0, fz, 0.0, 0.0, 0.0],
                extended: None,
            }),
        }
    }

    /// The board's answers to `script` (all arriving at once), polled
    /// `polls` times.
    fn run(role: Role, script: Vec<Message>, polls: usize) -> (Vec<Message>, u64) {
        let timed = script.into_iter().map(|m| (0, m)).collect();
        run_timed(role, timed, polls)
    }

    /// The board's answers to `script`, each message arriving at its time.
    fn run_timed(role: Role, script: Vec<(u64, Message)>, polls: usize) -> (Vec<Message>, u64) {
        let (sent, now, _) = run_failing(role, script, polls, Vec::new());
        (sent, now)
    }

    /// [`run_timed`], with the sends `timed_out` (counted from 0) not
    /// taken by the line in time; also how many the board counted so.
    fn run_failing(
        role: Role,
        script: Vec<(u64, Message)>,
        polls: usize,
        timed_out: Vec<usize>,
    ) -> (Vec<Message>, u64, u64) {
        let scenario = Config::default().scenario("<test>").expect("scenario");
        let options = BoardOptions {
            role,
            link: "serial:/dev/fake".parse().expect("spec"),
            extended: false,
            pace: false,
            fault: None,
            quiet: true,
            live: None,
        };
        let now = Arc::new(AtomicU64::new(1_000_000_000));
        let clock = FakeClock(Arc::clone(&now));
        let mut link = FakeLink {
            now: Arc::clone(&now),
            inbox: script.into(),
            sent: Vec::new(),
            timed_out,
            sends: 0,
        };
        let progress = crate::progress::Progress::default();
        let mut board = Board::new(&options, &scenario, &clock, &mut link);
        board.progress = Some(&progress);
        for _ in 0..polls {
            board
                .poll()
                .expect("a write timeout does not end the board");
        }
        let unwritten = board.unwritten;
        drop(board);
        // The status line counts every answer the board sent.
        let answers = link
            .sent
            .iter()
            .filter(|m| matches!(m.body, Body::State(_) | Body::Wrench(_)))
            .count();
        assert_eq!(progress.counts().cycles, answers as u64);
        (link.sent, now.load(Ordering::Relaxed), unwritten)
    }

    #[test]
    fn a_frame_the_line_does_not_take_in_time_is_dropped_and_the_board_serves_on() {
        // The HELLO_ACK is send 0, the answer to cycle 0 send 1: lost.
        let script = vec![hello(Role::Controller), state(0), state(0), state(1)];
        let timed = script.into_iter().map(|m| (0, m)).collect();
        let (sent, _, unwritten) = run_failing(Role::Controller, timed, 4, vec![1]);
        assert_eq!(unwritten, 1);
        let cycles: Vec<u32> = sent
            .iter()
            .filter(|m| matches!(m.body, Body::Wrench(_)))
            .map(|m| m.cycle)
            .collect();
        // Cycle 0 asked again gets its answer; cycle 1 follows.
        assert_eq!(cycles, [0, 1]);
    }

    use crate::config::Config;

    #[test]
    fn a_state_asked_again_gets_the_same_wrench_again() {
        let script = vec![
            hello(Role::Controller),
            state(0),
            state(1),
            state(1),
            state(2),
        ];
        let (sent, _) = run(Role::Controller, script, 5);
        let wrenches: Vec<&Message> = sent
            .iter()
            .filter(|m| matches!(m.body, Body::Wrench(_)))
            .collect();
        assert_eq!(
            wrenches.iter().map(|m| m.cycle).collect::<Vec<_>>(),
            [0, 1, 1, 2]
        );
        assert_eq!(wrenches[1], wrenches[2], "the cached answer, to the bit");
    }

    #[test]
    fn a_wrench_asked_again_is_not_integrated_twice() {
        let script = vec![
            hello(Role::Plant),
            wrench(0, 0.0),
            wrench(1, 30.0),
            wrench(1, 30.0),
            wrench(2, 30.0),
        ];
        let (sent, _) = run(Role::Plant, script, 5);
        let states: Vec<&Message> = sent
            .iter()
            .filter(|m| matches!(m.body, Body::State(_)))
            .collect();
        assert_eq!(states.len(), 8, "two states for each of four requests");
        assert_eq!(
            states[2], states[4],
            "cycle 1's truth, sent again unchanged"
        );
        assert_eq!(states[3], states[5], "cycle 1's measured state, sent again");
        let Body::State(s1) = states[2].body else {
            unreachable!()
        };
        let Body::State(s2) = states[6].body else {
            unreachable!()
        };
        assert_ne!(s1.position, s2.position, "cycle 2 is a step further");
    }

    #[test]
    fn an_idle_session_beats_every_period_and_a_silent_host_gets_bye_2() {
        let (sent, end) = run(Role::Controller, vec![hello(Role::Controller)], 40);
        let beats = sent
            .iter()
            .filter(|m| matches!(m.body, Body::Heartbeat { status: 1, .. }))
            .count();
        // 2 s of silence at one wait of 100 ms per poll: about 20 beats,
        // then the BYE, then nothing (no session, no beats).
        assert!((18..=21).contains(&beats), "{beats} heartbeats");
        let byes: Vec<usize> = sent
            .iter()
            .enumerate()
            .filter(|(_, m)| matches!(m.body, Body::Bye { reason: 2 }))
            .map(|(i, _)| i)
            .collect();
        assert_eq!(byes.len(), 1, "{sent:?}");
        assert_eq!(byes[0], sent.len() - 1, "nothing after the BYE");
        assert!(end >= 1_000_000_000 + 2_000_000_000);
        // Outside a session a board stays quiet.
        let (sent, _) = run(Role::Controller, Vec::new(), 30);
        assert!(sent.is_empty(), "{sent:?}");
    }

    #[test]
    fn host_heartbeats_keep_a_session_alive_past_the_timeout() {
        // The host beats every 150 ms for 5 s (its other processes are
        // starting), then sends cycle 0: the session is still there, and
        // cycle 0 is answered before any BYE.
        let start = 1_000_000_000;
        let mut script = vec![(start, hello(Role::Controller))];
        for i in 1..=34 {
            let beat = Body::Heartbeat {
                clock_ns: 0,
                status: 1,
            };
            script.push((start + i * 150_000_000, Message::outside_cycles(beat)));
        }
        script.push((start + 35 * 150_000_000, state(0)));
        let (sent, _) = run_timed(Role::Controller, script, 80);
        let answered = sent
            .iter()
            .position(|m| m.cycle == 0 && matches!(m.body, Body::Wrench(_)))
            .unwrap_or_else(|| panic!("cycle 0 never answered: {sent:?}"));
        assert!(
            !sent[..answered]
                .iter()
                .any(|m| matches!(m.body, Body::Bye { .. })),
            "the board gave the session up"
        );
    }
}
