//! The closed loop allocates nothing per cycle.
//!
//! This test binary installs a counting global allocator (a wrapper around
//! [`std::alloc::System`] that counts every allocation and reallocation made
//! by the test's thread) and checks, after setup and a warm-up, that the
//! per-cycle work makes none:
//! first through `executive::sim::run` on the default scenario (the counter
//! read by the observer at cycle 10 and at the last cycle), then through a
//! hand-written loop of measurement noise, `RelativeState::new`,
//! `Controller::command`, rotor allocation and the plant's RK4 step for each
//! of the four laws. It is the only test in its binary so that nothing else
//! allocates while it counts. Run with `cargo test -p executive --test no_alloc`.
// Implementing `GlobalAlloc` requires `unsafe` (the trait and its methods are
// unsafe); this file only forwards to `System`, so the workspace's
// `unsafe_code = "deny"` is lifted here alone.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;
use std::sync::atomic::{AtomicU64, Ordering};

use controller::{Controller, Fdsm, Fsm, Law, Lsm, Pd, RelativeState};
use executive::config::{Config, Scenario};
use executive::sim::{self, Outcome};
use plant::MeasurementNoise;

/// Allocations (including reallocations) made by counting threads.
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// Whether this thread's allocations are counted. Only the test's own
    /// thread is: libtest's main thread allocates for its own bookkeeping
    /// after spawning the test thread, and on this 2-vCPU machine that lands
    /// inside the counted window in about one run in three (4 allocations,
    /// none of them the loop's). A `const` thread-local of a `Copy` type
    /// needs no allocation and no destructor, so the allocator can read it.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

/// Counts one allocation if the calling thread is counted.
fn count() {
    if COUNTED.try_with(Cell::get).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

/// `System`, counting each allocation of a counted thread in [`ALLOCATIONS`].
struct CountingAllocator;

// SAFETY: every method forwards to `System` with the caller's arguments
// unchanged, so `System`'s guarantees carry over; counting has no effect on
// the memory handed out.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller upholds `GlobalAlloc::alloc`'s contract.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller upholds `GlobalAlloc::alloc_zeroed`'s contract.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: the caller upholds `GlobalAlloc::realloc`'s contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller upholds `GlobalAlloc::dealloc`'s contract.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// The allocation counter now.
fn allocations() -> u64 {
    ALLOCATIONS.load(Ordering::SeqCst)
}

/// Cycles of the hand-written loop run before counting starts.
const WARM_UP_CYCLES: u64 = 10;
/// Cycles of the hand-written loop counted, per law (2 s at 1 kHz).
const COUNTED_CYCLES: u64 = 2000;

/// Runs cycles `from..to` of `scenario`'s loop with `controller`, from the
/// state and noise stream in `state`.
fn run_cycles(
    scenario: &Scenario,
    controller: &mut Controller,
    state: &mut (plant::PlantState, MeasurementNoise),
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
        let relative = RelativeState::new(&measured, &desired);
        let command = controller.command(&relative);
        black_box(scenario.rotors.allocate(&command.wrench));
        *x = scenario.plant.step(x, &command.wrench, t, h);
    }
}

#[test]
fn the_closed_loop_allocates_nothing_per_cycle() {
    // Count this thread's allocations from here on.
    COUNTED.set(true);

    // The counter sees allocations at all (the allocator is installed).
    let before = allocations();
    drop(black_box(Vec::<u64>::with_capacity(16)));
    assert!(
        allocations() > before,
        "the counting allocator is not in use"
    );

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

    // 2. Plant step + RelativeState::new + Controller::command, for each law.
    let laws = [
        Law::Fdsm(Fdsm::default()),
        Law::Lsm(Lsm::default()),
        Law::Fsm(Fsm::default()),
        Law::Pd(Pd::default()),
    ];
    for law in laws {
        let mut controller = Controller {
            law,
            ..scenario.controller
        };
        let mut state = (
            scenario.initial,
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
            "{}: the plant state stays finite",
            law.name()
        );
        assert_eq!(
            made,
            0,
            "{}: {made} allocations over {COUNTED_CYCLES} cycles",
            law.name()
        );
    }
}
