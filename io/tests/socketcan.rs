//! octolink over SocketCAN, on `vcan0` where the kernel has it. This
//! project's development VM has no CAN in its kernel: there the tests say so
//! and pass without checking anything, which is why they print it; with
//! `OCTOHIL_REQUIRE_VCAN=1` they fail instead.

use std::time::{Duration, Instant};

use io::can_link::CanLink;
use io::link::{Body, Message, Precision, StateBody, TimeBlock};
use io::serial::End;
use io::serial::MessageLink as _;

fn state(cycle: u32, precision: Precision) -> Message {
    Message {
        cycle,
        precision,
        fallback: false,
        body: Body::State(StateBody {
            time: TimeBlock {
                rx_ns: 0,
                tx_ns: 42,
            },
            position: [1.0, -2.0, 3.0],
            attitude: [1.0, 0.0, 0.0, 0.0],
            velocity: [0.1; 3],
            angular_velocity: [0.0; 3],
            true_state: false,
        }),
    }
}

/// Both ends on vcan0, or why not.
fn pair(fd: bool) -> Option<(CanLink, CanLink)> {
    let host = match CanLink::open("vcan0", fd, End::Host) {
        Ok(l) => l,
        Err(e) => {
            assert!(
                std::env::var("OCTOHIL_REQUIRE_VCAN").as_deref() != Ok("1"),
                "OCTOHIL_REQUIRE_VCAN=1 and no vcan0: {e}"
            );
            eprintln!(
                "SKIPPED: SocketCAN test needs a vcan0 interface (modprobe vcan; ip link add vcan0 type vcan; ip link set up vcan0): {e}"
            );
            return None;
        }
    };
    let board = CanLink::open("vcan0", fd, End::Board).expect("a second socket on vcan0");
    Some((host, board))
}

#[test]
fn messages_cross_vcan_in_classic_and_fd_frames() {
    for fd in [false, true] {
        let Some((mut host, mut board)) = pair(fd) else {
            return;
        };
        for (k, p) in [(1, Precision::F64), (2, Precision::F32)] {
            let m = state(k, p);
            host.send(&m, io::clock::after(Duration::from_millis(100)))
                .expect("send");
            let got = board
                .receive_until(io::clock::after(Duration::from_millis(500)))
                .expect("receive")
                .expect("a message");
            assert_eq!(got.cycle, k);
        }
        assert_eq!(board.counts().rejected(), 0);
    }
}

#[test]
fn a_silent_bus_costs_the_deadline_and_no_more() {
    let Some((mut host, _board)) = pair(false) else {
        return;
    };
    let start = Instant::now();
    let got = host
        .receive_until(io::clock::after(Duration::from_millis(30)))
        .expect("no error");
    assert!(got.is_none());
    assert!(start.elapsed() < Duration::from_millis(500));
}
