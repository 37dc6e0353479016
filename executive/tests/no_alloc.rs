//! The closed loop allocates nothing per cycle.
//!
//! This test binary installs the executive's counting global allocator
//! (`executive::rt::alloc_count`, which counts the allocations and reallocations
//! of the threads that ask to be counted: here the test's own) and checks, after setup and a warm-up, that the
//! per-cycle work makes none:
//! first through `executive::sim::run` on the default scenario (the counter
//! read by the observer at cycle 10 and at the last cycle), then through a
//! hand-written loop of measurement noise, `RelativeState::in_formulation`,
//! `Controller::command`, rotor allocation and the plant's RK4 step for each
//! of the four laws in each of the three formulations. It is the only test in its binary so that nothing else
//! allocates while it counts. Run with `cargo test -p executive --test no_alloc`.

mod common;

use std::hint::black_box;

use controller::{Controller, Fdsm, Formulation, Fsm, Law, Lsm, Pd, RelativeState};
use executive::config::{Config, Scenario};
use executive::cycle::Outcome;
use executive::rt::alloc_count::{count as allocations, CountingAllocator};
use executive::sim;
use plant::{MeasurementNoise, Vehicle};

// The binary's own allocator, counting only threads that ask: libtest's main
// thread allocates for its own bookkeeping after spawning the test thread,
// and on this 2-vCPU machine that landed inside the counted window in about
// one run in three (4 allocations, none of them the loop's).
#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Cycles of the hand-written loop run before counting starts.
const WARM_UP_CYCLES: u64 = 10;
/// Cycles of the hand-written loop counted, per law (2 s at 1 kHz).
const COUNTED_CYCLES: u64 = 2000;

/// Runs cycles `from..to` of `scenario`'s loop with `controller`, from the
/// state and noise stream in `state`.
fn run_cycles(
    scenario: &Scenario,
    controller: &mut Controller,
    state: &mut (Vehicle, MeasurementNoise),
    from: u64,
    to: u64,
) {
    let (x, noise) = state;
    let h = scenario.step_s();
    for k in from..to {
        let t = k as f64 / scenario.rate_hz;
        let truth = x.measure();
        let desired = scenario.trajectory.at(t);
        let measured = noise.corrupt(&truth);
        let relative = RelativeState::in_formulation(x.formulation(), &measured, &desired);
        let command = controller.command(&relative);
        black_box(scenario.rotors.allocate(&command.wrench));
        x.step(&scenario.plant, &command.wrench, t, h);
    }
}

#[test]
fn the_closed_loop_allocates_nothing_per_cycle() {
    common::count_this_threads_allocations();

    // Setup may allocate: the configuration, the scenario, the closure.
    let scenario = Config::default()
        .scenario("<defaults>")
        .expect("the default configuration is valid");
    let last = scenario.cycles - 1;

    // 1. The one-process scenario runner, FDSM with default noise, 20 s.
    let (mut at_cycle_10, mut at_last_cycle) = (None, None);
    let result = sim::run(&scenario, |record| {
        if record.k == 10 {
            at_cycle_10 = Some(allocations());
        }
        if record.k == last {
            at_last_cycle = Some(allocations());
        }
    });
    assert_eq!(
        result.outcome,
        Outcome::Completed,
        "the default scenario completes"
    );
    let at_cycle_10 = at_cycle_10.expect("cycle 10 was observed");
    let at_last_cycle = at_last_cycle.expect("the last cycle was observed");
    assert_eq!(
        at_last_cycle - at_cycle_10,
        0,
        "sim::run allocated {} times over cycles 10..{last}",
        at_last_cycle - at_cycle_10
    );

    // 2. Plant step + relative state + Controller::command, for each law in
    //    each formulation.
    let laws = [
        Law::Fdsm(Fdsm::default()),
        Law::Lsm(Lsm::default()),
        Law::Fsm(Fsm::default()),
        Law::Pd(Pd::default()),
    ];
    for (law, formulation) in laws
        .into_iter()
        .flat_map(|l| Formulation::ALL.map(|f| (l, f)))
    {
        let mut controller = Controller {
            law,
            ..scenario.controller
        };
        let mut state = (
            Vehicle::new(formulation, &scenario.initial),
            MeasurementNoise::new(scenario.noise, scenario.seed),
        );
        run_cycles(&scenario, &mut controller, &mut state, 0, WARM_UP_CYCLES);
        let start = allocations();
        run_cycles(
            &scenario,
            &mut controller,
            &mut state,
            WARM_UP_CYCLES,
            WARM_UP_CYCLES + COUNTED_CYCLES,
        );
        let made = allocations() - start;
        assert!(
            state.0.is_finite(),
            "{} in {formulation}: the plant state stays finite",
            law.name()
        );
        assert_eq!(
            made,
            0,
            "{} in {formulation}: {made} allocations over {COUNTED_CYCLES} cycles",
            law.name()
        );
    }
}
