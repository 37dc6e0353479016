//! `octohil run`: the fixed-rate executive, with the plant and the controller
//! as separate processes exchanging state and wrench over iceoryx2.
//!
//! Owns the shape of a run: the set-up ([`setup`]), the real-time set-up of
//! the cycle thread, the loop ([`cycle_loop`], over [`ports`]), the end and
//! the report ([`summary`]). The decisions of each cycle are the arbiter's
//! (`crate::cycle::arbiter`); the processes are [`supervisor`]'s. For
//! cycle k with period T:
//!
//! 1. sleep until the absolute release `t0 + kT` (CLOCK_MONOTONIC,
//!    `TIMER_ABSTIME`); send the plant the release with the wrench applied
//!    over the previous cycle;
//! 2. the plant integrates to `t_k` and publishes its true state (to the
//!    executive) and its measured state (to the controller and the executive);
//! 3. the controller answers with the wrench for `[t_k, t_{k+1}]`; the
//!    executive waits for it until the deadline, counted from the actual
//!    release;
//! 4. the executive applies it if it is on time, finite and within limits,
//!    and the policy's fallback otherwise, records the cycle, and moves on.
//!
//! **Catching up.** The schedule is absolute: a late wake-up runs cycle k
//! late (counted as `host_late`), and the next release is still `t0 +
//! (k+1)T`, so a burst of lateness is absorbed by the cycles that follow and
//! nothing drifts. No cycle is ever skipped: each one is integrated exactly
//! once, so the simulated time stays the cycle count times T and a late host
//! cannot change what is simulated, only when.
//!
//! With `--afap` nothing sleeps and nothing runs at real-time priority; the
//! executive waits for every wrench (the `wait` policy) up to the
//! supervision timeout, so the results never depend on the host's timing and
//! equal `octohil sim` bit for bit.

pub mod budget;
pub mod cycle_loop;
pub mod ports;
pub mod role;
pub mod setup;
pub mod summary;
pub mod supervisor;

use std::time::Duration;

use io::wire::{status, Release};
use plant::DualVector;

use self::cycle_loop::{run_loop, LoopOutput, LoopSettings, Observer};
use self::ports::LoopPorts as _;
use self::role::options::Fault;
use self::summary::{LinkJson, ProcessJson, RunExtras, RunOutput};
use crate::config::{Config, Policy, Scenario};
use crate::cycle::events::{EventJson, EventKind, Events};
use crate::cycle::ArbiterSettings;
use crate::rt::{
    monotonic_ns, setup_current_thread, DmaLatencyGuard, MonotonicClock, RealtimeJson,
    RealtimeRequest,
};

/// Channel names, shared by the executive and the roles.
pub mod topics {
    /// Executive -> plant.
    pub const RELEASE: &str = "release";
    /// Plant -> controller, executive: measured state.
    pub const STATE: &str = "state";
    /// Plant -> executive: true state.
    pub const TRUTH: &str = "truth";
    /// Controller -> executive: one channel per controller process, since
    /// a channel keeps its one writer slot for life.
    #[must_use]
    pub fn wrench(generation: u32) -> String {
        format!("wrench-{generation}")
    }

    /// Controller processes a run can have: the first and its restarts.
    pub const MAX_CONTROLLER_GENERATIONS: u32 = 8;
}

/// How `octohil run` was asked to run, beyond the configuration.
#[derive(Clone, Debug)]
pub struct RunMode {
    /// As fast as possible: no sleeping, no real-time priority, `wait` policy.
    pub afap: bool,
    /// A fault for the first controller process to inject (testing).
    pub fault: Option<Fault>,
    /// The controller is a flight board behind this link.
    pub controller_link: Option<io::spec::LinkSpec>,
    /// The plant is a flight board behind this link.
    pub plant_link: Option<io::spec::LinkSpec>,
    /// Number width on the link.
    pub link_precision: io::link::Precision,
    /// Hold the link to its nominal baud.
    pub link_pace: bool,
    /// A link emulated on the shared-memory path.
    pub emulation: Option<crate::cycle::emulation::LinkEmulation>,
}

/// Runs the scenario as three processes, telling `observer` what happens.
pub fn run(
    config: &Config,
    scenario: &Scenario,
    mode: &RunMode,
    observer: &mut impl Observer,
) -> anyhow::Result<RunOutput> {
    let exec = &config.executive;
    let policy = if mode.afap { Policy::Wait } else { exec.policy };
    let cpus = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    // --afap takes no real-time priority, but it keeps the CPU pinning and
    // the DMA latency request, and its waits yield instead of sleeping: the
    // three processes hand over to each other on one CPU by a context switch,
    // with no wake-up, no cross-CPU interrupt and no idle state in between.
    // Measured here: 180x real time, against 55x with blocking waits.
    let roles_cpu = exec.cpu.unwrap_or(cpus - 1);
    let request = RealtimeRequest {
        priority: (!mode.afap && exec.priority > 0).then_some(exec.priority),
        cpu: Some(roles_cpu),
        lock_memory: !mode.afap && exec.lock_memory,
    };
    // Polled hops: a poller must never hold the CPU its input comes from,
    // so the executive moves to a CPU of its own (with the log writer's,
    // CPU 0 on two CPUs) and the plant and the controller share the other.
    let polled = setup::polled_hops(config, mode);
    let own_request = RealtimeRequest {
        cpu: Some(if polled {
            (roles_cpu + 1) % cpus
        } else {
            roles_cpu
        }),
        ..request
    };
    let mut started = match setup::start(config, mode, &request) {
        Ok(s) => s,
        Err(e) => return Ok(failed_start(scenario, mode, policy, &e)),
    };

    // The cycle thread is this one: real-time set-up after the children are
    // up, so their start-up is not at real-time priority.
    let (realtime, dma) = realtime_setup(&own_request, exec.dma_latency);
    let mut events = Events::with_capacity(4096);
    if !realtime.refused.is_empty() || (exec.dma_latency && dma.is_none()) {
        events.push(
            0,
            EventKind::PrivilegeMissing,
            "a real-time request was refused",
        );
    }
    let settings = loop_settings(config, scenario, mode, policy);
    // A PX4 board in real time answers when it answers: its newest command
    // applies while it is young enough. Everything else is lockstep.
    let max_age_cycles = if settings.motor_level && !mode.afap {
        scenario.mavlink.max_command_age_cycles
    } else {
        0
    };
    let arbiter = ArbiterSettings {
        policy,
        max_age_cycles,
        stop_after: exec.stop_after,
    };
    let out = run_loop(
        &MonotonicClock,
        &mut started.ports,
        observer,
        scenario,
        settings,
        arbiter,
        events,
        &realtime,
    )?;
    drop(dma);
    let processes = stop_roles(started, scenario.cycles);
    let windows = (settings.spin_ns / 1000, settings.poll_ns / 1000);
    Ok(report(out, windows, mode, policy, realtime, processes))
}

/// The loop's settings for this run.
fn loop_settings(
    config: &Config,
    scenario: &Scenario,
    mode: &RunMode,
    policy: Policy,
) -> LoopSettings {
    let exec = &config.executive;
    let period_ns = scenario.period_ns();
    let supervision_ns = (exec.supervision_timeout_s * 1e9) as u64;
    let wall = i128::from(crate::rt::host::unix_now_ns());
    LoopSettings {
        cycles: scenario.cycles,
        period_ns,
        answer_within_ns: if policy == Policy::Wait {
            supervision_ns
        } else {
            (exec.deadline_fraction * period_ns as f64) as u64
        },
        supervision_ns,
        sleep: !mode.afap,
        respawn: exec.respawn,
        controller_link: mode.controller_link.is_some(),
        plant_link: mode.plant_link.is_some(),
        unix_minus_clock_ns: wall - i128::from(monotonic_ns()),
        safe_wrench: exec.safe_wrench.map(DualVector::from_array),
        spin_ns: if mode.afap {
            0
        } else {
            exec.spin_us.saturating_mul(1000)
        },
        poll_ns: if setup::polled_hops(config, mode) {
            exec.poll_us.saturating_mul(1000)
        } else {
            0
        },
        motor_level: config.executive.motor_board(),
        ardupilot: config.executive.ardupilot_controller(),
    }
}

/// Real-time set-up of the calling thread, and the DMA latency request.
fn realtime_setup(
    request: &RealtimeRequest,
    dma_latency: bool,
) -> (RealtimeJson, Option<DmaLatencyGuard>) {
    let got = setup_current_thread(request);
    let dma = if dma_latency {
        match DmaLatencyGuard::hold() {
            Ok(g) => Some(g),
            Err(e) => {
                eprintln!("octohil: cannot hold the CPU DMA latency at 0: {e}");
                None
            }
        }
    } else {
        None
    };
    for r in &got.refused {
        eprintln!("octohil: real-time request refused, running without it: {r}");
    }
    let realtime = RealtimeJson {
        sched_policy: got.sched_policy,
        priority: got.priority,
        affinity: got.affinity,
        mlockall: got.mlockall,
        dma_latency_held: dma.is_some(),
        refused: got.refused,
    };
    (realtime, dma)
}

/// Stops the roles (the plant by its last release, both by SIGTERM) and
/// lists every process the run had.
fn stop_roles(mut started: setup::Started, cycles: u64) -> Vec<ProcessJson> {
    // Before the last release: the controller ends when the plant passes it
    // on, and must not be started again for that.
    started.plant.stop_respawning();
    started.controller.stop_respawning();
    let _ = started.ports.send_release(&Release {
        cycle: cycles,
        status: status::FINAL,
        ..Release::default()
    });
    let own = std::process::id();
    let mut processes = vec![ProcessJson {
        role: "executive",
        pid: own,
        cpu_time_s: crate::rt::host::cpu_time_s(own),
    }];
    for (role, s) in [
        ("plant", &started.plant),
        ("controller", &started.controller),
    ] {
        if let Ok(pids) = s.status.pids.lock() {
            processes.extend(pids.iter().map(|&pid| ProcessJson {
                role,
                pid,
                cpu_time_s: crate::rt::host::cpu_time_s(pid),
            }));
        }
    }
    started.plant.shutdown(Duration::from_secs(1));
    started.controller.shutdown(Duration::from_secs(1));
    processes
}

/// The run's output from what the loop left.
fn report(
    out: LoopOutput,
    (spin_us, poll_us): (u64, u64),
    mode: &RunMode,
    policy: Policy,
    realtime: RealtimeJson,
    processes: Vec<ProcessJson>,
) -> RunOutput {
    let result = out.recorder.finish(out.outcome);
    let planned_ns = (out.wall_time_s * 1e9).max(1.0);
    let spin = summary::SpinJson {
        window_us: spin_us,
        overslept: out.spin.overslept,
        spin_share: out.spin.spun_ns as f64 / planned_ns,
    };
    let poll = summary::PollJson { window_us: poll_us };
    let events = out
        .events
        .list()
        .iter()
        .map(|e| EventJson {
            cycle: e.cycle,
            kind: e.kind.as_str(),
            detail: e.detail.to_string(),
        })
        .collect();
    RunOutput {
        result,
        stop: out.stop,
        wall_time_s: out.wall_time_s,
        extras: RunExtras {
            stop_reason: out.stop.map(summary::StopReason::as_str),
            mode: if mode.afap { "afap" } else { "realtime" },
            policy: policy.as_str(),
            timing: out.timings.summary(),
            timings: out.timings,
            misses: out.misses,
            events,
            events_dropped: out.events.dropped(),
            realtime,
            processes,
            trace_dropped: out.trace_dropped,
            allocations: out.allocations,
            link: mode
                .controller_link
                .as_ref()
                .map(|spec| LinkJson::new(spec, mode.link_precision, &out.link_counts)),
            plant_link: mode
                .plant_link
                .as_ref()
                .map(|spec| LinkJson::new(spec, mode.link_precision, &out.plant_link_counts)),
            error: None,
            spin,
            poll,
            mavlink: out
                .mavlink
                .as_ref()
                .map(|t| summary::MavlinkJson::new(&t.last, &t.ages)),
            ardupilot: out.ardupilot.map(summary::ArdupilotJson::from),
        },
    }
}

/// The output of a run whose roles never became ready: no cycle, the
/// reason, and the same report as any stopped run, so `--json` still
/// prints its one object and the log still closes with its summary.
fn failed_start(
    scenario: &Scenario,
    mode: &RunMode,
    policy: Policy,
    e: &anyhow::Error,
) -> RunOutput {
    let mut events = Events::with_capacity(1);
    events.push(
        0,
        EventKind::Stopped,
        summary::StopReason::StartupFailed.as_str(),
    );
    let out = LoopOutput {
        recorder: crate::cycle::Recorder::new(scenario),
        outcome: crate::cycle::Outcome::Stopped { cycle: 0 },
        stop: Some(summary::StopReason::StartupFailed),
        timings: crate::cycle::events::Timings::new(),
        misses: crate::cycle::events::Misses::default(),
        events,
        trace_dropped: 0,
        link_counts: io::wire::LinkCounts::default(),
        plant_link_counts: io::wire::LinkCounts::default(),
        allocations: summary::AllocationsJson::default(),
        wall_time_s: 0.0,
        start_unix_ns: crate::rt::host::unix_now_ns(),
        spin: cycle_loop::SpinCounts::default(),
        mavlink: None,
        ardupilot: None,
    };
    let realtime = RealtimeJson::none();
    let executive = ProcessJson {
        role: "executive",
        pid: std::process::id(),
        cpu_time_s: None,
    };
    let mut output = report(out, (0, 0), mode, policy, realtime, vec![executive]);
    output.extras.error = Some(format!("{e:#}"));
    output
}
