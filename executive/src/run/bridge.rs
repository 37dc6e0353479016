//! The controller (or plant) process when that side of the loop is a flight
//! board: a bridge between the executive's shared memory and an octolink
//! link.
//!
//! Owns the host's side of the protocol: the handshake (`HELLO`, retried
//! until the board answers or the start-up timeout), the first clock
//! offset (`TIME_SYNC`), and per cycle: the measured state out as `STATE`,
//! the board's `WRENCH` for that same cycle back, by a deadline. Answers
//! for other cycles are counted (lost, duplicated, stale, ahead) and never
//! applied. A cycle without an answer by the deadline publishes nothing:
//! the executive sees a late controller and applies its fallback policy, as
//! with any controller. The executive and its supervision are unchanged.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::{bail, Context as _};
use io::link::message::{Hello, ACK_OK, VERSION};
use io::link::session::{Arrival, Exchange, Lockstep};
use io::link::{Body, Message, Precision, Role, TimeBlock};
use io::serial::{End, MessageLink};
use io::spec::LinkSpec;
use io::transport::Sender as _;
use io::wire::{status, StateMessage, WrenchMessage};

use super::roles::{announce, ControllerPorts, PlantPorts, RoleOptions};
use crate::board::state_body;
use crate::config::{Config, Scenario};
use crate::rt::alloc_count::{track_this_thread, SinceWarmup};
use crate::rt::monotonic_ns;

const POLL: Duration = Duration::from_millis(100);

/// Says HELLO until the board accepts, refuses, or `timeout` passes.
fn handshake(
    link: &mut dyn MessageLink,
    role: Role,
    scenario: &Scenario,
    precision: Precision,
    timeout: Duration,
) -> anyhow::Result<()> {
    let session = std::process::id() ^ (monotonic_ns() as u32);
    let hello = Message {
        cycle: 0,
        precision: Precision::F64,
        fallback: false,
        body: Body::Hello(Hello {
            version: VERSION,
            role,
            precision,
            rate_mhz: (scenario.rate_hz * 1000.0).round() as u32,
            planned_cycles: u32::try_from(scenario.cycles)
                .context("a link run has at most 2^32 cycles")?,
            session,
        }),
    };
    let give_up = io::clock::after(timeout);
    while monotonic_ns() < give_up {
        link.send(&hello, io::clock::after(POLL))?;
        let retry = io::clock::after(Duration::from_millis(200)).min(give_up);
        while let Some(m) = link.receive_until(retry)? {
            let Body::HelloAck(ack) = m.body else {
                continue;
            };
            if ack.session != session {
                continue;
            }
            match ack.status {
                ACK_OK => return Ok(()),
                1 => bail!(
                    "the board on {} speaks protocol version {}, not {VERSION}",
                    link.path(),
                    ack.version
                ),
                2 => bail!("the board on {} refuses the {role:?} role", link.path()),
                3 => bail!("the board on {} refuses {precision:?} numbers", link.path()),
                4 => bail!(
                    "the board on {} refuses the rate {} Hz (its configuration has another)",
                    link.path(),
                    scenario.rate_hz
                ),
                s => bail!("the board on {} refused the run (status {s})", link.path()),
            }
        }
    }
    bail!(
        "no board answered on {} within {:.1} s (is `octohil board` running on the other end?)",
        link.path(),
        timeout.as_secs_f64()
    )
}

/// Three clock probes; the one with the shortest round trip gives the
/// offset (the least queueing, so the most symmetric).
fn first_offset(link: &mut dyn MessageLink) -> anyhow::Result<Option<Exchange>> {
    let mut best: Option<Exchange> = None;
    for i in 0..3 {
        let t1 = monotonic_ns();
        link.send(
            &Message {
                cycle: i,
                precision: Precision::F64,
                fallback: false,
                body: Body::TimeSync { t1 },
            },
            io::clock::after(POLL),
        )?;
        let deadline = io::clock::after(POLL);
        while let Some(m) = link.receive_until(deadline)? {
            if let Body::TimeSyncReply { t1: echo, t2, t3 } = m.body {
                if echo == t1 {
                    let e = Exchange::measure(t1, t2, t3, monotonic_ns());
                    if let Some(e) = e {
                        if best.is_none_or(|b| e.round_trip_ns < b.round_trip_ns) {
                            best = Some(e);
                        }
                    }
                    break;
                }
            }
        }
    }
    Ok(best)
}

/// Opens the host's end of `spec` and greets the board as `role`, giving up
/// a little before the executive's start-up timeout (so the reason printed
/// is this one, not a bare "not ready"); prints the first clock offset.
fn connect(
    options: &RoleOptions,
    spec: &LinkSpec,
    config: &Config,
    scenario: &Scenario,
    role: Role,
) -> anyhow::Result<Box<dyn MessageLink>> {
    let mut link = spec.open(End::Host)?;
    if options.link_pace {
        link.set_pace(spec.baud());
    }
    handshake(
        link.as_mut(),
        role,
        scenario,
        options.link_precision,
        Duration::from_secs_f64(0.8 * config.executive.startup_timeout_s),
    )?;
    let who = match role {
        Role::Controller => "controller",
        Role::Plant => "plant",
    };
    match first_offset(link.as_mut())? {
        Some(e) => eprintln!(
            "octohil {who}: board on {} ready: round trip {:.1} us, clock offset {} ns",
            link.path(),
            e.round_trip_ns as f64 / 1e3,
            e.offset_ns
        ),
        None => eprintln!(
            "octohil {who}: board on {} ready (no time-sync reply)",
            link.path()
        ),
    }
    Ok(link)
}

/// The exchange's figures and the link's counts, for the wire message.
fn figures(
    exchange: Option<Exchange>,
    lockstep: &Lockstep,
    link: &dyn MessageLink,
) -> io::wire::LinkFigures {
    let c = lockstep.counts();
    let f = link.counts();
    let n = |x: u64| u32::try_from(x).unwrap_or(u32::MAX);
    io::wire::LinkFigures {
        round_trip_ns: exchange.map_or(0, |e| e.round_trip_ns),
        offset_ns: exchange.map_or(0, |e| e.offset_ns),
        counts: io::wire::LinkCounts {
            lost: n(c.lost),
            duplicated: n(c.duplicated),
            stale: n(c.stale),
            ahead: n(c.ahead),
            crc: n(f.crc),
            framing: n(f.framing),
            oversize: n(f.oversize),
            malformed: n(f.malformed),
        },
    }
}

/// Ends the session (`BYE`) and says what the link counted.
fn finish(who: &str, link: &mut dyn MessageLink, lockstep: &Lockstep, failed: bool) {
    let _ = link.send(
        &Message {
            cycle: 0,
            precision: Precision::F64,
            fallback: false,
            body: Body::Bye {
                reason: u8::from(failed) * 2,
            },
        },
        io::clock::after(POLL),
    );
    let c = lockstep.counts();
    let f = link.counts();
    eprintln!(
        "octohil {who}: link {}: answers {} lost {} duplicated {} stale {} ahead {}; frames rejected {} (crc {}, framing {}, oversize {}, malformed {})",
        link.path(),
        c.current,
        c.lost,
        c.duplicated,
        c.stale,
        c.ahead,
        f.rejected(),
        f.crc,
        f.framing,
        f.oversize,
        f.malformed
    );
}

/// Runs the bridge until the executive stops it.
pub fn bridge_main(
    options: &RoleOptions,
    spec: &LinkSpec,
    config: &Config,
    scenario: &Scenario,
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    let exec = &config.executive;
    let mut link = connect(options, spec, config, scenario, Role::Controller)?;

    let mut ports = ControllerPorts::open(options)?;
    announce("controller", options)?;

    // How long the board has to answer: the executive's own deadline in
    // real time, the supervision timeout with --afap (no deadlines).
    let period = Duration::from_secs_f64(1.0 / scenario.rate_hz);
    let answer_within = if options.yield_wait {
        Duration::from_secs_f64(exec.supervision_timeout_s)
    } else {
        period.mul_f64(exec.deadline_fraction)
    };
    let mut lockstep = Lockstep::new();
    let mut late_sends = 0u64;
    let mut allocations = SinceWarmup::default();
    track_this_thread();
    let result = (|| -> anyhow::Result<()> {
        while let Some(state) = ports.next_state(stop)? {
            let received_ns = monotonic_ns();
            let deadline = io::clock::after(answer_within);
            allocations.at_cycle(state.cycle);
            let cycle = u32::try_from(state.cycle).context("cycle beyond 2^32")?;
            let t1 = monotonic_ns();
            let out = Message {
                cycle,
                precision: options.link_precision,
                fallback: false,
                body: Body::State(state_body(
                    &state.state,
                    TimeBlock {
                        rx_ns: 0,
                        tx_ns: t1,
                    },
                    false,
                )),
            };
            match link.send(&out, deadline) {
                Ok(_) => {}
                // Too late to send this cycle's state (the bridge woke late,
                // or the line is full): this cycle goes unanswered, and the
                // executive applies its fallback. The next cycle tries again.
                Err(io::serial::SerialError::WriteTimeout { .. }) => {
                    late_sends += 1;
                    continue;
                }
                Err(e) => return Err(e.into()),
            }
            let answer = loop {
                let Some(m) = link.receive_until(deadline)? else {
                    break None;
                };
                let Body::Wrench(w) = m.body else { continue };
                if lockstep.classify(cycle, m.cycle) == Arrival::Current {
                    break Some((w, monotonic_ns()));
                }
            };
            // No answer by the deadline: publish nothing; the executive
            // counts a late controller and applies its fallback.
            let Some((w, t4)) = answer else { continue };
            let exchange = Exchange::measure(t1, w.time.rx_ns, w.time.tx_ns, t4);
            let (unsaturated, surface) = w.extended.unwrap_or((w.wrench, [0.0; 6]));
            let link_figures = figures(exchange, &lockstep, link.as_ref());
            let mut message = WrenchMessage {
                cycle: state.cycle,
                status: status::OK,
                allocations: u32::try_from(allocations.allocations()).unwrap_or(u32::MAX),
                state_received_ns: received_ns,
                sent_ns: 0,
                wrench: w.wrench,
                unsaturated,
                surface,
                link: link_figures,
            };
            if message.wrench != message.unsaturated {
                message.status |= status::SATURATED;
            }
            message.sent_ns = monotonic_ns();
            ports.wrench_out.send(&message)?;
        }
        Ok(())
    })();
    if late_sends > 0 {
        eprintln!("octohil controller: {late_sends} states were too late to send");
    }
    finish("controller", link.as_mut(), &lockstep, result.is_err());
    result
}

/// The plant process when the plant is a flight board: each release goes
/// out as `WRENCH` (the wrench applied over the last cycle), and the board's
/// true and measured `STATE` of that cycle come back and are published as
/// the plant's. Waits are bounded by the supervision timeout, as the
/// executive's wait for the plant is; a board that stops answering ends
/// the process, and the executive stops the run (`plant_lost`).
pub fn plant_bridge_main(
    options: &RoleOptions,
    spec: &LinkSpec,
    config: &Config,
    scenario: &Scenario,
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    use io::link::WrenchBody;
    let exec = &config.executive;
    let mut link = connect(options, spec, config, scenario, Role::Plant)?;
    let mut ports = PlantPorts::open(options)?;
    announce("plant", options)?;

    let answer_within = Duration::from_secs_f64(exec.supervision_timeout_s);
    let mut lockstep = Lockstep::new();
    let mut allocations = SinceWarmup::default();
    track_this_thread();
    let result = (|| -> anyhow::Result<()> {
        let mut next_cycle = 0u64;
        while let Some(release) = ports.next_release(next_cycle, stop)? {
            allocations.at_cycle(release.cycle);
            let cycle = u32::try_from(release.cycle).context("cycle beyond 2^32")?;
            let deadline = io::clock::after(answer_within);
            let out = Message {
                cycle,
                precision: options.link_precision,
                fallback: release.status & status::FALLBACK != 0,
                body: Body::Wrench(WrenchBody {
                    time: TimeBlock {
                        rx_ns: 0,
                        tx_ns: monotonic_ns(),
                    },
                    wrench: release.applied,
                    extended: None,
                }),
            };
            let t1 = monotonic_ns();
            link.send(&out, deadline)?;
            let (mut truth, mut measured) = (None, None);
            while truth.is_none() || measured.is_none() {
                let Some(m) = link.receive_until(deadline)? else {
                    bail!(
                        "the board on {} sent no state for cycle {cycle} within {:.1} s",
                        link.path(),
                        answer_within.as_secs_f64()
                    );
                };
                let Body::State(s) = m.body else { continue };
                if m.cycle != cycle {
                    lockstep.classify(cycle, m.cycle);
                    continue;
                }
                if s.true_state {
                    truth = Some(s);
                } else {
                    lockstep.classify(cycle, m.cycle);
                    measured = Some(s);
                }
            }
            let t4 = monotonic_ns();
            let allocated = u32::try_from(allocations.allocations()).unwrap_or(u32::MAX);
            // The exchange: the wrench out at t1, the measured state (sent
            // after the truth) back at t4.
            let exchange =
                measured.and_then(|s| Exchange::measure(t1, s.time.rx_ns, s.time.tx_ns, t4));
            let link_figures = figures(exchange, &lockstep, link.as_ref());
            for (s, out, bits) in [
                (truth, &mut ports.truth_out, status::TRUTH),
                (measured, &mut ports.state_out, status::OK),
            ] {
                let s = s.unwrap_or_default();
                out.send(&StateMessage {
                    cycle: release.cycle,
                    status: bits,
                    allocations: allocated,
                    sent_ns: monotonic_ns(),
                    state: crate::board::vehicle_state(&s),
                    link: link_figures,
                })?;
            }
            next_cycle = release.cycle + 1;
        }
        Ok(())
    })();
    finish("plant", link.as_mut(), &lockstep, result.is_err());
    result
}
