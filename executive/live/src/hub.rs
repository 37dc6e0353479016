//! Between the log writer and the live view's clients: the channels, the
//! one-off messages kept for clients that join late, each client's
//! subscriptions and its bounded queue of frames, and the count of what a
//! client missed.
//!
//! Owns routing and counting, and nothing of sockets or time: the writer's
//! thread publishes into it without blocking, each client's task takes its
//! frames from it. A client that reads slower than the run fills its own
//! queue and no other: what its full queue refuses, and what was still
//! queued for it when it left, is what it missed (`live_dropped`).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use crossbeam::queue::ArrayQueue;
use tokio::sync::Notify;

use super::protocol::{message_data, ChannelInfo};

/// Frames one client's queue holds: about 0.7 s of every topic of a
/// 1-kHz run, so a client that stalls that long loses nothing.
pub const CLIENT_QUEUE: usize = 4096;

/// A lock whose holder panicked is still good here: every update under
/// these locks is a single insert or remove.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// One connected client.
#[derive(Debug)]
pub struct Peer {
    /// Channel id to the client's subscription id.
    subscriptions: Mutex<BTreeMap<u64, u32>>,
    queue: ArrayQueue<Vec<u8>>,
    /// Woken when a frame is queued or a channel is added.
    pub wake: Notify,
    /// Frames taken into the queue.
    routed: AtomicU64,
    /// Frames the client's task sent whole.
    delivered: AtomicU64,
    /// Frames the full queue refused.
    refused: AtomicU64,
}

impl Peer {
    fn new(capacity: usize) -> Self {
        Self {
            subscriptions: Mutex::new(BTreeMap::new()),
            queue: ArrayQueue::new(capacity.max(1)),
            wake: Notify::new(),
            routed: AtomicU64::new(0),
            delivered: AtomicU64::new(0),
            refused: AtomicU64::new(0),
        }
    }

    /// The next frame to send, if any.
    pub fn next_frame(&self) -> Option<Vec<u8>> {
        self.queue.pop()
    }

    /// A frame taken from [`Self::next_frame`] went out whole.
    pub fn sent(&self) {
        self.delivered.fetch_add(1, Ordering::Relaxed);
    }

    /// Frames refused so far because the queue was full.
    pub fn refused(&self) -> u64 {
        self.refused.load(Ordering::Relaxed)
    }

    /// What the client has missed if it left now: refused, or queued and
    /// never sent whole.
    fn missed(&self) -> u64 {
        let routed = self.routed.load(Ordering::Relaxed);
        let delivered = self.delivered.load(Ordering::Relaxed);
        self.refused() + routed.saturating_sub(delivered)
    }

    fn offer(&self, subscription: u32, log_time_ns: u64, data: &[u8]) {
        if self
            .queue
            .push(message_data(subscription, log_time_ns, data))
            .is_ok()
        {
            self.routed.fetch_add(1, Ordering::Relaxed);
            self.wake.notify_one();
        } else {
            self.refused.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// What a subscription request came to.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Subscribed {
    /// Channel ids the server does not have.
    pub unknown: Vec<u64>,
}

/// The live view's routing table.
#[derive(Debug)]
pub struct Hub {
    channels: Mutex<Vec<ChannelInfo>>,
    /// A one-off channel's last message: its log time and bytes.
    one_offs: Mutex<BTreeMap<u64, (u64, Vec<u8>)>>,
    peers: Mutex<Vec<Arc<Peer>>>,
    peer_count: AtomicUsize,
    /// Missed by clients that have left.
    missed_by_gone: AtomicU64,
    queue_capacity: usize,
}

impl Hub {
    /// A hub whose clients' queues hold `queue_capacity` frames each.
    #[must_use]
    pub fn new(queue_capacity: usize) -> Self {
        Self {
            channels: Mutex::new(Vec::new()),
            one_offs: Mutex::new(BTreeMap::new()),
            peers: Mutex::new(Vec::new()),
            peer_count: AtomicUsize::new(0),
            missed_by_gone: AtomicU64::new(0),
            queue_capacity,
        }
    }

    /// Adds a channel (ids count from 1) and wakes the clients, who
    /// advertise it. A channel the hub has already, with the same topic
    /// and schema, keeps its id (a board's next run, whose log opens the
    /// same channels again), as the protocol allows.
    pub fn add_channel(&self, topic: &'static str, schema: logs::schema::Schema) -> u64 {
        let id = {
            let mut channels = lock(&self.channels);
            let same = |c: &&ChannelInfo| (c.topic, c.schema) == (topic, schema);
            if let Some(c) = channels.iter().find(same) {
                return c.id;
            }
            let id = channels.len() as u64 + 1;
            channels.push(ChannelInfo { id, topic, schema });
            id
        };
        for p in lock(&self.peers).iter() {
            p.wake.notify_one();
        }
        id
    }

    /// The channels after the first `known`.
    #[must_use]
    pub fn channels_after(&self, known: usize) -> Vec<ChannelInfo> {
        lock(&self.channels)
            .get(known..)
            .unwrap_or_default()
            .to_vec()
    }

    /// Whether any client is connected (the writer's cheap test before it
    /// copies anything).
    #[must_use]
    pub fn has_peers(&self) -> bool {
        self.peer_count.load(Ordering::Relaxed) > 0
    }

    /// Keeps `data` as the one-off channel's message for clients that
    /// subscribe later.
    pub fn keep_one_off(&self, channel: u64, log_time_ns: u64, data: &[u8]) {
        lock(&self.one_offs).insert(channel, (log_time_ns, data.to_vec()));
    }

    /// Queues `data` for every client subscribed to `channel`.
    pub fn publish(&self, channel: u64, log_time_ns: u64, data: &[u8]) {
        for p in lock(&self.peers).iter() {
            let subscription = lock(&p.subscriptions).get(&channel).copied();
            if let Some(s) = subscription {
                p.offer(s, log_time_ns, data);
            }
        }
    }

    /// A new client.
    pub fn join(&self) -> Arc<Peer> {
        let p = Arc::new(Peer::new(self.queue_capacity));
        lock(&self.peers).push(Arc::clone(&p));
        self.peer_count.fetch_add(1, Ordering::Relaxed);
        p
    }

    /// A client gone: what it missed is kept in the count.
    pub fn leave(&self, peer: &Arc<Peer>) {
        let mut peers = lock(&self.peers);
        if let Some(i) = peers.iter().position(|p| Arc::ptr_eq(p, peer)) {
            peers.swap_remove(i);
            self.peer_count.fetch_sub(1, Ordering::Relaxed);
            self.missed_by_gone
                .fetch_add(peer.missed(), Ordering::Relaxed);
        }
    }

    /// Every client gone (the server stopping).
    pub fn leave_all(&self) {
        let peers: Vec<_> = lock(&self.peers).clone();
        for p in &peers {
            self.leave(p);
        }
    }

    /// Subscribes `peer`; a one-off channel's kept message is queued for
    /// it at once.
    pub fn subscribe(&self, peer: &Peer, pairs: &[(u32, u64)]) -> Subscribed {
        let known = lock(&self.channels).len() as u64;
        let mut out = Subscribed::default();
        for &(subscription, channel) in pairs {
            if channel == 0 || channel > known {
                out.unknown.push(channel);
                continue;
            }
            lock(&peer.subscriptions).insert(channel, subscription);
            let kept = lock(&self.one_offs).get(&channel).cloned();
            if let Some((t, data)) = kept {
                peer.offer(subscription, t, &data);
            }
        }
        out
    }

    /// Ends these subscriptions of `peer`.
    pub fn unsubscribe(&self, peer: &Peer, subscriptions: &[u32]) {
        lock(&peer.subscriptions).retain(|_, s| !subscriptions.contains(s));
    }

    /// Frames clients missed: refused by a full queue, or left unsent when
    /// a client went. Final once every client has left.
    #[must_use]
    pub fn missed(&self) -> u64 {
        let live: u64 = lock(&self.peers).iter().map(|p| p.refused()).sum();
        self.missed_by_gone.load(Ordering::Relaxed) + live
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::MESSAGE_DATA_HEADER;

    fn schema(name: &'static str) -> logs::schema::Schema {
        logs::schema::Schema { name, data: b"" }
    }

    fn hub_with_channels(capacity: usize) -> Hub {
        let hub = Hub::new(capacity);
        assert_eq!(hub.add_channel("/a", schema("A")), 1);
        assert_eq!(hub.add_channel("/scene", schema("S")), 2);
        hub
    }

    fn drain(p: &Peer) -> Vec<(u32, u64, Vec<u8>)> {
        std::iter::from_fn(|| p.next_frame())
            .map(|f| {
                p.sent();
                let sub = u32::from_le_bytes([f[1], f[2], f[3], f[4]]);
                let mut t = [0u8; 8];
                t.copy_from_slice(&f[5..MESSAGE_DATA_HEADER]);
                (
                    sub,
                    u64::from_le_bytes(t),
                    f[MESSAGE_DATA_HEADER..].to_vec(),
                )
            })
            .collect()
    }

    #[test]
    fn a_message_reaches_only_the_clients_subscribed_to_its_channel() {
        let hub = hub_with_channels(8);
        let (a, b) = (hub.join(), hub.join());
        assert_eq!(hub.subscribe(&a, &[(5, 1)]), Subscribed::default());
        hub.publish(1, 10, b"x");
        hub.publish(2, 11, b"y");
        assert_eq!(drain(&a), [(5, 10, b"x".to_vec())]);
        assert!(drain(&b).is_empty());
        hub.unsubscribe(&a, &[5]);
        hub.publish(1, 12, b"z");
        assert!(drain(&a).is_empty());
        assert_eq!(hub.missed(), 0);
    }

    #[test]
    fn a_late_subscriber_gets_the_one_off_message_kept() {
        let hub = hub_with_channels(8);
        hub.keep_one_off(2, 3, b"scene");
        let p = hub.join();
        hub.subscribe(&p, &[(0, 2)]);
        assert_eq!(drain(&p), [(0, 3, b"scene".to_vec())]);
    }

    #[test]
    fn unknown_channels_are_named_and_not_subscribed() {
        let hub = hub_with_channels(8);
        let p = hub.join();
        let s = hub.subscribe(&p, &[(0, 0), (1, 3), (2, 1)]);
        assert_eq!(s.unknown, [0, 3]);
        hub.publish(1, 1, b"x");
        assert_eq!(drain(&p).len(), 1);
    }

    #[test]
    fn a_stalled_client_misses_what_its_queue_refuses_and_what_it_left_unsent() {
        let hub = hub_with_channels(3);
        let (stalled, reading) = (hub.join(), hub.join());
        hub.subscribe(&stalled, &[(0, 1)]);
        hub.subscribe(&reading, &[(0, 1)]);
        for t in 0..10 {
            hub.publish(1, t, b"m");
            drain(&reading);
        }
        // Three queued, seven refused; the reading client missed nothing.
        assert_eq!(stalled.refused(), 7);
        assert_eq!(hub.missed(), 7);
        // One of the three goes out; the other two are lost when it leaves.
        assert!(stalled.next_frame().is_some());
        stalled.sent();
        hub.leave_all();
        assert_eq!(hub.missed(), 9);
        assert!(!hub.has_peers());
        // Leaving twice counts once.
        hub.leave(&stalled);
        assert_eq!(hub.missed(), 9);
    }

    #[test]
    fn a_frame_taken_but_not_sent_whole_counts_as_missed() {
        let hub = hub_with_channels(4);
        let p = hub.join();
        hub.subscribe(&p, &[(0, 1)]);
        hub.publish(1, 0, b"m");
        assert!(p.next_frame().is_some());
        hub.leave(&p);
        assert_eq!(hub.missed(), 1);
    }

    #[test]
    fn a_channel_opened_again_keeps_its_id() {
        let hub = hub_with_channels(1);
        assert_eq!(hub.add_channel("/a", schema("A")), 1);
        assert_eq!(hub.add_channel("/a", schema("A2")), 3);
        assert_eq!(hub.channels_after(0).len(), 3);
    }

    #[test]
    fn channels_added_later_are_listed_after_those_known() {
        let hub = hub_with_channels(1);
        assert_eq!(hub.channels_after(1).len(), 1);
        hub.add_channel("/c", schema("C"));
        let after: Vec<_> = hub.channels_after(2).into_iter().map(|c| c.topic).collect();
        assert_eq!(after, ["/c"]);
        assert!(hub.channels_after(9).is_empty());
    }
}
