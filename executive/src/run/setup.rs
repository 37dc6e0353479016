//! The start of a run: signal flags, the run's iceoryx2 namespace and
//! every channel, the roles' command lines, and the two supervised
//! processes. Everything is created here before the first cycle, so the
//! loop only uses what exists.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context as _;
use io::ipc::{clean_dead_nodes, IpcNode};
use io::wire::{Release, StateMessage, WrenchMessage};

use super::ports::IpcPorts;
use super::supervisor::{SpawnSpec, Supervisor};
use super::{topics, RunMode};
use crate::config::Config;
use crate::rt::{monotonic_ns, RealtimeRequest};

/// A run whose roles are up.
pub struct Started {
    /// The executive's ports.
    pub ports: IpcPorts,
    /// The plant's supervisor.
    pub plant: Supervisor,
    /// The controller's supervisor.
    pub controller: Supervisor,
}

/// Creates the run's channels and starts the plant and the controller.
pub fn start(
    config: &Config,
    mode: &RunMode,
    realtime: &RealtimeRequest,
) -> anyhow::Result<Started> {
    let interrupted = Arc::new(AtomicBool::new(false));
    let terminated = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&interrupted))?;
    signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&terminated))?;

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
        let mut rx = node.receiver(&topics::wrench(g))?;
        rx.set_yield_wait(mode.afap);
        wrench.push(rx);
    }
    let mut release = node.sender(topics::RELEASE)?;
    release.set_notify(!mode.afap);
    let (state, truth) = (node.receiver(topics::STATE)?, node.receiver(topics::TRUTH)?);

    let (plant, controller) = spawn(config, mode, realtime, &run_id)?;
    let pid_of = |s: &Supervisor| s.status.pid.load(Ordering::SeqCst);
    eprintln!(
        "octohil: run {run_id}: plant pid {}, controller pid {}",
        pid_of(&plant),
        pid_of(&controller)
    );
    Ok(Started {
        ports: IpcPorts {
            release,
            state,
            truth,
            wrench,
            plant: Arc::clone(&plant.status),
            controller: Arc::clone(&controller.status),
            interrupted,
            terminated,
            channels,
            node,
            poll_until_ns: 0,
        },
        plant,
        controller,
    })
}

/// True when the run's hops poll (`poll_us`, real time only): the one
/// predicate the placement, the priorities and the loop's window follow.
pub(super) fn polled_hops(config: &Config, mode: &RunMode) -> bool {
    !mode.afap && config.executive.poll_us > 0
}

/// The arguments every role gets.
fn role_args(mode: &RunMode, realtime: &RealtimeRequest, run_id: &str) -> Vec<String> {
    let mut args = vec![
        "--run-id".to_string(),
        run_id.to_string(),
        "--parent-pid".to_string(),
        std::process::id().to_string(),
    ];
    if let Some(c) = realtime.cpu {
        args.extend(["--cpu".to_string(), c.to_string()]);
    }
    if realtime.lock_memory {
        args.push("--lock-memory".to_string());
    }
    if mode.afap {
        args.push("--yield-wait".to_string());
    }
    // Every cycle thread at the same priority on the same CPU: a
    // notification then runs its receiver as soon as the sender blocks.
    // Staggered priorities (each receiver above its sender) were tried and
    // measured worse: the receiver preempted its sender inside the notifying
    // system call, and the wrench hop went from ~6 us to ~15 us.
    if let Some(p) = realtime.priority {
        args.extend(["--priority".to_string(), p.to_string()]);
    }
    args
}

/// `args` with the board link of a role behind one (see `role::bridge`).
fn with_link(
    mode: &RunMode,
    mut args: Vec<String>,
    link: Option<&io::spec::LinkSpec>,
) -> Vec<String> {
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
}

/// Starts the plant, then the controller; stops the plant again if the
/// controller does not come up.
fn spawn(
    config: &Config,
    mode: &RunMode,
    realtime: &RealtimeRequest,
    run_id: &str,
) -> anyhow::Result<(Supervisor, Supervisor)> {
    let exec = &config.executive;
    let config_json =
        serde_json::to_string(config).context("encoding the configuration for the roles")?;
    let startup = Duration::from_secs_f64(exec.startup_timeout_s);
    let plant_args = role_args(mode, realtime, run_id);
    let plant = Supervisor::start(SpawnSpec {
        role: "plant",
        args: with_link(mode, plant_args, mode.plant_link.as_ref()),
        first_only_args: Vec::new(),
        config_json: config_json.clone(),
        respawn: false,
        max_generations: 1,
        startup_timeout: startup,
    })?;
    // Polled hops put the plant and the controller on one CPU, both polling
    // around the release: the controller a step below the plant, so its
    // poll gives way to the plant it waits for (a SCHED_FIFO poller at the
    // same priority would hold the CPU until its window closed).
    let controller_realtime = if polled_hops(config, mode) {
        RealtimeRequest {
            priority: realtime.priority.map(|p| p.saturating_sub(1).max(1)),
            ..*realtime
        }
    } else {
        *realtime
    };
    let mut controller_args = with_link(
        mode,
        role_args(mode, &controller_realtime, run_id),
        mode.controller_link.as_ref(),
    );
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
    // A board's bridge waits for the board to connect before it is up.
    let controller_startup = if exec.mavlink_controller() {
        startup + Duration::from_secs_f64(config.mavlink.connect_timeout_s)
    } else if exec.ardupilot_controller() {
        startup + Duration::from_secs_f64(config.ardupilot.connect_timeout_s)
    } else {
        startup
    };
    let controller = Supervisor::start(SpawnSpec {
        role: "controller",
        args: controller_args,
        first_only_args: mode
            .fault
            .map(|f| vec!["--fault".to_string(), f.to_string()])
            .unwrap_or_default(),
        config_json,
        respawn: exec.respawn,
        max_generations: topics::MAX_CONTROLLER_GENERATIONS,
        startup_timeout: controller_startup,
    });
    match controller {
        Ok(c) => Ok((plant, c)),
        Err(e) => {
            plant.shutdown(Duration::from_secs(1));
            Err(e)
        }
    }
}
