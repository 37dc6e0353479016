//! The executive's cycle loop, generic over its clock and its ports, so a
//! test drives its timing (late wake-ups, catch-up, deadlines, a silent
//! peer) with a fake clock and fake ports, deterministically, and a real
//! run drives it with CLOCK_MONOTONIC and iceoryx2.
//!
//! For cycle k with period T:
//!
//! 1. sleep until the absolute release `t0 + kT`, or run at once when that
//!    time has passed (catching up: no cycle is ever skipped); send the
//!    plant the release with the command applied over the last cycle;
//! 2. collect the controller's answers until the deadline and the plant's
//!    true and measured states;
//! 3. let the arbiter decide what is applied, record the cycle and tell the
//!    observer.
//!
//! Owns the order of those steps and the timing figures of each cycle. It
//! decides nothing itself (the arbiter does) and never allocates after its
//! warm-up; the set-up and the end of a run are `run`'s.

use io::wire::{status, LinkCounts, Release, StateMessage, WrenchMessage};
use logs::{CycleStatus, CycleTiming};
use plant::disturbance::weight;
use plant::dual_quaternion::rotate_inverse;
use plant::nalgebra::Vector3;
use plant::DualVector;

use super::ports::{Health, LoopPorts};
use super::summary::{AllocationsJson, StopReason};
use crate::config::Policy;
use crate::config::Scenario;
use crate::cycle::actuation::hover;
use crate::cycle::arbiter::{CycleAnswers, LinkTally, Notice, Rejection};
use crate::cycle::convert::{command, from_wire};
use crate::cycle::events::{Event, EventKind, Events, Misses, Timings};
use crate::cycle::{
    Actuation, ActuationRules, Actuator, Arbiter, Arrival, CycleRecord, Outcome, Recorder,
};
use crate::rt::alloc_count::{track_this_thread, SinceWarmup};
use crate::rt::{Clock, RealtimeJson};

/// What the loop tells whoever records the run (the log, the trace). Called
/// on the cycle thread: nothing here may block or, after `started`, allocate.
pub trait Observer {
    /// Every role is ready and the release clock starts: cycle k is released
    /// at `start_unix_ns + k T` (the log's time base). `realtime` is what the
    /// cycle thread got. Called once, before the first cycle.
    fn started(&mut self, start_unix_ns: u64, realtime: &RealtimeJson);
    /// A recorded cycle with what the executive measured of it; false when
    /// the observer had to drop something (counted as `trace_dropped`).
    fn cycle(&mut self, record: &CycleRecord, timing: &CycleTiming, status: &CycleStatus) -> bool;
    /// An event, in order.
    fn event(&mut self, event: &Event, start_unix_ns: u64);
}

/// How the loop runs: the schedule, the deadlines and the supervision.
#[derive(Clone, Copy, Debug)]
pub struct LoopSettings {
    /// Cycles to run.
    pub cycles: u64,
    /// T [ns].
    pub period_ns: u64,
    /// How long after its release a cycle waits for the controller [ns].
    pub answer_within_ns: u64,
    /// How long a cycle waits for the plant [ns].
    pub supervision_ns: u64,
    /// Sleep until each release (real time); false runs as fast as
    /// possible, in lockstep.
    pub sleep: bool,
    /// A controller that exits is restarted (the run goes on).
    pub respawn: bool,
    /// The controller is a board behind a link (its figures are recorded).
    pub controller_link: bool,
    /// The plant is a board behind a link.
    pub plant_link: bool,
    /// Wall clock minus the loop's clock [ns], for the log's time base.
    pub unix_minus_clock_ns: i128,
    /// A fixed safe wrench; `None`: gravity compensation.
    pub safe_wrench: Option<DualVector>,
    /// Spin on the clock for this long before each release instead of
    /// sleeping to it [ns]; 0 sleeps all the way.
    pub spin_ns: u64,
    /// The controller commands motors (a PX4 or ArduPilot board): its safe
    /// fallback is the hover command rather than a gravity-compensating
    /// wrench.
    pub motor_level: bool,
    /// The controller is ArduPilot's JSON backend (its figures, not
    /// MAVLink's).
    pub ardupilot: bool,
    /// Polled hops' window [ns]; 0: every hop blocks on its event.
    pub poll_ns: u64,
}

/// What the spinning release did over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SpinCounts {
    /// Time spent spinning [ns].
    pub spun_ns: u64,
    /// Sleeps that woke after the release itself: no spin was left.
    pub overslept: u64,
}

/// What the loop leaves for the run's report.
pub struct LoopOutput {
    /// The executive's record of the cycles.
    pub recorder: Recorder,
    /// How the vehicle fared.
    pub outcome: Outcome,
    /// Why the loop stopped early, if it did.
    pub stop: Option<StopReason>,
    /// The latency histograms.
    pub timings: Timings,
    /// Miss counts by cause.
    pub misses: Misses,
    /// What happened.
    pub events: Events,
    /// Records the observer dropped.
    pub trace_dropped: u64,
    /// The controller link's counts, as last reported.
    pub link_counts: LinkCounts,
    /// The plant link's counts, as last reported.
    pub plant_link_counts: LinkCounts,
    /// Heap allocations of each process's cycle thread after warm-up.
    pub allocations: AllocationsJson,
    /// The loop's time on its clock [s].
    pub wall_time_s: f64,
    /// Cycle 0's scheduled release [ns since the Unix epoch].
    pub start_unix_ns: u64,
    /// What the spinning release did.
    pub spin: SpinCounts,
    /// The bridge to a PX4 board: its last figures and the command ages.
    pub mavlink: Option<MavlinkTally>,
    /// The bridge to ArduPilot: its last figures.
    pub ardupilot: Option<io::wire::ArdupilotFigures>,
}

/// What the loop keeps of a MAVLink bridge's figures.
pub struct MavlinkTally {
    /// The bridge's counts, as last reported.
    pub last: io::wire::MavlinkFigures,
    /// The age of each cycle's applied command [ns], in the histogram the
    /// run's timings use (made here, before the cycles, so recording never
    /// allocates).
    pub ages: logs::Latency,
}

impl MavlinkTally {
    fn new() -> anyhow::Result<Self> {
        Ok(Self {
            last: io::wire::MavlinkFigures::default(),
            ages: logs::Latency::new(),
        })
    }

    fn add(&mut self, w: &WrenchMessage) {
        self.last = w.mavlink;
        self.ages.record(w.mavlink.command_age_ns);
    }
}

/// One cycle's release.
struct Released {
    at_ns: u64,
    timing: CycleTiming,
    status: CycleStatus,
}

/// What came back in one cycle.
struct Exchange {
    answers: CycleAnswers<Actuation>,
    /// The message that answered this cycle, whether or not it is applied.
    wrench: Option<WrenchMessage>,
    wrench_received_ns: u64,
    truth: StateMessage,
    measured: StateMessage,
    decided_ns: u64,
}

/// The loop's state across cycles.
struct CycleLoop<'a, C: Clock, P: LoopPorts, O: Observer> {
    clock: &'a C,
    ports: &'a mut P,
    observer: &'a mut O,
    settings: LoopSettings,
    scenario: &'a Scenario,
    arbiter: Arbiter<ActuationRules>,
    actuator: Actuator,
    recorder: Recorder,
    timings: Timings,
    misses: Misses,
    events: Events,
    events_told: usize,
    t0: u64,
    start_unix_ns: u64,
    applied_prev: DualVector,
    applied_prev_fallback: bool,
    controller_generation: u32,
    controller_down: bool,
    /// A new controller process came up: the next release wakes it.
    new_controller: bool,
    trace_dropped: u64,
    link_counts: LinkCounts,
    plant_link_counts: LinkCounts,
    link_tally: LinkTally,
    plant_link_tally: LinkTally,
    allocations: AllocationsJson,
    spin: SpinCounts,
    mavlink: Option<MavlinkTally>,
    ardupilot: Option<io::wire::ArdupilotFigures>,
}

/// Runs the loop to its last cycle or its stop. `events` may already hold
/// what the set-up noticed; `policy` and `stop_after` are the arbiter's.
#[allow(clippy::too_many_arguments)]
pub fn run_loop<C: Clock, P: LoopPorts, O: Observer>(
    clock: &C,
    ports: &mut P,
    observer: &mut O,
    scenario: &Scenario,
    settings: LoopSettings,
    arbiter: crate::cycle::ArbiterSettings,
    events: Events,
    realtime: &RealtimeJson,
) -> anyhow::Result<LoopOutput> {
    let generation = ports.health().controller_generation;
    let t0 = clock.now_ns() + 2 * settings.period_ns;
    let start_unix_ns = u64::try_from(i128::from(t0) + settings.unix_minus_clock_ns).unwrap_or(0);
    let mut lp = CycleLoop {
        clock,
        ports,
        observer,
        settings,
        scenario,
        arbiter: Arbiter::new(
            ActuationRules {
                limits: scenario.controller.limits,
            },
            arbiter,
        ),
        actuator: Actuator::new(
            plant::motors::Motors::new(scenario.rotors, scenario.motor_time_constant_s)
                .map_err(|e| anyhow::anyhow!("motor time constant {} s", e.0))?,
            scenario.step_s(),
        ),
        recorder: Recorder::new(scenario),
        timings: Timings::new(),
        misses: Misses::default(),
        events,
        events_told: 0,
        t0,
        start_unix_ns,
        applied_prev: DualVector::zero(),
        applied_prev_fallback: false,
        controller_generation: generation,
        controller_down: false,
        new_controller: false,
        trace_dropped: 0,
        link_counts: LinkCounts::default(),
        plant_link_counts: LinkCounts::default(),
        link_tally: LinkTally::default(),
        plant_link_tally: LinkTally::default(),
        allocations: AllocationsJson::default(),
        spin: SpinCounts::default(),
        mavlink: if settings.motor_level && !settings.ardupilot {
            Some(MavlinkTally::new()?)
        } else {
            None
        },
        ardupilot: settings.ardupilot.then(io::wire::ArdupilotFigures::default),
    };
    lp.observer.started(start_unix_ns, realtime);
    lp.events.push(
        0,
        EventKind::Started,
        "every role is ready; the release clock starts",
    );
    let mut warmup = SinceWarmup::default();
    track_this_thread();
    let start = clock.now_ns();
    let (outcome, stop) = lp.cycles(&mut warmup)?;
    let wall_time_s = clock.now_ns().saturating_sub(start) as f64 / 1e9;
    lp.allocations.executive = warmup.allocations();
    Ok(lp.finish(outcome, stop, wall_time_s))
}

impl<C: Clock, P: LoopPorts, O: Observer> CycleLoop<'_, C, P, O> {
    /// Every cycle, until the last or a stop.
    fn cycles(
        &mut self,
        warmup: &mut SinceWarmup,
    ) -> anyhow::Result<(Outcome, Option<StopReason>)> {
        for k in 0..self.settings.cycles {
            if let Some(stop) = self.watch(k, self.ports.health()) {
                return Ok((Outcome::Completed, Some(stop)));
            }
            warmup.at_cycle(k);
            let released = self.release(k)?;
            let Some(exchange) = self.exchange(k, released.at_ns)? else {
                self.events.push(
                    k,
                    EventKind::PlantUnresponsive,
                    "no state from the plant within the supervision timeout",
                );
                return Ok((Outcome::Completed, Some(StopReason::PlantLost)));
            };
            match self.decide(k, released, &exchange) {
                CycleEnd::Next => {}
                CycleEnd::Stop(outcome, stop) => return Ok((outcome, Some(stop))),
            }
        }
        Ok((Outcome::Completed, None))
    }

    /// The roles and signals at the top of cycle `k`: why to stop, if so.
    fn watch(&mut self, k: u64, h: Health) -> Option<StopReason> {
        if h.interrupted {
            return Some(StopReason::Interrupted);
        }
        if h.terminated {
            return Some(StopReason::Terminated);
        }
        if !h.plant_alive {
            self.events
                .push(k, EventKind::PlantExited, "the plant process exited");
            return Some(StopReason::PlantLost);
        }
        if !h.controller_alive && !self.controller_down {
            self.controller_down = true;
            self.events.push(
                k,
                EventKind::ControllerExited,
                "the controller process ended",
            );
            if !self.settings.respawn {
                return Some(StopReason::ControllerExited);
            }
        }
        if h.controller_alive && h.controller_generation != self.controller_generation {
            self.controller_generation = h.controller_generation;
            self.controller_down = false;
            self.new_controller = true;
            self.events.push(
                k,
                EventKind::ControllerRespawned,
                "a new controller process is ready",
            );
        }
        None
    }

    /// Releases cycle `k`: sleeps until its time (or catches up), then
    /// sends the plant the command applied over the last cycle.
    fn release(&mut self, k: u64) -> anyhow::Result<Released> {
        // A cycle whose time has already come (the host was late before)
        // runs at once: that is how the absolute schedule catches up. Its
        // lateness goes into `release_lag`, not into `wakeup`, which holds
        // real sleeps only, as cyclictest's does.
        let period = self.settings.period_ns;
        let scheduled = self.t0 + k * period;
        let mut timing = CycleTiming::default();
        let mut status = CycleStatus::default();
        if self.settings.sleep {
            let slept = self.clock.now_ns() < scheduled;
            if slept {
                self.sleep_to(scheduled);
            } else {
                status.catch_up = true;
            }
            let lag = self.clock.now_ns().saturating_sub(scheduled);
            if slept {
                timing.wakeup_ns = Some(lag);
                status.late_wakeup = lag > period / 2;
            }
            timing.release_lag_ns = Some(lag);
            status.host_late = lag > period / 2;
        }
        let at_ns = self.clock.now_ns();
        let mut release_status = if k == 0 { status::FIRST } else { status::OK };
        if self.applied_prev_fallback {
            release_status |= status::FALLBACK;
        }
        // A controller waits for its first state on its event: wake it.
        if k == 0 || std::mem::take(&mut self.new_controller) {
            release_status |= status::WAKE;
        }
        self.ports.send_release(&Release {
            cycle: k,
            status: release_status,
            poll_ns: u32::try_from(self.settings.poll_ns).unwrap_or(u32::MAX),
            scheduled_ns: scheduled - self.t0,
            due_ns: scheduled,
            sent_ns: at_ns,
            applied: self.applied_prev.to_array(),
        })?;
        Ok(Released {
            at_ns,
            timing,
            status,
        })
    }

    /// Sleeps until `scheduled`: with a spin window, until that much before
    /// it and then on the clock for the rest, counting a sleep that
    /// overslept the window and the time spent spinning.
    fn sleep_to(&mut self, scheduled: u64) {
        let window = self.settings.spin_ns;
        if window == 0 {
            self.clock.sleep_until(scheduled);
            return;
        }
        self.clock.sleep_until(scheduled.saturating_sub(window));
        let woke = self.clock.now_ns();
        if woke >= scheduled {
            self.spin.overslept += 1;
            return;
        }
        self.clock.spin_until(scheduled);
        self.spin.spun_ns += self.clock.now_ns().saturating_sub(woke);
    }

    /// The controller's answers by the deadline, then the plant's states;
    /// `None` when the plant said nothing within the supervision timeout.
    fn exchange(&mut self, k: u64, released_ns: u64) -> anyhow::Result<Option<Exchange>> {
        let generation = self
            .controller_generation
            .max(1)
            .min(self.ports.max_generations().max(1));
        if generation != self.arbiter.live_generation() {
            self.arbiter.generation_started(generation);
        }
        let deadline = released_ns + self.settings.answer_within_ns;
        if self.settings.poll_ns > 0 {
            self.ports
                .poll_until(self.t0 + k * self.settings.period_ns + self.settings.poll_ns);
        }
        let mut answers = self.arbiter.begin(k);
        let mut wrench = None;
        while let Some(w) = self.ports.receive_wrench(generation, deadline)? {
            let current = answers.classify(w.cycle, generation) == Arrival::Current;
            if current && w.status & status::NO_WRENCH != 0 {
                // An emulated link's lost answer: a late controller, at once.
                break;
            }
            if current && w.sent_ns > deadline {
                // Sent after the deadline, so it cannot have come by it: a
                // late answer, though this thread (preempted on a busy
                // host) first looked when it was already waiting. Every
                // sender stamps the host's monotonic clock.
                break;
            }
            let c = if w.status & status::MOTORS != 0 {
                Actuation::Motors(w.motors)
            } else {
                Actuation::Wrench(command(w.wrench, w.unsaturated, w.surface))
            };
            if answers.offer(w.cycle, generation, c) == Arrival::Current {
                wrench = Some(w);
                break;
            }
        }
        let wrench_received_ns = self.clock.now_ns();
        // The plant sent its states before the controller could answer, so
        // they are here unless the plant is in trouble.
        let plant_deadline = released_ns + self.settings.supervision_ns;
        let truth = receive_for(k, plant_deadline, |d| self.ports.receive_truth(d))?;
        let measured = receive_for(k, plant_deadline, |d| self.ports.receive_state(d))?;
        let (Some(truth), Some(measured)) = (truth, measured) else {
            return Ok(None);
        };
        Ok(Some(Exchange {
            answers,
            wrench,
            wrench_received_ns,
            truth,
            measured,
            decided_ns: self.clock.now_ns(),
        }))
    }

    /// Decides cycle `k`, records it and tells the observer.
    fn decide(&mut self, k: u64, released: Released, x: &Exchange) -> CycleEnd {
        let Released {
            at_ns: released_ns,
            mut timing,
            mut status,
        } = released;
        self.allocations.plant = self.allocations.plant.max(u64::from(x.truth.allocations));
        self.link_figures(x, &mut timing, &mut status);
        let measured = from_wire(&x.measured.state);
        let motor_level = self.settings.motor_level;
        let (scenario, settings) = (self.scenario, self.settings);
        let safe = || safe_command(scenario, &settings, &measured.attitude);
        let decision = self.arbiter.decide(&x.answers, safe, &mut status);
        for notice in decision.notices() {
            let texts = if motor_level {
                &MOTOR_TEXTS
            } else {
                &WRENCH_TEXTS
            };
            let (kind, detail) = event_of(notice, texts);
            self.events.push(k, kind, detail);
        }
        timing.cycle_ns = Some(x.decided_ns.saturating_sub(released_ns));
        let truth = from_wire(&x.truth.state);
        let errors = match self.recorder.check(k, &truth) {
            Ok(e) => e,
            Err(why) => {
                return CycleEnd::Stop(Outcome::Diverged { cycle: k, why }, StopReason::Diverged)
            }
        };
        // The histograms and counts are filled from exactly what the log
        // gets, so `octohil report` reproduces them.
        self.timings.record(&timing);
        self.misses.add(&status);
        for (f, starts) in crate::cycle::faults::edges(&self.scenario.faults, k) {
            let kind = if starts {
                EventKind::FaultStarted
            } else {
                EventKind::FaultEnded
            };
            self.events
                .push(k, kind, crate::cycle::faults::edge_detail(f, starts));
        }
        let health = crate::cycle::faults::rotor_health(&self.scenario.faults, k);
        let applied = self.actuator.apply(&decision.applied, &health);
        let motors = decision
            .applied
            .motors()
            .map(|u| (u, self.actuator.rotor_speeds()));
        let mut record = self
            .recorder
            .record_actuation(k, &errors, &measured, &applied, motors);
        if self.settings.motor_level {
            record.sensors = x.wrench.as_ref().map(|w| w.sample);
        }
        if !self.scenario.faults.is_empty() {
            record.environment = Some((x.truth.wind_mps, health.efficiency));
        }
        if !self.observer.cycle(&record, &timing, &status) {
            self.trace_dropped += 1;
        }
        self.tell_events();
        self.applied_prev = applied.wrench;
        self.applied_prev_fallback = decision.fallback;
        if decision.stop {
            return CycleEnd::Stop(Outcome::Completed, StopReason::TooManyMisses);
        }
        CycleEnd::Next
    }

    /// The cycle's stage timings, the links' figures and this cycle's link
    /// rejections (both links' added up).
    fn link_figures(&mut self, x: &Exchange, timing: &mut CycleTiming, status: &mut CycleStatus) {
        let mut rejected = 0u32;
        if self.settings.plant_link {
            let l = &x.measured.link;
            timing.plant_link_round_trip_ns = Some(l.round_trip_ns);
            timing.plant_link_offset_ns = Some(l.offset_ns);
            rejected =
                rejected.saturating_add(self.plant_link_tally.new_rejections(l.counts.thrown()));
            self.plant_link_counts = l.counts;
        }
        if let Some(w) = &x.wrench {
            timing.round_trip_ns = Some(x.wrench_received_ns.saturating_sub(x.measured.sent_ns));
            self.allocations.controller = self.allocations.controller.max(u64::from(w.allocations));
            timing.state_to_controller_ns =
                Some(w.state_received_ns.saturating_sub(x.truth.sent_ns));
            timing.controller_compute_ns = Some(w.sent_ns.saturating_sub(w.state_received_ns));
            timing.wrench_to_apply_ns = Some(x.decided_ns.saturating_sub(w.sent_ns));
            if let Some(t) = &mut self.mavlink {
                t.add(w);
            }
            if let Some(a) = &mut self.ardupilot {
                *a = w.ardupilot;
            }
            if self.settings.controller_link {
                timing.link_round_trip_ns = Some(w.link.round_trip_ns);
                timing.link_offset_ns = Some(w.link.offset_ns);
                // Lost answers are this cycle's `controller_late`; the rest
                // are frames and answers thrown away.
                rejected =
                    rejected.saturating_add(self.link_tally.new_rejections(w.link.counts.thrown()));
                self.link_counts = w.link.counts;
            }
        }
        status.link_rejected = rejected;
    }

    /// Tells the observer the events it has not heard yet.
    fn tell_events(&mut self) {
        for e in &self.events.list()[self.events_told..] {
            self.observer.event(e, self.start_unix_ns);
        }
        self.events_told = self.events.list().len();
    }

    fn finish(
        mut self,
        mut outcome: Outcome,
        stop: Option<StopReason>,
        wall_time_s: f64,
    ) -> LoopOutput {
        let last_cycle = self.recorder.cycles();
        if let Some(s) = stop {
            self.events.push(last_cycle, EventKind::Stopped, s.as_str());
            if outcome == Outcome::Completed {
                outcome = Outcome::Stopped { cycle: last_cycle };
            }
        }
        self.tell_events();
        LoopOutput {
            recorder: self.recorder,
            outcome,
            stop,
            timings: self.timings,
            misses: self.misses,
            events: self.events,
            trace_dropped: self.trace_dropped,
            link_counts: self.link_counts,
            plant_link_counts: self.plant_link_counts,
            allocations: self.allocations,
            wall_time_s,
            start_unix_ns: self.start_unix_ns,
            spin: self.spin,
            mavlink: self.mavlink,
            ardupilot: self.ardupilot,
        }
    }
}

/// How a cycle ended.
enum CycleEnd {
    Next,
    Stop(Outcome, StopReason),
}

/// What the event list says of each notice, at one command level.
struct NoticeTexts {
    non_finite: &'static str,
    out_of_limit: &'static str,
    late: &'static str,
    safe: &'static str,
    held: &'static str,
    resumed: &'static str,
}

/// A wrench-level controller's.
const WRENCH_TEXTS: NoticeTexts = NoticeTexts {
    non_finite: "non-finite wrench",
    out_of_limit: "wrench outside the limits",
    late: "no wrench by the deadline",
    safe: "safe wrench applied",
    held: "last good wrench held",
    resumed: "the controller's wrench is applied again",
};

/// A motor-level board's.
const MOTOR_TEXTS: NoticeTexts = NoticeTexts {
    non_finite: "non-finite motor command",
    out_of_limit: "motor command outside [0, 1]",
    late: "no motor command from the board by the deadline",
    safe: "the board is silent or refused: hover command applied",
    held: "the board is silent or refused: its last good motor command held",
    resumed: "the board's motor commands are applied again",
};

/// The event of an arbiter's notice.
fn event_of(notice: Notice, t: &NoticeTexts) -> (EventKind, &'static str) {
    match notice {
        Notice::Rejected(Rejection::NonFinite) => (EventKind::WrenchRejected, t.non_finite),
        Notice::Rejected(Rejection::OutOfLimit) => (EventKind::WrenchRejected, t.out_of_limit),
        // The arbiter reports a late answer as a fallback, not a rejection.
        Notice::Rejected(Rejection::Late) => (EventKind::WrenchRejected, t.late),
        Notice::FallbackApplied(Policy::Safe) => (EventKind::FallbackApplied, t.safe),
        Notice::FallbackApplied(_) => (EventKind::FallbackApplied, t.held),
        Notice::ControlResumed => (EventKind::ControlResumed, t.resumed),
    }
}

/// The message of cycle `k` from `receive`, waiting until `deadline_ns`;
/// messages of other cycles are dropped.
fn receive_for<T: io::wire::CycleMessage>(
    k: u64,
    deadline_ns: u64,
    mut receive: impl FnMut(u64) -> anyhow::Result<Option<T>>,
) -> anyhow::Result<Option<T>> {
    while let Some(m) = receive(deadline_ns)? {
        if m.cycle() == k {
            return Ok(Some(m));
        }
    }
    Ok(None)
}

/// The safe policy's command: the hover command under a motor-level board;
/// else the configured safe wrench, or gravity compensation.
fn safe_command(
    scenario: &Scenario,
    settings: &LoopSettings,
    attitude: &plant::nalgebra::Quaternion<f64>,
) -> Actuation {
    if settings.motor_level {
        let body = &scenario.plant.body;
        return Actuation::Motors(hover(&scenario.rotors, body.mass, scenario.plant.gravity));
    }
    let w = settings
        .safe_wrench
        .unwrap_or_else(|| gravity_compensation(scenario, attitude));
    Actuation::Wrench(controller::Command {
        wrench: w,
        unsaturated: w,
        surface: DualVector::zero(),
    })
}

/// Gravity compensation `-F_g` in body axes for the measured attitude.
fn gravity_compensation(
    scenario: &Scenario,
    attitude: &plant::nalgebra::Quaternion<f64>,
) -> DualVector {
    let model = &scenario.controller.model;
    let f = -rotate_inverse(attitude, &weight(model.body.mass, model.gravity));
    DualVector::new(f, Vector3::zeros())
}
