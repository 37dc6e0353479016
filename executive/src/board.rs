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
/// the session up and waits for a new `HELLO`.
pub const SESSION_TIMEOUT: Duration = Duration::from_secs(2);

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

/// One session: the side it runs, its precision, when the host last spoke.
struct Session {
    side: Side,
    precision: Precision,
    last_heard_ns: u64,
}

/// The board between sessions and in one.
struct Board<'a, C: Clock> {
    options: &'a BoardOptions,
    scenario: &'a Scenario,
    clock: &'a C,
    link: &'a mut dyn MessageLink,
    session: Option<Session>,
    runs: u64,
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
            let message = match self.link.receive_until(self.reply_by()) {
                Ok(m) => m,
                // The host closed its end between runs: wait for the next one.
                Err(SerialError::Disconnected { .. }) if self.options.link.is_pty() => {
                    std::thread::sleep(Duration::from_millis(50));
                    continue;
                }
                Err(e) => return Err(e.into()),
            };
            let now = self.clock.now_ns();
            if self
                .session
                .as_ref()
                .is_some_and(|s| now.saturating_sub(s.last_heard_ns) > ns(SESSION_TIMEOUT))
            {
                eprintln!("octohil board: the host went silent; the session is over");
                self.session = None;
            }
            let Some(m) = message else { continue };
            self.answer(&m, now)?;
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
                self.link.send(&reply, self.reply_by())?;
                Ok(())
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
        self.link.send(&ack, self.reply_by())?;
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
        self.link.send(&answer, self.reply_by())?;
        Ok(())
    }

    /// A `WRENCH` to a plant board: the vehicle brought to this cycle, its
    /// true and measured `STATE` back.
    fn wrench(&mut self, m: &Message, w: &WrenchBody, rx_ns: u64) -> anyhow::Result<()> {
        let deadline = self.reply_by();
        let Some(session) = self.session.as_mut() else {
            return Ok(());
        };
        let Side::Plant(core) = &mut session.side else {
            return Ok(());
        };
        session.last_heard_ns = rx_ns;
        // The wrench of cycle k was applied over [t_{k-1}, t_k].
        let applied = plant::DualVector::from_array(w.wrench);
        core.integrate_to(u64::from(m.cycle), false, &applied);
        let truth = core.truth();
        let measured = core.measure(&truth);
        for (state, true_state) in [(truth, true), (measured, false)] {
            let answer = Message {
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
            };
            self.link.send(&answer, deadline)?;
        }
        Ok(())
    }
}
