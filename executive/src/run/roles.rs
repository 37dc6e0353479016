//! The plant and controller processes: thin adapters that put a pure core
//! behind the transport.
//!
//! Each role reads the resolved configuration (JSON) from stdin, arranges to
//! die with the executive, opens its ports, prints `ready` on stdout, and
//! then answers messages until told to stop: the plant answers a release
//! with its true and measured state, the controller answers a state with a
//! wrench. Every wait is bounded (100 ms), so a role notices SIGTERM, the
//! executive's `FINAL` release, or an orphaned state promptly. Neither role
//! allocates per message.

use std::io::{Read as _, Write as _};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{bail, Context as _};
use io::ipc::{IpcNode, IpcReceiver, IpcSender};
use io::transport::{Receiver as _, Sender as _};
use io::wire::{status, Release, StateMessage, WrenchMessage};

use super::topics;
use crate::config::Config;
use crate::cycle::convert::{from_wire, to_wire};
use crate::cycle::emulation::{DelayLine, LinkEmulation};
use crate::cycle::{ControllerCore, PlantCore};
use crate::rt::alloc_count::{track_this_thread, SinceWarmup};
use crate::rt::{monotonic_ns, setup_current_thread, RealtimeRequest};

/// How long a role waits for a message before it checks whether to stop.
const POLL: Duration = Duration::from_millis(100);

/// A fault the controller injects on purpose, for the supervision tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// Send a NaN force.
    Nan,
    /// Send a force far outside the limits.
    OutOfLimit,
    /// Sleep this long before answering [ms].
    Sleep(u64),
    /// Exit with status 3 without answering.
    Exit,
    /// Kill itself with SIGKILL without answering.
    Kill,
}

/// A fault at one cycle: `KIND@CYCLE`, KIND one of `nan`, `out-of-limit`,
/// `sleep:MS`, `exit`, `kill`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// What.
    pub kind: FaultKind,
    /// When.
    pub cycle: u64,
}

impl std::str::FromStr for Fault {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (kind, cycle) = s
            .split_once('@')
            .ok_or_else(|| format!("`{s}`: expected KIND@CYCLE"))?;
        let cycle = cycle
            .parse()
            .map_err(|_| format!("`{cycle}`: the cycle must be a non-negative integer"))?;
        let kind = match kind {
            "nan" => FaultKind::Nan,
            "out-of-limit" => FaultKind::OutOfLimit,
            "exit" => FaultKind::Exit,
            "kill" => FaultKind::Kill,
            other => match other.strip_prefix("sleep:").map(str::parse) {
                Some(Ok(ms)) => FaultKind::Sleep(ms),
                _ => {
                    return Err(format!(
                        "`{other}`: expected nan, out-of-limit, sleep:MS, exit or kill"
                    ))
                }
            },
        };
        Ok(Self { kind, cycle })
    }
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.kind {
            FaultKind::Nan => write!(f, "nan@{}", self.cycle),
            FaultKind::OutOfLimit => write!(f, "out-of-limit@{}", self.cycle),
            FaultKind::Sleep(ms) => write!(f, "sleep:{ms}@{}", self.cycle),
            FaultKind::Exit => write!(f, "exit@{}", self.cycle),
            FaultKind::Kill => write!(f, "kill@{}", self.cycle),
        }
    }
}

/// What every role is told on its command line.
#[derive(Clone, Debug)]
pub struct RoleOptions {
    /// The run's id: the iceoryx2 namespace.
    pub run_id: String,
    /// The executive's pid: the role exits when it is no longer the parent.
    pub parent_pid: u32,
    /// Real-time settings of the role's cycle thread.
    pub realtime: RealtimeRequest,
    /// A fault to inject (controller only).
    pub fault: Option<Fault>,
    /// Wait by yielding (the executive's `--afap` mode).
    pub yield_wait: bool,
    /// Which process of its role this is, from 1 (the controller writes the
    /// wrench channel of its generation).
    pub generation: u32,
    /// The controller is a flight board behind this link: this process
    /// bridges shared memory and the link instead of running the law.
    pub link: Option<io::spec::LinkSpec>,
    /// Number width on the link.
    pub link_precision: io::link::Precision,
    /// Hold the link to its nominal baud.
    pub link_pace: bool,
    /// An emulated link on the shared-memory path (controller only).
    pub emulation: Option<LinkEmulation>,
}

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

fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&stop))?;
    signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&stop))?;
    Ok(stop)
}

pub(super) fn announce(role: &str, options: &RoleOptions) -> anyhow::Result<()> {
    let report = setup_current_thread(&options.realtime);
    for r in &report.refused {
        eprintln!("octohil {role}: real-time request refused: {r}");
    }
    let mut out = std::io::stdout().lock();
    writeln!(out, "ready").context("announcing readiness")?;
    out.flush().context("announcing readiness")?;
    Ok(())
}

/// The plant role's ports: releases in, true and measured states out.
pub(super) struct PlantPorts {
    releases: IpcReceiver<Release>,
    /// The true state, to the executive.
    pub truth_out: IpcSender<StateMessage>,
    /// The measured state, to the controller and the executive.
    pub state_out: IpcSender<StateMessage>,
    /// Declared last: dropped after the ports it made.
    _node: IpcNode,
}

impl PlantPorts {
    pub(super) fn open(options: &RoleOptions) -> anyhow::Result<Self> {
        let node = IpcNode::new(&options.run_id, "plant")?;
        let mut releases: IpcReceiver<Release> = node.receiver(topics::RELEASE)?;
        releases.set_yield_wait(options.yield_wait);
        let mut truth_out: IpcSender<StateMessage> = node.sender(topics::TRUTH)?;
        let mut state_out: IpcSender<StateMessage> = node.sender(topics::STATE)?;
        truth_out.set_notify(!options.yield_wait);
        state_out.set_notify(!options.yield_wait);
        Ok(Self {
            releases,
            truth_out,
            state_out,
            _node: node,
        })
    }

    /// The release of cycle `next_cycle`; `None` when the run is over (the
    /// executive's `FINAL` release, or SIGTERM); an error when a release was
    /// lost. Each wait is bounded, so `stop` is seen promptly.
    pub(super) fn next_release(
        &mut self,
        next_cycle: u64,
        stop: &AtomicBool,
    ) -> anyhow::Result<Option<Release>> {
        while !stop.load(Ordering::Relaxed) {
            let Some(release) = self.releases.receive_until(io::clock::after(POLL))? else {
                continue;
            };
            if release.status & status::FINAL != 0 {
                return Ok(None);
            }
            if release.cycle != next_cycle {
                bail!(
                    "release of cycle {} where cycle {next_cycle} was due: a release was lost",
                    release.cycle
                );
            }
            return Ok(Some(release));
        }
        Ok(None)
    }
}

/// The controller role's ports: measured states in, wrenches out on this
/// process's generation channel.
pub(super) struct ControllerPorts {
    states: IpcReceiver<StateMessage>,
    /// The wrench, to the executive.
    pub wrench_out: IpcSender<WrenchMessage>,
    /// Declared last: dropped after the ports it made.
    _node: IpcNode,
}

impl ControllerPorts {
    pub(super) fn open(options: &RoleOptions) -> anyhow::Result<Self> {
        let node = IpcNode::new(
            &options.run_id,
            &format!("controller-{}", std::process::id()),
        )?;
        let mut states: IpcReceiver<StateMessage> = node.receiver(topics::STATE)?;
        states.set_yield_wait(options.yield_wait);
        let mut wrench_out: IpcSender<WrenchMessage> =
            node.sender(&topics::wrench(options.generation))?;
        wrench_out.set_notify(!options.yield_wait);
        Ok(Self {
            states,
            wrench_out,
            _node: node,
        })
    }

    /// The newest state; `None` once `stop` is set. After a stall only the
    /// newest is answered: the older ones are past their deadlines already.
    pub(super) fn next_state(&mut self, stop: &AtomicBool) -> anyhow::Result<Option<StateMessage>> {
        while !stop.load(Ordering::Relaxed) {
            let Some(mut state) = self.states.receive_until(io::clock::after(POLL))? else {
                continue;
            };
            while let Some(newer) = self.states.try_receive()? {
                state = newer;
            }
            return Ok(Some(state));
        }
        Ok(None)
    }
}

/// `octohil plant`: the simulated vehicle.
pub fn plant_main(options: &RoleOptions) -> anyhow::Result<()> {
    die_with_parent(options.parent_pid)?;
    let stop = stop_flag()?;
    let config = read_config()?;
    let scenario = config.scenario("<from the executive>")?;
    if let Some(spec) = &options.link {
        return super::bridge::plant_bridge_main(options, spec, &config, &scenario, &stop);
    }
    let mut core = PlantCore::new(&scenario);
    let mut ports = PlantPorts::open(options)?;
    announce("plant", options)?;

    let mut next_cycle = 0u64;
    let mut allocations = SinceWarmup::default();
    track_this_thread();
    while let Some(release) = ports.next_release(next_cycle, &stop)? {
        if release.status & status::FIRST == 0 {
            let applied = plant::DualVector::from_array(release.applied);
            core.advance(release.cycle - 1, &applied);
        }
        allocations.at_cycle(release.cycle);
        let allocated = u32::try_from(allocations.allocations()).unwrap_or(u32::MAX);
        let truth = core.truth();
        let measured = core.measure(&truth);
        ports.truth_out.send(&StateMessage {
            cycle: release.cycle,
            status: status::TRUTH,
            allocations: allocated,
            sent_ns: monotonic_ns(),
            state: to_wire(&truth),
            ..StateMessage::default()
        })?;
        ports.state_out.send(&StateMessage {
            cycle: release.cycle,
            status: status::OK,
            allocations: allocated,
            sent_ns: monotonic_ns(),
            state: to_wire(&measured),
            ..StateMessage::default()
        })?;
        next_cycle = release.cycle + 1;
    }
    Ok(())
}

/// `octohil controller`: the control law behind the transport.
pub fn controller_main(options: &RoleOptions) -> anyhow::Result<()> {
    die_with_parent(options.parent_pid)?;
    let stop = stop_flag()?;
    let config = read_config()?;
    let scenario = config.scenario("<from the executive>")?;
    if let Some(spec) = &options.link {
        return super::bridge::bridge_main(options, spec, &config, &scenario, &stop);
    }
    let mut core = ControllerCore::new(&scenario);

    let mut ports = ControllerPorts::open(options)?;
    announce("controller", options)?;

    let mut delay_line = options.emulation.map(DelayLine::new);
    let mut allocations = SinceWarmup::default();
    track_this_thread();
    while let Some(state) = ports.next_state(&stop)? {
        let received_ns = monotonic_ns();
        allocations.at_cycle(state.cycle);
        let measured = from_wire(&state.state);
        let mut command = core.update(state.cycle, &measured);
        let mut status_bits = status::OK;
        if let Some(line) = delay_line.as_mut() {
            match line.pass(state.cycle, command) {
                Some(old) => command = old,
                None => status_bits |= status::NO_WRENCH,
            }
        }
        let mut message = WrenchMessage {
            cycle: state.cycle,
            status: status_bits,
            allocations: u32::try_from(allocations.allocations()).unwrap_or(u32::MAX),
            state_received_ns: received_ns,
            sent_ns: 0,
            wrench: command.wrench.to_array(),
            unsaturated: command.unsaturated.to_array(),
            surface: command.surface.to_array(),
            ..WrenchMessage::default()
        };
        if message.wrench != message.unsaturated {
            message.status |= status::SATURATED;
        }
        if !state.state.is_finite() {
            message.status |= status::NON_FINITE_INPUT;
        }
        if let Some(f) = options.fault.filter(|f| f.cycle == state.cycle) {
            match f.kind {
                FaultKind::Nan => message.wrench[0] = f64::NAN,
                FaultKind::OutOfLimit => message.wrench[0] = 1e9,
                FaultKind::Sleep(ms) => std::thread::sleep(Duration::from_millis(ms)),
                FaultKind::Exit => std::process::exit(3),
                FaultKind::Kill => {
                    nix::sys::signal::raise(nix::sys::signal::Signal::SIGKILL)?;
                }
            }
        }
        message.sent_ns = monotonic_ns();
        ports.wrench_out.send(&message)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_and_print_back() {
        for s in [
            "nan@5",
            "out-of-limit@0",
            "sleep:20@100",
            "exit@7",
            "kill@9",
        ] {
            let f: Fault = s.parse().expect("valid fault");
            assert_eq!(f.to_string(), s);
        }
        assert!("nan".parse::<Fault>().is_err());
        assert!("boom@3".parse::<Fault>().is_err());
        assert!("sleep:x@3".parse::<Fault>().is_err());
    }
}
