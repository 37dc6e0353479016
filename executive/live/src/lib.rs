//! The live view of `octohil` (`run --live`, `board --live`), a crate of
//! its own so that tokio and the WebSocket stack are this crate's alone:
//! the run served over the
//! Foxglove WebSocket protocol while it flies, with the log's topics,
//! schemas and bytes.
//!
//! Owns the server's thread (a tokio runtime of its own, built on a thread
//! started before the run takes real-time priority: unpinned, normal
//! priority), the writer's side ([`logs::MessageTap`]) and the thinning of
//! the stream. Routing and counting are [`hub`]'s, the sockets
//! [`server`]'s, the wire shapes [`protocol`]'s. It is fed from the log
//! writer's thread, never from the cycle thread: with no client connected
//! a message costs a flag read. Each client has a bounded queue of its
//! own: a client slower than the run misses what its queue refuses, and
//! that is counted (`live_dropped`), so a slow client never holds the
//! writer, let alone a cycle.
//!
//! The server is the project's, not the Foxglove SDK's (used before,
//! foxglove 0.25): the SDK drops a slow client's oldest messages without a
//! count anyone can read, and a live view that cannot say what it missed
//! cannot be trusted for a plot of a run.

pub mod hub;
pub mod protocol;
mod server;

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::Context as _;

use hub::{Hub, CLIENT_QUEUE};
pub use server::SHUTDOWN;

/// Topics sent once per run, and again to each client that subscribes.
const ONE_OFF: [&str; 2] = logs::writer::topics::ONE_OFFS;

/// The running live view.
pub struct Live {
    hub: Arc<Hub>,
    /// Where it listens.
    pub address: SocketAddr,
    server: Option<JoinHandle<()>>,
    stop: tokio::sync::watch::Sender<bool>,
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
/// of its last message passed.
struct Tap {
    hub: Arc<Hub>,
    channels: BTreeMap<&'static str, (u64, Option<u64>)>,
    thinning: Thinning,
}

impl logs::MessageTap for Tap {
    fn channel(&mut self, topic: &'static str, schema: logs::schema::Schema) {
        let id = self.hub.add_channel(topic, schema);
        self.channels.insert(topic, (id, None));
    }

    fn message(&mut self, topic: &'static str, log_time_ns: u64, data: &[u8]) {
        let Some((channel, last)) = self.channels.get_mut(topic) else {
            return;
        };
        let one_off = ONE_OFF.contains(&topic);
        if one_off {
            self.hub.keep_one_off(*channel, log_time_ns, data);
        }
        // Nobody connected: nothing to copy or queue.
        if !self.hub.has_peers() {
            return;
        }
        let per_cycle = !one_off && topic != logs::writer::topics::EVENTS;
        if per_cycle && !self.thinning.passes(last, log_time_ns) {
            return;
        }
        self.hub.publish(*channel, log_time_ns, data);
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
        let hub = Arc::new(Hub::new(CLIENT_QUEUE));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let (stop, stop_rx) = tokio::sync::watch::channel(false);
        let server = {
            let hub = Arc::clone(&hub);
            std::thread::Builder::new()
                .name("live-view".to_string())
                .spawn(move || run_server(hub, address, &ready_tx, stop_rx))
                .context("starting the live view's thread")?
        };
        let address = ready_rx
            .recv_timeout(Duration::from_secs(10))
            .context("the live view's server did not start")??;
        let live = Self {
            hub,
            address,
            server: Some(server),
            stop,
        };
        let tap = live.tap(thinning);
        Ok((live, tap))
    }

    /// Another writer's side, for another log fed to the same clients (a
    /// board's next run): its channels keep their ids.
    #[must_use]
    pub fn tap(&self, thinning: Thinning) -> Box<dyn logs::MessageTap> {
        Box::new(Tap {
            hub: Arc::clone(&self.hub),
            channels: BTreeMap::new(),
            thinning,
        })
    }

    /// Messages clients missed so far (final after [`Self::stop`]).
    #[must_use]
    pub fn dropped(&self) -> u64 {
        self.hub.missed()
    }

    /// Stops the server, giving clients [`SHUTDOWN`] to take what was
    /// queued for them; returns what they missed.
    pub fn stop(mut self) -> u64 {
        self.stop_now();
        self.dropped()
    }

    fn stop_now(&mut self) {
        let _ = self.stop.send(true);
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

/// The server's thread: a tokio runtime of its own, the server on it,
/// until told to stop.
fn run_server(
    hub: Arc<Hub>,
    address: SocketAddr,
    ready: &std::sync::mpsc::Sender<anyhow::Result<SocketAddr>>,
    stop: tokio::sync::watch::Receiver<bool>,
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
    let bound = runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind(address).await?;
        let at = listener.local_addr()?;
        Ok::<_, std::io::Error>((listener, at))
    });
    match bound {
        Ok((listener, at)) => {
            let _ = ready.send(Ok(at));
            // A new session each start (the protocol's sessionId): the
            // wall clock's nanoseconds.
            let session = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos())
                .to_string();
            runtime.block_on(server::serve(listener, hub, stop, session));
            runtime.shutdown_timeout(Duration::from_millis(100));
        }
        Err(e) => {
            let _ = ready.send(Err(anyhow::anyhow!("the live view on {address}: {e}")));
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
