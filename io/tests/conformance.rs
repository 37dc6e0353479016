//! One conformance suite for every transport behind the io contract
//! (`io::transport`): iceoryx2 shared memory, and serial, SLCAN and
//! SocketCAN links (`io::link_channel`). What the executive relies on:
//!
//! - a wait on a silent channel returns nothing at its deadline, not
//!   before and not much after;
//! - lockstep: a message sent is the next one received, whole, in order;
//! - nothing is delivered twice;
//! - errors carry a kind.

use std::time::{Duration, Instant};

use io::ipc::IpcNode;
use io::link::Precision;
use io::link_channel::LinkChannel;
use io::serial::End;
use io::spec::LinkSpec;
use io::transport::{Receiver, Sender, TransportError as _};
use io::wire::{status, StateMessage, VehicleState, WrenchMessage};

fn state(k: u64) -> StateMessage {
    let x = k as f64;
    StateMessage {
        cycle: k,
        status: if k % 2 == 0 {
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
        status: status::OK,
        state_received_ns: 5 + k,
        sent_ns: 9 + k,
        wrench: [x, 0.0, 12.57, -0.0, 1e-3, -x],
        unsaturated: [x * 2.0, 0.0, 12.57, 0.0, 1e-3, -x],
        surface: [0.25; 6],
        ..WrenchMessage::default()
    }
}

/// The suite, for one direction of `T`.
fn conforms<T, S, R>(name: &str, tx: &mut S, rx: &mut R, make: impl Fn(u64) -> T)
where
    T: PartialEq + std::fmt::Debug,
    S: Sender<T>,
    R: Receiver<T>,
{
    // Silence: nothing, at the deadline.
    let start = Instant::now();
    let got = rx
        .receive_until(io::clock::after(Duration::from_millis(20)))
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
    // Lockstep: each message is the next one received, whole.
    for k in 0..50 {
        tx.send(&make(k)).expect("send");
        let got = rx
            .receive_until(io::clock::after(Duration::from_millis(500)))
            .expect("receive")
            .unwrap_or_else(|| panic!("{name}: message {k} never came"));
        assert_eq!(got, make(k), "{name}: message {k} changed on the way");
        // Nothing twice.
        assert_eq!(
            rx.try_receive().expect("try"),
            None,
            "{name}: {k} came twice"
        );
    }
}

#[test]
fn iceoryx2_shared_memory_conforms() {
    let run = format!("conformance-{}", std::process::id());
    let node = IpcNode::new(&run, "test").expect("node");
    let _states = node
        .create_channel::<StateMessage>("state")
        .expect("channel");
    let _wrenches = node
        .create_channel::<WrenchMessage>("wrench")
        .expect("channel");
    let mut tx = node.sender::<StateMessage>("state").expect("sender");
    let mut rx = node.receiver::<StateMessage>("state").expect("receiver");
    conforms("iceoryx2 state", &mut tx, &mut rx, state);
    let mut tx = node.sender::<WrenchMessage>("wrench").expect("sender");
    let mut rx = node.receiver::<WrenchMessage>("wrench").expect("receiver");
    conforms("iceoryx2 wrench", &mut tx, &mut rx, wrench);
}

/// Host and board ends of `scheme` over a new pty.
fn pty_pair(scheme: &str) -> (LinkChannel, LinkChannel) {
    let board_spec: LinkSpec = format!("{scheme}:pty").parse().expect("spec");
    let board = board_spec.open(End::Board).expect("pty");
    let host_spec: LinkSpec = format!("{scheme}:{}", board.path()).parse().expect("spec");
    let host = host_spec.open(End::Host).expect("open the pty");
    let within = Duration::from_millis(100);
    (
        LinkChannel::new(host, Precision::F64, within),
        LinkChannel::new(board, Precision::F64, within),
    )
}

fn link_conforms(name: &str, mut host: LinkChannel, mut board: LinkChannel) {
    conforms(&format!("{name} state"), &mut host, &mut board, state);
    conforms(&format!("{name} wrench"), &mut board, &mut host, wrench);
}

#[test]
fn serial_over_a_pty_conforms() {
    let (host, board) = pty_pair("serial");
    link_conforms("serial", host, board);
}

#[test]
fn slcan_over_a_pty_conforms() {
    let (host, board) = pty_pair("slcan");
    link_conforms("slcan", host, board);
}

#[test]
fn socketcan_conforms_where_the_kernel_has_vcan() {
    for fd in [false, true] {
        let spec = LinkSpec::Can {
            iface: "vcan0".to_string(),
            fd,
        };
        let host = match spec.open(End::Host) {
            Ok(l) => l,
            Err(e) => {
                eprintln!("SKIPPED: SocketCAN conformance needs vcan0: {e}");
                return;
            }
        };
        let board = spec.open(End::Board).expect("a second socket on vcan0");
        let within = Duration::from_millis(100);
        link_conforms(
            if fd { "can fd" } else { "can" },
            LinkChannel::new(host, Precision::F64, within),
            LinkChannel::new(board, Precision::F64, within),
        );
    }
}

#[test]
fn a_vanished_peer_is_an_error_of_kind_disconnected() {
    let (mut host, board) = pty_pair("serial");
    drop(board);
    let start = Instant::now();
    let r: Result<Option<StateMessage>, _> =
        host.receive_until(io::clock::after(Duration::from_millis(200)));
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
