//! `octohil board`: a flight board, emulated. It runs one side of the loop
//! behind octolink exactly as firmware would, with the `no_std` codec
//! (`io::link`), and serves runs one after another until it is stopped.
//!
//! Owns the board's side of the protocol: the handshake, answering each
//! cycle's message, time-sync replies, the end of a session. The host side
//! (the link bridge in the controller or plant process) is
//! `run::role::bridge`'s. Time comes through the [`Clock`] it is given.
//!
//! As the controller it answers each `STATE` with the paper's controller's
//! `WRENCH`; as the plant it answers each `WRENCH` (the wrench applied over
//! the last cycle) by integrating the model and sending its true and its
//! measured `STATE`.

use std::io::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context as _;
use io::link::message::{HelloAck, HelloStatus, VERSION};
use io::link::{Body, Message, Precision, Role, TimeBlock, WrenchBody};
use io::over_link::{state_body, vehicle_state};
use io::serial::{End, MessageLink, SerialError};
use io::spec::LinkSpec;

use crate::config::Scenario;
use crate::cycle::convert::{from_wire, to_wire};
use crate::cycle::{ControllerCore, PlantCore};
use crate::rt::{Clock, MonotonicClock};

/// How long a board in a run waits for the next message before it gives
/// the session up (with `BYE` reason 2) and waits for a new `HELLO`.
pub const SESSION_TIMEOUT: Duration = Duration::from_secs(2);

/// How long a board in a session may send nothing before it sends a
/// `HEARTBEAT` (io/PROTOCOL.md, "Sessions").
pub const HEARTBEAT_PERIOD: Duration = Duration::from_millis(100);

fn ns(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

/// The side of the loop a session runs (one per session: its size does not
/// matter).
#[allow(clippy::large_enum_variant)]
enum Side {
    Controller(ControllerCore),
    Plant(PlantCore),
}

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
}

/// Serves runs until SIGINT or SIGTERM. Prints the link's path as the first
/// line of stdout.
pub fn board_main(options: &BoardOptions, scenario: &Scenario) -> anyhow::Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&stop))?;
    signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&stop))?;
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
        match options.role {
            Role::Controller => "controller",
            Role::Plant => "plant",
        },
        link.path()
    );
    let mut board = Board {
        options,
        scenario,
        clock: &MonotonicClock,
        link: link.as_mut(),
        session: None,
        runs: 0,
        last_sent_ns: 0,
    };
    board.serve(&stop)?;
    let runs = board.runs;
    let c = link.counts();
    eprintln!(
        "octohil board: stopped after {} runs; frames ok {}, rejected {} (crc {}, framing {}, oversize {}, malformed {})",
        runs,
        c.ok,
        c.rejected(),
        c.crc,
        c.framing,
        c.oversize,
        c.malformed
    );
    Ok(())
}

/// One session: the side it runs, its precision, when the host last spoke,
/// and the last cycle's answer (sent again if the host asks again).
struct Session {
    side: Side,
    precision: Precision,
    last_heard_ns: u64,
    answered: Option<(u32, [Option<Message>; 2])>,
}

/// The board between sessions and in one.
struct Board<'a, C: Clock> {
    options: &'a BoardOptions,
    scenario: &'a Scenario,
    clock: &'a C,
    link: &'a mut dyn MessageLink,
    session: Option<Session>,
    runs: u64,
    last_sent_ns: u64,
}

impl<C: Clock> Board<'_, C> {
    /// How long a reply may take to go out.
    const REPLY_WITHIN: Duration = Duration::from_millis(100);

    fn reply_by(&self) -> u64 {
        self.clock.now_ns() + ns(Self::REPLY_WITHIN)
    }

    /// Answers messages until `stop` is set.
    fn serve(&mut self, stop: &AtomicBool) -> anyhow::Result<()> {
        while !stop.load(Ordering::Relaxed) {
            self.poll()?;
        }
        Ok(())
    }

    /// Sends `m` and notes when, for the heartbeat.
    fn send(&mut self, m: &Message) -> anyhow::Result<()> {
        self.link.send(m, self.reply_by())?;
        self.last_sent_ns = self.clock.now_ns();
        Ok(())
    }

    /// One wait for a message (up to a heartbeat period), its answer, and
    /// the session's liveness: a heartbeat when the board has sent nothing
    /// for a period, the end of the session when the host has been silent
    /// for [`SESSION_TIMEOUT`].
    fn poll(&mut self) -> anyhow::Result<()> {
        let wait_until = self.clock.now_ns() + ns(HEARTBEAT_PERIOD);
        let message = match self.link.receive_until(wait_until) {
            Ok(m) => m,
            // The host closed its end between runs: wait for the next one.
            Err(SerialError::Disconnected { .. }) if self.options.link.is_pty() => {
                std::thread::sleep(Duration::from_millis(50));
                return Ok(());
            }
            Err(e) => return Err(e.into()),
        };
        let now = self.clock.now_ns();
        if let Some(m) = message {
            // Any message is a sign of life, a HEARTBEAT too.
            if let Some(s) = self.session.as_mut() {
                s.last_heard_ns = now;
            }
            return self.answer(&m, now);
        }
        let Some(session) = &self.session else {
            return Ok(());
        };
        if now.saturating_sub(session.last_heard_ns) > ns(SESSION_TIMEOUT) {
            eprintln!("octohil board: the host went silent; the session is over");
            self.session = None;
            return self.send(&Message::outside_cycles(Body::Bye { reason: 2 }));
        }
        if now.saturating_sub(self.last_sent_ns) >= ns(HEARTBEAT_PERIOD) {
            let beat = Body::Heartbeat {
                clock_ns: now,
                status: 1,
            };
            return self.send(&Message::outside_cycles(beat));
        }
        Ok(())
    }

    /// Answers one message received at `rx_ns`.
    fn answer(&mut self, m: &Message, rx_ns: u64) -> anyhow::Result<()> {
        match m.body {
            Body::Hello(h) => self.hello(&h, rx_ns),
            Body::TimeSync { t1 } => {
                let reply = Message {
                    cycle: m.cycle,
                    precision: Precision::F64,
                    fallback: false,
                    body: Body::TimeSyncReply {
                        t1,
                        t2: rx_ns,
                        t3: self.clock.now_ns(),
                    },
                };
                self.send(&reply)
            }
            Body::State(s) => self.state(m, &s, rx_ns),
            Body::Wrench(w) => self.wrench(m, &w, rx_ns),
            Body::Bye { .. } => {
                if self.session.take().is_some() {
                    eprintln!("octohil board: run {} over", self.runs);
                }
                Ok(())
            }
            Body::Heartbeat { .. } | Body::HelloAck(_) | Body::TimeSyncReply { .. } => Ok(()),
        }
    }

    /// A `HELLO`: accept the run or say why not.
    fn hello(&mut self, h: &io::link::message::Hello, rx_ns: u64) -> anyhow::Result<()> {
        let rate_mhz = (self.scenario.rate_hz * 1000.0).round() as u32;
        let status = if h.version != VERSION {
            HelloStatus::Version
        } else if h.role != self.options.role {
            HelloStatus::Role
        } else if h.rate_mhz != rate_mhz {
            HelloStatus::Rate
        } else {
            HelloStatus::Accepted
        };
        let ack = Message::outside_cycles(Body::HelloAck(HelloAck::answering(
            h,
            self.options.role,
            status,
        )));
        self.send(&ack)?;
        if status != HelloStatus::Accepted {
            eprintln!("octohil board: refused a run ({status:?}): {h:?}");
            return Ok(());
        }
        self.runs += 1;
        eprintln!(
            "octohil board: run {}: {} cycles at {} Hz, {:?} numbers",
            self.runs,
            h.planned_cycles,
            f64::from(h.rate_mhz) / 1000.0,
            h.precision
        );
        let side = match self.options.role {
            Role::Controller => Side::Controller(ControllerCore::new(self.scenario)),
            Role::Plant => Side::Plant(PlantCore::new(self.scenario)),
        };
        self.session = Some(Session {
            side,
            precision: h.precision,
            last_heard_ns: rx_ns,
            answered: None,
        });
        Ok(())
    }

    /// A `STATE` to a controller board: the law's `WRENCH` back.
    fn state(&mut self, m: &Message, s: &io::link::StateBody, rx_ns: u64) -> anyhow::Result<()> {
        let extended = self.options.extended;
        let Some(session) = self.session.as_mut() else {
            return Ok(());
        };
        let Side::Controller(core) = &mut session.side else {
            return Ok(());
        };
        session.last_heard_ns = rx_ns;
        if m.precision != session.precision {
            eprintln!("octohil board: a state in the wrong precision, ignored");
            return Ok(());
        }
        if let Some((cycle, answers)) = session.answered {
            if cycle == m.cycle {
                // Asked again (a lost frame): the same answer again.
                return self.resend(answers);
            }
        }
        let measured = from_wire(&vehicle_state(s));
        let command = core.update(u64::from(m.cycle), &measured);
        let answer = Message {
            cycle: m.cycle,
            precision: session.precision,
            fallback: false,
            body: Body::Wrench(WrenchBody {
                time: TimeBlock {
                    rx_ns,
                    tx_ns: self.clock.now_ns(),
                },
                wrench: command.wrench.to_array(),
                extended: extended
                    .then(|| (command.unsaturated.to_array(), command.surface.to_array())),
            }),
        };
        session.answered = Some((m.cycle, [Some(answer), None]));
        self.send(&answer)
    }

    /// Sends a cycle's cached answers again.
    fn resend(&mut self, answers: [Option<Message>; 2]) -> anyhow::Result<()> {
        for a in answers.iter().flatten() {
            self.send(a)?;
        }
        Ok(())
    }

    /// A `WRENCH` to a plant board: the vehicle brought to this cycle, its
    /// true and measured `STATE` back.
    fn wrench(&mut self, m: &Message, w: &WrenchBody, rx_ns: u64) -> anyhow::Result<()> {
        let Some(session) = self.session.as_mut() else {
            return Ok(());
        };
        let Side::Plant(core) = &mut session.side else {
            return Ok(());
        };
        session.last_heard_ns = rx_ns;
        if let Some((cycle, answers)) = session.answered {
            if cycle == m.cycle {
                // Asked again: the same states, not a second integration.
                return self.resend(answers);
            }
        }
        // The wrench of cycle k was applied over [t_{k-1}, t_k].
        let applied = plant::DualVector::from_array(w.wrench);
        core.integrate_to(u64::from(m.cycle), false, &applied);
        let truth = core.truth();
        let measured = core.measure(&truth);
        let mut answers = [None; 2];
        for (slot, (state, true_state)) in
            answers.iter_mut().zip([(truth, true), (measured, false)])
        {
            *slot = Some(Message {
                cycle: m.cycle,
                precision: session.precision,
                fallback: false,
                body: Body::State(state_body(
                    &to_wire(&state),
                    TimeBlock {
                        rx_ns,
                        tx_ns: self.clock.now_ns(),
                    },
                    true_state,
                )),
            });
        }
        session.answered = Some((m.cycle, answers));
        self.resend(answers)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use io::link::message::Hello;
    use io::link::serial::FrameCounts;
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
    }

    impl MessageLink for FakeLink {
        fn send(&mut self, m: &Message, _: u64) -> Result<usize, SerialError> {
            self.sent.push(*m);
            Ok(1)
        }
        fn receive_until(&mut self, deadline_ns: u64) -> Result<Option<Message>, SerialError> {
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
        let scenario = Config::default().scenario("<test>").expect("scenario");
        let options = BoardOptions {
            role,
            link: "serial:/dev/fake".parse().expect("spec"),
            extended: false,
            pace: false,
        };
        let now = Arc::new(AtomicU64::new(1_000_000_000));
        let clock = FakeClock(Arc::clone(&now));
        let mut link = FakeLink {
            now: Arc::clone(&now),
            inbox: script.into(),
            sent: Vec::new(),
        };
        let mut board = Board {
            options: &options,
            scenario: &scenario,
            clock: &clock,
            link: &mut link,
            session: None,
            runs: 0,
            last_sent_ns: 0,
        };
        for _ in 0..polls {
            board.poll().expect("the fake link never fails");
        }
        (link.sent, now.load(Ordering::Relaxed))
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
