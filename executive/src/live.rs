//! The live view (`run --live`): the run served over the Foxglove WebSocket
//! protocol while it flies, with the log's topics, schemas and bytes.
//!
//! Owns the WebSocket server (the `foxglove` crate's, on a tokio runtime of
//! its own built on a thread started before the run takes real-time
//! priority: unpinned, normal priority), the bounded queue between the log
//! writer and that server, and the one-off messages a client that joins
//! late is sent when it subscribes. It is fed from the log writer's thread
//! through [`logs::MessageTap`], never from the cycle thread: with no client
//! connected a message costs a queue push, and what the queue cannot take
//! is dropped and counted (`live_dropped`), so a slow client never holds
//! the writer, let alone a cycle.

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::Context as _;
use crossbeam::queue::ArrayQueue;
use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{Context, PartialMetadata, RawChannel, Schema};

/// How long the end of a run waits for the live view's clients to close.
const SHUTDOWN: Duration = Duration::from_secs(2);
/// Messages the queue between the writer and the server holds.
const QUEUE: usize = 16_384;
/// Topics sent once per run, and again to each client that subscribes.
const ONE_OFF: [&str; 2] = [logs::writer::topics::RUN, logs::writer::topics::SCENE];

/// A message on its way to the server: its channel, log time and bytes.
type Queued = (Arc<RawChannel>, u64, Vec<u8>);

/// A one-off topic's channel and its last message.
type OneOff = (Arc<RawChannel>, Vec<u8>);

/// What the tap, the forwarder and the server's listener share.
struct Shared {
    context: Arc<Context>,
    /// The one-off topics' channels and their last message, for clients
    /// that join late.
    one_offs: Mutex<BTreeMap<&'static str, OneOff>>,
    queue: ArrayQueue<Queued>,
    dropped: AtomicU64,
    stop: AtomicBool,
}

/// The running live view.
pub struct Live {
    shared: Arc<Shared>,
    /// Where it listens.
    pub address: SocketAddr,
    server: Option<JoinHandle<()>>,
    forwarder: Option<JoinHandle<()>>,
    stop_server: Option<std::sync::mpsc::Sender<()>>,
}

/// Which per-cycle messages the live view passes (`--live-hz`): on each
/// topic the first, then each one at least the gap of log time after the
/// last one passed. The log keeps every cycle; only the stream is thinned.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Thinning {
    gap_ns: u64,
}

impl Thinning {
    /// At most `hz` messages a second on each per-cycle topic; `None`: all.
    #[must_use]
    pub fn at_hz(hz: Option<f64>) -> Self {
        Self {
            gap_ns: hz
                .filter(|h| *h > 0.0)
                .map_or(0, |h| (1e9 / h).round() as u64),
        }
    }

    /// Whether the message at `log_time_ns` passes, given the log time of
    /// the last one passed on its topic (updated when it passes).
    pub fn passes(self, last: &mut Option<u64>, log_time_ns: u64) -> bool {
        match *last {
            Some(l) if self.gap_ns > 0 && log_time_ns < l.saturating_add(self.gap_ns) => false,
            _ => {
                *last = Some(log_time_ns);
                true
            }
        }
    }
}

/// The writer's side: see [`logs::MessageTap`]. It keeps its own map of
/// the channels (filled before the writer starts), each with the log time
/// of its last message passed, so a message takes no lock on its way to
/// the queue.
struct Tap {
    shared: Arc<Shared>,
    channels: BTreeMap<&'static str, (Arc<RawChannel>, Option<u64>)>,
    thinning: Thinning,
}

impl logs::MessageTap for Tap {
    fn channel(&mut self, topic: &'static str, schema_name: &'static str, schema: &'static str) {
        let built = self
            .shared
            .context
            .channel_builder(topic)
            .message_encoding("json")
            .schema(Schema::new(schema_name, "jsonschema", schema.as_bytes()))
            .build_raw();
        match built {
            Ok(c) => {
                self.channels.insert(topic, (c, None));
            }
            Err(e) => eprintln!("octohil: live view: channel {topic}: {e}"),
        }
    }

    fn message(&mut self, topic: &'static str, log_time_ns: u64, data: &[u8]) {
        let Some((channel, last)) = self.channels.get_mut(topic) else {
            return;
        };
        let one_off = ONE_OFF.contains(&topic);
        if one_off {
            if let Ok(mut m) = self.shared.one_offs.lock() {
                m.insert(topic, (Arc::clone(channel), data.to_vec()));
            }
        }
        // Nobody subscribed: nothing to copy or queue.
        if !channel.has_sinks() {
            return;
        }
        let per_cycle = !one_off && topic != logs::writer::topics::EVENTS;
        if per_cycle && !self.thinning.passes(last, log_time_ns) {
            return;
        }
        let queued = (Arc::clone(channel), log_time_ns, data.to_vec());
        if self.shared.queue.push(queued).is_err() {
            self.shared.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// Sends a client that subscribes to a one-off topic its message.
struct Resend(Arc<Shared>);

impl ServerListener for Resend {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let topic = channel.topic();
        let Some(topic) = ONE_OFF.iter().find(|t| **t == topic) else {
            return;
        };
        let last = self
            .0
            .one_offs
            .lock()
            .ok()
            .and_then(|m| m.get(topic).cloned());
        if let Some((ch, data)) = last {
            ch.log_to_sink(&data, client.sink_id());
        }
    }
}

impl Live {
    /// Starts the server on `address` (port 0: any free one), passing the
    /// per-cycle messages `thinning` lets through. Call before the run
    /// takes real-time priority: its threads inherit this thread's.
    pub fn start(
        address: SocketAddr,
        thinning: Thinning,
    ) -> anyhow::Result<(Self, Box<dyn logs::MessageTap>)> {
        if !address.ip().is_loopback() {
            eprintln!(
                "octohil: warning: the live view on {address} is open to the network, with no authentication"
            );
        }
        let shared = Arc::new(Shared {
            context: Context::new(),
            one_offs: Mutex::new(BTreeMap::new()),
            queue: ArrayQueue::new(QUEUE),
            dropped: AtomicU64::new(0),
            stop: AtomicBool::new(false),
        });
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let (stop_tx, stop_rx) = std::sync::mpsc::channel::<()>();
        let server = {
            let shared = Arc::clone(&shared);
            std::thread::Builder::new()
                .name("live-view".to_string())
                .spawn(move || serve(&shared, address, &ready_tx, &stop_rx))
                .context("starting the live view's thread")?
        };
        let address = ready_rx
            .recv_timeout(Duration::from_secs(10))
            .context("the live view's server did not start")??;
        let forwarder = {
            let shared = Arc::clone(&shared);
            std::thread::Builder::new()
                .name("live-forward".to_string())
                .spawn(move || forward(&shared))
                .context("starting the live view's forwarder")?
        };
        let tap = Box::new(Tap {
            shared: Arc::clone(&shared),
            channels: BTreeMap::new(),
            thinning,
        });
        Ok((
            Self {
                shared,
                address,
                server: Some(server),
                forwarder: Some(forwarder),
                stop_server: Some(stop_tx),
            },
            tap,
        ))
    }

    /// Messages the live view's queue could not take so far.
    #[must_use]
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }

    /// Stops the forwarder and the server.
    pub fn stop(mut self) -> u64 {
        self.stop_now();
        self.dropped()
    }

    fn stop_now(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(f) = self.forwarder.take() {
            let _ = f.join();
        }
        if let Some(s) = self.stop_server.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.server.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        self.stop_now();
    }
}

/// The server's thread: a tokio runtime of its own, the server on it, until
/// told to stop.
fn serve(
    shared: &Arc<Shared>,
    address: SocketAddr,
    ready: &std::sync::mpsc::Sender<anyhow::Result<SocketAddr>>,
    stop: &std::sync::mpsc::Receiver<()>,
) {
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            let _ = ready.send(Err(anyhow::anyhow!("the live view's runtime: {e}")));
            return;
        }
    };
    let server = foxglove::WebSocketServer::new()
        .name("octohil")
        .context(&shared.context)
        .bind(address.ip().to_string(), address.port())
        .tokio_runtime(runtime.handle())
        .listener(Arc::new(Resend(Arc::clone(shared))));
    match runtime.block_on(server.start()) {
        Ok(handle) => {
            let bound = SocketAddr::new(address.ip(), handle.port());
            let _ = ready.send(Ok(bound));
            let _ = stop.recv();
            let shutdown = handle.stop();
            // A client that stopped reading never takes its close frame:
            // the run's end does not wait on it longer than this.
            let wait = tokio::time::timeout(SHUTDOWN, shutdown.wait());
            if runtime.block_on(wait).is_err() {
                eprintln!(
                    "octohil: live view: a client did not close within {} s; dropped",
                    SHUTDOWN.as_secs()
                );
            }
            runtime.shutdown_timeout(Duration::from_millis(100));
        }
        Err(e) => {
            let _ = ready.send(Err(anyhow::anyhow!("the live view on {address}: {e}")));
        }
    }
}

/// Hands the queued messages to the server's channels, until stopped.
fn forward(shared: &Shared) {
    loop {
        match shared.queue.pop() {
            Some((channel, log_time, data)) => channel.log_with_meta(
                &data,
                PartialMetadata {
                    log_time: Some(log_time),
                },
            ),
            None if shared.stop.load(Ordering::Relaxed) => return,
            None => std::thread::sleep(Duration::from_millis(1)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Thinning;

    fn passed(t: Thinning, times: impl IntoIterator<Item = u64>) -> Vec<u64> {
        let mut last = None;
        times
            .into_iter()
            .filter(|&x| t.passes(&mut last, x))
            .collect()
    }

    #[test]
    fn unthinned_passes_everything() {
        assert_eq!(passed(Thinning::at_hz(None), [0, 1, 1, 2]), [0, 1, 1, 2]);
    }

    #[test]
    fn fifty_hertz_of_a_kilohertz_run_is_every_twentieth_cycle() {
        let kept = passed(Thinning::at_hz(Some(50.0)), (0..100).map(|k| k * 1_000_000));
        assert_eq!(kept, [0, 20_000_000, 40_000_000, 60_000_000, 80_000_000]);
    }

    #[test]
    fn a_gap_in_the_stream_passes_the_next_message_at_once() {
        let times = [0, 5_000_000, 70_000_000, 75_000_000, 95_000_000];
        let kept = passed(Thinning::at_hz(Some(50.0)), times);
        assert_eq!(kept, [0, 70_000_000, 95_000_000]);
    }

    #[test]
    fn a_rate_above_the_run_s_passes_every_cycle() {
        let times: Vec<u64> = (0..10).map(|k| k * 1_000_000).collect();
        assert_eq!(passed(Thinning::at_hz(Some(5000.0)), times.clone()), times);
    }
}
