//! What a PX4 board's MAVLink costs on a UART per cycle, and the highest
//! loop rate the line carries: every frame at its full MAVLink 2 length
//! (12 bytes of header and checksum around the untrimmed payload, so the
//! figures are upper bounds), at 10 bits a byte.
//!
//! - to the board: `HIL_SENSOR` every cycle, plus the `HIL_GPS` and
//!   `HIL_STATE_QUATERNION` shares at their rates and a `HEARTBEAT` a
//!   second, averaged over the cycles (the UART's buffer absorbs the cycle
//!   that carries a GPS fix);
//! - back: one `HIL_ACTUATOR_CONTROLS` a cycle.

use io::mavlink::common::{
    HEARTBEAT_DATA, HIL_ACTUATOR_CONTROLS_DATA, HIL_GPS_DATA, HIL_SENSOR_DATA,
    HIL_STATE_QUATERNION_DATA,
};
use io::mavlink::MessageData;
use io::spec::Budget;

/// Header, start byte and checksum of an unsigned MAVLink 2 frame.
const FRAMING: usize = 12;

/// The longest frame of message `M`.
fn frame<M: MessageData>() -> usize {
    FRAMING + M::ENCODED_LEN
}

/// Bytes a cycle each way, and the line's figures, for `baud` at
/// `rate_hz` with GPS at `gps_hz` and ground truth at `state_quaternion_hz`.
#[must_use]
pub fn budget(baud: u32, rate_hz: f64, gps_hz: f64, state_quaternion_hz: f64) -> Budget {
    let share = |hz: f64| (hz / rate_hz).clamp(0.0, 1.0);
    let to = frame::<HIL_SENSOR_DATA>() as f64
        + share(gps_hz) * frame::<HIL_GPS_DATA>() as f64
        + share(state_quaternion_hz) * frame::<HIL_STATE_QUATERNION_DATA>() as f64
        + share(1.0) * frame::<HEARTBEAT_DATA>() as f64;
    let to_board = to.ceil() as usize;
    let from_board = frame::<HIL_ACTUATOR_CONTROLS_DATA>();
    let line = f64::from(baud) / 10.0;
    Budget {
        to_board,
        from_board,
        line_bytes_per_s: line,
        max_rate_hz: line / to_board.max(from_board) as f64,
        exchange_s: (to_board + from_board) as f64 / line,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jmavsims_hitl_rate_fits_a_921600_uart() {
        // HIL_SENSOR 65 + 12, HIL_ACTUATOR_CONTROLS 81 + 12.
        let b = budget(921_600, 250.0, 10.0, 0.0);
        assert_eq!(b.from_board, 93);
        // 77 + 0.04 * 51 (GPS) + 21 / 250 (heartbeat), rounded up.
        assert_eq!(b.to_board, 80);
        assert!((b.max_rate_hz - 92_160.0 / 93.0).abs() < 1e-9);
        assert!(b.lockstep_max_hz(0.75) > 250.0);
        // Ground truth every cycle costs a frame of 76 bytes more.
        let with_truth = budget(921_600, 250.0, 10.0, 250.0);
        assert_eq!(with_truth.to_board, 80 + 76);
    }
}
