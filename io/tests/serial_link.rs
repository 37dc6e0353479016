//! octolink over a real pseudo-terminal: messages both ways, bounded waits
//! on a silent peer, garbage counted and skipped, a vanished peer reported.

use std::io::Write as _;
use std::time::{Duration, Instant};

use io::link::{Body, Message, Precision, TimeBlock, WrenchBody};
use io::serial::{LinkError, MessageLink as _, SerialLink};

fn wrench(cycle: u32) -> Message {
    Message {
        cycle,
        precision: Precision::F64,
        fallback: false,
        body: Body::Wrench(WrenchBody {
            time: TimeBlock { rx_ns: 1, tx_ns: 2 },
            wrench: [0.5, -0.25, 12.5, 0.0, 0.001, -0.002],
            extended: None,
        }),
    }
}

fn soon(ms: u64) -> u64 {
    io::clock::after(Duration::from_millis(ms))
}

#[test]
fn messages_cross_a_pty_both_ways_in_order() {
    let mut board = SerialLink::open_pty().expect("pty");
    let mut host = SerialLink::open(board.path(), 921_600).expect("open the pty's path");
    for k in 0..50 {
        host.send(&wrench(k), soon(100)).expect("send");
    }
    for k in 0..50 {
        let m = board
            .receive_until(soon(500))
            .expect("receive")
            .expect("a message");
        assert_eq!(m, wrench(k));
        board.send(&wrench(1000 + k), soon(100)).expect("answer");
    }
    for k in 0..50 {
        let m = host
            .receive_until(soon(500))
            .expect("receive")
            .expect("an answer");
        assert_eq!(m.cycle, 1000 + k);
    }
    assert_eq!(host.counts().rejected(), 0);
}

#[test]
fn a_silent_peer_costs_exactly_the_deadline() {
    let board = SerialLink::open_pty().expect("pty");
    let mut host = SerialLink::open(board.path(), 921_600).expect("open");
    let start = Instant::now();
    let got = host
        .receive_until(io::clock::after(Duration::from_millis(30)))
        .expect("no error");
    let waited = start.elapsed();
    assert!(got.is_none());
    assert!(waited >= Duration::from_millis(30), "{waited:?}");
    assert!(
        waited < Duration::from_millis(500),
        "{waited:?}: the wait is bounded"
    );
}

#[test]
fn garbage_on_the_line_is_counted_and_the_next_frame_reads() {
    let mut board = SerialLink::open_pty().expect("pty");
    let path = board.path().to_string();
    let mut host = SerialLink::open(&path, 921_600).expect("open");
    // Raw garbage written straight to the device, then a good frame.
    let mut raw = std::fs::OpenOptions::new()
        .write(true)
        .open(&path)
        .expect("raw");
    raw.write_all(&[0x42, 0x13, 0x00, 0xFF, 0xFE, 0x00])
        .expect("garbage");
    host.send(&wrench(7), soon(100)).expect("send");
    let m = board
        .receive_until(soon(500))
        .expect("receive")
        .expect("the good frame");
    assert_eq!(m.cycle, 7);
    assert_eq!(board.counts().rejected(), 2, "{:?}", board.counts());
}

#[test]
fn a_vanished_board_is_reported_not_waited_for() {
    let board = SerialLink::open_pty().expect("pty");
    let mut host = SerialLink::open(board.path(), 921_600).expect("open");
    drop(board);
    let start = Instant::now();
    let r = host.receive_until(io::clock::after(Duration::from_millis(200)));
    assert!(
        matches!(r, Err(LinkError::Disconnected { .. }) | Ok(None)),
        "{r:?}"
    );
    assert!(start.elapsed() < Duration::from_secs(1));
    let w = host.send(&wrench(1), soon(50));
    assert!(
        w.is_err() || r.is_err(),
        "the loss shows up on one side: {w:?} / {r:?}"
    );
}

#[test]
fn slcan_lines_carry_messages_and_garbage_lines_are_counted() {
    use io::serial::{End, Port, SlcanLink};
    let mut board =
        SlcanLink::on(Port::open_pty().expect("pty"), End::Board, 1_000_000).expect("board");
    let path = board.path().to_string();
    let mut host = SlcanLink::on(
        Port::open(&path, 921_600).expect("open"),
        End::Host,
        1_000_000,
    )
    .expect("host");
    // The host opened the adapter's channel: C, S8, O (answered by nobody
    // here, which an adapter would do; no refusal, so no error).
    let mut raw = std::fs::OpenOptions::new()
        .write(true)
        .open(&path)
        .expect("raw");
    raw.write_all(b"T1234\rT0000000ZZ\rhello\r")
        .expect("garbage lines");
    let m = wrench(12);
    let bytes = host.send(&m, soon(100)).expect("send");
    assert_eq!(
        bytes, 287,
        "an f64 WRENCH is 11 CAN frames, 287 bytes of SLCAN text"
    );
    let got = board
        .receive_until(soon(500))
        .expect("receive")
        .expect("a message");
    assert_eq!(got, m);
    assert_eq!(board.counts().framing, 2, "{:?}", board.counts());
    // And back the other way.
    board.send(&wrench(13), soon(100)).expect("answer");
    assert_eq!(
        host.receive_until(soon(500))
            .expect("receive")
            .map(|m| m.cycle),
        Some(13)
    );
}

#[test]
fn a_damaged_message_is_refused_and_the_next_one_reads() {
    for scheme in ["serial", "slcan"] {
        let board_spec: io::spec::LinkSpec = format!("{scheme}:pty").parse().expect("spec");
        let mut board = board_spec.open(io::serial::End::Board).expect("pty");
        let host_spec: io::spec::LinkSpec =
            format!("{scheme}:{}", board.path()).parse().expect("spec");
        let mut host = host_spec.open(io::serial::End::Host).expect("open");
        host.damage_next();
        host.send(&wrench(1), soon(100)).expect("send");
        host.send(&wrench(2), soon(100)).expect("send");
        let got = board.receive_until(soon(500)).expect("receive");
        assert_eq!(
            got.map(|m| m.cycle),
            Some(2),
            "{scheme}: the damaged one is dropped"
        );
        // Counted: one frame on serial; on SLCAN the first frame and the
        // rest of its transfer, which then continue nothing.
        let c = board.counts();
        assert!(c.rejected() >= 1, "{scheme}: and counted: {c:?}");
    }
}

#[test]
fn a_board_answers_adapter_commands_even_when_its_read_deadline_has_passed() {
    use io::serial::{End, Port, SlcanLink};
    let mut board =
        SlcanLink::on(Port::open_pty().expect("pty"), End::Board, 1_000_000).expect("board");
    let path = board.path().to_string();
    let mut host = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(&path)
        .expect("the host's end");
    host.write_all(b"C\rS8\rO\r").expect("adapter commands");
    std::thread::sleep(Duration::from_millis(20));
    // A loaded host: the read gets to the commands only after its deadline.
    // Reading them must not fail over the answers' writes.
    let mut deadline = io::clock::monotonic_ns();
    for _ in 0..3 {
        match board.receive_until(deadline) {
            Ok(None) => {}
            other => panic!("{other:?}"),
        }
        deadline = soon(20);
    }
    let mut answers = [0u8; 3];
    use std::io::Read as _;
    host.read_exact(&mut answers).expect("three answers");
    assert_eq!(&answers, b"\r\r\r");
}
