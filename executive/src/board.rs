//! `octohil board`: a flight board, emulated. It runs one side of the loop
//! behind octolink exactly as firmware would, with the `no_std` codec
//! (`io::link`), and serves runs one after another until it is stopped.
//!
//! Owns the board's side of the protocol: the handshake, answering each
//! cycle's message, time-sync replies, the end of a session. The host side
//! (the link bridge in the controller process) is `run::roles`'.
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
use io::serial::{End, SerialError};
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
    let rate_mhz = (scenario.rate_hz * 1000.0).round() as u32;
    let clock = MonotonicClock;
    let reply_within = ns(Duration::from_millis(100));
    let mut session: Option<(Side, Precision, u64)> = None;
    let mut runs = 0u64;
    while !stop.load(Ordering::Relaxed) {
        let message = match link.receive_until(clock.now_ns() + reply_within) {
            Ok(m) => m,
            // The host closed its end between runs: wait for the next one.
            Err(SerialError::Disconnected { .. }) if options.link.is_pty() => {
                std::thread::sleep(Duration::from_millis(50));
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        let now = clock.now_ns();
        if let Some((_, _, last)) = &session {
            if now.saturating_sub(*last) > ns(SESSION_TIMEOUT) {
                eprintln!("octohil board: the host went silent; the session is over");
                session = None;
            }
        }
        let Some(m) = message else { continue };
        let rx_ns = clock.now_ns();
        match m.body {
            Body::Hello(h) => {
                let status = if h.version != VERSION {
                    HelloStatus::Version
                } else if h.role != options.role {
                    HelloStatus::Role
                } else if h.rate_mhz != rate_mhz {
                    HelloStatus::Rate
                } else {
                    HelloStatus::Accepted
                };
                let ack = Message {
                    cycle: 0,
                    precision: Precision::F64,
                    fallback: false,
                    body: Body::HelloAck(HelloAck {
                        version: VERSION,
                        role: options.role,
                        precision: h.precision,
                        session: h.session,
                        status,
                    }),
                };
                link.send(&ack, now + reply_within)?;
                if status == HelloStatus::Accepted {
                    runs += 1;
                    eprintln!(
                        "octohil board: run {runs}: {} cycles at {} Hz, {:?} numbers",
                        h.planned_cycles,
                        f64::from(h.rate_mhz) / 1000.0,
                        h.precision
                    );
                    let side = match options.role {
                        Role::Controller => Side::Controller(ControllerCore::new(scenario)),
                        Role::Plant => Side::Plant(PlantCore::new(scenario)),
                    };
                    session = Some((side, h.precision, now));
                } else {
                    eprintln!("octohil board: refused a run ({status:?}): {h:?}");
                }
            }
            Body::TimeSync { t1 } => {
                let reply = Message {
                    cycle: m.cycle,
                    precision: Precision::F64,
                    fallback: false,
                    body: Body::TimeSyncReply {
                        t1,
                        t2: rx_ns,
                        t3: clock.now_ns(),
                    },
                };
                link.send(&reply, now + reply_within)?;
            }
            Body::State(s) => {
                let Some((Side::Controller(core), precision, last)) = session.as_mut() else {
                    continue;
                };
                *last = now;
                if m.precision != *precision {
                    eprintln!("octohil board: a state in the wrong precision, ignored");
                    continue;
                }
                let measured = from_wire(&vehicle_state(&s));
                let command = core.update(u64::from(m.cycle), &measured);
                let answer = Message {
                    cycle: m.cycle,
                    precision: *precision,
                    fallback: false,
                    body: Body::Wrench(WrenchBody {
                        time: TimeBlock {
                            rx_ns,
                            tx_ns: clock.now_ns(),
                        },
                        wrench: command.wrench.to_array(),
                        extended: options
                            .extended
                            .then(|| (command.unsaturated.to_array(), command.surface.to_array())),
                    }),
                };
                link.send(&answer, now + reply_within)?;
            }
            Body::Wrench(w) => {
                let Some((Side::Plant(core), precision, last)) = session.as_mut() else {
                    continue;
                };
                *last = now;
                // The wrench of cycle k was applied over [t_{k-1}, t_k].
                let applied = plant::DualVector::from_array(w.wrench);
                core.integrate_to(u64::from(m.cycle), false, &applied);
                let truth = core.truth();
                let measured = core.measure(&truth);
                for (state, true_state) in [(truth, true), (measured, false)] {
                    let answer = Message {
                        cycle: m.cycle,
                        precision: *precision,
                        fallback: false,
                        body: Body::State(state_body(
                            &to_wire(&state),
                            TimeBlock {
                                rx_ns,
                                tx_ns: clock.now_ns(),
                            },
                            true_state,
                        )),
                    };
                    link.send(&answer, now + reply_within)?;
                }
            }
            Body::Bye { .. } => {
                if session.take().is_some() {
                    eprintln!("octohil board: run {runs} over");
                }
            }
            Body::Heartbeat { .. } | Body::HelloAck(_) | Body::TimeSyncReply { .. } => {}
        }
    }
    let c = link.counts();
    eprintln!(
        "octohil board: stopped after {runs} runs; frames ok {}, rejected {} (crc {}, framing {}, oversize {}, malformed {})",
        c.ok,
        c.rejected(),
        c.crc,
        c.framing,
        c.oversize,
        c.malformed
    );
    Ok(())
}
