//! The two decisions of a MAVLink bridge each cycle: what to send the board
//! ([`Schedule`]), and which of its commands answers the cycle
//! ([`CommandTracker`]).
//!
//! **Schedule.** `HIL_SENSOR` every cycle; `HIL_GPS` and
//! `HIL_STATE_QUATERNION` every `round(rate / hz)` cycles (0 Hz: never);
//! the simulator's `HEARTBEAT` once a second of simulated time. A board's
//! `SET_MESSAGE_INTERVAL` changes the rate of either of the two (interval
//! -1: stop, 0: back to the configured rate).
//!
//! **Commands.** Until the first `HIL_ACTUATOR_CONTROLS` the board is
//! booting: the cycle is answered with every motor at 0 (PX4 says nothing
//! while it starts, and nothing may reach the plant before it does). After
//! that:
//!
//! - *lockstep* (`--afap`, PX4 SITL): a command answers cycle k when its
//!   `time_usec` is at least the `HIL_SENSOR.time_usec` of cycle k (PX4
//!   SITL stamps its commands with the lockstep time, the sensor time it
//!   answers); an older one is stale and thrown away. Without an answer by
//!   the deadline the cycle has none, and the executive's fallback policy
//!   acts;
//! - *newest* (real time, HITL): the newest command applies, stamped with
//!   the cycle and the time it was received (the cycle's wait ends at the
//!   first command received in it); the arbiter refuses it once it is older
//!   than its age limit, so a board that falls silent gets the fallback.

use plant::motors::MotorCommand;

use super::messages::Controls;

/// MAVLink ids of the messages whose rate a board may set.
pub const HIL_GPS_ID: u32 = 113;
/// See [`HIL_GPS_ID`].
pub const HIL_STATE_QUATERNION_ID: u32 = 115;

/// Cycles between two messages at `hz`, 0 for never.
fn every(rate_hz: f64, hz: f64) -> u64 {
    if hz > 0.0 && hz.is_finite() {
        ((rate_hz / hz).round() as u64).max(1)
    } else {
        0
    }
}

/// What goes out besides `HIL_SENSOR`, by cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    rate_hz: f64,
    gps_hz: f64,
    state_quaternion_hz: f64,
    gps_every: u64,
    state_quaternion_every: u64,
}

/// What is due at one cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Due {
    /// `HIL_GPS`.
    pub gps: bool,
    /// `HIL_STATE_QUATERNION`.
    pub state_quaternion: bool,
    /// The simulator's `HEARTBEAT`.
    pub heartbeat: bool,
}

impl Schedule {
    /// The configured rates at the run's `rate_hz`.
    #[must_use]
    pub fn new(rate_hz: f64, gps_hz: f64, state_quaternion_hz: f64) -> Self {
        Self {
            rate_hz,
            gps_hz,
            state_quaternion_hz,
            gps_every: every(rate_hz, gps_hz),
            state_quaternion_every: every(rate_hz, state_quaternion_hz),
        }
    }

    /// A board's `SET_MESSAGE_INTERVAL`; false for a message this schedule
    /// does not send.
    pub fn set_interval(&mut self, id: u32, interval_us: f32) -> bool {
        let (configured, slot) = match id {
            HIL_GPS_ID => (self.gps_hz, &mut self.gps_every),
            HIL_STATE_QUATERNION_ID => (self.state_quaternion_hz, &mut self.state_quaternion_every),
            _ => return false,
        };
        let hz = if interval_us < 0.0 {
            0.0
        } else if interval_us == 0.0 {
            configured
        } else {
            1e6 / f64::from(interval_us)
        };
        *slot = every(self.rate_hz, hz);
        true
    }

    /// What is due at cycle `k`.
    #[must_use]
    pub fn due(&self, k: u64) -> Due {
        let at = |n: u64| n > 0 && k.is_multiple_of(n);
        Due {
            gps: at(self.gps_every),
            state_quaternion: at(self.state_quaternion_every),
            heartbeat: at((self.rate_hz.round() as u64).max(1)),
        }
    }

    /// Cycles between `HIL_STATE_QUATERNION`s (0: none).
    #[must_use]
    pub fn state_quaternion_every(&self) -> u64 {
        self.state_quaternion_every
    }
}

/// How commands answer cycles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// One command per sensor sample, matched by time.
    Lockstep,
    /// The newest command, whatever it answers.
    Newest,
}

/// A command as held: when it came and what it says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Held {
    /// The cycle during which it was received.
    pub cycle: u64,
    /// When it was received [ns, the bridge's clock].
    pub received_ns: u64,
    /// The motor commands, model rotor order.
    pub motors: MotorCommand,
}

/// How one command was taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Taken {
    /// It answers this cycle (in lockstep, the wait is over).
    Answers,
    /// It answers an older sample (lockstep): thrown away.
    Stale,
}

/// What answers a cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Answer {
    /// No command yet: every motor at 0.
    Booting,
    /// This command.
    Command(Held),
    /// Nothing (lockstep, no answer by the deadline).
    Silent,
}

/// Which command answers each cycle.
#[derive(Clone, Copy, Debug)]
pub struct CommandTracker {
    mode: Mode,
    newest: Option<Held>,
    stale: u32,
}

impl CommandTracker {
    /// Booting, in `mode`.
    #[must_use]
    pub fn new(mode: Mode) -> Self {
        Self {
            mode,
            newest: None,
            stale: 0,
        }
    }

    /// A command `c` (as `motors`) received at `received_ns` during cycle
    /// `k`, whose sensor sample went out stamped `sensor_usec`.
    pub fn take(
        &mut self,
        k: u64,
        sensor_usec: u64,
        received_ns: u64,
        c: &Controls,
        motors: MotorCommand,
    ) -> Taken {
        if self.mode == Mode::Lockstep && c.time_usec < sensor_usec {
            self.stale = self.stale.saturating_add(1);
            return Taken::Stale;
        }
        self.newest = Some(Held {
            cycle: k,
            received_ns,
            motors,
        });
        Taken::Answers
    }

    /// True once cycle `k` has its answer: in lockstep the command for its
    /// sample, in newest mode the first command received during the cycle
    /// (a board that answers promptly is not made to wait out the window).
    #[must_use]
    pub fn answered(&self, k: u64) -> bool {
        self.newest.is_some_and(|h| h.cycle == k)
    }

    /// The answer to cycle `k`.
    #[must_use]
    pub fn answer(&self, k: u64) -> Answer {
        match (self.newest, self.mode) {
            (None, _) => Answer::Booting,
            (Some(h), Mode::Newest) => Answer::Command(h),
            (Some(h), Mode::Lockstep) if h.cycle == k => Answer::Command(h),
            (Some(_), Mode::Lockstep) => Answer::Silent,
        }
    }

    /// True once a first command came.
    #[must_use]
    pub fn locked(&self) -> bool {
        self.newest.is_some()
    }

    /// Commands thrown away as stale.
    #[must_use]
    pub fn stale(&self) -> u32 {
        self.stale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controls(time_usec: u64) -> Controls {
        Controls {
            time_usec,
            armed: true,
            outputs: [0.5; 16],
        }
    }

    #[test]
    fn before_the_first_command_the_motors_are_off() {
        let t = CommandTracker::new(Mode::Lockstep);
        assert_eq!(t.answer(0), Answer::Booting);
        assert!(!t.locked() && !t.answered(0));
        assert_eq!(CommandTracker::new(Mode::Newest).answer(5), Answer::Booting);
    }

    #[test]
    fn lockstep_matches_a_command_to_its_sample_by_time() {
        let mut t = CommandTracker::new(Mode::Lockstep);
        assert_eq!(
            t.take(3, 16_000, 10, &controls(12_000), [0.1; 8]),
            Taken::Stale
        );
        assert!(!t.answered(3));
        assert_eq!(
            t.take(3, 16_000, 20, &controls(16_000), [0.2; 8]),
            Taken::Answers
        );
        assert!(t.answered(3));
        let Answer::Command(h) = t.answer(3) else {
            panic!("answered")
        };
        assert_eq!((h.cycle, h.received_ns, h.motors), (3, 20, [0.2; 8]));
        // The next cycle without an answer is silent, not the old command.
        assert_eq!(t.answer(4), Answer::Silent);
        assert_eq!(t.stale(), 1);
    }

    #[test]
    fn newest_mode_keeps_the_newest_with_its_cycle() {
        let mut t = CommandTracker::new(Mode::Newest);
        t.take(7, 0, 100, &controls(1), [0.3; 8]);
        t.take(7, 0, 150, &controls(2), [0.4; 8]);
        let Answer::Command(h) = t.answer(9) else {
            panic!("a command")
        };
        assert_eq!((h.cycle, h.received_ns, h.motors), (7, 150, [0.4; 8]));
        assert!(
            t.answered(7) && !t.answered(8),
            "the wait ends at the cycle's first command"
        );
    }

    #[test]
    fn the_schedule_divides_the_rate_and_obeys_set_interval() {
        let mut s = Schedule::new(250.0, 10.0, 0.0);
        let due: Vec<u64> = (0..100).filter(|&k| s.due(k).gps).collect();
        assert_eq!(due, vec![0, 25, 50, 75]);
        assert!(!(0..100).any(|k| s.due(k).state_quaternion));
        assert!(s.due(0).heartbeat && s.due(250).heartbeat && !s.due(125).heartbeat);
        // PX4 SITL asks for HIL_STATE_QUATERNION at 200 Hz: every cycle at 250 Hz.
        assert!(s.set_interval(HIL_STATE_QUATERNION_ID, 5000.0));
        assert_eq!(s.state_quaternion_every(), 1);
        assert!(s.set_interval(HIL_STATE_QUATERNION_ID, -1.0));
        assert_eq!(s.state_quaternion_every(), 0);
        assert!(!s.set_interval(33, 1000.0));
    }
}
