//! A minimal controller board, the shape of a firmware's main loop: the
//! `no_std` octolink session (`io::link::board::SerialBoard`) over a serial
//! port, answering each state with a constant hover thrust. The board
//! implements only what its role needs (`Board::start` and
//! `ControllerBoard::control`), and a write the port refuses comes back
//! from the session as an error of the port's own type. On a
//! microcontroller, `Port` becomes the UART driver and `monotonic_ns` a
//! hardware timer; nothing else here uses `std`.
//!
//! ```sh
//! cargo run -p io --example minimal_board -- pty        # prints /dev/pts/N
//! octohil run --controller-link serial:/dev/pts/N --duration 1
//! ```
//!
//! (Hovering with a fixed thrust does not track the paper's target, so the
//! run's metrics are poor; the point is the protocol.)

use io::clock::monotonic_ns;
use io::link::board::{Board, BoardSide, ControllerBoard, SerialBoard, WrenchAnswer};
use io::link::message::{Hello, HelloStatus};
use io::link::StateBody;
use io::serial::Port;

/// The firmware's own part: here, a constant thrust along body z.
struct Hover {
    thrust_n: f64,
}

impl Board for Hover {
    fn start(&mut self, hello: &Hello) -> Result<(), HelloStatus> {
        // This board runs at 1 kHz only.
        if hello.rate_mhz == 1_000_000 {
            Ok(())
        } else {
            Err(HelloStatus::Rate)
        }
    }
}

impl ControllerBoard for Hover {
    fn control(&mut self, _cycle: u32, _state: &StateBody, _fallback: bool) -> WrenchAnswer {
        WrenchAnswer {
            wrench: [0.0, 0.0, self.thrust_n, 0.0, 0.0, 0.0],
            extended: None,
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| "pty".to_string());
    let mut port = if path == "pty" {
        Port::open_pty()?
    } else {
        Port::open(&path, 921_600)?
    };
    println!("{}", port.path());
    let mut board = SerialBoard::new();
    let mut hover = Hover { thrust_n: 12.58 };
    let clock = monotonic_ns;
    // The firmware's main loop: a byte in (or a timeout), answers out, no
    // allocation. A write the port refuses comes back from the session;
    // this board stops on it (a firmware might count it and serve on, as
    // the session stands as after a frame lost on the wire).
    loop {
        let byte = port.next_byte(monotonic_ns() + 100_000_000)?;
        let mut write = |frame: &[u8]| port.write_all(frame, monotonic_ns() + 100_000_000);
        let step = match byte {
            Some(b) => {
                let side = BoardSide::Controller(&mut hover);
                board.feed(b, monotonic_ns(), side, &clock, &mut write)
            }
            None => board.idle(monotonic_ns(), &clock, &mut write),
        };
        step.map_err(|failed| failed.error)?;
    }
}
