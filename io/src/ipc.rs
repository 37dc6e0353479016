//! The iceoryx2 shared-memory transport.
//!
//! Owns the mapping of a run's channels onto iceoryx2 services: each channel
//! `octohil/<run>/<topic>` is a publish-subscribe service of a wire type plus
//! an event service of the same name that wakes the receiver, so every wait
//! blocks in the kernel (no polling) and is bounded by a deadline. The run id
//! in every name keeps two runs on one host apart. It also owns the clean-up
//! of resources that dead nodes left behind.
//!
//! Nodes are created with iceoryx2's own signal handling disabled: the
//! executive and the roles handle SIGINT and SIGTERM themselves.

use std::fmt::Debug;
use std::time::Instant;

use iceoryx2::node::NodeState;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::transport::{ErrorKind, Receiver, Sender, TransportError};

/// An iceoryx2 failure, with its kind and iceoryx2's own description.
#[derive(Debug, thiserror::Error)]
#[error("iceoryx2 {what}: {detail}")]
pub struct IpcError {
    kind: ErrorKind,
    what: &'static str,
    detail: String,
}

impl IpcError {
    fn new(kind: ErrorKind, what: &'static str, detail: impl Debug) -> Self {
        Self {
            kind,
            what,
            detail: format!("{detail:?}"),
        }
    }
}

impl TransportError for IpcError {
    fn kind(&self) -> ErrorKind {
        self.kind
    }
}

/// How deep each receiver's queue is: a few cycles, so a late reader can
/// still see what it missed and count it as stale; the oldest is dropped
/// when full, so a dead reader never blocks a writer.
const QUEUE_DEPTH: usize = 8;

/// Publishers per service: the live one plus a respawned one while the dead
/// one's resources are being cleaned.
const MAX_PUBLISHERS: usize = 4;

/// Subscribers per service (the executive and one role, with room for a
/// respawned role).
const MAX_SUBSCRIBERS: usize = 4;

/// One process's iceoryx2 node.
pub struct IpcNode {
    node: Node<ipc::Service>,
    run_id: String,
}

impl IpcNode {
    /// A node named `<role>` for the run `run_id` (letters, digits, `-`, `_`).
    pub fn new(run_id: &str, role: &str) -> Result<Self, IpcError> {
        quiet();
        let name = NodeName::new(&format!("octohil-{run_id}-{role}"))
            .map_err(|e| IpcError::new(ErrorKind::Setup, "node name", e))?;
        let node = NodeBuilder::new()
            .name(&name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "node", e))?;
        Ok(Self {
            node,
            run_id: run_id.to_string(),
        })
    }

    fn service_name(&self, topic: &str) -> Result<ServiceName, IpcError> {
        ServiceName::new(&format!("octohil/{}/{topic}", self.run_id))
            .map_err(|e| IpcError::new(ErrorKind::Setup, "service name", e))
    }

    fn event(
        &self,
        topic: &str,
    ) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, IpcError> {
        self.node
            .service_builder(&self.service_name(topic)?)
            .event()
            .max_notifiers(MAX_PUBLISHERS)
            .max_listeners(MAX_SUBSCRIBERS)
            .open_or_create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "event service", e))
    }

    fn pubsub<T: Debug + ZeroCopySend + Copy + 'static>(
        &self,
        topic: &str,
    ) -> Result<
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>,
        IpcError,
    > {
        self.node
            .service_builder(&self.service_name(topic)?)
            .publish_subscribe::<T>()
            .enable_safe_overflow(true)
            .subscriber_max_buffer_size(QUEUE_DEPTH)
            .history_size(0)
            .max_publishers(MAX_PUBLISHERS)
            .max_subscribers(MAX_SUBSCRIBERS)
            .open_or_create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "publish-subscribe service", e))
    }

    /// The sending end of `topic`.
    pub fn sender<T: Debug + ZeroCopySend + Copy + 'static>(
        &self,
        topic: &str,
    ) -> Result<IpcSender<T>, IpcError> {
        let publisher = self
            .pubsub::<T>(topic)?
            .publisher_builder()
            .create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "publisher", e))?;
        let notifier = self
            .event(topic)?
            .notifier_builder()
            .create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "notifier", e))?;
        Ok(IpcSender {
            publisher,
            notifier,
            notify: true,
        })
    }

    /// The receiving end of `topic`.
    pub fn receiver<T: Debug + ZeroCopySend + Copy + 'static>(
        &self,
        topic: &str,
    ) -> Result<IpcReceiver<T>, IpcError> {
        let subscriber = self
            .pubsub::<T>(topic)?
            .subscriber_builder()
            .create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "subscriber", e))?;
        let listener = self
            .event(topic)?
            .listener_builder()
            .create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "listener", e))?;
        Ok(IpcReceiver {
            subscriber,
            listener,
            yield_wait: false,
        })
    }
}

/// iceoryx2 warns on every start that it found no config file and uses its
/// defaults, which is what this project wants; keep its log to errors unless
/// `IOX2_LOG_LEVEL` says otherwise.
fn quiet() {
    set_log_level_from_env_or(LogLevel::Error);
}

/// Removes what dead iceoryx2 nodes of this host left behind (shared memory,
/// service registrations); returns how many dead nodes were cleaned.
pub fn clean_dead_nodes() -> Result<usize, IpcError> {
    quiet();
    let mut cleaned = 0;
    Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = state {
            if view.try_remove_stale_resources().is_ok() {
                cleaned += 1;
            }
        }
        CallbackProgression::Continue
    })
    .map_err(|e| IpcError::new(ErrorKind::Setup, "node list", e))?;
    Ok(cleaned)
}

/// Publisher and notifier of one channel.
pub struct IpcSender<T: Debug + ZeroCopySend + Copy + 'static> {
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    notify: bool,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> IpcSender<T> {
    /// Skips the wake-up notification after each send: for receivers that
    /// yield-wait (see [`IpcReceiver::set_yield_wait`]) it is a system call
    /// that nobody listens to.
    pub fn set_notify(&mut self, on: bool) {
        self.notify = on;
    }
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Sender<T> for IpcSender<T> {
    type Error = IpcError;

    fn send(&mut self, message: &T) -> Result<(), IpcError> {
        self.publisher
            .send_copy(*message)
            .map_err(|e| IpcError::new(ErrorKind::Other, "send", e))?;
        if self.notify {
            self.notifier
                .notify()
                .map_err(|e| IpcError::new(ErrorKind::Other, "notify", e))?;
        }
        Ok(())
    }
}

/// Subscriber and listener of one channel.
pub struct IpcReceiver<T: Debug + ZeroCopySend + Copy + 'static> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
    yield_wait: bool,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> IpcReceiver<T> {
    /// Waits by yielding the CPU in a loop instead of sleeping in the
    /// kernel. Only for processes at normal priority that share one CPU (the
    /// executive's `--afap` mode): a hand-over is then a context switch, with
    /// no wake-up and no idle state in between. Still bounded by each
    /// deadline. Never at real-time priority: a yielding SCHED_FIFO task
    /// would starve everything of lower priority.
    pub fn set_yield_wait(&mut self, on: bool) {
        self.yield_wait = on;
    }
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Receiver<T> for IpcReceiver<T> {
    type Error = IpcError;

    fn try_receive(&mut self) -> Result<Option<T>, IpcError> {
        let sample = self
            .subscriber
            .receive()
            .map_err(|e| IpcError::new(ErrorKind::Other, "receive", e))?;
        Ok(sample.map(|s| *s.payload()))
    }

    fn receive_until(&mut self, deadline: Instant) -> Result<Option<T>, IpcError> {
        loop {
            if let Some(m) = self.try_receive()? {
                return Ok(Some(m));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            if self.yield_wait {
                std::thread::yield_now();
                continue;
            }
            // Wakes on the sender's notification or at the deadline. Not
            // with `Listener::timed_wait`: it sleeps on a socket receive
            // timeout, which the kernel rounds up to whole jiffies (4 ms at
            // HZ=250), so a sub-millisecond deadline would be overslept by
            // several cycles. ppoll on the listener's descriptor sleeps on a
            // high-resolution timer instead.
            if !wait_readable(&self.listener, deadline - now) {
                // Interrupted by a signal: the caller, who handles signals,
                // decides what to do.
                return self.try_receive();
            }
            // Consume the notifications; they carry nothing we need.
            self.listener
                .try_wait(|_| {})
                .map_err(|e| IpcError::new(ErrorKind::Other, "wait", e))?;
        }
    }
}

/// Sleeps until the listener's descriptor is readable or `timeout` passes;
/// false when a signal interrupted the sleep.
fn wait_readable(listener: &Listener<ipc::Service>, timeout: std::time::Duration) -> bool {
    use nix::poll::{ppoll, PollFd, PollFlags};
    use nix::sys::time::TimeSpec;
    // SAFETY: the descriptor belongs to `listener`, which outlives this
    // borrow; it is only polled, never closed or read here.
    #[allow(unsafe_code)]
    let fd =
        unsafe { std::os::fd::BorrowedFd::borrow_raw(listener.file_descriptor().native_handle()) };
    let mut fds = [PollFd::new(fd, PollFlags::POLLIN)];
    let timeout = TimeSpec::from_duration(timeout);
    !matches!(
        ppoll(&mut fds, Some(timeout), None),
        Err(nix::errno::Errno::EINTR)
    )
}
