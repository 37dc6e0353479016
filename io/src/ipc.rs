//! The iceoryx2 shared-memory transport.
//!
//! Owns the mapping of a run's channels onto iceoryx2 services. Each channel
//! `octohil/<run>/<topic>` is a blackboard holding the newest message, plus an
//! event service of the same name that wakes the receiver, so every wait
//! blocks in the kernel and is bounded by a deadline; a receiver may also
//! poll for a bounded window first, and its sender then skips the wake-up
//! ([`IpcReceiver::receive_polling`], [`IpcSender::send_to_poller`]). The run id
//! in every name keeps two runs on one host apart. It also owns the clean-up
//! of resources that dead nodes left behind.
//!
//! **Why a blackboard and not publish-subscribe.** iceoryx2 0.10's publisher
//! boxes a small shared state for every loaned sample: one heap allocation
//! per message, on every cycle path. A blackboard entry is updated in place
//! in shared memory and read by copy: no allocation at all. What it changes:
//! a channel holds the newest message only, not a queue. That suits a
//! lockstep cycle: the executive sends a release only after the plant has
//! answered the previous one, and a receiver wants the newest state or
//! wrench, never an old one; stale and out-of-order messages are still told
//! apart by their cycle numbers. A channel must be created (by the
//! executive, [`IpcNode::create_channel`]) before either end opens it, and
//! has one writer for its life (a restarted writer gets a new channel).
//!
//! Nodes are created with iceoryx2's own signal handling disabled: the
//! executive and the roles handle SIGINT and SIGTERM themselves.

use std::fmt::Debug;

use iceoryx2::node::NodeState;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::reader::{BlackboardValue, EntryHandle};
use iceoryx2::port::writer::EntryHandleMut;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::blackboard::PortFactory as BlackboardFactory;

use crate::clock::monotonic_ns;
use crate::transport::{Delivery, ErrorKind, Receiver, Sender, TransportError};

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

/// Notifiers per event service (room for restarted senders).
const MAX_NOTIFIERS: usize = 16;

/// Readers and listeners per channel: the executive and one role, with room
/// for restarted roles, whose dead predecessors' slots may not come back.
const MAX_READERS: usize = 16;

/// The one key of every channel's blackboard.
const KEY: u64 = 0;

/// A channel's payload: plain old data with a default for the initial value.
pub trait Payload: Debug + ZeroCopySend + Copy + Default + 'static {}
impl<T: Debug + ZeroCopySend + Copy + Default + 'static> Payload for T {}

/// Keeps a channel in existence while its creator lives.
pub struct Channel {
    _blackboard: BlackboardFactory<ipc::Service, u64>,
}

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
            .max_notifiers(MAX_NOTIFIERS)
            .max_listeners(MAX_READERS)
            .open_or_create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "event service", e))
    }

    fn blackboard(&self, topic: &str) -> Result<BlackboardFactory<ipc::Service, u64>, IpcError> {
        self.node
            .service_builder(&self.service_name(topic)?)
            .blackboard_opener::<u64>()
            .max_readers(MAX_READERS)
            .open()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "opening a channel", e))
    }

    /// Creates the channel `topic` for messages of type `T`, holding
    /// `T::default()` until the first send. Both ends open it afterwards;
    /// it lives while the returned [`Channel`] or any end does.
    pub fn create_channel<T: Payload>(&self, topic: &str) -> Result<Channel, IpcError> {
        let blackboard = self
            .node
            .service_builder(&self.service_name(topic)?)
            .blackboard_creator::<u64>()
            .max_readers(MAX_READERS)
            .add::<T>(KEY, T::default())
            .create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "creating a channel", e))?;
        self.event(topic)?;
        Ok(Channel {
            _blackboard: blackboard,
        })
    }

    /// The sending end of `topic`. A channel has one writer slot for its
    /// whole life: iceoryx2 0.10 does not give back the slot of a writer
    /// whose process died, so a restarted sender needs a channel of its own.
    pub fn sender<T: Payload>(&self, topic: &str) -> Result<IpcSender<T>, IpcError> {
        let writer = self
            .blackboard(topic)?
            .writer_builder()
            .create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "writer", e))?;
        let entry = writer
            .entry::<T>(&KEY)
            .map_err(|e| IpcError::new(ErrorKind::Setup, "writer entry", e))?;
        let notifier = self
            .event(topic)?
            .notifier_builder()
            .create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "notifier", e))?;
        Ok(IpcSender {
            entry,
            notifier,
            notify: true,
        })
    }

    /// The receiving end of `topic`. What the channel holds when it opens is
    /// taken as already seen: only later sends are received.
    pub fn receiver<T: Payload>(&self, topic: &str) -> Result<IpcReceiver<T>, IpcError> {
        let reader = self
            .blackboard(topic)?
            .reader_builder()
            .create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "reader", e))?;
        let entry = reader
            .entry::<T>(&KEY)
            .map_err(|e| IpcError::new(ErrorKind::Setup, "reader entry", e))?;
        let listener = self
            .event(topic)?
            .listener_builder()
            .create()
            .map_err(|e| IpcError::new(ErrorKind::Setup, "listener", e))?;
        let last = entry.get();
        Ok(IpcReceiver {
            entry,
            last,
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

/// Writer and notifier of one channel.
pub struct IpcSender<T: Payload> {
    entry: EntryHandleMut<ipc::Service, u64, T>,
    notifier: Notifier<ipc::Service>,
    notify: bool,
}

impl<T: Payload> IpcSender<T> {
    /// Skips the wake-up notification after each send: for receivers that
    /// yield-wait (see [`IpcReceiver::set_yield_wait`]) it is a system call
    /// that nobody listens to.
    pub fn set_notify(&mut self, on: bool) {
        self.notify = on;
    }
}

impl<T: Payload> IpcSender<T> {
    /// Sends to a receiver that polls for it until `peer_polls_until_ns`
    /// (CLOCK_MONOTONIC; see [`IpcReceiver::receive_polling`]), waking it
    /// only when its window may have closed by now: within
    /// [`POLL_MARGIN_NS`] of its end, or after. True when it notified.
    ///
    /// Why a late notification cannot be lost: the message is written and
    /// fenced before the clock is read, and the receiver reads the clock and
    /// fences before its last look. A send that read the clock before the
    /// window's end was in shared memory before the receiver saw the end, so
    /// that last look finds it; the margin covers what the two CPUs' clocks
    /// might disagree by.
    pub fn send_to_poller(
        &mut self,
        message: &T,
        peer_polls_until_ns: u64,
    ) -> Result<bool, IpcError> {
        self.entry.update_with_copy(*message);
        std::sync::atomic::fence(std::sync::atomic::Ordering::SeqCst);
        let polling = monotonic_ns().saturating_add(POLL_MARGIN_NS) < peer_polls_until_ns;
        let notify = self.notify && !polling;
        if notify {
            self.notifier
                .notify()
                .map_err(|e| IpcError::new(ErrorKind::Other, "notify", e))?;
        }
        Ok(notify)
    }
}

/// How close to the end of a receiver's poll window a sender wakes it
/// anyway [ns] (see [`IpcSender::send_to_poller`]).
pub const POLL_MARGIN_NS: u64 = 5_000;

impl<T: Payload> Sender<T> for IpcSender<T> {
    type Error = IpcError;

    fn send(&mut self, message: &T) -> Result<(), IpcError> {
        self.entry.update_with_copy(*message);
        if self.notify {
            self.notifier
                .notify()
                .map_err(|e| IpcError::new(ErrorKind::Other, "notify", e))?;
        }
        Ok(())
    }
}

/// Reader and listener of one channel.
pub struct IpcReceiver<T: Payload> {
    entry: EntryHandle<ipc::Service, u64, T>,
    /// The last value taken; a receive returns a value only when the
    /// channel's generation has moved on from it.
    last: BlackboardValue<T>,
    listener: Listener<ipc::Service>,
    yield_wait: bool,
}

impl<T: Payload> IpcReceiver<T> {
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

impl<T: Payload> IpcReceiver<T> {
    /// The next message, polled for on the CPU until `poll_until_ns`, then
    /// waited for in the kernel until `deadline_ns` as
    /// [`Receiver::receive_until`] does (both CLOCK_MONOTONIC); with
    /// `poll_until_ns` 0, that wait alone. A poll never
    /// outlasts its window, so a silent sender costs the window and no more.
    /// The sender must skip its wake-up only through
    /// [`IpcSender::send_to_poller`] with the same window's end.
    pub fn receive_polling(
        &mut self,
        poll_until_ns: u64,
        deadline_ns: u64,
    ) -> Result<Option<T>, IpcError> {
        if poll_until_ns == 0 {
            // No window (the hops wait on events): the ordinary wait.
            return self.receive_until(deadline_ns);
        }
        let until = poll_until_ns.min(deadline_ns);
        while monotonic_ns() < until {
            if let Some(m) = self.try_receive()? {
                return Ok(Some(m));
            }
            core::hint::spin_loop();
        }
        // The window is over (seen on the clock): fence before the last look,
        // which `receive_until` takes before it blocks.
        std::sync::atomic::fence(std::sync::atomic::Ordering::SeqCst);
        self.receive_until(deadline_ns)
    }
}

impl<T: Payload> Receiver<T> for IpcReceiver<T> {
    type Error = IpcError;

    fn try_receive(&mut self) -> Result<Option<T>, IpcError> {
        if self.entry.is_up_to_date(&self.last) {
            return Ok(None);
        }
        self.last = self.entry.get();
        Ok(Some(*self.last))
    }

    fn delivery(&self) -> Delivery {
        Delivery::Newest
    }

    fn receive_until(&mut self, deadline_ns: u64) -> Result<Option<T>, IpcError> {
        loop {
            if let Some(m) = self.try_receive()? {
                return Ok(Some(m));
            }
            let now = monotonic_ns();
            if now >= deadline_ns {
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
            if !wait_readable(
                &self.listener,
                std::time::Duration::from_nanos(deadline_ns - now),
            ) {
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
