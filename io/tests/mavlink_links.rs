//! The MAVLink link over the real transports: a pseudo-terminal, TCP on
//! loopback and UDP both ways. Each test sends a sensor message one way and
//! an actuator message back, with noise and a damaged frame in between that
//! must be counted and never delivered.

use io::clock::{after, monotonic_ns};
use io::mavlink::common::{HIL_ACTUATOR_CONTROLS_DATA, HIL_SENSOR_DATA};
use io::mavlink::frame::{write_v2, MAX_FRAME};
use io::mavlink::{MavHeader, MavLink, MavMessage, MavlinkSpec};
use io::serial::End;
use std::time::Duration;

fn sensor(t: u64) -> MavMessage {
    MavMessage::HIL_SENSOR(HIL_SENSOR_DATA {
        time_usec: t,
        zacc: -9.81,
        ..Default::default()
    })
}

fn controls(t: u64) -> MavMessage {
    let mut c = HIL_ACTUATOR_CONTROLS_DATA {
        time_usec: t,
        ..Default::default()
    };
    c.controls[..8].fill(0.42);
    MavMessage::HIL_ACTUATOR_CONTROLS(c)
}

fn receive(link: &mut MavLink) -> MavMessage {
    let deadline = after(Duration::from_secs(2));
    loop {
        let r = link
            .receive_until(deadline)
            .expect("the link stays up")
            .expect("a frame arrives in time");
        if let Some(m) = r.message {
            return m;
        }
    }
}

/// Junk, a frame with a flipped payload bit, then the real message.
fn send_through_noise(link: &mut MavLink, m: &MavMessage) {
    let mut damaged = [0; MAX_FRAME];
    let header = MavHeader {
        system_id: 9,
        component_id: 9,
        sequence: 0,
    };
    let n = write_v2(&mut damaged, header, m);
    damaged[11] ^= 0x01;
    let deadline = after(Duration::from_secs(1));
    link.send_frame(&[0x00, 0x42, 0x17], deadline)
        .expect("junk is written");
    link.send_frame(&damaged[..n], deadline)
        .expect("the damaged frame is written");
    link.send(m, deadline).expect("the message is written");
}

fn exchange(host: &mut MavLink, board: &mut MavLink, stream: bool) {
    send_through_noise(host, &sensor(4000));
    assert_eq!(receive(board), sensor(4000));
    board
        .send(&controls(4000), after(Duration::from_secs(1)))
        .expect("sent");
    assert_eq!(receive(host), controls(4000));
    let c = board.counts();
    assert_eq!(c.crc, 1, "{c:?}");
    if stream {
        // The junk, and the damaged frame past its start byte.
        assert!(c.skipped_bytes > 3, "{c:?}");
    }
}

/// `spec` opened as `end`, within a second.
fn opened(spec: &str, end: End) -> MavLink {
    let parsed: MavlinkSpec = spec.parse().expect("valid");
    parsed
        .open(end, after(Duration::from_secs(1)))
        .unwrap_or_else(|e| panic!("{spec} opens: {e}"))
}

#[test]
fn over_a_pseudo_terminal() {
    let mut board = opened("mavlink+serial:pty", End::Board);
    let path = board.describe().to_string();
    let mut host = opened(&format!("mavlink+serial:{path}"), End::Host);
    exchange(&mut host, &mut board, true);
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

/// The host listening on a free port and the board connected to it, as PX4
/// SITL connects to its simulator.
fn tcp_pair() -> (MavLink, MavLink) {
    let spec: MavlinkSpec = format!("mavlink+tcp:127.0.0.1:{}", free_port())
        .parse()
        .expect("valid");
    let board_spec = spec.clone();
    let board =
        std::thread::spawn(move || board_spec.open(End::Board, after(Duration::from_secs(5))));
    let host = spec
        .open(End::Host, after(Duration::from_secs(5)))
        .expect("accepts");
    (host, board.join().expect("no panic").expect("connects"))
}

#[test]
fn over_tcp_the_board_connects_as_px4_does() {
    let (mut host, mut board) = tcp_pair();
    exchange(&mut host, &mut board, true);
}

#[test]
fn a_tcp_host_without_a_board_says_so_by_its_deadline() {
    let spec: MavlinkSpec = format!("mavlink+tcp:127.0.0.1:{}", free_port())
        .parse()
        .expect("valid");
    let start = monotonic_ns();
    let Err(e) = spec.open(End::Host, after(Duration::from_millis(300))) else {
        panic!("nobody connected");
    };
    assert!(e.to_string().contains("no peer connected"), "{e}");
    assert!(monotonic_ns() - start < 2_000_000_000);
}

#[test]
fn over_udp_either_end_may_send_first() {
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .map(|a| a.port())
        .expect("a free port");
    // The board binds and answers; octohil sends first.
    let mut board = opened(&format!("mavlink+udp:0.0.0.0:{port}"), End::Board);
    let mut host = opened(&format!("mavlink+udp:127.0.0.1:{port}"), End::Host);
    exchange(&mut host, &mut board, false);
}

#[test]
fn a_dead_peer_is_an_error_not_a_hang() {
    let (mut host, board) = tcp_pair();
    drop(board);
    let e = host.receive_until(after(Duration::from_secs(2)));
    assert!(e.is_err(), "a closed connection is reported");
}
