//! The messages of one cycle, as they travel: `#[repr(C)]`, fixed size, no
//! pointers, so they can live in shared memory (iceoryx2 `ZeroCopySend`) and
//! be encoded byte for byte on a serial or CAN link.
//!
//! Owns the message layouts, their units and frames, and the status word.
//! It must not hold behaviour beyond trivial accessors: what a message means
//! is decided by the roles that send and receive it.
//!
//! One cycle k carries three messages:
//!
//! 1. [`Release`] executive -> plant at the release of cycle k, with the
//!    wrench applied over `[t_{k-1}, t_k]` (the applied command);
//! 2. [`StateMessage`] plant -> controller and executive: the measured state at
//!    `t_k`; and the true state, to the executive only, for the record;
//! 3. [`WrenchMessage`] controller -> executive: the wrench for `[t_k, t_{k+1}]`.

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

/// Status bits carried by every message.
pub mod status {
    /// Nothing to report.
    pub const OK: u32 = 0;
    /// The applied wrench is the executive's fallback, not the controller's.
    pub const FALLBACK: u32 = 1 << 0;
    /// The first cycle: the plant has nothing to integrate yet.
    pub const FIRST: u32 = 1 << 1;
    /// The sender's last message: the run is over.
    pub const FINAL: u32 = 1 << 2;
    /// The state is the true one (not measured).
    pub const TRUTH: u32 = 1 << 3;
    /// The controller's wrench was clipped by its saturation.
    pub const SATURATED: u32 = 1 << 4;
    /// The sender found its input non-finite and sent what it could.
    pub const NON_FINITE_INPUT: u32 = 1 << 5;
    /// No wrench for this cycle: an emulated link lost it (or has nothing
    /// to deliver yet). The executive counts a late controller at once
    /// instead of waiting for one.
    pub const NO_WRENCH: u32 = 1 << 6;
    /// The wrench message's unsaturated wrench and sliding variable are
    /// the controller's (on a link: sent with the `EXTENDED` flag).
    pub const EXTENDED: u32 = 1 << 7;
    /// On a wrench message: the command is motor-level (`motors`), not a
    /// wrench; on a release: `motors` is what was applied.
    pub const MOTORS: u32 = 1 << 8;
    /// On a release with polled hops: the plant wakes the controller for
    /// this cycle's state instead of assuming it polls (the first cycle, and
    /// the first after a new controller came up, whose first wait is on its
    /// event); the controller's next wait is on its event too.
    pub const WAKE: u32 = 1 << 9;
}

/// A vehicle state: pose in the inertial frame, velocities in body axes.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
#[cfg_attr(feature = "ipc", type_name("octohil::VehicleState"))]
pub struct VehicleState {
    /// Position of the body origin, inertial frame [m].
    pub position_m: [f64; 3],
    /// Attitude `q_{B/I}` as `[w, x, y, z]`, unit, `w >= 0`.
    pub attitude_wxyz: [f64; 4],
    /// Linear velocity `v^B`, the inertial velocity in body axes [m/s].
    pub velocity_mps: [f64; 3],
    /// Angular velocity `ω^B`, body axes [rad/s].
    pub angular_velocity_radps: [f64; 3],
}

impl VehicleState {
    /// True when every component is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.position_m
            .iter()
            .chain(self.attitude_wxyz.iter())
            .chain(self.velocity_mps.iter())
            .chain(self.angular_velocity_radps.iter())
            .all(|x| x.is_finite())
    }
}

/// Executive -> plant: release of cycle `cycle`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
#[cfg_attr(feature = "ipc", type_name("octohil::Release"))]
pub struct Release {
    /// The cycle released, from 0.
    pub cycle: u64,
    /// [`status`] bits (`FIRST`, `FALLBACK` for the applied wrench, `FINAL`).
    pub status: u32,
    /// The polled hops' window [ns]; 0 when the roles block on events.
    /// Each receiver polls for its input of cycle k from `due_k - poll_ns`
    /// (the plant and the controller; the executive from the release)
    /// until `due_k + poll_ns`, then blocks; a sender skips the wake-up while
    /// its receiver polls (see `io::ipc`). The plant polls for every release
    /// but the first; the controller for every state after one without
    /// [`status::WAKE`].
    pub poll_ns: u32,
    /// Scheduled release, nanoseconds since the run's t0.
    pub scheduled_ns: u64,
    /// The same scheduled release on CLOCK_MONOTONIC [ns]: the hops' poll
    /// windows are placed on it.
    pub due_ns: u64,
    /// When this message was sent, CLOCK_MONOTONIC [ns].
    pub sent_ns: u64,
    /// Wrench applied over `[t_{k-1}, t_k]`, body frame: `[f_x, f_y, f_z]` [N]
    /// then `[τ_x, τ_y, τ_z]` [N·m]. Ignored with `FIRST`.
    pub applied: [f64; 6],
}

/// Plant -> controller (measured) and executive (measured and true).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
#[cfg_attr(feature = "ipc", type_name("octohil::StateMessage"))]
pub struct StateMessage {
    /// The cycle this state belongs to: the state at `t_k`.
    pub cycle: u64,
    /// [`status`] bits (`TRUTH` on the true state).
    pub status: u32,
    /// Heap allocations the sender's cycle thread made after its warm-up
    /// (saturating); a real-time sender keeps this at zero.
    pub allocations: u32,
    /// When this message was sent, CLOCK_MONOTONIC [ns].
    pub sent_ns: u64,
    /// The state.
    pub state: VehicleState,
    /// Over a flight-board link (the plant is a board): the exchange.
    pub link: LinkFigures,
    /// The non-gravitational force per unit mass over the cycle that ended
    /// at this state, body axes: what an accelerometer reads [m/s²]. Zero
    /// from a plant behind a link, which does not report it.
    pub specific_force_mps2: [f64; 3],
    /// The air's velocity the cycle ended in, inertial [m/s] (a run with a
    /// wind fault; zero in still air or from a plant behind a link).
    pub wind_mps: [f64; 3],
    /// The release this state answers, CLOCK_MONOTONIC [ns] (its
    /// [`Release::due_ns`]), and the poll window [ns] it came with: the
    /// controller places its own poll window on them.
    pub due_ns: u64,
    /// See [`Self::due_ns`]; 0 when the hops block on events, or when the
    /// release had [`status::WAKE`]: the controller's next wait is then on
    /// its event.
    pub poll_ns: u32,
    /// Zero; keeps the layout free of padding.
    pub reserved: u32,
}

/// What a flight-board link's bridge measured of one exchange, and its
/// counts so far; all zero when the sender is not behind a link.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
#[cfg_attr(feature = "ipc", type_name("octohil::LinkFigures"))]
pub struct LinkFigures {
    /// The exchange's round trip without the board's own time [ns].
    pub round_trip_ns: u64,
    /// Board clock minus host clock [ns].
    pub offset_ns: i64,
    /// Counts so far by cause (saturating).
    pub counts: LinkCounts,
}

/// What a flight-board link threw away so far, by cause (saturating
/// totals since the session began). Eight `u32`s in the order of
/// [`LINK_COUNT_NAMES`].
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
#[cfg_attr(feature = "ipc", type_name("octohil::LinkCounts"))]
pub struct LinkCounts {
    /// Cycles the board never answered by the deadline.
    pub lost: u32,
    /// Answers repeated for a cycle already answered.
    pub duplicated: u32,
    /// Answers for an earlier cycle.
    pub stale: u32,
    /// Answers for a later cycle than the current one.
    pub ahead: u32,
    /// Frames with a CRC mismatch.
    pub crc: u32,
    /// Frames with bad framing.
    pub framing: u32,
    /// Frames longer than any message.
    pub oversize: u32,
    /// Frames that carried no valid message.
    pub malformed: u32,
}

impl LinkCounts {
    /// Every count with its name, in the order of [`LINK_COUNT_NAMES`].
    #[must_use]
    pub fn named(&self) -> [(&'static str, u32); 8] {
        let v = [
            self.lost,
            self.duplicated,
            self.stale,
            self.ahead,
            self.crc,
            self.framing,
            self.oversize,
            self.malformed,
        ];
        let mut out = [("", 0); 8];
        for (o, (name, value)) in out.iter_mut().zip(LINK_COUNT_NAMES.iter().zip(v)) {
            *o = (name, value);
        }
        out
    }

    /// What the link threw away: every cause but `lost` (an unanswered
    /// cycle, which the executive sees for itself as a late controller).
    #[must_use]
    pub fn thrown(&self) -> u64 {
        self.named()
            .iter()
            .skip(1)
            .map(|&(_, n)| u64::from(n))
            .sum()
    }
}

/// Controller -> executive: the wrench for `[t_k, t_{k+1}]`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
#[cfg_attr(feature = "ipc", type_name("octohil::WrenchMessage"))]
pub struct WrenchMessage {
    /// The cycle of the state this wrench answers.
    pub cycle: u64,
    /// [`status`] bits (`SATURATED`, `NON_FINITE_INPUT`).
    pub status: u32,
    /// Heap allocations the sender's cycle thread made after its warm-up
    /// (saturating).
    pub allocations: u32,
    /// When the state arrived, CLOCK_MONOTONIC [ns].
    pub state_received_ns: u64,
    /// When this message was sent, CLOCK_MONOTONIC [ns].
    pub sent_ns: u64,
    /// The wrench to apply, saturated, body frame `[f [N], τ [N·m]]`.
    pub wrench: [f64; 6],
    /// The law's wrench before saturation `[f [N], τ [N·m]]`.
    pub unsaturated: [f64; 6],
    /// The sliding variable s `[real (rad/s), dual (m/s)]`.
    pub surface: [f64; 6],
    /// Over a flight-board link (the controller is a board): the exchange.
    pub link: LinkFigures,
    /// With [`status::MOTORS`]: normalised motor commands `u ∈ [0, 1]`, in
    /// the model's rotor order.
    pub motors: [f64; 8],
    /// Over MAVLink: what the bridge sent, received and forwarded so far.
    pub mavlink: MavlinkFigures,
    /// Over ArduPilot's JSON backend: what the bridge counted so far.
    pub ardupilot: ArdupilotFigures,
    /// Over MAVLink: the synthesized sample sent for the state this message
    /// answers (accelerometer, gyroscope, magnetometer in FRD, then static
    /// pressure [hPa], pressure altitude [m], temperature [°C]).
    pub sample: [f64; 12],
}

/// What a MAVLink bridge counted so far, and the age of the command it
/// answers this cycle with; all zero for any other controller.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
pub struct MavlinkFigures {
    /// How long before this message the command was received [ns].
    pub command_age_ns: u64,
    /// `HIL_SENSOR` sent.
    pub sensor_sent: u32,
    /// `HIL_GPS` sent.
    pub gps_sent: u32,
    /// `HIL_STATE_QUATERNION` sent.
    pub state_quaternion_sent: u32,
    /// `HIL_ACTUATOR_CONTROLS` received.
    pub actuator_controls: u32,
    /// `HEARTBEAT`s received.
    pub heartbeats: u32,
    /// `COMMAND_LONG`s received (and answered).
    pub command_longs: u32,
    /// Other messages received, counted and not used.
    pub ignored: u32,
    /// Frames forwarded to the ground station.
    pub to_ground_station: u32,
    /// Frames forwarded from the ground station to the board.
    pub from_ground_station: u32,
    /// Frames and bytes thrown away: bad checksums, unknown flags, noise
    /// (each run of noise counts once), undecodable payloads.
    pub garbled: u32,
    /// Messages to the board that missed their write deadline (it stopped
    /// reading).
    pub late_sends: u32,
    /// Zero; keeps the layout free of padding.
    pub reserved: u32,
}

/// What an ArduPilot JSON bridge counted so far; all zero for any other
/// controller.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
pub struct ArdupilotFigures {
    /// Servo packets of a frame not seen before.
    pub frames: u32,
    /// Packets of the newest frame again, answered with the same state.
    pub repeated: u32,
    /// New frames that came after their cycle's answer was due.
    pub late: u32,
    /// Frames whose packets never arrived (the count skipped them).
    pub lost: u32,
    /// Times the last state was sent again after a silence (lockstep).
    pub resent: u32,
    /// Times the frame count went back: ArduPilot started again.
    pub restarts: u32,
    /// Datagrams that were not servo packets.
    pub garbled: u32,
    /// Channels in the newest packet (16 or 32).
    pub channels: u32,
}

/// The names of [`LinkCounts`]' fields, in order: cycles never answered,
/// repeated answers, answers for older and for later cycles, and frames
/// thrown away for a CRC mismatch, bad framing, oversize and a bad message.
pub const LINK_COUNT_NAMES: [&str; 8] = [
    "lost",
    "duplicated",
    "stale",
    "ahead",
    "crc",
    "framing",
    "oversize",
    "malformed",
];

/// A message that belongs to one cycle.
pub trait CycleMessage: Copy {
    /// The cycle number.
    fn cycle(&self) -> u64;
}

impl CycleMessage for Release {
    fn cycle(&self) -> u64 {
        self.cycle
    }
}

impl CycleMessage for StateMessage {
    fn cycle(&self) -> u64 {
        self.cycle
    }
}

impl CycleMessage for WrenchMessage {
    fn cycle(&self) -> u64 {
        self.cycle
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_fixed_and_padding_free() {
        // 8-byte fields only, so the sizes are the sums: no hidden padding
        // that a link would have to carry.
        assert_eq!(core::mem::size_of::<VehicleState>(), 13 * 8);
        assert_eq!(core::mem::size_of::<Release>(), 8 + 4 + 4 + 8 + 8 + 8 + 48);
        assert_eq!(
            core::mem::size_of::<StateMessage>(),
            8 + 8 + 8 + 104 + 48 + 24 + 24 + 8 + 4 + 4
        );
        assert_eq!(core::mem::size_of::<MavlinkFigures>(), 8 + 12 * 4);
        assert_eq!(core::mem::size_of::<ArdupilotFigures>(), 8 * 4);
        assert_eq!(
            core::mem::size_of::<WrenchMessage>(),
            8 + 8 + 8 + 8 + 3 * 48 + 2 * 8 + 8 * 4 + 64 + 56 + 32 + 96
        );
    }

    #[test]
    fn link_counts_are_eight_words_named_in_order_and_thrown_leaves_lost_out() {
        assert_eq!(core::mem::size_of::<LinkCounts>(), 8 * 4);
        let c = LinkCounts {
            lost: 1,
            duplicated: 2,
            stale: 3,
            ahead: 4,
            crc: 5,
            framing: 6,
            oversize: 7,
            malformed: u32::MAX,
        };
        let named = c.named();
        for (i, (name, value)) in named.iter().enumerate() {
            assert_eq!(*name, LINK_COUNT_NAMES[i]);
            if i < 7 {
                assert_eq!(*value, i as u32 + 1, "{name}");
            }
        }
        assert_eq!(c.thrown(), 2 + 3 + 4 + 5 + 6 + 7 + u64::from(u32::MAX));
    }

    #[test]
    fn finiteness_sees_every_field() {
        let mut s = VehicleState::default();
        assert!(s.is_finite());
        s.angular_velocity_radps[2] = f64::NAN;
        assert!(!s.is_finite());
    }
}
