//! A role's side of the run's shared-memory channels: the plant's
//! (releases in, true and measured states out) and the controller's
//! (measured states in, wrenches out on its generation's channel), shared
//! by the simulated roles and the board bridges. Every wait is bounded by
//! [`POLL`], so a role sees the end of the run promptly.

use std::io::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{bail, Context as _};
use io::ipc::{IpcNode, IpcReceiver, IpcSender};
use io::transport::{Receiver as _, Sender as _};
use io::wire::{status, Release, StateMessage, WrenchMessage};

use super::options::RoleOptions;
use crate::rt::alloc_count::{track_this_thread, SinceWarmup};
use crate::rt::setup_current_thread;
use crate::run::topics;

/// How long a role waits for a message before it checks whether to stop.
pub const POLL: Duration = Duration::from_millis(100);

/// Sets up the role's cycle thread and tells the executive it is ready
/// (`ready` on stdout).
pub fn announce(role: &str, options: &RoleOptions) -> anyhow::Result<()> {
    prepare_cycle_thread(role, options);
    say_ready()
}

/// The real-time set-up of the role's cycle thread (priority, CPU, locked
/// memory), each refusal said on stderr.
pub fn prepare_cycle_thread(role: &str, options: &RoleOptions) {
    let report = setup_current_thread(&options.realtime);
    for r in &report.refused {
        eprintln!("octohil {role}: real-time request refused: {r}");
    }
}

/// Tells the executive the role is ready (`ready` on stdout).
pub fn say_ready() -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "ready").context("announcing readiness")?;
    out.flush().context("announcing readiness")?;
    Ok(())
}

/// The plant role's ports: releases in, true and measured states out.
pub struct PlantPorts {
    releases: IpcReceiver<Release>,
    /// The true state, to the executive.
    pub truth_out: IpcSender<StateMessage>,
    /// The measured state, to the controller and the executive.
    pub state_out: IpcSender<StateMessage>,
    /// Polled hops: the next release is polled for until then [ns].
    poll_until_ns: u64,
    /// Declared last: dropped after the ports it made.
    _node: IpcNode,
}

impl PlantPorts {
    /// Opens the plant's channels of the run.
    pub fn open(options: &RoleOptions) -> anyhow::Result<Self> {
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
            poll_until_ns: 0,
            _node: node,
        })
    }

    /// Polled hops: the next wait for a release polls until `until_ns`
    /// (CLOCK_MONOTONIC) before it blocks; one wait only.
    pub fn poll_next(&mut self, until_ns: u64) {
        self.poll_until_ns = until_ns;
    }

    /// The release of cycle `next_cycle`; `None` when the run is over (the
    /// executive's `FINAL` release, or SIGTERM); an error when a release was
    /// lost. Each wait is bounded, so `stop` is seen promptly.
    pub fn next_release(
        &mut self,
        next_cycle: u64,
        stop: &AtomicBool,
    ) -> anyhow::Result<Option<Release>> {
        self.next_release_or_idle(next_cycle, stop, &mut || Ok(()))
    }

    /// [`Self::next_release`], calling `idle` after every [`POLL`] without
    /// one (a board bridge's heartbeat).
    pub fn next_release_or_idle(
        &mut self,
        next_cycle: u64,
        stop: &AtomicBool,
        idle: &mut dyn FnMut() -> anyhow::Result<()>,
    ) -> anyhow::Result<Option<Release>> {
        while !stop.load(Ordering::Relaxed) {
            // The window is for the first wait only: after it, wait on events.
            let poll_until = std::mem::take(&mut self.poll_until_ns);
            let Some(release) = self
                .releases
                .receive_polling(poll_until, io::clock::after(POLL))?
            else {
                idle()?;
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
pub struct ControllerPorts {
    states: IpcReceiver<StateMessage>,
    /// The wrench, to the executive.
    pub wrench_out: IpcSender<WrenchMessage>,
    /// Polled hops: the next state is polled for until then [ns].
    poll_until_ns: u64,
    /// The run's fault schedule: a `link` fault drops the states of its
    /// window, so nothing reaches the controller and no answer leaves it.
    faults: Vec<crate::config::Fault>,
    /// Declared last: dropped after the ports it made.
    _node: IpcNode,
}

impl ControllerPorts {
    /// Opens this controller process's channels of the run, whose fault
    /// schedule is `scenario`'s.
    pub fn open(options: &RoleOptions, scenario: &crate::config::Scenario) -> anyhow::Result<Self> {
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
            poll_until_ns: 0,
            faults: scenario.faults.clone(),
            _node: node,
        })
    }

    /// Polled hops: the next wait for a state polls until `until_ns`
    /// (CLOCK_MONOTONIC) before it blocks; one wait only.
    pub fn poll_next(&mut self, until_ns: u64) {
        self.poll_until_ns = until_ns;
    }

    /// The newest state; `None` once `stop` is set or the plant's last
    /// message ([`status::FINAL`]) came. After a stall only the newest is
    /// answered: the older ones are past their deadlines already.
    pub fn next_state(&mut self, stop: &AtomicBool) -> anyhow::Result<Option<StateMessage>> {
        self.next_state_or_idle(stop, &mut || Ok(()))
    }

    /// [`Self::next_state`], calling `idle` after every [`POLL`] without one
    /// (a board bridge's heartbeat).
    pub fn next_state_or_idle(
        &mut self,
        stop: &AtomicBool,
        idle: &mut dyn FnMut() -> anyhow::Result<()>,
    ) -> anyhow::Result<Option<StateMessage>> {
        while !stop.load(Ordering::Relaxed) {
            let poll_until = std::mem::take(&mut self.poll_until_ns);
            let Some(mut state) = self
                .states
                .receive_polling(poll_until, io::clock::after(POLL))?
            else {
                idle()?;
                continue;
            };
            while let Some(newer) = self.states.try_receive()? {
                state = newer;
            }
            if state.status & status::FINAL != 0 {
                return Ok(None);
            }
            if crate::cycle::faults::controller_cut(&self.faults, state.cycle) {
                // Nothing of the cycle goes on; a board's session is kept.
                idle()?;
                continue;
            }
            let delay = crate::cycle::faults::controller_delay_ns(&self.faults, state.cycle);
            if delay > 0 {
                // The state arrives this late after the plant sent it.
                std::thread::sleep(io::clock::until(state.sent_ns.saturating_add(delay)));
            }
            return Ok(Some(state));
        }
        Ok(None)
    }

    /// A board bridge's loop: each state to `answer`, and the answer it
    /// gives (if any) to the executive, with the allocations this thread
    /// made since its warm-up; until the run's last state or `stop`.
    pub fn answer_each(
        &mut self,
        stop: &AtomicBool,
        mut answer: impl FnMut(&StateMessage) -> anyhow::Result<Option<WrenchMessage>>,
    ) -> anyhow::Result<()> {
        let mut allocations = SinceWarmup::default();
        track_this_thread();
        while let Some(state) = self.next_state(stop)? {
            allocations.at_cycle(state.cycle);
            if let Some(mut w) = answer(&state)? {
                w.allocations = u32::try_from(allocations.allocations()).unwrap_or(u32::MAX);
                self.wrench_out.send(&w)?;
            }
        }
        Ok(())
    }
}

/// A polled role's wait for its next input: it sleeps until `from_ns`, then
/// polls until `until_ns`, then blocks (CLOCK_MONOTONIC [ns]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PollWindow {
    /// When the poll starts.
    pub from_ns: u64,
    /// When the poll gives way to a blocking wait.
    pub until_ns: u64,
}

impl PollWindow {
    /// The window around the release after the one due at `due_ns`, for
    /// a window of `poll_ns` either side; `None` when the hops do not poll.
    #[must_use]
    pub fn after(due_ns: u64, poll_ns: u32, period_ns: u64) -> Option<Self> {
        let (w, next) = (u64::from(poll_ns), due_ns.checked_add(period_ns)?);
        (w > 0).then(|| Self {
            from_ns: next.saturating_sub(w),
            until_ns: next.saturating_add(w),
        })
    }

    /// When the receivers of what answers the release due at `due_ns` stop
    /// polling for it; `None` when the hops do not poll.
    #[must_use]
    pub fn answers_until(due_ns: u64, poll_ns: u32) -> Option<u64> {
        (poll_ns > 0).then(|| due_ns.saturating_add(u64::from(poll_ns)))
    }
}

/// Sends `message` on `tx`: with `peer_polls_until`, to receivers that poll
/// for it until then, skipping their wake-up while they do.
pub fn deliver<T: io::ipc::Payload>(
    tx: &mut IpcSender<T>,
    message: &T,
    peer_polls_until: Option<u64>,
) -> anyhow::Result<()> {
    match peer_polls_until {
        Some(until) => {
            tx.send_to_poller(message, until)?;
        }
        None => tx.send(message)?,
    }
    Ok(())
}
