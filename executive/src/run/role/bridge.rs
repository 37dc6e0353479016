//! The controller (or plant) process when that side of the loop is a flight
//! board: a bridge between the executive's shared memory and an octolink
//! link, through `io::link_channel` (the path the conformance suite tests).
//!
//! Owns the host's side of the protocol: the handshake (`HELLO`, retried
//! until the board answers or the start-up timeout), the first clock
//! offset (`TIME_SYNC`), and per cycle: the measured state out as `STATE`,
//! the board's `WRENCH` for that same cycle back, by a deadline. Answers
//! for other cycles are counted (lost, duplicated, stale, ahead) and never
//! applied. A cycle without an answer by the deadline publishes nothing:
//! the executive sees a late controller and applies its fallback policy, as
//! with any controller. A board that has sent nothing at all for the
//! supervision timeout, or that says `BYE`, ends the process with the
//! reason, and the executive stops the run: the line cannot tell a hung
//! board from a slow one, so silence is the only sign. Time comes through
//! the [`Clock`] it is given.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::{bail, Context as _};
use io::link::message::{Hello, HelloStatus, VERSION};
use io::link::serial::FrameCounts;
use io::link::session::{Arrival, Exchange, Liveness, Lockstep};
use io::link::{Body, Message, Precision, Role};
use io::link_channel::LinkChannel;
use io::serial::{End, MessageLink};
use io::spec::LinkSpec;
use io::transport::{Receiver as _, Sender as _};
use io::wire::{status, LinkCounts, LinkFigures, Release, StateMessage, WrenchMessage};

use super::options::RoleOptions;
use super::ports::{prepare_cycle_thread, say_ready, ControllerPorts, PlantPorts, POLL};
use crate::config::{Config, Scenario};
use crate::rt::alloc_count::{track_this_thread, SinceWarmup};
use crate::rt::Clock;

use io::clock::nanos as ns;

/// What the handshake threw away while it waited for its answer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Dropped {
    /// Messages that were not a `HELLO_ACK`.
    other_kind: u32,
    /// `HELLO_ACK`s for another session.
    other_session: u32,
    /// `HELLO_ACK`s whose `F32` flag disagreed with the precision asked.
    precision_flag: u32,
}

/// The `HELLO` of this run. Its flags stay clear, as v1 has them.
fn hello(
    role: Role,
    scenario: &Scenario,
    precision: Precision,
    session: u32,
) -> anyhow::Result<Message> {
    Ok(Message::outside_cycles(Body::Hello(Hello {
        version: VERSION,
        role,
        precision,
        rate_mhz: (scenario.rate_hz * 1000.0).round() as u32,
        planned_cycles: u32::try_from(scenario.cycles)
            .context("a link run has at most 2^32 cycles")?,
        session,
    })))
}

/// Says HELLO until the board accepts, refuses, or `timeout` passes. A
/// `HELLO_ACK` is taken with its `F32` flag clear or agreeing with the
/// precision asked; every answer dropped is counted and, if no board
/// accepts, said with its reason.
fn handshake(
    link: &mut dyn MessageLink,
    clock: &impl Clock,
    role: Role,
    scenario: &Scenario,
    precision: Precision,
    timeout: Duration,
) -> anyhow::Result<()> {
    let session = std::process::id() ^ (clock.now_ns() as u32);
    let hello = hello(role, scenario, precision, session)?;
    let frames_before = link.counts();
    let mut dropped = Dropped::default();
    let give_up = clock.now_ns().saturating_add(ns(timeout));
    while clock.now_ns() < give_up {
        link.send(&hello, clock.now_ns() + ns(POLL))?;
        let retry = (clock.now_ns() + ns(Duration::from_millis(200))).min(give_up);
        while let Some(m) = link.receive_until(retry)? {
            let Body::HelloAck(ack) = m.body else {
                dropped.other_kind += 1;
                continue;
            };
            if ack.session != session {
                dropped.other_session += 1;
            } else if m.precision != Precision::F64 && m.precision != precision {
                dropped.precision_flag += 1;
            } else {
                return accepted(
                    ack.status,
                    ack.version,
                    link.path(),
                    role,
                    precision,
                    scenario,
                );
            }
        }
    }
    bail!(
        "{}",
        unanswered(link, timeout, precision, dropped, &frames_before)
    )
}

/// The board's answer, as a result.
fn accepted(
    status: HelloStatus,
    version: u16,
    path: &str,
    role: Role,
    precision: Precision,
    scenario: &Scenario,
) -> anyhow::Result<()> {
    match status {
        HelloStatus::Accepted => Ok(()),
        HelloStatus::Version => {
            bail!("the board on {path} speaks protocol version {version}, not {VERSION}")
        }
        HelloStatus::Role => bail!("the board on {path} refuses the {role:?} role"),
        HelloStatus::Precision => bail!("the board on {path} refuses {precision:?} numbers"),
        HelloStatus::Rate => bail!(
            "the board on {path} refuses the rate {} Hz (its configuration has another)",
            scenario.rate_hz
        ),
        HelloStatus::Other(s) => bail!("the board on {path} refused the run (status {s})"),
    }
}

/// Why no board accepted: nothing came, or what came and was dropped.
fn unanswered(
    link: &dyn MessageLink,
    timeout: Duration,
    precision: Precision,
    dropped: Dropped,
    frames_before: &FrameCounts,
) -> String {
    let f = link.counts();
    let damaged = f.rejected().saturating_sub(frames_before.rejected());
    let (path, s) = (link.path(), timeout.as_secs_f64());
    if dropped == Dropped::default() && damaged == 0 {
        return format!(
            "no board answered on {path} within {s:.1} s (is `octohil board` running on the other end?)"
        );
    }
    let mut why = Vec::new();
    if dropped.precision_flag > 0 {
        why.push(format!(
            "{} HELLO_ACK with the F32 flag set where {} was asked",
            dropped.precision_flag,
            precision.as_str()
        ));
    }
    if dropped.other_session > 0 {
        why.push(format!(
            "{} HELLO_ACK for another session id",
            dropped.other_session
        ));
    }
    if dropped.other_kind > 0 {
        why.push(format!(
            "{} messages that were not HELLO_ACK",
            dropped.other_kind
        ));
    }
    if damaged > 0 {
        why.push(format!(
            "{damaged} damaged frames (crc {}, framing {}, oversize {}, malformed {})",
            f.crc - frames_before.crc,
            f.framing - frames_before.framing,
            f.oversize - frames_before.oversize,
            f.malformed - frames_before.malformed
        ));
    }
    format!(
        "no board accepted the run on {path} within {s:.1} s; the host dropped what it got: {}",
        why.join("; ")
    )
}

/// Three clock probes; the one with the shortest round trip gives the
/// offset (the least queueing, so the most symmetric).
fn first_offset(
    link: &mut dyn MessageLink,
    clock: &impl Clock,
) -> anyhow::Result<Option<Exchange>> {
    let mut best: Option<Exchange> = None;
    for i in 0..3 {
        let t1 = clock.now_ns();
        let probe = Message {
            cycle: i,
            precision: Precision::F64,
            fallback: false,
            body: Body::TimeSync { t1 },
        };
        link.send(&probe, clock.now_ns() + ns(POLL))?;
        let deadline = clock.now_ns() + ns(POLL);
        while let Some(m) = link.receive_until(deadline)? {
            let Body::TimeSyncReply { t1: echo, t2, t3 } = m.body else {
                continue;
            };
            if echo != t1 {
                continue;
            }
            if let Some(e) = Exchange::measure(t1, t2, t3, clock.now_ns()) {
                if best.is_none_or(|b| e.round_trip_ns < b.round_trip_ns) {
                    best = Some(e);
                }
            }
            break;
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
    clock: &impl Clock,
) -> anyhow::Result<LinkChannel> {
    let mut link = spec.open(End::Host)?;
    if options.link_pace {
        link.set_pace(spec.baud());
    }
    let timeout = Duration::from_secs_f64(0.8 * config.executive.startup_timeout_s);
    handshake(
        link.as_mut(),
        clock,
        role,
        scenario,
        options.link_precision,
        timeout,
    )?;
    match first_offset(link.as_mut(), clock)? {
        Some(e) => eprintln!(
            "octohil {}: board on {} ready: round trip {:.1} us, clock offset {} ns",
            role.as_str(),
            link.path(),
            e.round_trip_ns as f64 / 1e3,
            e.offset_ns
        ),
        None => eprintln!(
            "octohil {}: board on {} ready (no time-sync reply)",
            role.as_str(),
            link.path()
        ),
    }
    Ok(LinkChannel::new(link, options.link_precision, POLL))
}

/// The exchange's figures and the link's counts, for the wire message.
fn figures(exchange: Option<Exchange>, lockstep: &Lockstep, link: &dyn MessageLink) -> LinkFigures {
    let c = lockstep.counts();
    let f = link.counts();
    let n = |x: u64| u32::try_from(x).unwrap_or(u32::MAX);
    LinkFigures {
        round_trip_ns: exchange.map_or(0, |e| e.round_trip_ns),
        offset_ns: exchange.map_or(0, |e| e.offset_ns),
        counts: LinkCounts {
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
fn finish(role: Role, channel: &mut LinkChannel, lockstep: &Lockstep, failed: bool) {
    let bye = Message::outside_cycles(Body::Bye {
        reason: u8::from(failed) * 2,
    });
    let _ = channel.link().send(&bye, io::clock::after(POLL));
    let c = lockstep.counts();
    let link = channel.link_ref();
    let f = link.counts();
    eprintln!(
        "octohil {}: link {}: answers {} lost {} duplicated {} stale {} ahead {}; frames rejected {} (crc {}, framing {}, oversize {}, malformed {})",
        role.as_str(),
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

/// A `HEARTBEAT` in a run, for a link that has had nothing else to carry
/// for a poll (io/PROTOCOL.md, "Sessions").
fn heartbeat(link: &mut dyn MessageLink, clock: &impl Clock) -> anyhow::Result<()> {
    let beat = Body::Heartbeat {
        clock_ns: clock.now_ns(),
        status: 1,
    };
    link.send(&Message::outside_cycles(beat), clock.now_ns() + ns(POLL))?;
    Ok(())
}

fn cycle32(cycle: u64) -> anyhow::Result<u32> {
    u32::try_from(cycle).context("cycle beyond 2^32")
}

/// What the controller bridge keeps across cycles.
struct ControllerBridge<'a, C: Clock> {
    channel: LinkChannel,
    clock: &'a C,
    lockstep: Lockstep,
    answer_within_ns: u64,
    late_sends: u64,
    /// How long the board has been silent, and how long it may be before
    /// it counts as gone (the supervision timeout).
    liveness: Liveness,
    silent_within_ns: u64,
}

impl<C: Clock> ControllerBridge<'_, C> {
    /// One cycle: the state out, the board's wrench for it back by the
    /// deadline; `None` when there is nothing to publish (too late to send,
    /// or no answer in time).
    fn cycle(
        &mut self,
        state: &StateMessage,
        allocations: u64,
    ) -> anyhow::Result<Option<WrenchMessage>> {
        let received_ns = self.clock.now_ns();
        let deadline = received_ns + self.answer_within_ns;
        let cycle = cycle32(state.cycle)?;
        let t1 = self.clock.now_ns();
        // What was heard up to the last cycle is a sign of life before now.
        self.liveness.silent_ns(self.channel.heard(), t1);
        // FALLBACK rides on this cycle's STATE: the wrench applied over the
        // last cycle was the host's, not the board's (io/PROTOCOL.md).
        let out = StateMessage {
            cycle: state.cycle,
            status: state.status & status::FALLBACK,
            sent_ns: t1,
            state: state.state,
            ..StateMessage::default()
        };
        match self.channel.send_by(&out, deadline) {
            Ok(_) => {}
            // Too late to send this cycle's state (the bridge woke late, or
            // the line is full): this cycle goes unanswered, and the
            // executive applies its fallback. The next cycle tries again.
            Err(io::serial::SerialError::WriteTimeout { .. }) => {
                self.late_sends += 1;
                return Ok(None);
            }
            Err(e) => return Err(e.into()),
        }
        let (w, t4) = loop {
            let Some(w): Option<WrenchMessage> = self.channel.receive_until(deadline)? else {
                self.board_alive()?;
                return Ok(None);
            };
            if self.lockstep.classify(cycle, cycle32(w.cycle)?) == Arrival::Current {
                break (w, self.clock.now_ns());
            }
        };
        let exchange = Exchange::measure(t1, w.state_received_ns, w.sent_ns, t4);
        let mut message = WrenchMessage {
            cycle: state.cycle,
            status: w.status & status::EXTENDED,
            allocations: u32::try_from(allocations).unwrap_or(u32::MAX),
            state_received_ns: received_ns,
            sent_ns: 0,
            wrench: w.wrench,
            unsaturated: w.unsaturated,
            surface: w.surface,
            link: figures(exchange, &self.lockstep, self.channel.link_ref()),
            ..WrenchMessage::default()
        };
        if message.wrench != message.unsaturated {
            message.status |= status::SATURATED;
        }
        message.sent_ns = self.clock.now_ns();
        Ok(Some(message))
    }

    /// After a cycle went unanswered: an error once the board has sent
    /// nothing at all (no answer, no heartbeat) for the supervision
    /// timeout. Without it a board that hangs or dies where the line cannot
    /// tell (CAN, a UART) would cost every cycle its wait: in lockstep the
    /// supervision timeout each, a 2-s run turned into half an hour.
    fn board_alive(&mut self) -> anyhow::Result<()> {
        let silent = self
            .liveness
            .silent_ns(self.channel.heard(), self.clock.now_ns());
        if silent >= self.silent_within_ns {
            bail!(
                "the board on {} has sent nothing for {:.1} s (the supervision timeout is {:.1} s): it has hung, died or lost the line",
                self.channel.link_ref().path(),
                silent as f64 / 1e9,
                self.silent_within_ns as f64 / 1e9
            );
        }
        Ok(())
    }
}

/// The controller process when the controller is a board: runs the bridge
/// until the executive stops it.
pub fn controller(
    options: &RoleOptions,
    spec: &LinkSpec,
    config: &Config,
    scenario: &Scenario,
    stop: &AtomicBool,
    clock: &impl Clock,
) -> anyhow::Result<()> {
    let exec = &config.executive;
    // The ports and the thread first: opening the ports and locking memory
    // can take seconds on a loaded host, and once the board has accepted,
    // the host must keep talking (a board ends a session it has not heard
    // from for 2 s).
    let mut ports = ControllerPorts::open(options)?;
    prepare_cycle_thread("controller", options);
    let channel = connect(options, spec, config, scenario, Role::Controller, clock)?;
    say_ready()?;
    // How long the board has to answer: the executive's own deadline in
    // real time, the supervision timeout with --afap (no deadlines).
    let answer_within_s = if options.yield_wait {
        exec.supervision_timeout_s
    } else {
        exec.deadline_fraction / scenario.rate_hz
    };
    let mut bridge = ControllerBridge {
        liveness: Liveness::new(channel.heard(), clock.now_ns()),
        silent_within_ns: ns(Duration::from_secs_f64(exec.supervision_timeout_s)),
        channel,
        clock,
        lockstep: Lockstep::new(),
        answer_within_ns: ns(Duration::from_secs_f64(answer_within_s)),
        late_sends: 0,
    };
    let mut allocations = SinceWarmup::default();
    track_this_thread();
    let mut serve = || -> anyhow::Result<()> {
        // While the executive has no state for it (its other processes are
        // starting), the board hears a HEARTBEAT every POLL (100 ms).
        loop {
            let channel = &mut bridge.channel;
            let mut beat = || heartbeat(channel.link(), clock);
            let Some(state) = ports.next_state_or_idle(stop, &mut beat)? else {
                break;
            };
            allocations.at_cycle(state.cycle);
            if let Some(m) = bridge.cycle(&state, allocations.allocations())? {
                ports.wrench_out.send(&m)?;
            }
        }
        Ok(())
    };
    let result = serve();
    if bridge.late_sends > 0 {
        eprintln!(
            "octohil controller: {} states were too late to send",
            bridge.late_sends
        );
    }
    finish(
        Role::Controller,
        &mut bridge.channel,
        &bridge.lockstep,
        result.is_err(),
    );
    result
}

/// One plant cycle over the link: the applied wrench out, the board's true
/// and measured states of that cycle back, with the link's figures.
fn plant_cycle(
    channel: &mut LinkChannel,
    lockstep: &mut Lockstep,
    clock: &impl Clock,
    release: &Release,
    answer_within_ns: u64,
) -> anyhow::Result<(StateMessage, StateMessage, LinkFigures)> {
    let cycle = cycle32(release.cycle)?;
    let deadline = clock.now_ns() + answer_within_ns;
    let out = WrenchMessage {
        cycle: release.cycle,
        status: release.status & status::FALLBACK,
        sent_ns: clock.now_ns(),
        wrench: release.applied,
        ..WrenchMessage::default()
    };
    let t1 = clock.now_ns();
    channel.send_by(&out, deadline)?;
    let (mut truth, mut measured) = (None, None);
    while truth.is_none() || measured.is_none() {
        let Some(s): Option<StateMessage> = channel.receive_until(deadline)? else {
            bail!(
                "the board on {} sent no state for cycle {cycle} within {:.1} s",
                channel.link_ref().path(),
                answer_within_ns as f64 / 1e9
            );
        };
        let got = cycle32(s.cycle)?;
        if got != cycle {
            lockstep.classify(cycle, got);
        } else if s.status & status::TRUTH != 0 {
            truth = Some(s);
        } else {
            lockstep.classify(cycle, got);
            measured = Some((s, channel.last_time()));
        }
    }
    let t4 = clock.now_ns();
    let (truth, (measured, time)) = (truth.unwrap_or_default(), measured.unwrap_or_default());
    // The exchange: the wrench out at t1, the measured state (sent after
    // the truth) back at t4.
    let exchange = time.and_then(|t| Exchange::measure(t1, t.rx_ns, t.tx_ns, t4));
    Ok((
        truth,
        measured,
        figures(exchange, lockstep, channel.link_ref()),
    ))
}

/// The plant process when the plant is a flight board: each release goes
/// out as `WRENCH` (the wrench applied over the last cycle), and the board's
/// true and measured `STATE` of that cycle come back and are published as
/// the plant's. Waits are bounded by the supervision timeout, as the
/// executive's wait for the plant is; a board that stops answering ends
/// the process, and the executive stops the run (`plant_lost`).
pub fn plant(
    options: &RoleOptions,
    spec: &LinkSpec,
    config: &Config,
    scenario: &Scenario,
    stop: &AtomicBool,
    clock: &impl Clock,
) -> anyhow::Result<()> {
    // The ports and the thread first, as for the controller board.
    let mut ports = PlantPorts::open(options)?;
    prepare_cycle_thread("plant", options);
    let mut channel = connect(options, spec, config, scenario, Role::Plant, clock)?;
    say_ready()?;
    let answer_within_ns = ns(Duration::from_secs_f64(
        config.executive.supervision_timeout_s,
    ));
    let mut lockstep = Lockstep::new();
    let mut allocations = SinceWarmup::default();
    track_this_thread();
    let mut serve = || -> anyhow::Result<()> {
        let mut next_cycle = 0u64;
        loop {
            let mut beat = || heartbeat(channel.link(), clock);
            let Some(release) = ports.next_release_or_idle(next_cycle, stop, &mut beat)? else {
                break;
            };
            allocations.at_cycle(release.cycle);
            let (truth, measured, link) = plant_cycle(
                &mut channel,
                &mut lockstep,
                clock,
                &release,
                answer_within_ns,
            )?;
            let allocated = u32::try_from(allocations.allocations()).unwrap_or(u32::MAX);
            for (s, out, bits) in [
                (truth, &mut ports.truth_out, status::TRUTH),
                (
                    measured,
                    &mut ports.state_out,
                    release.status & status::FALLBACK,
                ),
            ] {
                out.send(&StateMessage {
                    cycle: release.cycle,
                    status: bits,
                    allocations: allocated,
                    sent_ns: clock.now_ns(),
                    state: s.state,
                    link,
                    ..StateMessage::default()
                })?;
            }
            next_cycle = release.cycle + 1;
        }
        Ok(())
    };
    let result = serve();
    finish(Role::Plant, &mut channel, &lockstep, result.is_err());
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use io::link::message::{flags, HelloAck};
    use io::link::serial::{frame_bytes, FrameDecoder};
    use io::serial::{Port, SerialLink};

    /// How a fake board answers a `HELLO`.
    #[derive(Clone, Copy)]
    struct Answer {
        flags: u8,
        session_offset: u32,
    }

    /// A board on a new pty that answers the first `HELLO` once, marking
    /// its `HELLO_ACK` with `flags`, as a board written from the spec may.
    fn fake_board(answer: Answer) -> (String, std::thread::JoinHandle<()>) {
        let mut port = Port::open_pty().expect("pty");
        let path = port.path().to_string();
        let board = std::thread::spawn(move || {
            let mut decoder = FrameDecoder::new();
            let give_up = io::clock::after(Duration::from_secs(5));
            while let Ok(Some(b)) = port.next_byte(give_up) {
                let Some(Ok(m)) = decoder.push(b) else {
                    continue;
                };
                let Body::Hello(h) = m.body else { continue };
                let mut ack = HelloAck::answering(&h, h.role, HelloStatus::Accepted);
                ack.session = ack.session.wrapping_add(answer.session_offset);
                let ack = Message::outside_cycles(Body::HelloAck(ack));
                let mut raw = [0u8; 64];
                let n = ack.encode(&mut raw).expect("encode");
                raw[1] = answer.flags;
                let mut frame = [0u8; 128];
                let len = frame_bytes(&raw[..n], &mut frame).expect("frame");
                let _ = port.write_all(&frame[..len], io::clock::after(POLL));
                // Keep the line up a while so the host reads the answer.
                std::thread::sleep(Duration::from_millis(400));
                return;
            }
        });
        (path, board)
    }

    fn greet(path: &str, precision: Precision) -> anyhow::Result<()> {
        let scenario = Config::default().scenario("<test>").expect("scenario");
        let mut link = SerialLink::open(path, 921_600).expect("open the pty");
        handshake(
            &mut link,
            &crate::rt::MonotonicClock,
            Role::Controller,
            &scenario,
            precision,
            Duration::from_millis(300),
        )
    }

    #[test]
    fn an_ack_marked_f32_is_taken_when_f32_was_asked() {
        let (path, board) = fake_board(Answer {
            flags: flags::F32,
            session_offset: 0,
        });
        greet(&path, Precision::F32).expect("accepted");
        board.join().expect("board");
    }

    #[test]
    fn an_ack_with_its_flags_clear_is_taken_whatever_was_asked() {
        for precision in [Precision::F64, Precision::F32] {
            let (path, board) = fake_board(Answer {
                flags: 0,
                session_offset: 0,
            });
            greet(&path, precision).expect("accepted");
            board.join().expect("board");
        }
    }

    #[test]
    fn an_ack_dropped_for_its_f32_flag_is_said_instead_of_no_board_answered() {
        let (path, board) = fake_board(Answer {
            flags: flags::F32,
            session_offset: 0,
        });
        let e = greet(&path, Precision::F64).expect_err("refused");
        let e = format!("{e:#}");
        assert!(
            e.contains("1 HELLO_ACK with the F32 flag set where f64 was asked"),
            "{e}"
        );
        assert!(!e.contains("no board answered"), "{e}");
        board.join().expect("board");
    }

    #[test]
    fn an_ack_for_another_session_is_said() {
        let (path, board) = fake_board(Answer {
            flags: 0,
            session_offset: 1,
        });
        let e = format!("{:#}", greet(&path, Precision::F64).expect_err("refused"));
        assert!(e.contains("1 HELLO_ACK for another session id"), "{e}");
        board.join().expect("board");
    }

    #[test]
    fn a_board_that_sends_garbage_is_said_to_send_damaged_frames() {
        let mut port = Port::open_pty().expect("pty");
        let path = port.path().to_string();
        let board = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(50));
            // A frame whose CRC cannot match, then silence.
            let _ = port.write_all(&[1, 2, 3, 4, 5, 6, 7, 0], io::clock::after(POLL));
            std::thread::sleep(Duration::from_millis(400));
        });
        let e = format!("{:#}", greet(&path, Precision::F64).expect_err("refused"));
        assert!(e.contains("damaged frames"), "{e}");
        board.join().expect("board");
    }

    #[test]
    fn the_state_after_a_fallback_carries_fallback_to_the_board() {
        let mut board = SerialLink::open_pty().expect("pty");
        let host = SerialLink::open(board.path(), 921_600).expect("open the pty");
        let seen = std::thread::spawn(move || {
            let mut flags = Vec::new();
            let give_up = io::clock::after(Duration::from_secs(5));
            while flags.len() < 2 {
                let Ok(Some(m)) = board.receive_until(give_up) else {
                    break;
                };
                let Body::State(_) = m.body else { continue };
                flags.push(m.fallback);
                let answer = Message {
                    cycle: m.cycle,
                    precision: Precision::F64,
                    fallback: false,
                    body: Body::Wrench(io::link::WrenchBody {
                        time: io::link::TimeBlock { rx_ns: 1, tx_ns: 2 },
                        wrench: [0.0, 0.0, 12.0, 0.0, 0.0, 0.0],
                        extended: None,
                    }),
                };
                let _ = board.send(&answer, io::clock::after(POLL));
            }
            // Keep the line up while the host reads the last answer.
            std::thread::sleep(Duration::from_millis(300));
            flags
        });
        let mut bridge = ControllerBridge {
            channel: LinkChannel::new(Box::new(host), Precision::F64, POLL),
            clock: &crate::rt::MonotonicClock,
            lockstep: Lockstep::new(),
            answer_within_ns: ns(Duration::from_secs(2)),
            late_sends: 0,
            liveness: Liveness::new(0, io::clock::monotonic_ns()),
            silent_within_ns: ns(Duration::from_secs(2)),
        };
        for (cycle, bits) in [(3, status::FALLBACK), (4, status::OK)] {
            let state = StateMessage {
                cycle,
                status: bits,
                ..StateMessage::default()
            };
            let w = bridge
                .cycle(&state, 0)
                .expect("no link error")
                .expect("answered");
            assert_eq!((w.cycle, w.wrench[2]), (cycle, 12.0));
        }
        assert_eq!(seen.join().expect("board"), [true, false]);
    }
}
