//! `octohil plant` and `octohil controller`: the role processes `run`
//! starts (hidden from the help).

use std::process::ExitCode;

use clap::Args;

use executive::run;
use executive::run::role::options::Fault;

use executive::config::LinkPrecision;

use super::UsageError;

#[derive(Args, Debug)]
pub(crate) struct RoleArgs {
    /// The run's id (its iceoryx2 namespace).
    #[arg(long)]
    run_id: String,
    /// The executive's pid.
    #[arg(long)]
    parent_pid: u32,
    /// SCHED_FIFO priority of the role's cycle thread.
    #[arg(long)]
    priority: Option<u8>,
    /// CPU for the role's cycle thread.
    #[arg(long)]
    cpu: Option<usize>,
    /// Lock memory.
    #[arg(long)]
    lock_memory: bool,
    /// A fault to inject (controller).
    #[arg(long)]
    fault: Option<Fault>,
    /// Wait by yielding the CPU (the executive's --afap mode).
    #[arg(long)]
    yield_wait: bool,
    /// Which process of its role this is, from 1.
    #[arg(long, default_value_t = 1)]
    generation: u32,
    /// The controller is a flight board on this link (bridge mode).
    #[arg(long)]
    link: Option<io::spec::LinkSpec>,
    /// Number width on the link.
    #[arg(long, value_enum, default_value = "f64")]
    link_precision: LinkPrecision,
    /// Hold the link to its nominal baud.
    #[arg(long)]
    link_pace: bool,
    /// Emulated link: delay [cycles].
    #[arg(long)]
    emulate_delay: Option<u64>,
    /// Emulated link: largest jitter [cycles].
    #[arg(long, default_value_t = 0)]
    emulate_jitter: u64,
    /// Emulated link: loss probability.
    #[arg(long, default_value_t = 0.0)]
    emulate_loss: f64,
    /// Emulated link: seed.
    #[arg(long, default_value_t = 0)]
    emulate_seed: u64,
}

pub(crate) fn role_command(args: &RoleArgs, controller: bool) -> Result<ExitCode, UsageError> {
    let options = run::role::options::RoleOptions {
        run_id: args.run_id.clone(),
        parent_pid: args.parent_pid,
        realtime: executive::rt::RealtimeRequest {
            priority: args.priority,
            cpu: args.cpu,
            lock_memory: args.lock_memory,
        },
        fault: args.fault,
        yield_wait: args.yield_wait,
        generation: args.generation,
        link: args.link.clone(),
        link_precision: args.link_precision.into(),
        link_pace: args.link_pace,
        emulation: args
            .emulate_delay
            .map(|delay| executive::cycle::emulation::LinkEmulation {
                delay,
                jitter: args.emulate_jitter,
                loss: args.emulate_loss,
                seed: args.emulate_seed,
            }),
    };
    let result = if controller {
        run::role::controller_main(&options)
    } else {
        run::role::plant_main(&options)
    };
    match result {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!(
                "octohil {}: {e:#}",
                if controller { "controller" } else { "plant" }
            );
            Ok(ExitCode::from(1))
        }
    }
}
