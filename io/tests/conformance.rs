//! One conformance suite for every transport behind the io contract
//! (`io::transport`), generated once per backend: iceoryx2 shared memory,
//! and serial, SLCAN and SocketCAN (classic and FD) links through
//! `io::link_channel`, the path the host's board bridges carry every cycle
//! on. Each case runs both ways (states one way, wrenches back). What the
//! executive relies on:
//!
//! - a wait on a silent channel returns nothing at its deadline, not
//!   before and not much after;
//! - lockstep: a message sent is the next one received, whole;
//! - nothing is delivered twice, nothing older than what came before;
//! - two sends before a receive: the newest always arrives, and the older
//!   one arrives first or not at all, as the backend declares
//!   (`Delivery::Queue` or `Delivery::Newest`);
//! - errors carry a kind.
//!
//! SocketCAN needs `vcan0`. Without it the SocketCAN cases print SKIPPED
//! and pass; with `OCTOHIL_REQUIRE_VCAN=1` they fail instead, so a host
//! that has vcan0 proves them.

use std::time::{Duration, Instant};

use io::clock::after;
use io::ipc::{Channel, IpcNode, IpcReceiver, IpcSender};
use io::link::Precision;
use io::link_channel::LinkChannel;
use io::serial::End;
use io::spec::LinkSpec;
use io::transport::{Delivery, Receiver, Sender, TransportError as _};
use io::wire::{status, StateMessage, VehicleState, WrenchMessage};

fn state(k: u64) -> StateMessage {
    let x = k as f64;
    StateMessage {
        cycle: k,
        status: if k.is_multiple_of(2) {
            status::TRUTH
        } else {
            status::OK
        },
        allocations: 0,
        sent_ns: 1_000_000 + k,
        state: VehicleState {
            position_m: [x, -x / 3.0, 20.0 + x * 1e-9],
            attitude_wxyz: [0.5, 0.5, -0.5, 0.5],
            velocity_mps: [0.1, 1e-300, -0.0],
            angular_velocity_radps: [f64::MIN_POSITIVE, 2.0, -3.5],
        },
        ..StateMessage::default()
    }
}

fn wrench(k: u64) -> WrenchMessage {
    let x = k as f64;
    WrenchMessage {
        cycle: k,
        status: status::EXTENDED,
        state_received_ns: 5 + k,
        sent_ns: 9 + k,
        wrench: [x, 0.0, 12.57, -0.0, 1e-3, -x],
        unsaturated: [x * 2.0, 0.0, 12.57, 0.0, 1e-3, -x],
        surface: [0.25; 6],
        ..WrenchMessage::default()
    }
}

/// Silence: nothing, at the deadline.
fn silence<T, R: Receiver<T>>(name: &str, rx: &mut R) {
    let start = Instant::now();
    let got = rx
        .receive_until(after(Duration::from_millis(20)))
        .expect("no error on silence");
    let waited = start.elapsed();
    assert!(got.is_none(), "{name}: a message out of nowhere");
    assert!(
        waited >= Duration::from_millis(20),
        "{name}: woke early ({waited:?})"
    );
    assert!(
        waited < Duration::from_millis(500),
        "{name}: overslept ({waited:?})"
    );
}

/// Lockstep: each message is the next one received, whole, and only once.
fn lockstep<T, S, R>(name: &str, tx: &mut S, rx: &mut R, make: impl Fn(u64) -> T)
where
    T: PartialEq + std::fmt::Debug,
    S: Sender<T>,
    R: Receiver<T>,
{
    for k in 0..50 {
        tx.send(&make(k)).expect("send");
        let got = rx
            .receive_until(after(Duration::from_millis(500)))
            .expect("receive")
            .unwrap_or_else(|| panic!("{name}: message {k} never came"));
        assert_eq!(got, make(k), "{name}: message {k} changed on the way");
        assert_eq!(
            rx.try_receive().expect("try"),
            None,
            "{name}: {k} came twice"
        );
    }
}

/// Two sends before a receive: what the backend declares it does.
fn two_sends_then_receive<T, S, R>(name: &str, tx: &mut S, rx: &mut R, make: impl Fn(u64) -> T)
where
    T: PartialEq + std::fmt::Debug,
    S: Sender<T>,
    R: Receiver<T>,
{
    tx.send(&make(100)).expect("send");
    tx.send(&make(101)).expect("send");
    // Give the second time to land (a link's bytes are on their way).
    std::thread::sleep(Duration::from_millis(20));
    let mut got = Vec::new();
    while let Some(m) = rx
        .receive_until(after(Duration::from_millis(100)))
        .expect("receive")
    {
        got.push(m);
    }
    let expected = match rx.delivery() {
        Delivery::Queue => vec![make(100), make(101)],
        Delivery::Newest => vec![make(101)],
    };
    assert_eq!(got, expected, "{name}: declares {:?}", rx.delivery());
}

/// Every case for one backend, both ways. `$fixture` is an
/// `Option<fixture>` (`None`: the backend is not on this host); the four
/// idents name the fixture's state sender and receiver, and its wrench
/// sender and receiver.
macro_rules! conformance {
    ($backend:ident, $fixture:expr, $stx:ident, $srx:ident, $wtx:ident, $wrx:ident) => {
        mod $backend {
            use super::*;

            #[test]
            fn a_silent_channel_returns_nothing_at_its_deadline() {
                let Some(mut f) = $fixture else { return };
                silence::<StateMessage, _>(concat!(stringify!($backend), " state"), &mut f.$srx);
                silence::<WrenchMessage, _>(concat!(stringify!($backend), " wrench"), &mut f.$wrx);
            }

            #[test]
            fn in_lockstep_each_message_arrives_whole_and_once() {
                let Some(mut f) = $fixture else { return };
                lockstep(
                    concat!(stringify!($backend), " state"),
                    &mut f.$stx,
                    &mut f.$srx,
                    state,
                );
                lockstep(
                    concat!(stringify!($backend), " wrench"),
                    &mut f.$wtx,
                    &mut f.$wrx,
                    wrench,
                );
            }

            #[test]
            fn two_sends_before_a_receive_deliver_as_the_backend_declares() {
                let Some(mut f) = $fixture else { return };
                two_sends_then_receive(
                    concat!(stringify!($backend), " state"),
                    &mut f.$stx,
                    &mut f.$srx,
                    state,
                );
                two_sends_then_receive(
                    concat!(stringify!($backend), " wrench"),
                    &mut f.$wtx,
                    &mut f.$wrx,
                    wrench,
                );
            }
        }
    };
}

/// The iceoryx2 channels of one test, in a namespace of their own.
struct Shm {
    state_tx: IpcSender<StateMessage>,
    state_rx: IpcReceiver<StateMessage>,
    wrench_tx: IpcSender<WrenchMessage>,
    wrench_rx: IpcReceiver<WrenchMessage>,
    _channels: [Channel; 2],
    _node: IpcNode,
}

fn shm() -> Option<Shm> {
    use std::sync::atomic::{AtomicU32, Ordering};
    static N: AtomicU32 = AtomicU32::new(0);
    let run = format!(
        "conformance-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    );
    let node = IpcNode::new(&run, "test").expect("node");
    let channels = [
        node.create_channel::<StateMessage>("state")
            .expect("channel"),
        node.create_channel::<WrenchMessage>("wrench")
            .expect("channel"),
    ];
    Some(Shm {
        state_tx: node.sender("state").expect("sender"),
        state_rx: node.receiver("state").expect("receiver"),
        wrench_tx: node.sender("wrench").expect("sender"),
        wrench_rx: node.receiver("wrench").expect("receiver"),
        _channels: channels,
        _node: node,
    })
}

/// The host's and the board's end of one link: states host to board,
/// wrenches back, as a controller board's run has them.
struct Link {
    host: LinkChannel,
    board: LinkChannel,
}

fn channel(link: Box<dyn io::serial::MessageLink>) -> LinkChannel {
    LinkChannel::new(link, Precision::F64, Duration::from_millis(100))
}

/// Host and board ends of `scheme` over a new pty.
fn pty_pair(scheme: &str) -> Option<Link> {
    let board_spec: LinkSpec = format!("{scheme}:pty").parse().expect("spec");
    let board = board_spec.open(End::Board).expect("pty");
    let host_spec: LinkSpec = format!("{scheme}:{}", board.path()).parse().expect("spec");
    let host = host_spec.open(End::Host).expect("open the pty");
    Some(Link {
        host: channel(host),
        board: channel(board),
    })
}

/// Both ends on vcan0; without it, SKIPPED, or a failure when
/// `OCTOHIL_REQUIRE_VCAN=1`.
fn vcan_pair(fd: bool) -> Option<Link> {
    let spec = LinkSpec::Can {
        iface: "vcan0".to_string(),
        fd,
    };
    let host = match spec.open(End::Host) {
        Ok(l) => l,
        Err(e) => {
            assert!(
                std::env::var("OCTOHIL_REQUIRE_VCAN").as_deref() != Ok("1"),
                "OCTOHIL_REQUIRE_VCAN=1 and no vcan0: {e}"
            );
            eprintln!("SKIPPED: SocketCAN conformance needs vcan0: {e}");
            return None;
        }
    };
    let board = spec.open(End::Board).expect("a second socket on vcan0");
    Some(Link {
        host: channel(host),
        board: channel(board),
    })
}

conformance!(iceoryx2, shm(), state_tx, state_rx, wrench_tx, wrench_rx);
conformance!(serial, pty_pair("serial"), host, board, board, host);
conformance!(slcan, pty_pair("slcan"), host, board, board, host);
conformance!(
    socketcan_classic,
    vcan_pair(false),
    host,
    board,
    board,
    host
);
conformance!(socketcan_fd, vcan_pair(true), host, board, board, host);

#[test]
fn a_vanished_peer_is_an_error_of_kind_disconnected() {
    let Link { mut host, board } = pty_pair("serial").expect("pty");
    drop(board);
    let start = Instant::now();
    let r: Result<Option<StateMessage>, _> = host.receive_until(after(Duration::from_millis(200)));
    let sent = Sender::<StateMessage>::send(&mut host, &state(1));
    let kinds: Vec<_> = [r.err(), sent.err()]
        .into_iter()
        .flatten()
        .map(|e| e.kind())
        .collect();
    assert!(
        kinds.contains(&io::transport::ErrorKind::Disconnected),
        "the loss is reported as Disconnected: {kinds:?}"
    );
    assert!(start.elapsed() < Duration::from_secs(1));
}

#[test]
fn a_link_keeps_the_peers_time_block_of_the_last_message() {
    let Link {
        mut host,
        mut board,
    } = pty_pair("serial").expect("pty");
    board.send(&wrench(3)).expect("send");
    let got: Option<WrenchMessage> = host
        .receive_until(after(Duration::from_millis(500)))
        .expect("receive");
    assert_eq!(got, Some(wrench(3)));
    let t = host.last_time().expect("a time block");
    assert_eq!((t.rx_ns, t.tx_ns), (5 + 3, 9 + 3));
}

#[test]
fn a_wrench_in_the_other_precision_is_refused_counted_and_never_delivered() {
    use io::over_link::OverLink as _;
    // io/PROTOCOL.md: the F32 flag of every STATE and WRENCH must agree
    // with the session's precision; one that disagrees is counted as
    // malformed and never read in the other precision.
    for scheme in ["serial", "slcan"] {
        let Link {
            mut host,
            mut board,
        } = pty_pair(scheme).expect("pty");
        let send = |board: &mut LinkChannel, k, precision| {
            let m = wrench(k).to_message(precision);
            board
                .link()
                .send(&m, after(Duration::from_millis(100)))
                .expect("send");
        };
        // The board speaks f32 in an f64 session.
        send(&mut board, 4, Precision::F32);
        let got: Option<WrenchMessage> = host
            .receive_until(after(Duration::from_millis(300)))
            .expect("no error");
        assert_eq!(got, None, "{scheme}: an f32 wrench in an f64 session");
        assert_eq!(host.wrong_precision(), 1, "{scheme}");
        assert_eq!(host.heard(), 1, "{scheme}: still a sign of life");
        // The session's own precision still goes through.
        send(&mut board, 5, Precision::F64);
        let got: Option<WrenchMessage> = host
            .receive_until(after(Duration::from_millis(500)))
            .expect("no error");
        assert_eq!(got, Some(wrench(5)), "{scheme}");
    }
}
