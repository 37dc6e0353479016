//! The executive's cycle loop driven by a fake clock and fake ports, in one
//! process and deterministically: the loop's own code, with time that
//! moves only when the loop sleeps or waits, and a plant and a controller
//! (the real cores) that answer on a script. What the real-time tests can
//! only sample on a noisy host is asserted here to the nanosecond: a late
//! wake-up, the catch-up after it, deadlines, a silent peer.

use std::cell::Cell;
use std::rc::Rc;

use executive::config::{Config, Policy, Scenario};
use executive::cycle::convert::{from_wire, to_wire};
use executive::cycle::events::{Event, EventKind, Events};
use executive::cycle::{ArbiterSettings, ControllerCore, CycleRecord, Outcome, PlantCore};
use executive::rt::{Clock, RealtimeJson};
use executive::run::cycle_loop::{run_loop, LoopOutput, LoopSettings, Observer};
use executive::run::ports::{Health, LoopPorts};
use executive::run::summary::StopReason;
use executive::sim;
use io::wire::{status, LinkCounts, LinkFigures, Release, StateMessage, WrenchMessage};
use logs::{CycleStatus, CycleTiming};

const T: u64 = 1_000_000;
const HOP: u64 = 10_000;
const COMPUTE: u64 = 10_000;

/// Time that moves only when the loop sleeps or a fake port makes it wait.
/// The n-th sleep (from 0) can be made to oversleep.
struct FakeClock {
    now: Cell<u64>,
    sleeps: Cell<u64>,
    oversleep: Vec<(u64, u64)>,
    /// Every sleep's and every spin's target, in order.
    targets: std::cell::RefCell<Vec<(char, u64)>>,
}

impl FakeClock {
    fn new(oversleep: Vec<(u64, u64)>) -> Rc<Self> {
        Rc::new(Self {
            now: Cell::new(1_000_000_000),
            sleeps: Cell::new(0),
            oversleep,
            targets: std::cell::RefCell::new(Vec::new()),
        })
    }

    fn advance_to(&self, t: u64) {
        self.now.set(self.now.get().max(t));
    }
}

impl Clock for FakeClock {
    fn now_ns(&self) -> u64 {
        self.now.get()
    }

    fn sleep_until(&self, t_ns: u64) {
        let n = self.sleeps.get();
        self.sleeps.set(n + 1);
        let extra = self
            .oversleep
            .iter()
            .find(|(i, _)| *i == n)
            .map_or(0, |(_, e)| *e);
        self.targets.borrow_mut().push(('s', t_ns));
        self.advance_to(t_ns + extra);
    }

    fn spin_until(&self, t_ns: u64) {
        self.targets.borrow_mut().push(('p', t_ns));
        self.advance_to(t_ns);
    }
}

/// The plant and the controller in-process, answering on a script.
struct FakePorts {
    clock: Rc<FakeClock>,
    plant: PlantCore,
    controller: ControllerCore,
    /// The controller stays silent from this cycle on.
    controller_silent_from: u64,
    /// The plant stays silent from this cycle on.
    plant_silent_from: u64,
    /// Put growing link counts in the states and the wrenches.
    links: bool,
    /// At this cycle the answer is sent 1 ms after the release, past the
    /// deadline, and the loop is handed it at once, as a loop thread
    /// preempted until after it came finds it waiting.
    answered_after_deadline_at: u64,
    truth: Option<StateMessage>,
    state: Option<StateMessage>,
    wrench: Option<(u64, WrenchMessage)>,
}

impl FakePorts {
    fn new(clock: &Rc<FakeClock>, s: &Scenario) -> Self {
        Self {
            clock: Rc::clone(clock),
            plant: PlantCore::new(s),
            controller: ControllerCore::new(s),
            controller_silent_from: u64::MAX,
            plant_silent_from: u64::MAX,
            links: false,
            answered_after_deadline_at: u64::MAX,
            truth: None,
            state: None,
            wrench: None,
        }
    }
}

impl LoopPorts for FakePorts {
    fn send_release(&mut self, r: &Release) -> anyhow::Result<()> {
        let k = r.cycle;
        if r.status & status::FIRST == 0 {
            let applied = plant::DualVector::from_array(r.applied);
            self.plant.advance(k - 1, &applied);
        }
        if k >= self.plant_silent_from {
            return Ok(());
        }
        let now = self.clock.now_ns();
        let truth = self.plant.truth();
        let measured = self.plant.measure(k, &truth);
        let link = |n: u64| LinkFigures {
            counts: LinkCounts {
                crc: u32::try_from(n).unwrap_or(u32::MAX),
                ..LinkCounts::default()
            },
            ..LinkFigures::default()
        };
        let plant_link = if self.links { link(k + 1) } else { link(0) };
        self.truth = Some(StateMessage {
            cycle: k,
            status: status::TRUTH,
            sent_ns: now,
            state: to_wire(&truth),
            link: plant_link,
            ..StateMessage::default()
        });
        self.state = Some(StateMessage {
            cycle: k,
            sent_ns: now,
            state: to_wire(&measured),
            link: plant_link,
            ..StateMessage::default()
        });
        if k >= self.controller_silent_from {
            return Ok(());
        }
        let c = self.controller.update(k, &from_wire(&to_wire(&measured)));
        let sent = if k == self.answered_after_deadline_at {
            now + T
        } else {
            now + HOP + COMPUTE
        };
        self.wrench = Some((
            sent + HOP,
            WrenchMessage {
                cycle: k,
                state_received_ns: now + HOP,
                sent_ns: sent,
                wrench: c.wrench.to_array(),
                unsaturated: c.unsaturated.to_array(),
                surface: c.surface.to_array(),
                link: if self.links {
                    link(2 * (k + 1))
                } else {
                    link(0)
                },
                ..WrenchMessage::default()
            },
        ));
        Ok(())
    }

    fn receive_wrench(
        &mut self,
        _: u32,
        deadline_ns: u64,
    ) -> anyhow::Result<Option<WrenchMessage>> {
        match self.wrench {
            Some((ready, w))
                if ready <= deadline_ns || w.cycle == self.answered_after_deadline_at =>
            {
                self.clock.advance_to(ready);
                self.wrench = None;
                Ok(Some(w))
            }
            _ => {
                self.clock.advance_to(deadline_ns);
                Ok(None)
            }
        }
    }

    fn receive_truth(&mut self, deadline_ns: u64) -> anyhow::Result<Option<StateMessage>> {
        let m = self.truth.take();
        if m.is_none() {
            self.clock.advance_to(deadline_ns);
        }
        Ok(m)
    }

    fn receive_state(&mut self, deadline_ns: u64) -> anyhow::Result<Option<StateMessage>> {
        let m = self.state.take();
        if m.is_none() {
            self.clock.advance_to(deadline_ns);
        }
        Ok(m)
    }

    fn health(&self) -> Health {
        Health {
            interrupted: false,
            terminated: false,
            plant_alive: true,
            controller_alive: true,
            controller_generation: 1,
        }
    }

    fn max_generations(&self) -> u32 {
        1
    }
}

/// Everything the loop told its observer.
#[derive(Default)]
struct Seen {
    cycles: Vec<(CycleRecord, CycleTiming, CycleStatus)>,
    events: Vec<Event>,
}

impl Observer for Seen {
    fn started(&mut self, _: u64, _: &RealtimeJson) {}

    fn cycle(&mut self, r: &CycleRecord, t: &CycleTiming, s: &CycleStatus) -> bool {
        self.cycles.push((*r, *t, *s));
        true
    }

    fn event(&mut self, e: &Event, _: u64) {
        self.events.push(*e);
    }
}

fn scenario(cycles: u64) -> Scenario {
    let mut c = Config::default();
    c.scenario.duration_s = cycles as f64 / c.scenario.rate_hz;
    c.scenario("<test>").expect("valid scenario")
}

fn settings(s: &Scenario) -> LoopSettings {
    LoopSettings {
        cycles: s.cycles,
        period_ns: T,
        answer_within_ns: 800_000,
        supervision_ns: 2_000_000_000,
        sleep: true,
        respawn: false,
        controller_link: false,
        plant_link: false,
        unix_minus_clock_ns: 0,
        safe_wrench: None,
        spin_ns: 0,
        poll_ns: 0,
        motor_level: false,
        ardupilot: false,
    }
}

fn run(
    clock: &Rc<FakeClock>,
    ports: &mut FakePorts,
    s: &Scenario,
    settings: LoopSettings,
    stop_after: u64,
) -> (LoopOutput, Seen) {
    let mut seen = Seen::default();
    let out = run_loop(
        &**clock,
        ports,
        &mut seen,
        s,
        settings,
        ArbiterSettings {
            policy: Policy::Hold,
            max_age_cycles: 0,
            stop_after,
        },
        Events::with_capacity(64),
        &RealtimeJson::none(),
    )
    .expect("the fake ports never fail");
    (out, seen)
}

/// The applied wrench of each cycle of `sim`.
fn sim_wrenches(s: &Scenario) -> Vec<[f64; 6]> {
    let mut w = Vec::new();
    sim::run(s, |c| w.push(c.command.wrench.to_array()));
    w
}

fn wrenches(seen: &Seen) -> Vec<[f64; 6]> {
    seen.cycles
        .iter()
        .map(|(r, _, _)| r.command.wrench.to_array())
        .collect()
}

#[test]
fn on_time_the_loop_wakes_exactly_on_schedule_and_flies_sims_commands() {
    let s = scenario(50);
    let clock = FakeClock::new(Vec::new());
    let mut ports = FakePorts::new(&clock, &s);
    let (out, seen) = run(&clock, &mut ports, &s, settings(&s), 0);
    assert_eq!(out.outcome, Outcome::Completed);
    assert_eq!(out.stop, None);
    assert_eq!(wrenches(&seen), sim_wrenches(&s), "bit for bit");
    for (r, t, st) in &seen.cycles {
        assert_eq!(t.wakeup_ns, Some(0), "cycle {}", r.k);
        assert_eq!(t.round_trip_ns, Some(2 * HOP + COMPUTE));
        assert_eq!(t.controller_compute_ns, Some(COMPUTE));
        assert_eq!(*st, CycleStatus::default(), "cycle {}", r.k);
    }
    // 50 periods from t0, the last one's exchange after it; t0 is 2 T after
    // the start.
    assert_eq!(
        clock.now_ns(),
        1_000_000_000 + 2 * T + 49 * T + 2 * HOP + COMPUTE
    );
}

#[test]
fn a_late_wake_up_runs_its_cycle_late_and_the_next_ones_catch_up_without_a_skip() {
    let s = scenario(50);
    // The sixth sleep (cycle 5's) wakes 3.5 periods late.
    let clock = FakeClock::new(vec![(5, 3 * T + T / 2)]);
    let mut ports = FakePorts::new(&clock, &s);
    let (out, seen) = run(&clock, &mut ports, &s, settings(&s), 0);
    assert_eq!(out.outcome, Outcome::Completed);
    let ks: Vec<u64> = seen.cycles.iter().map(|(r, _, _)| r.k).collect();
    assert_eq!(
        ks,
        (0..50).collect::<Vec<_>>(),
        "every cycle once, in order"
    );
    let exchange = 2 * HOP + COMPUTE;
    for (r, t, st) in &seen.cycles {
        let k = r.k;
        match k {
            5 => {
                assert_eq!(t.wakeup_ns, Some(3 * T + T / 2));
                assert!(st.late_wakeup && st.host_late && !st.catch_up);
            }
            6..=8 => {
                // Released at once, as soon as the one before is done.
                let lag = (8 - k) * T + T / 2 + (k - 5) * exchange;
                assert_eq!(t.wakeup_ns, None, "cycle {k} did not sleep");
                assert_eq!(t.release_lag_ns, Some(lag), "cycle {k}");
                assert!(st.catch_up && st.host_late && !st.late_wakeup, "cycle {k}");
            }
            _ => {
                assert_eq!(t.wakeup_ns, Some(0), "cycle {k} back on schedule");
                assert!(!st.catch_up && !st.host_late && !st.late_wakeup);
            }
        }
        assert!(!st.fallback && !st.controller_late, "cycle {k} answered");
    }
    assert_eq!((out.misses.catch_up, out.misses.late_wakeups), (3, 1));
    assert_eq!(out.misses.host_late, 4);
    assert_eq!(
        out.timings.wakeup.histogram().len(),
        47,
        "catch-up cycles did not sleep"
    );
    // Lateness changes when, never what, is simulated.
    assert_eq!(wrenches(&seen), sim_wrenches(&s));
}

#[test]
fn a_silent_controller_gets_the_fallback_at_its_deadline_and_stop_after_ends_the_run() {
    let s = scenario(50);
    let clock = FakeClock::new(Vec::new());
    let mut ports = FakePorts::new(&clock, &s);
    ports.controller_silent_from = 10;
    let (out, seen) = run(&clock, &mut ports, &s, settings(&s), 5);
    assert_eq!(out.stop, Some(StopReason::TooManyMisses));
    assert_eq!(out.outcome, Outcome::Stopped { cycle: 15 });
    assert_eq!(seen.cycles.len(), 15);
    let held = seen.cycles[9].0.command.wrench;
    for (r, t, st) in &seen.cycles[10..] {
        assert!(st.controller_late && st.fallback, "cycle {}", r.k);
        assert_eq!(r.command.wrench, held, "hold: the last good wrench");
        // The wait ended exactly at the deadline; the plant's states were
        // already there.
        assert_eq!(t.cycle_ns, Some(800_000), "cycle {}", r.k);
        assert_eq!(t.round_trip_ns, None);
    }
    let kinds: Vec<(u64, EventKind)> = seen.events.iter().map(|e| (e.cycle, e.kind)).collect();
    assert_eq!(
        kinds,
        [
            (0, EventKind::Started),
            (10, EventKind::FallbackApplied),
            (15, EventKind::Stopped)
        ]
    );
    assert_eq!(out.misses.controller_late, 5);
}

#[test]
fn a_silent_plant_stops_the_run_after_the_supervision_timeout() {
    let s = scenario(50);
    let clock = FakeClock::new(Vec::new());
    let mut ports = FakePorts::new(&clock, &s);
    ports.plant_silent_from = 3;
    let (out, seen) = run(&clock, &mut ports, &s, settings(&s), 0);
    assert_eq!(out.stop, Some(StopReason::PlantLost));
    assert_eq!(out.outcome, Outcome::Stopped { cycle: 3 });
    assert_eq!(seen.cycles.len(), 3);
    assert!(seen
        .events
        .iter()
        .any(|e| e.cycle == 3 && e.kind == EventKind::PlantUnresponsive));
    // Cycle 3 was released on time and waited out the whole timeout.
    assert_eq!(
        clock.now_ns(),
        1_000_000_000 + 2 * T + 3 * T + 2_000_000_000
    );
}

#[test]
fn with_both_links_each_cycle_counts_both_links_rejections() {
    let s = scenario(20);
    let clock = FakeClock::new(Vec::new());
    let mut ports = FakePorts::new(&clock, &s);
    ports.links = true;
    let mut with_links = settings(&s);
    with_links.controller_link = true;
    with_links.plant_link = true;
    let (out, seen) = run(&clock, &mut ports, &s, with_links, 0);
    // The plant link throws one frame away a cycle, the controller's two.
    for (r, _, st) in &seen.cycles {
        assert_eq!(st.link_rejected, 3, "cycle {}", r.k);
    }
    assert_eq!(out.misses.link_rejected, 60);
    assert_eq!((out.plant_link_counts.crc, out.link_counts.crc), (20, 40));
}

#[test]
fn a_spin_window_sleeps_to_its_start_spins_to_the_release_and_counts_an_overslept_sleep() {
    let s = scenario(20);
    // The sixth sleep wakes 150 us late: past the 100-us window.
    let clock = FakeClock::new(vec![(5, 150_000)]);
    let mut ports = FakePorts::new(&clock, &s);
    let mut spinning = settings(&s);
    spinning.spin_ns = 100_000;
    let (out, seen) = run(&clock, &mut ports, &s, spinning, 0);
    let t0 = 1_000_000_000 + 2 * T;
    let targets = clock.targets.borrow().clone();
    // Each cycle: a sleep to 100 us before its release, then a spin to the
    // release; the overslept cycle has no spin.
    let mut expected = Vec::new();
    for k in 0..20 {
        let release = t0 + k * T;
        expected.push(('s', release - 100_000));
        if k != 5 {
            expected.push(('p', release));
        }
    }
    assert_eq!(targets, expected);
    assert_eq!(out.spin.overslept, 1);
    assert_eq!(out.spin.spun_ns, 19 * 100_000, "the whole window, 19 times");
    for (r, t, _) in &seen.cycles {
        let lag = if r.k == 5 { 50_000 } else { 0 };
        assert_eq!(t.wakeup_ns, Some(lag), "cycle {}", r.k);
    }
    assert_eq!(
        wrenches(&seen),
        sim_wrenches(&s),
        "spinning changes when, not what"
    );
}

#[test]
fn an_answer_sent_after_the_deadline_is_late_even_if_the_loop_first_looks_after_it_came() {
    let s = scenario(20);
    let clock = FakeClock::new(Vec::new());
    let mut ports = FakePorts::new(&clock, &s);
    ports.answered_after_deadline_at = 7;
    let (out, seen) = run(&clock, &mut ports, &s, settings(&s), 0);
    assert_eq!(out.outcome, Outcome::Completed);
    let late: Vec<u64> = seen
        .cycles
        .iter()
        .filter(|(_, _, st)| st.controller_late)
        .map(|(r, _, _)| r.k)
        .collect();
    assert_eq!(late, [7], "the one answer sent after its deadline");
    let (r, _, st) = &seen.cycles[7];
    assert!(st.fallback);
    assert_eq!(r.command.wrench, seen.cycles[6].0.command.wrench, "held");
    assert_eq!(out.misses.controller_late, 1);
}
