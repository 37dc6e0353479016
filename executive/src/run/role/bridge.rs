//! The controller (or plant) process when that side of the loop is a flight
//! board: a bridge between the executive's shared memory and an octolink
//! link, through `io::link_channel` (the path the conformance suite tests).
//!
//! Starts the session through the one host session, `io::link::host` (the
//! `HELLO`, retried until the board answers or the start-up timeout, the
//! verdict on the ack, and the `TIME_SYNC` probes whose best gives the
//! first clock offset): that is the session's to decide, and this bridge
//! only gives it the link and the clock. Owns the rest of the host's side
//! of the protocol, per cycle: the measured state out as `STATE`,
//! the board's `WRENCH` for that same cycle back, by a deadline, the
//! request sent again every 100 ms of the wait (a lost frame then costs
//! 100 ms, not the wait, and the board keeps hearing the host). Answers
//! for other cycles, or in the other precision, are counted (lost,
//! duplicated, stale, ahead, malformed) and never applied. A cycle without
//! an answer by the deadline publishes nothing:
//! the executive sees a late controller and applies its fallback policy, as
//! with any controller. A board that has sent nothing at all for the
//! supervision timeout, or that says `BYE`, ends the process with the
//! reason, and the executive stops the run: the line cannot tell a hung
//! board from a slow one, so silence is the only sign. Time comes through
//! the [`Clock`] it is given.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::{bail, Context as _};
use io::link::host::{Dropped, Greeting, HelloError, HostSession, Mismatch, Plan};
use io::link::message::{Hello, VERSION};
use io::link::serial::FrameCounts;
use io::link::session::{Arrival, Exchange, Liveness, Lockstep, REQUEST_REPEAT_NS};
use io::link::{Body, Message, Precision, Role};
use io::link_channel::LinkChannel;
use io::over_link::OverLink;
use io::serial::{greet, End, MessageLink};
use io::spec::LinkSpec;
use io::transport::{Receiver as _, Sender as _};
use io::wire::{status, LinkCounts, LinkFigures, Release, StateMessage, WrenchMessage};

use super::options::RoleOptions;
use super::ports::{prepare_cycle_thread, say_ready, ControllerPorts, PlantPorts, POLL};
use crate::config::{Config, Scenario};
use crate::rt::alloc_count::{track_this_thread, SinceWarmup};
use crate::rt::Clock;

use io::clock::nanos as ns;

/// The `HELLO` of this run.
fn hello(
    role: Role,
    scenario: &Scenario,
    precision: Precision,
    session: u32,
) -> anyhow::Result<Hello> {
    Ok(Hello {
        version: VERSION,
        role,
        precision,
        rate_mhz: (scenario.rate_hz * 1000.0).round() as u32,
        planned_cycles: u32::try_from(scenario.cycles)
            .context("a link run has at most 2^32 cycles")?,
        session,
    })
}

/// Greets the board and probes its clock, as the one host session
/// (`io::link::host`) decides: `HELLO` until the board accepts, refuses,
/// or `timeout` passes; then the clock probes, each awaited [`POLL`]. An
/// ack that accepts a session other than the one asked is refused (the
/// board is told so with `BYE` 2); what was dropped while no ack came is
/// said with the reason.
fn handshake(
    link: &mut dyn MessageLink,
    clock: &impl Clock,
    role: Role,
    scenario: &Scenario,
    precision: Precision,
    timeout: Duration,
) -> anyhow::Result<Greeting> {
    let session = std::process::id() ^ (clock.now_ns() as u32);
    let plan = Plan {
        give_up_after_ns: ns(timeout),
        probe_wait_ns: Some(ns(POLL)),
        mismatch: Mismatch::Refuse,
    };
    let mut host = HostSession::new(
        hello(role, scenario, precision, session)?,
        plan,
        clock.now_ns(),
    );
    let frames_before = link.counts();
    match greet(link, clock, &mut host, ns(POLL))? {
        Ok(greeting) => Ok(greeting),
        Err(HelloError::Refused(why)) => bail!("the board on {} {why}", link.path()),
        Err(HelloError::Unanswered { dropped, .. }) => {
            bail!("{}", unanswered(link, timeout, dropped, &frames_before))
        }
    }
}

/// Why no board accepted: nothing came, or what came and was dropped.
fn unanswered(
    link: &dyn MessageLink,
    timeout: Duration,
    dropped: Dropped,
    frames_before: &FrameCounts,
) -> String {
    let f = link.counts();
    let damaged = f.rejected().saturating_sub(frames_before.rejected());
    let (path, s) = (link.path(), timeout.as_secs_f64());
    if dropped.is_empty() && damaged == 0 {
        return format!(
            "no board answered on {path} within {s:.1} s (is `octohil board` running on the other end?)"
        );
    }
    let mut why = dropped.to_string();
    if damaged > 0 {
        if !why.is_empty() {
            why.push_str("; ");
        }
        why.push_str(&format!(
            "{damaged} damaged frames (crc {}, framing {}, oversize {}, malformed {})",
            f.crc - frames_before.crc,
            f.framing - frames_before.framing,
            f.oversize - frames_before.oversize,
            f.malformed - frames_before.malformed
        ));
    }
    format!(
        "no board accepted the run on {path} within {s:.1} s; the host dropped what it got: {why}"
    )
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
    let greeting = handshake(
        link.as_mut(),
        clock,
        role,
        scenario,
        options.link_precision,
        timeout,
    )?;
    match greeting.offset() {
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
/// `malformed` counts, with the frames whose message was not one, the
/// answers refused for an `F32` flag that disagreed with the session's
/// precision (io/PROTOCOL.md, "Link counts").
fn figures(exchange: Option<Exchange>, lockstep: &Lockstep, channel: &LinkChannel) -> LinkFigures {
    let c = lockstep.counts();
    let f = channel.link_ref().counts();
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
            malformed: n(f.malformed.saturating_add(channel.wrong_precision())),
        },
    }
}

/// What a bridge did besides one request and one answer per cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Tally {
    /// Requests sent again while their answer was awaited.
    repeated: u64,
    /// Cycles whose request the line did not take by their deadline.
    late_sends: u64,
    /// Cycles the bridge never asked: it fell behind, and only the newest
    /// state goes to the board.
    skipped: u64,
}

/// Ends the session (`BYE`) and says what the link counted.
fn finish(role: Role, channel: &mut LinkChannel, lockstep: &Lockstep, tally: Tally, failed: bool) {
    let bye = Message::outside_cycles(Body::Bye {
        reason: u8::from(failed) * 2,
    });
    let _ = channel.link().send(&bye, io::clock::after(POLL));
    let c = lockstep.counts();
    let link = channel.link_ref();
    let f = link.counts();
    let wrong = channel.wrong_precision();
    eprintln!(
        "octohil {}: link {}: answers {} lost {} duplicated {} stale {} ahead {}; requests repeated {}; frames rejected {} (crc {}, framing {}, oversize {}, malformed {}, of which {wrong} in the wrong precision)",
        role.as_str(),
        link.path(),
        c.current,
        c.lost,
        c.duplicated,
        c.stale,
        c.ahead,
        tally.repeated,
        f.rejected() + wrong,
        f.crc,
        f.framing,
        f.oversize,
        f.malformed + wrong
    );
    if tally.late_sends + tally.skipped > 0 {
        eprintln!(
            "octohil {}: {} cycles went without a request to the board: {} too late to send, {} skipped when the bridge fell behind (io/PROTOCOL.md, \"Cycles the host does not ask\")",
            role.as_str(),
            tally.late_sends + tally.skipped,
            tally.late_sends,
            tally.skipped
        );
    }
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

/// A cycle's request on the line: sent once, and again every
/// [`REQUEST_REPEAT_NS`] while its answer is awaited, until `deadline_ns`
/// (io/PROTOCOL.md, "Repeats and strays"). The repeats recover a frame lost
/// either way and keep the board hearing the host through a long lockstep
/// wait, which a `HEARTBEAT` would otherwise have to.
struct Request<'a, T> {
    message: &'a T,
    deadline_ns: u64,
    next_repeat_ns: u64,
    repeats: u64,
}

impl<'a, T: OverLink> Request<'a, T> {
    /// `message`, sent at `sent_ns`, awaited until `deadline_ns`.
    fn new(message: &'a T, sent_ns: u64, deadline_ns: u64) -> Self {
        Self {
            message,
            deadline_ns,
            next_repeat_ns: sent_ns.saturating_add(REQUEST_REPEAT_NS),
            repeats: 0,
        }
    }

    /// The next message of the answer's type by the deadline, repeating
    /// the request while none comes; `None` at the deadline. A repeat the
    /// line does not take in time is skipped: the next one may go.
    fn answer<R: OverLink>(
        &mut self,
        channel: &mut LinkChannel,
        clock: &impl Clock,
    ) -> anyhow::Result<Option<R>> {
        loop {
            let until = self.deadline_ns.min(self.next_repeat_ns);
            if let Some(r) = channel.receive_until(until)? {
                return Ok(Some(r));
            }
            let now = clock.now_ns();
            if now >= self.deadline_ns {
                return Ok(None);
            }
            if now >= self.next_repeat_ns {
                match channel.send_by(self.message, self.deadline_ns) {
                    Ok(_) | Err(io::serial::LinkError::WriteTimeout { .. }) => {}
                    Err(e) => return Err(e.into()),
                }
                self.repeats += 1;
                self.next_repeat_ns = now.saturating_add(REQUEST_REPEAT_NS);
            }
        }
    }
}

/// What the controller bridge keeps across cycles.
struct ControllerBridge<'a, C: Clock> {
    channel: LinkChannel,
    clock: &'a C,
    lockstep: Lockstep,
    answer_within_ns: u64,
    tally: Tally,
    /// The last cycle whose state came from the executive.
    last_cycle: Option<u64>,
    /// The last exchange measured on a request sent once: a repeated one's
    /// times mix two sends, so it reports this one again.
    last_exchange: Option<Exchange>,
    /// How long the board has been silent, and how long it may be before
    /// it counts as gone (the supervision timeout).
    liveness: Liveness,
    silent_within_ns: u64,
}

impl<C: Clock> ControllerBridge<'_, C> {
    /// One cycle: the state out, the board's wrench for it back by the
    /// deadline (the state sent again every [`REQUEST_REPEAT_NS`] of the
    /// wait); `None` when there is nothing to publish (too late to send,
    /// or no answer in time).
    fn cycle(
        &mut self,
        state: &StateMessage,
        allocations: u64,
    ) -> anyhow::Result<Option<WrenchMessage>> {
        let received_ns = self.clock.now_ns();
        let deadline = received_ns + self.answer_within_ns;
        let cycle = cycle32(state.cycle)?;
        if let Some(last) = self.last_cycle {
            self.tally.skipped += state.cycle.saturating_sub(last).saturating_sub(1);
        }
        self.last_cycle = Some(state.cycle);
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
            Err(io::serial::LinkError::WriteTimeout { .. }) => {
                self.tally.late_sends += 1;
                return Ok(None);
            }
            Err(e) => return Err(e.into()),
        }
        let mut request = Request::new(&out, t1, deadline);
        let answered = loop {
            let Some(w): Option<WrenchMessage> = request.answer(&mut self.channel, self.clock)?
            else {
                break None;
            };
            if self.lockstep.classify(cycle, cycle32(w.cycle)?) == Arrival::Current {
                break Some((w, self.clock.now_ns()));
            }
        };
        self.tally.repeated += request.repeats;
        let Some((w, t4)) = answered else {
            self.board_alive()?;
            return Ok(None);
        };
        if request.repeats == 0 {
            let measured = Exchange::measure(t1, w.state_received_ns, w.sent_ns, t4);
            self.last_exchange = measured.or(self.last_exchange);
        }
        let mut message = WrenchMessage {
            cycle: state.cycle,
            status: w.status & status::EXTENDED,
            allocations: u32::try_from(allocations).unwrap_or(u32::MAX),
            state_received_ns: received_ns,
            sent_ns: 0,
            wrench: w.wrench,
            unsaturated: w.unsaturated,
            surface: w.surface,
            link: figures(self.last_exchange, &self.lockstep, &self.channel),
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
    let mut ports = ControllerPorts::open(options, scenario)?;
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
        tally: Tally::default(),
        last_cycle: None,
        last_exchange: None,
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
    finish(
        Role::Controller,
        &mut bridge.channel,
        &bridge.lockstep,
        bridge.tally,
        result.is_err(),
    );
    result
}

/// What the plant bridge keeps across cycles.
struct PlantBridge<'a, C: Clock> {
    channel: LinkChannel,
    clock: &'a C,
    lockstep: Lockstep,
    answer_within_ns: u64,
    tally: Tally,
    /// As the controller bridge's: the last exchange of a request sent once.
    last_exchange: Option<Exchange>,
}

impl<C: Clock> PlantBridge<'_, C> {
    /// One plant cycle over the link: the applied wrench out (again every
    /// [`REQUEST_REPEAT_NS`] of the wait), the board's true and measured
    /// states of that cycle back, with the link's figures.
    fn cycle(
        &mut self,
        release: &Release,
    ) -> anyhow::Result<(StateMessage, StateMessage, LinkFigures)> {
        let cycle = cycle32(release.cycle)?;
        let deadline = self.clock.now_ns() + self.answer_within_ns;
        let t1 = self.clock.now_ns();
        let out = WrenchMessage {
            cycle: release.cycle,
            status: release.status & status::FALLBACK,
            sent_ns: t1,
            wrench: release.applied,
            ..WrenchMessage::default()
        };
        self.channel.send_by(&out, deadline)?;
        let mut request = Request::new(&out, t1, deadline);
        let (mut truth, mut measured) = (None, None);
        while truth.is_none() || measured.is_none() {
            let Some(s): Option<StateMessage> = request.answer(&mut self.channel, self.clock)?
            else {
                bail!(
                    "the board on {} sent no state for cycle {cycle} within {:.1} s",
                    self.channel.link_ref().path(),
                    self.answer_within_ns as f64 / 1e9
                );
            };
            let got = cycle32(s.cycle)?;
            if got != cycle {
                self.lockstep.classify(cycle, got);
            } else if s.status & status::TRUTH != 0 {
                // A repeat's truth is the same as the first's.
                truth = Some(s);
            } else if self.lockstep.classify(cycle, got) == Arrival::Current {
                measured = Some((s, self.channel.last_time()));
            }
        }
        let t4 = self.clock.now_ns();
        self.tally.repeated += request.repeats;
        let (truth, (measured, time)) = (truth.unwrap_or_default(), measured.unwrap_or_default());
        // The exchange: the wrench out at t1, the measured state (sent after
        // the truth) back at t4.
        if request.repeats == 0 {
            let e = time.and_then(|t| Exchange::measure(t1, t.rx_ns, t.tx_ns, t4));
            self.last_exchange = e.or(self.last_exchange);
        }
        let link = figures(self.last_exchange, &self.lockstep, &self.channel);
        Ok((truth, measured, link))
    }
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
    let channel = connect(options, spec, config, scenario, Role::Plant, clock)?;
    say_ready()?;
    let mut bridge = PlantBridge {
        channel,
        clock,
        lockstep: Lockstep::new(),
        answer_within_ns: ns(Duration::from_secs_f64(
            config.executive.supervision_timeout_s,
        )),
        tally: Tally::default(),
        last_exchange: None,
    };
    let mut allocations = SinceWarmup::default();
    track_this_thread();
    let mut serve = || -> anyhow::Result<()> {
        let mut next_cycle = 0u64;
        loop {
            let channel = &mut bridge.channel;
            let mut beat = || heartbeat(channel.link(), clock);
            let Some(release) = ports.next_release_or_idle(next_cycle, stop, &mut beat)? else {
                break;
            };
            allocations.at_cycle(release.cycle);
            let (truth, measured, link) = bridge.cycle(&release)?;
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
    finish(
        Role::Plant,
        &mut bridge.channel,
        &bridge.lockstep,
        bridge.tally,
        result.is_err(),
    );
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use io::link::message::{flags, HelloAck, HelloStatus};
    use io::link::serial::{frame_bytes, FrameDecoder};
    use io::serial::{Port, SerialLink};

    /// How a fake board answers a `HELLO`.
    #[derive(Clone, Copy)]
    struct Answer {
        flags: u8,
        session_offset: u32,
        /// The precision the ack echoes, when not the one asked.
        echoes: Option<Precision>,
        status: HelloStatus,
    }

    impl Answer {
        /// Accepted, as asked, marked with `flags`.
        fn flagged(flags: u8) -> Self {
            Self {
                flags,
                session_offset: 0,
                echoes: None,
                status: HelloStatus::Accepted,
            }
        }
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
                let mut ack = HelloAck::answering(&h, h.role, answer.status);
                ack.session = ack.session.wrapping_add(answer.session_offset);
                ack.precision = answer.echoes.unwrap_or(ack.precision);
                let ack = Message::outside_cycles(Body::HelloAck(ack));
                let mut raw = [0u8; 64];
                let n = ack.encode(&mut raw).expect("encode");
                raw[1] = answer.flags;
                let mut frame = [0u8; 128];
                let len = frame_bytes(&raw[..n], &mut frame).expect("frame");
                let _ = port.write_all(&frame[..len], io::clock::after(POLL));
                // Keep the line up while the host reads the answer and
                // sends its clock probes (3 x 100 ms, unanswered here).
                std::thread::sleep(Duration::from_millis(800));
                return;
            }
        });
        (path, board)
    }

    fn hail(path: &str, precision: Precision) -> anyhow::Result<()> {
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
        .map(|_| ())
    }

    #[test]
    fn an_ack_marked_f32_is_taken_when_f32_was_asked() {
        let (path, board) = fake_board(Answer::flagged(flags::F32));
        hail(&path, Precision::F32).expect("accepted");
        board.join().expect("board");
    }

    #[test]
    fn an_ack_with_its_flags_clear_is_taken_whatever_was_asked() {
        for precision in [Precision::F64, Precision::F32] {
            let (path, board) = fake_board(Answer::flagged(0));
            hail(&path, precision).expect("accepted");
            board.join().expect("board");
        }
    }

    #[test]
    fn an_ack_dropped_for_its_f32_flag_is_said_instead_of_no_board_answered() {
        let (path, board) = fake_board(Answer::flagged(flags::F32));
        let e = hail(&path, Precision::F64).expect_err("refused");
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
            session_offset: 1,
            ..Answer::flagged(0)
        });
        let e = format!("{:#}", hail(&path, Precision::F64).expect_err("refused"));
        assert!(e.contains("1 HELLO_ACK for another session id"), "{e}");
        board.join().expect("board");
    }

    #[test]
    fn an_ack_that_accepts_another_precision_than_asked_refuses_the_session() {
        let (path, board) = fake_board(Answer {
            echoes: Some(Precision::F32),
            ..Answer::flagged(0)
        });
        let e = format!("{:#}", hail(&path, Precision::F64).expect_err("refused"));
        assert!(
            e.contains("echoes f32 numbers where f64 was asked")
                && e.contains("refuses the session"),
            "{e}"
        );
        board.join().expect("board");
    }

    #[test]
    fn a_refusal_says_what_was_refused_not_a_version_that_agrees() {
        let (path, board) = fake_board(Answer {
            status: HelloStatus::Version,
            ..Answer::flagged(0)
        });
        let e = format!("{:#}", hail(&path, Precision::F64).expect_err("refused"));
        assert!(!e.contains("version 1, not 1"), "{e}");
        assert!(
            e.contains(
                "refuses protocol version 1 (status 1), though its HELLO_ACK says it speaks it"
            ),
            "{e}"
        );
        board.join().expect("board");
        let (path, board) = fake_board(Answer {
            status: HelloStatus::Other(9),
            ..Answer::flagged(0)
        });
        let e = format!("{:#}", hail(&path, Precision::F64).expect_err("refused"));
        assert!(
            e.contains("status 9, which protocol version 1 does not name"),
            "{e}"
        );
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
        let e = format!("{:#}", hail(&path, Precision::F64).expect_err("refused"));
        assert!(e.contains("damaged frames"), "{e}");
        board.join().expect("board");
    }

    /// A controller bridge on `host`, answers awaited up to 2 s.
    /// A board's answer for `cycle`: 12 N up.
    fn lift(cycle: u32) -> Message {
        Message {
            cycle,
            precision: Precision::F64,
            fallback: false,
            body: Body::Wrench(io::link::WrenchBody {
                time: io::link::TimeBlock { rx_ns: 1, tx_ns: 2 },
                wrench: [0.0, 0.0, 12.0, 0.0, 0.0, 0.0],
                extended: None,
            }),
        }
    }

    fn bridge_on(host: SerialLink) -> ControllerBridge<'static, crate::rt::MonotonicClock> {
        ControllerBridge {
            channel: LinkChannel::new(Box::new(host), Precision::F64, POLL),
            clock: &crate::rt::MonotonicClock,
            lockstep: Lockstep::new(),
            answer_within_ns: ns(Duration::from_secs(2)),
            tally: Tally::default(),
            last_cycle: None,
            last_exchange: None,
            liveness: Liveness::new(0, io::clock::monotonic_ns()),
            silent_within_ns: ns(Duration::from_secs(2)),
        }
    }

    #[test]
    fn a_request_whose_answer_was_lost_is_sent_again_and_answered() {
        let mut board = SerialLink::open_pty().expect("pty");
        let host = SerialLink::open(board.path(), 921_600).expect("open the pty");
        let seen = std::thread::spawn(move || {
            // The first STATE's answer is "lost": the board answers only
            // the repeat, which must be the same request.
            let mut got: Vec<(u64, Message)> = Vec::new();
            let give_up = io::clock::after(Duration::from_secs(5));
            while got.len() < 2 {
                let Ok(Some(m)) = board.receive_until(give_up) else {
                    break;
                };
                let Body::State(_) = m.body else { continue };
                got.push((io::clock::monotonic_ns(), m));
            }
            if let Some((_, m)) = got.last() {
                let answer = lift(m.cycle);
                let _ = board.send(&answer, io::clock::after(POLL));
            }
            std::thread::sleep(Duration::from_millis(300));
            got
        });
        let mut bridge = bridge_on(host);
        let state = StateMessage::default();
        let w = bridge
            .cycle(&state, 0)
            .expect("no link error")
            .expect("answered after the repeat");
        assert_eq!((w.cycle, w.wrench[2]), (0, 12.0));
        assert_eq!(bridge.tally.repeated, 1);
        let c = bridge.lockstep.counts();
        assert_eq!((c.current, c.lost, c.duplicated), (1, 0, 0));
        let got = seen.join().expect("board");
        assert_eq!(got.len(), 2, "the request and its repeat");
        assert_eq!(got[0].1, got[1].1, "the same request again");
        let gap = got[1].0 - got[0].0;
        assert!(gap >= REQUEST_REPEAT_NS * 9 / 10, "repeated after {gap} ns");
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
                let answer = lift(m.cycle);
                let _ = board.send(&answer, io::clock::after(POLL));
            }
            // Keep the line up while the host reads the last answer.
            std::thread::sleep(Duration::from_millis(300));
            flags
        });
        let mut bridge = bridge_on(host);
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
