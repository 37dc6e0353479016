//! The polled hop over real iceoryx2 channels: a receiver that polls only
//! inside its window, then blocks, and a sender that skips the wake-up only
//! while that window is open. What is held here is behaviour, not speed:
//!
//! - a poll never outlasts its window: with nothing sent, the receiver's
//!   thread spends about the window on the CPU and sleeps the rest of its
//!   wait (a dead or hung sender costs the window, no more);
//! - a message sent inside the window, without a wake-up, is received;
//! - a message sent after the window closed wakes the blocked receiver
//!   (it is not left to its deadline).

use std::time::{Duration, Instant};

use io::clock::{after, monotonic_ns};
use io::ipc::{Channel, IpcNode, IpcReceiver, IpcSender, POLL_MARGIN_NS};
use io::transport::Receiver as _;
use io::wire::StateMessage;

struct Hop {
    run: String,
    rx: IpcReceiver<StateMessage>,
    _channel: Channel,
    node: IpcNode,
}

fn hop(name: &str) -> Hop {
    let run = format!("polled-{name}-{}", std::process::id());
    let node = IpcNode::new(&run, "test").expect("node");
    let channel = node
        .create_channel::<StateMessage>("state")
        .expect("channel");
    Hop {
        rx: node.receiver("state").expect("receiver"),
        run,
        _channel: channel,
        node,
    }
}

/// Sends cycle `cycle` from another thread (and node) after `delay`, to a
/// receiver that polls until `until`; joins to whether it woke it.
fn send_later(run: &str, cycle: u64, delay: Duration, until: u64) -> std::thread::JoinHandle<bool> {
    let run = run.to_string();
    std::thread::spawn(move || {
        // iceoryx2's ports stay on the thread that made them.
        let node = IpcNode::new(&run, "sender").expect("node");
        let mut tx: IpcSender<StateMessage> = node.sender("state").expect("sender");
        std::thread::sleep(delay);
        let m = StateMessage {
            cycle,
            ..StateMessage::default()
        };
        tx.send_to_poller(&m, until).expect("send")
    })
}

/// CPU time of the calling thread [s].
fn thread_cpu_s() -> f64 {
    let t = nix::time::clock_gettime(nix::time::ClockId::CLOCK_THREAD_CPUTIME_ID)
        .expect("thread CPU clock");
    t.tv_sec() as f64 + t.tv_nsec() as f64 * 1e-9
}

#[test]
fn a_silent_sender_costs_the_window_and_no_more() {
    let mut h = hop("silent");
    let window = Duration::from_millis(30);
    let wait = Duration::from_millis(400);
    let (cpu0, wall0) = (thread_cpu_s(), Instant::now());
    let got =
        h.rx.receive_polling(after(window), after(wait))
            .expect("receive");
    let (cpu, wall) = (thread_cpu_s() - cpu0, wall0.elapsed());
    assert!(got.is_none());
    assert!(wall >= wait, "returned after {wall:?}, before its deadline");
    // Polling the whole wait would be ~0.4 s of CPU; the window is 0.03 s.
    assert!(
        cpu < 0.15,
        "{cpu:.3} s of CPU over a {wall:?} wait with a 30 ms window: the poll outlasted its window"
    );
}

#[test]
fn a_message_sent_inside_the_window_needs_no_wake_up() {
    let mut h = hop("inside");
    let until = after(Duration::from_millis(300));
    let sender = send_later(&h.run, 7, Duration::from_millis(50), until);
    let got =
        h.rx.receive_polling(until, after(Duration::from_secs(5)))
            .expect("receive");
    assert_eq!(got.map(|m| m.cycle), Some(7));
    let woke = sender.join().expect("sender thread");
    assert!(!woke, "the sender woke a receiver that was polling");
}

#[test]
fn a_message_sent_after_the_window_wakes_the_blocked_receiver() {
    let mut h = hop("after");
    // The window closes at once; the receiver then blocks for up to 5 s.
    let until = monotonic_ns() + POLL_MARGIN_NS / 2;
    let deadline = after(Duration::from_secs(5));
    let start = Instant::now();
    let sender = send_later(&h.run, 9, Duration::from_millis(100), until);
    let got = h.rx.receive_polling(until, deadline).expect("receive");
    assert_eq!(got.map(|m| m.cycle), Some(9));
    let woke = sender.join().expect("sender thread");
    assert!(
        woke,
        "the sender skipped the wake-up after the window closed"
    );
    let waited = start.elapsed();
    assert!(
        waited < Duration::from_secs(2),
        "woken after {waited:?}: the receiver sat out its deadline"
    );
}

#[test]
fn a_receiver_past_its_window_still_takes_what_was_already_sent() {
    let mut h = hop("already");
    let m = StateMessage {
        cycle: 3,
        ..StateMessage::default()
    };
    let mut tx: IpcSender<StateMessage> = h.node.sender("state").expect("sender");
    tx.send_to_poller(&m, after(Duration::from_secs(1)))
        .expect("send");
    // A window already over: the last look before blocking finds it.
    let got =
        h.rx.receive_polling(monotonic_ns(), after(Duration::from_secs(5)))
            .expect("receive");
    assert_eq!(got.map(|m| m.cycle), Some(3));
    assert!(h.rx.try_receive().expect("receive").is_none());
}
