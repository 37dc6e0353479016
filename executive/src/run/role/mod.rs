//! The plant and controller processes: thin adapters that put a pure core
//! (or a board link) behind the run's shared memory.
//!
//! Each role reads the resolved configuration (JSON) from stdin, arranges to
//! die with the executive, opens its ports, prints `ready` on stdout (or
//! `error: <why>` when it cannot start), and
//! then answers messages until told to stop: the plant answers a release
//! with its true and measured state, the controller answers a state with a
//! wrench. Every wait is bounded ([`ports::POLL`]), so a role notices
//! SIGTERM, the executive's `FINAL` release, or an orphaned state promptly.
//! Neither role allocates per message.
//!
//! This module only dispatches: to the simulated [`plant`] or
//! [`controller`], or to the [`bridge`] when a board stands behind an
//! octolink link, or to the [`px4_bridge`] for a PX4 board over MAVLink,
//! or to the [`ardupilot_bridge`] for ArduPilot SITL's JSON backend.
//! [`options`] is what a role is told, [`ports`] its channels.

pub mod ardupilot_bridge;
pub mod bridge;
pub mod controller;
pub mod options;
pub mod plant;
pub mod ports;
pub mod px4_bridge;

use std::io::{Read as _, Write as _};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::{bail, Context as _};

use self::options::RoleOptions;
use crate::config::{Config, Scenario};
use crate::rt::MonotonicClock;

/// Reads the configuration the executive wrote to stdin.
fn read_config() -> anyhow::Result<Config> {
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .context("reading the configuration from stdin")?;
    serde_json::from_str(&text).context("parsing the configuration from stdin")
}

/// Dies with the executive: SIGKILL when the spawning thread exits, and a
/// check that the parent did not already die before the request was made.
fn die_with_parent(parent_pid: u32) -> anyhow::Result<()> {
    nix::sys::prctl::set_pdeathsig(nix::sys::signal::Signal::SIGKILL)
        .context("PR_SET_PDEATHSIG")?;
    let parent = nix::unistd::getppid().as_raw();
    if u32::try_from(parent).ok() != Some(parent_pid) {
        bail!("the executive (pid {parent_pid}) is gone; parent is now {parent}");
    }
    Ok(())
}

/// Set by SIGTERM or SIGINT.
fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&stop))?;
    signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&stop))?;
    Ok(stop)
}

/// What every role does first: die with the executive, catch the stop
/// signals, read the configuration.
fn prologue(options: &RoleOptions) -> anyhow::Result<(Arc<AtomicBool>, Config, Scenario)> {
    die_with_parent(options.parent_pid)?;
    let stop = stop_flag()?;
    let config = read_config()?;
    let scenario = config.scenario("<from the executive>")?;
    Ok((stop, config, scenario))
}

/// Says on stdout, where the executive waits for `ready`, why the role
/// failed: `error: <why>` on one line, which the supervisor carries into
/// the run's error. Once `ready` was said nobody reads stdout any more, and
/// the line is lost harmlessly.
fn say_not_ready(result: anyhow::Result<()>) -> anyhow::Result<()> {
    if let Err(e) = &result {
        let why = format!("{e:#}").replace('\n', "; ");
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "error: {why}");
        let _ = out.flush();
    }
    result
}

/// `octohil plant`: the simulated vehicle, or the bridge to a plant board.
pub fn plant_main(options: &RoleOptions) -> anyhow::Result<()> {
    say_not_ready(plant_role(options))
}

fn plant_role(options: &RoleOptions) -> anyhow::Result<()> {
    let (stop, config, scenario) = prologue(options)?;
    match &options.link {
        Some(spec) => bridge::plant(options, spec, &config, &scenario, &stop, &MonotonicClock),
        None => plant::serve(options, &scenario, &stop, &MonotonicClock),
    }
}

/// `octohil controller`: the control law, or the bridge to a controller
/// board.
pub fn controller_main(options: &RoleOptions) -> anyhow::Result<()> {
    say_not_ready(controller_role(options))
}

fn controller_role(options: &RoleOptions) -> anyhow::Result<()> {
    let (stop, config, scenario) = prologue(options)?;
    match &options.link {
        Some(io::spec::LinkSpec::Mavlink(spec)) => {
            px4_bridge::controller(options, spec, &config, &scenario, &stop, &MonotonicClock)
        }
        Some(io::spec::LinkSpec::Ardupilot(spec)) => {
            ardupilot_bridge::controller(options, spec, &config, &scenario, &stop, &MonotonicClock)
        }
        Some(spec) => bridge::controller(options, spec, &config, &scenario, &stop, &MonotonicClock),
        None => controller::serve(options, &scenario, &stop, &MonotonicClock),
    }
}
