//! `octohil run`: the fixed-rate executive, with the plant and the controller
//! as separate processes exchanging state and wrench over iceoryx2.
//!
//! Owns the cycle loop and its decisions. For cycle k with period T:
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

pub mod bridge;
pub mod roles;
pub mod supervisor;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use io::ipc::{clean_dead_nodes, IpcNode, IpcReceiver, IpcSender};
use io::transport::Sender as _;
use io::wire::{status, Release, StateMessage, WrenchMessage};
use plant::disturbance::weight;
use plant::dual_quaternion::rotate_inverse;
use plant::nalgebra::Vector3;
use plant::DualVector;
use serde::Serialize;

use self::roles::Fault;
use self::supervisor::{SpawnSpec, Supervisor};
use crate::alloc_count::{track_this_thread, SinceWarmup};
use crate::config::{Config, Policy, Scenario};
use crate::cycle::convert::{command, from_wire};
use crate::cycle::events::{
    CycleStatus, CycleTiming, Event, EventJson, EventKind, Events, Misses, TimingSummary, Timings,
};
use crate::cycle::{CycleRecord, Outcome, RunResult};
use crate::rt::{
    monotonic_ns, setup_current_thread, sleep_until, DmaLatencyGuard, RealtimeReport,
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

/// Why the loop stopped before its last cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// SIGINT.
    Interrupted,
    /// SIGTERM.
    Terminated,
    /// `stop_after` consecutive misses.
    TooManyMisses,
    /// The controller exited and `respawn` is off.
    ControllerExited,
    /// The plant exited or stopped answering.
    PlantLost,
    /// The vehicle diverged.
    Diverged,
}

impl StopReason {
    /// The JSON's `stop_reason`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Interrupted => "sigint",
            Self::Terminated => "sigterm",
            Self::TooManyMisses => "too_many_misses",
            Self::ControllerExited => "controller_exited",
            Self::PlantLost => "plant_lost",
            Self::Diverged => "diverged",
        }
    }

    /// The process exit code for this stop.
    #[must_use]
    pub fn exit_code(self) -> u8 {
        match self {
            Self::Interrupted => 130,
            Self::Terminated => 143,
            _ => 1,
        }
    }
}

/// One process of the run.
#[derive(Clone, Debug, Serialize)]
pub struct ProcessJson {
    /// `executive`, `plant` or `controller`.
    pub role: &'static str,
    /// Its pid.
    pub pid: u32,
}

/// The real-time facts of the run (the `realtime` object).
#[derive(Clone, Debug, Serialize)]
pub struct RealtimeJson {
    /// `SCHED_FIFO` or `SCHED_OTHER` (the executive's cycle thread).
    pub sched_policy: String,
    /// SCHED_FIFO priority in force.
    pub priority: Option<u8>,
    /// CPU of the cycle threads.
    pub affinity: Option<usize>,
    /// mlockall in force in the executive.
    pub mlockall: bool,
    /// /dev/cpu_dma_latency held at 0.
    pub dma_latency_held: bool,
    /// What was asked for and refused.
    pub refused: Vec<String>,
}

/// Everything `octohil run` reports besides the metrics.
#[derive(Clone, Debug, Serialize)]
pub struct RunExtras {
    /// `sigint`, `sigterm`, `too_many_misses`, ...; `null` when completed.
    pub stop_reason: Option<&'static str>,
    /// `realtime` or `afap`.
    pub mode: &'static str,
    /// The fallback policy.
    pub policy: &'static str,
    /// Latency percentiles.
    pub timing: TimingSummary,
    /// The histograms themselves (attached to the log).
    #[serde(skip)]
    pub timings: Timings,
    /// Miss counts by cause.
    pub misses: Misses,
    /// What happened, in order.
    pub events: Vec<EventJson>,
    /// Events that did not fit in the list.
    pub events_dropped: u64,
    /// Real-time facts.
    pub realtime: RealtimeJson,
    /// Every process of the run.
    pub processes: Vec<ProcessJson>,
    /// Trace rows dropped because the writer fell behind (real time only).
    pub trace_dropped: u64,
    /// Heap allocations of each process's cycle thread after warm-up.
    pub allocations: AllocationsJson,
    /// The flight-board link, when the controller is behind one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkJson>,
    /// The flight-board link, when the plant is behind one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plant_link: Option<LinkJson>,
}

/// The `link` object of `run --json`: the link and what it threw away, by
/// cause, as the bridge last reported.
#[derive(Clone, Debug, Serialize)]
pub struct LinkJson {
    /// The link, as given.
    pub spec: String,
    /// `f64` or `f32`.
    pub precision: &'static str,
    /// Counts by cause: `lost`, `duplicated`, `stale`, `ahead`, `crc`,
    /// `framing`, `oversize`, `malformed`.
    pub counts: std::collections::BTreeMap<&'static str, u32>,
}

impl LinkJson {
    fn new(spec: &io::spec::LinkSpec, precision: io::link::Precision, counts: [u32; 8]) -> Self {
        Self {
            spec: spec.to_string(),
            precision: precision.as_str(),
            counts: io::wire::LINK_COUNT_NAMES
                .iter()
                .copied()
                .zip(counts)
                .collect(),
        }
    }
}

/// Heap allocations on the cycle path after warm-up, per process (the
/// largest a role reported during the run).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct AllocationsJson {
    /// The executive's cycle thread.
    pub executive: u64,
    /// The plant's.
    pub plant: u64,
    /// The controller's (over every controller process of the run).
    pub controller: u64,
}

/// The result of `octohil run`.
pub struct RunOutput {
    /// Metrics and outcome, as `sim` reports them.
    pub result: RunResult,
    /// Why it stopped early, if it did.
    pub stop: Option<StopReason>,
    /// The rest of the report.
    pub extras: RunExtras,
    /// Wall time of the loop [s].
    pub wall_time_s: f64,
}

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

/// The executive's ports.
struct Ports {
    release: IpcSender<Release>,
    state: IpcReceiver<StateMessage>,
    truth: IpcReceiver<StateMessage>,
    /// One per controller generation, index = generation - 1.
    wrench: Vec<IpcReceiver<WrenchMessage>>,
    _channels: Vec<io::ipc::Channel>,
    _node: IpcNode,
}

/// Waits for the message of cycle `k` on `rx` until `deadline`, counting
/// and dropping older ones (and newer ones, which cannot be right).
fn receive_cycle<T: io::wire::CycleMessage>(
    rx: &mut impl io::transport::Receiver<T>,
    k: u64,
    deadline: u64,
    stale: &mut u64,
    out_of_order: &mut u64,
) -> anyhow::Result<Option<T>> {
    loop {
        match rx.receive_until(deadline)? {
            None => return Ok(None),
            Some(m) if m.cycle() == k => return Ok(Some(m)),
            Some(m) if m.cycle() < k => *stale += 1,
            Some(_) => *out_of_order += 1,
        }
    }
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

/// Runs the scenario as three processes, telling `observer` what happens.
#[allow(clippy::too_many_lines)]
pub fn run(
    config: &Config,
    scenario: &Scenario,
    mode: &RunMode,
    observer: &mut impl Observer,
) -> anyhow::Result<RunOutput> {
    let exec = &config.executive;
    let policy = if mode.afap { Policy::Wait } else { exec.policy };
    let period_ns = (1e9 / scenario.rate_hz).round() as u64;
    let deadline_ns = if policy == Policy::Wait {
        (exec.supervision_timeout_s * 1e9) as u64
    } else {
        (exec.deadline_fraction * period_ns as f64) as u64
    };
    let supervision_ns = (exec.supervision_timeout_s * 1e9) as u64;
    let cpus = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    // --afap takes no real-time priority, but it keeps the CPU pinning and
    // the DMA latency request, and its waits yield instead of sleeping: the
    // three processes hand over to each other on one CPU by a context switch,
    // with no wake-up, no cross-CPU interrupt and no idle state in between.
    // Measured here: 180x real time, against 55x with blocking waits.
    let realtime = RealtimeRequest {
        priority: (!mode.afap && exec.priority > 0).then_some(exec.priority),
        cpu: Some(exec.cpu.unwrap_or(cpus - 1)),
        lock_memory: !mode.afap && exec.lock_memory,
    };

    let stop_int = Arc::new(AtomicBool::new(false));
    let stop_term = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&stop_int))?;
    signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&stop_term))?;

    match clean_dead_nodes() {
        Ok(0) => {}
        Ok(n) => eprintln!("octohil: removed the resources of {n} dead iceoryx2 node(s)"),
        Err(e) => eprintln!("octohil: could not check for dead iceoryx2 nodes: {e}"),
    }
    let run_id = format!("{}-{:x}", std::process::id(), monotonic_ns());
    let node = IpcNode::new(&run_id, "executive")?;
    // The executive creates every channel before any role starts, so the
    // roles only ever open them.
    let mut channels = vec![
        node.create_channel::<Release>(topics::RELEASE)?,
        node.create_channel::<StateMessage>(topics::STATE)?,
        node.create_channel::<StateMessage>(topics::TRUTH)?,
    ];
    let mut wrench = Vec::new();
    for g in 1..=topics::MAX_CONTROLLER_GENERATIONS {
        channels.push(node.create_channel::<WrenchMessage>(&topics::wrench(g))?);
        wrench.push(node.receiver(&topics::wrench(g))?);
    }
    let mut ports = Ports {
        release: node.sender(topics::RELEASE)?,
        state: node.receiver(topics::STATE)?,
        truth: node.receiver(topics::TRUTH)?,
        wrench,
        _channels: channels,
        _node: node,
    };

    let config_json =
        serde_json::to_string(config).context("encoding the configuration for the roles")?;
    let mut role_args = vec![
        "--run-id".to_string(),
        run_id.clone(),
        "--parent-pid".to_string(),
        std::process::id().to_string(),
    ];
    if let Some(c) = realtime.cpu {
        role_args.extend(["--cpu".to_string(), c.to_string()]);
    }
    if realtime.lock_memory {
        role_args.push("--lock-memory".to_string());
    }
    if mode.afap {
        role_args.push("--yield-wait".to_string());
        for w in &mut ports.wrench {
            w.set_yield_wait(true);
        }
        ports.release.set_notify(false);
    }
    let startup = Duration::from_secs_f64(exec.startup_timeout_s);
    // Every cycle thread at the same priority on the same CPU: a
    // notification then runs its receiver as soon as the sender blocks.
    // Staggered priorities (each receiver above its sender) were tried and
    // measured worse: the receiver preempted its sender inside the notifying
    // system call, and the wrench hop went from ~6 us to ~15 us.
    if let Some(p) = realtime.priority {
        role_args.extend(["--priority".to_string(), p.to_string()]);
    }
    // A role behind a board link bridges to it (see `bridge`).
    let with_link = |mut args: Vec<String>, link: Option<&io::spec::LinkSpec>| {
        if let Some(link) = link {
            args.extend([
                "--link".to_string(),
                link.to_string(),
                "--link-precision".to_string(),
                mode.link_precision.as_str().to_string(),
            ]);
            if mode.link_pace {
                args.push("--link-pace".to_string());
            }
        }
        args
    };
    let plant_args = with_link(role_args.clone(), mode.plant_link.as_ref());
    let plant = Supervisor::start(SpawnSpec {
        role: "plant",
        args: plant_args,
        first_only_args: Vec::new(),
        config_json: config_json.clone(),
        respawn: false,
        max_generations: 1,
        startup_timeout: startup,
    })?;
    let mut controller_args = with_link(role_args, mode.controller_link.as_ref());
    if let Some(e) = mode.emulation {
        controller_args.extend([
            "--emulate-delay".to_string(),
            e.delay.to_string(),
            "--emulate-jitter".to_string(),
            e.jitter.to_string(),
            "--emulate-loss".to_string(),
            e.loss.to_string(),
            "--emulate-seed".to_string(),
            e.seed.to_string(),
        ]);
    }
    let controller = match Supervisor::start(SpawnSpec {
        role: "controller",
        args: controller_args,
        first_only_args: mode
            .fault
            .map(|f| vec!["--fault".to_string(), f.to_string()])
            .unwrap_or_default(),
        config_json,
        respawn: exec.respawn,
        max_generations: topics::MAX_CONTROLLER_GENERATIONS,
        startup_timeout: startup,
    }) {
        Ok(c) => c,
        Err(e) => {
            plant.shutdown(Duration::from_secs(1));
            return Err(e);
        }
    };
    let pid_of = |s: &Supervisor| s.status.pid.load(Ordering::SeqCst);
    eprintln!(
        "octohil: run {run_id}: plant pid {}, controller pid {}",
        pid_of(&plant),
        pid_of(&controller)
    );

    // The cycle thread is this one: real-time set-up after the children are
    // up, so their start-up is not at real-time priority.
    let rt_report: RealtimeReport = setup_current_thread(&realtime);
    let dma = if exec.dma_latency {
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
    for r in &rt_report.refused {
        eprintln!("octohil: real-time request refused, running without it: {r}");
    }

    let mut recorder = crate::cycle::Recorder::new(scenario);
    let mut timings = Timings::new();
    let mut misses = Misses::default();
    let mut events = Events::with_capacity(4096);
    if !rt_report.refused.is_empty() || (exec.dma_latency && dma.is_none()) {
        events.push(
            0,
            EventKind::PrivilegeMissing,
            "a real-time request was refused",
        );
    }

    let safe_fixed = exec.safe_wrench.map(DualVector::from_array);
    let limits = scenario.controller.limits;
    let mut applied_prev = DualVector::zero();
    let mut applied_prev_fallback = false;
    let mut last_good: Option<DualVector> = None;
    let mut consecutive_misses = 0u64;
    let mut controller_generation = controller.status.generation.load(Ordering::SeqCst);
    let mut controller_down = false;
    let mut trace_dropped = 0u64;
    let mut link_counts = [0u32; 8];
    let mut plant_link_counts = [0u32; 8];
    // What a link threw away: every cause but `lost` (a late answer, which
    // the executive counts itself).
    let thrown = |c: &[u32; 8]| c[1..].iter().map(|&x| u64::from(x)).sum::<u64>();
    let mut outcome = Outcome::Completed;
    let mut stop: Option<StopReason> = None;

    let dma_latency_held = dma.is_some();
    let realtime_json = RealtimeJson {
        sched_policy: rt_report.sched_policy.clone(),
        priority: rt_report.priority,
        affinity: rt_report.affinity,
        mlockall: rt_report.mlockall,
        dma_latency_held,
        refused: rt_report.refused.clone(),
    };
    let t0 = monotonic_ns() + 2 * period_ns;
    let start_unix_ns = crate::logging::unix_now_ns() + (t0 - monotonic_ns());
    observer.started(start_unix_ns, &realtime_json);
    events.push(
        0,
        EventKind::Started,
        "every role is ready; the release clock starts",
    );
    let mut events_told = 0usize;
    let mut tell_events = |events: &Events, observer: &mut dyn FnMut(&Event)| {
        for e in &events.list()[events_told..] {
            observer(e);
        }
        events_told = events.list().len();
    };

    let mut allocations = SinceWarmup::default();
    let mut role_allocations = AllocationsJson::default();
    track_this_thread();
    let start_wall = Instant::now();

    for k in 0..scenario.cycles {
        if stop_int.load(Ordering::Relaxed) {
            stop = Some(StopReason::Interrupted);
            break;
        }
        if stop_term.load(Ordering::Relaxed) {
            stop = Some(StopReason::Terminated);
            break;
        }
        if !plant.status.alive.load(Ordering::Relaxed) {
            events.push(k, EventKind::PlantExited, "the plant process exited");
            stop = Some(StopReason::PlantLost);
            break;
        }
        let alive = controller.status.alive.load(Ordering::Relaxed);
        let generation = controller.status.generation.load(Ordering::Relaxed);
        if !alive && !controller_down {
            controller_down = true;
            events.push(
                k,
                EventKind::ControllerExited,
                "the controller process ended",
            );
            if !exec.respawn {
                stop = Some(StopReason::ControllerExited);
                break;
            }
        }
        if alive && generation != controller_generation {
            controller_generation = generation;
            controller_down = false;
            events.push(
                k,
                EventKind::ControllerRespawned,
                "a new controller process is ready",
            );
        }

        // 1. Release. A cycle whose time has already come (the host was
        // late before) runs at once: that is how the absolute schedule
        // catches up. Its lateness goes into `release_lag`, not into
        // `wakeup`, which holds real sleeps only, as cyclictest's does.
        let scheduled = t0 + k * period_ns;
        allocations.at_cycle(k);
        let mut timing = CycleTiming::default();
        let mut status = CycleStatus::default();
        if !mode.afap {
            let slept = monotonic_ns() < scheduled;
            if slept {
                sleep_until(scheduled);
            } else {
                status.catch_up = true;
            }
            let released = monotonic_ns();
            let lag = released.saturating_sub(scheduled);
            if slept {
                timing.wakeup_ns = Some(lag);
                status.late_wakeup = lag > period_ns / 2;
            }
            timing.release_lag_ns = Some(lag);
            status.host_late = lag > period_ns / 2;
        }
        let released = monotonic_ns();
        let mut release_status = if k == 0 { status::FIRST } else { status::OK };
        if applied_prev_fallback {
            release_status |= status::FALLBACK;
        }
        ports.release.send(&Release {
            cycle: k,
            status: release_status,
            reserved: 0,
            scheduled_ns: scheduled - t0,
            sent_ns: released,
            applied: applied_prev.to_array(),
        })?;

        // 2-3. The controller's answer, by the deadline.
        let deadline = released + deadline_ns;
        let generation_index =
            ((controller_generation.max(1) - 1) as usize).min(ports.wrench.len() - 1);
        let (mut stale, mut out_of_order) = (0u64, 0u64);
        let wrench = receive_cycle(
            &mut ports.wrench[generation_index],
            k,
            deadline,
            &mut stale,
            &mut out_of_order,
        )?;
        status.stale = u32::try_from(stale).unwrap_or(u32::MAX);
        status.out_of_order = u32::try_from(out_of_order).unwrap_or(u32::MAX);
        // An emulated link's lost answer: a late controller, at once.
        let wrench = wrench.filter(|w| w.status & status::NO_WRENCH == 0);
        let wrench_received = monotonic_ns();
        // The plant sent its states before the controller could answer, so
        // they are here unless the plant is in trouble.
        let plant_deadline = released + supervision_ns;
        let (mut ignored_stale, mut ignored_order) = (0, 0);
        let truth = receive_cycle(
            &mut ports.truth,
            k,
            plant_deadline,
            &mut ignored_stale,
            &mut ignored_order,
        )?;
        let measured = receive_cycle(
            &mut ports.state,
            k,
            plant_deadline,
            &mut ignored_stale,
            &mut ignored_order,
        )?;
        let (Some(truth), Some(measured)) = (truth, measured) else {
            events.push(
                k,
                EventKind::PlantUnresponsive,
                "no state from the plant within the supervision timeout",
            );
            stop = Some(StopReason::PlantLost);
            break;
        };
        let decided = monotonic_ns();
        role_allocations.plant = role_allocations.plant.max(u64::from(truth.allocations));
        if mode.plant_link.is_some() {
            timing.plant_link_round_trip_ns = Some(measured.link.round_trip_ns);
            timing.plant_link_offset_ns = Some(measured.link.offset_ns);
            let new = thrown(&measured.link.counts).saturating_sub(thrown(&plant_link_counts));
            status.link_rejected = status
                .link_rejected
                .saturating_add(u32::try_from(new).unwrap_or(u32::MAX));
            plant_link_counts = measured.link.counts;
        }

        // 4. Decide.
        if wrench.is_some() {
            timing.round_trip_ns = Some(wrench_received.saturating_sub(measured.sent_ns));
        }
        let measured = from_wire(&measured.state);
        let (cmd, fallback) = match wrench {
            Some(w) => {
                role_allocations.controller =
                    role_allocations.controller.max(u64::from(w.allocations));
                timing.state_to_controller_ns =
                    Some(w.state_received_ns.saturating_sub(truth.sent_ns));
                timing.controller_compute_ns = Some(w.sent_ns.saturating_sub(w.state_received_ns));
                timing.wrench_to_apply_ns = Some(decided.saturating_sub(w.sent_ns));
                if mode.controller_link.is_some() {
                    timing.link_round_trip_ns = Some(w.link.round_trip_ns);
                    timing.link_offset_ns = Some(w.link.offset_ns);
                    // Lost answers are this cycle's `controller_late`;
                    // the rest are frames and answers thrown away.
                    let new = thrown(&w.link.counts).saturating_sub(thrown(&link_counts));
                    status.link_rejected = u32::try_from(new).unwrap_or(u32::MAX);
                    link_counts = w.link.counts;
                }
                let proposed = DualVector::from_array(w.wrench);
                if !proposed.is_finite() {
                    status.non_finite = true;
                    events.push(k, EventKind::WrenchRejected, "non-finite wrench");
                    (None, true)
                } else if !limits.admits(&proposed) {
                    status.out_of_limit = true;
                    events.push(k, EventKind::WrenchRejected, "wrench outside the limits");
                    (None, true)
                } else {
                    (Some(command(w.wrench, w.unsaturated, w.surface)), false)
                }
            }
            None => {
                status.controller_late = true;
                (None, true)
            }
        };
        let cmd = match cmd {
            Some(c) => {
                if consecutive_misses > 0 {
                    events.push(
                        k,
                        EventKind::ControlResumed,
                        "the controller's wrench is applied again",
                    );
                }
                consecutive_misses = 0;
                last_good = Some(c.wrench);
                c
            }
            None => {
                if consecutive_misses == 0 {
                    events.push(
                        k,
                        EventKind::FallbackApplied,
                        match policy {
                            Policy::Safe => "safe wrench applied",
                            _ => "last good wrench held",
                        },
                    );
                }
                consecutive_misses += 1;
                status.fallback = true;
                let safe = safe_fixed
                    .unwrap_or_else(|| gravity_compensation(scenario, &measured.attitude));
                let w = match policy {
                    Policy::Safe => safe,
                    Policy::Hold | Policy::Wait => last_good.unwrap_or(safe),
                };
                let w = limits.saturate(&w);
                controller::Command {
                    wrench: w,
                    unsaturated: w,
                    surface: DualVector::zero(),
                }
            }
        };
        timing.cycle_ns = Some(decided.saturating_sub(released));

        let truth_m = from_wire(&truth.state);
        let errors = match recorder.check(k, &truth_m) {
            Ok(e) => e,
            Err(why) => {
                outcome = Outcome::Diverged { cycle: k, why };
                stop = Some(StopReason::Diverged);
                break;
            }
        };
        // The histograms and counts are filled from exactly what the log
        // gets, so `octohil report` reproduces them.
        timings.record(&timing);
        misses.add(&status);
        let record = recorder.record(k, &errors, &measured, &cmd);
        if !observer.cycle(&record, &timing, &status) {
            trace_dropped += 1;
        }
        tell_events(&events, &mut |e| observer.event(e, start_unix_ns));
        applied_prev = cmd.wrench;
        applied_prev_fallback = fallback;
        if exec.stop_after > 0 && consecutive_misses >= exec.stop_after {
            stop = Some(StopReason::TooManyMisses);
            break;
        }
    }
    let wall_time_s = start_wall.elapsed().as_secs_f64();
    role_allocations.executive = allocations.allocations();
    let last_cycle = recorder.cycles();
    if let Some(s) = stop {
        events.push(last_cycle, EventKind::Stopped, s.as_str());
        if outcome == Outcome::Completed {
            outcome = Outcome::Stopped { cycle: last_cycle };
        }
    }
    tell_events(&events, &mut |e| observer.event(e, start_unix_ns));
    drop(dma);

    // Stop the roles: the plant by its last release, both by SIGTERM.
    let _ = ports.release.send(&Release {
        cycle: scenario.cycles,
        status: status::FINAL,
        ..Release::default()
    });
    let mut processes = vec![ProcessJson {
        role: "executive",
        pid: std::process::id(),
    }];
    for (role, s) in [("plant", &plant), ("controller", &controller)] {
        if let Ok(pids) = s.status.pids.lock() {
            processes.extend(pids.iter().map(|&pid| ProcessJson { role, pid }));
        }
    }
    plant.shutdown(Duration::from_secs(1));
    controller.shutdown(Duration::from_secs(1));

    let result = recorder.finish(outcome);
    Ok(RunOutput {
        result,
        stop,
        wall_time_s,
        extras: RunExtras {
            stop_reason: stop.map(StopReason::as_str),
            mode: if mode.afap { "afap" } else { "realtime" },
            policy: policy.as_str(),
            timing: timings.summary(),
            timings,
            misses,
            events: events
                .list()
                .iter()
                .map(|e| EventJson {
                    cycle: e.cycle,
                    kind: e.kind.as_str(),
                    detail: e.detail.to_string(),
                })
                .collect(),
            events_dropped: events.dropped(),
            realtime: realtime_json,
            processes,
            trace_dropped,
            allocations: role_allocations,
            link: mode
                .controller_link
                .as_ref()
                .map(|spec| LinkJson::new(spec, mode.link_precision, link_counts)),
            plant_link: mode
                .plant_link
                .as_ref()
                .map(|spec| LinkJson::new(spec, mode.link_precision, plant_link_counts)),
        },
    })
}
