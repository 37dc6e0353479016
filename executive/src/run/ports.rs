//! The executive's side of the loop's channels, as the loop sees them: one
//! trait, [`LoopPorts`], so the loop runs the same over iceoryx2 (the
//! [`IpcPorts`] of a real run) and over the fake ports of a test.
//!
//! Owns the mapping from the loop's questions (send this release; the next
//! wrench, truth or state by this deadline; are the roles alive, has a
//! signal come) onto the transports and the supervisors. It decides
//! nothing: which answer is good is the arbiter's.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use io::ipc::{Channel, IpcNode, IpcReceiver, IpcSender};
use io::transport::Sender as _;
use io::wire::{status, Release, StateMessage, WrenchMessage};

use super::supervisor::RoleStatus;

/// What the loop knows of the processes and signals at the top of a cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Health {
    /// SIGINT came.
    pub interrupted: bool,
    /// SIGTERM came.
    pub terminated: bool,
    /// The plant process is up.
    pub plant_alive: bool,
    /// The current controller process is up.
    pub controller_alive: bool,
    /// The controller's generation: 1 for the first process, one more for
    /// each restart.
    pub controller_generation: u32,
}

/// The executive's ports, whatever carries them. Every receive waits no
/// later than its deadline, in nanoseconds of the loop's clock.
pub trait LoopPorts {
    /// Sends the release of a cycle to the plant.
    fn send_release(&mut self, release: &Release) -> anyhow::Result<()>;
    /// The next wrench from the controller process of `generation`.
    fn receive_wrench(
        &mut self,
        generation: u32,
        deadline_ns: u64,
    ) -> anyhow::Result<Option<WrenchMessage>>;
    /// The plant's next true state.
    fn receive_truth(&mut self, deadline_ns: u64) -> anyhow::Result<Option<StateMessage>>;
    /// The plant's next measured state.
    fn receive_state(&mut self, deadline_ns: u64) -> anyhow::Result<Option<StateMessage>>;
    /// The roles and the signals, now.
    fn health(&self) -> Health;
    /// Controller generations this run can have (answers from higher ones
    /// are not listened to).
    fn max_generations(&self) -> u32;
    /// Polled hops: this cycle's receives poll until `until_ns` (the loop's
    /// clock) before they block. Ports that cannot poll ignore it.
    fn poll_until(&mut self, _until_ns: u64) {}
}

/// The run's shared-memory ports, the supervisors' status and the signal
/// flags.
pub struct IpcPorts {
    /// To the plant.
    pub release: IpcSender<Release>,
    /// The measured state.
    pub state: IpcReceiver<StateMessage>,
    /// The true state.
    pub truth: IpcReceiver<StateMessage>,
    /// One per controller generation, index = generation - 1.
    pub wrench: Vec<IpcReceiver<WrenchMessage>>,
    /// The plant's supervisor's status.
    pub plant: Arc<RoleStatus>,
    /// The controller's supervisor's status.
    pub controller: Arc<RoleStatus>,
    /// Set by SIGINT.
    pub interrupted: Arc<AtomicBool>,
    /// Set by SIGTERM.
    pub terminated: Arc<AtomicBool>,
    /// Declared after the ports they made: dropped last.
    pub channels: Vec<Channel>,
    /// The executive's node.
    pub node: IpcNode,
    /// Polled hops: receives poll until this time (CLOCK_MONOTONIC [ns]),
    /// and the release is sent to a plant that polls for it until then.
    pub poll_until_ns: u64,
}

impl LoopPorts for IpcPorts {
    fn send_release(&mut self, release: &Release) -> anyhow::Result<()> {
        // The plant polls for every release but the first (its first wait
        // has no schedule to place a window on).
        if release.poll_ns > 0 && release.status & status::FIRST == 0 {
            let until = release.due_ns + u64::from(release.poll_ns);
            self.release.send_to_poller(release, until)?;
        } else {
            self.release.send(release)?;
        }
        Ok(())
    }

    fn receive_wrench(
        &mut self,
        generation: u32,
        deadline_ns: u64,
    ) -> anyhow::Result<Option<WrenchMessage>> {
        let index = usize::try_from(generation.max(1) - 1).unwrap_or(usize::MAX);
        let Some(rx) = self.wrench.get_mut(index) else {
            return Ok(None);
        };
        Ok(rx.receive_polling(self.poll_until_ns, deadline_ns)?)
    }

    fn receive_truth(&mut self, deadline_ns: u64) -> anyhow::Result<Option<StateMessage>> {
        Ok(self
            .truth
            .receive_polling(self.poll_until_ns, deadline_ns)?)
    }

    fn receive_state(&mut self, deadline_ns: u64) -> anyhow::Result<Option<StateMessage>> {
        Ok(self
            .state
            .receive_polling(self.poll_until_ns, deadline_ns)?)
    }

    fn health(&self) -> Health {
        Health {
            interrupted: self.interrupted.load(Ordering::Relaxed),
            terminated: self.terminated.load(Ordering::Relaxed),
            plant_alive: self.plant.alive.load(Ordering::Relaxed),
            controller_alive: self.controller.alive.load(Ordering::Relaxed),
            controller_generation: self.controller.generation.load(Ordering::Relaxed),
        }
    }

    fn max_generations(&self) -> u32 {
        u32::try_from(self.wrench.len()).unwrap_or(u32::MAX)
    }

    fn poll_until(&mut self, until_ns: u64) {
        self.poll_until_ns = until_ns;
    }
}
