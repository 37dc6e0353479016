//! Which of ArduPilot's servo packets is a new frame, and what the bridge
//! counted (pure). ArduPilot moves `frame_count` on only after it accepted
//! a reply, so:
//!
//! - the same count again is a packet resent because its reply did not
//!   arrive (or was refused): answer it again, do not step;
//! - a count more than one ahead skips frames whose packets never reached
//!   the bridge (ArduPilot took a resent state as their reply): `lost`;
//! - a count that goes back is ArduPilot restarted: a new frame, counted.

use io::ardupilot::ServoPacket;
use io::wire::ArdupilotFigures;

/// What a packet is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arrival {
    /// A frame not seen before: its PWM answers the state last sent.
    New,
    /// The newest frame again: send the same state again.
    Repeat,
    /// A count below the newest: ArduPilot started again.
    Restart,
}

/// The frames seen so far.
#[derive(Clone, Copy, Debug, Default)]
pub struct Frames {
    newest: Option<u32>,
    figures: ArdupilotFigures,
}

impl Frames {
    /// Classifies `p` and counts it.
    pub fn arrive(&mut self, p: &ServoPacket) -> Arrival {
        let f = &mut self.figures;
        f.channels = u32::from(p.channels);
        let count = p.frame_count;
        let arrival = match self.newest {
            Some(n) if count == n => {
                f.repeated = f.repeated.saturating_add(1);
                return Arrival::Repeat;
            }
            Some(n) if count < n => {
                f.restarts = f.restarts.saturating_add(1);
                Arrival::Restart
            }
            Some(n) => {
                f.lost = f.lost.saturating_add(count - n - 1);
                Arrival::New
            }
            None => Arrival::New,
        };
        f.frames = f.frames.saturating_add(1);
        self.newest = Some(count);
        arrival
    }

    /// A new frame came after its cycle's answer was due.
    pub fn late(&mut self) {
        self.figures.late = self.figures.late.saturating_add(1);
    }

    /// The last state was sent again after a silence.
    pub fn resent(&mut self) {
        self.figures.resent = self.figures.resent.saturating_add(1);
    }

    /// The counts, with the link's `garbled` datagrams.
    #[must_use]
    pub fn figures(&self, garbled: u32) -> ArdupilotFigures {
        ArdupilotFigures {
            garbled,
            ..self.figures
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packet(frame_count: u32) -> ServoPacket {
        ServoPacket {
            frame_rate: 400,
            frame_count,
            channels: 16,
            pwm: [0; 32],
        }
    }

    #[test]
    fn new_repeated_skipped_and_restarted_frames_are_told_apart() {
        let mut f = Frames::default();
        assert_eq!(f.arrive(&packet(5)), Arrival::New);
        assert_eq!(f.arrive(&packet(6)), Arrival::New);
        assert_eq!(f.arrive(&packet(6)), Arrival::Repeat);
        assert_eq!(f.arrive(&packet(9)), Arrival::New);
        assert_eq!(f.arrive(&packet(0)), Arrival::Restart);
        assert_eq!(f.arrive(&packet(1)), Arrival::New);
        f.late();
        f.resent();
        let got = f.figures(3);
        assert_eq!(
            got,
            ArdupilotFigures {
                frames: 5,
                repeated: 1,
                late: 1,
                lost: 2,
                resent: 1,
                restarts: 1,
                garbled: 3,
                channels: 16,
            }
        );
    }
}
