//! The controller process when the controller is a PX4 board over MAVLink:
//! a bridge between the executive's shared memory and the board, with a
//! ground station's traffic passed through.
//!
//! Per cycle k: the state of cycle k in (true: the pose noise does not act
//! on a MAVLink board, its sensors have their own), its synthesized sensors
//! out as `HIL_SENSOR` (and `HIL_GPS`, `HIL_STATE_QUATERNION`, `HEARTBEAT`
//! when due), then the board's messages until the command tracker has the
//! cycle's answer or the deadline passes: in lockstep (`--afap`) the
//! supervision timeout once the board has spoken, a short boot window
//! before; in real time the executive's own deadline. The answer goes to
//! the executive as motor commands (`status::MOTORS`) with the bridge's
//! counts. What decides is `crate::px4`; this is the adapter.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::Context as _;
use io::mavlink::{MavLink, MavMessage, MavlinkSpec, Received};
use io::serial::End;
use io::wire::{status, MavlinkFigures, StateMessage, WrenchMessage};
use plant::nalgebra::Vector3;
use plant::sensors::{Sensors, FIELDS_UPDATED};

use super::options::RoleOptions;
use super::ports::{announce, ControllerPorts};
use crate::config::{Config, Scenario};
use crate::cycle::convert::from_wire;
use crate::cycle::faults::SensorFaults;
use crate::px4::messages::{self, answer, controls, motors, sensor_time_usec, Request};
use crate::px4::session::{Answer, CommandTracker, Mode, Schedule};
use crate::rt::Clock;

/// How long a lockstep cycle waits for a board that has not spoken yet:
/// PX4 says nothing while it boots, and the loop runs on with the motors
/// off until it does.
const BOOT_WINDOW: Duration = Duration::from_millis(2);

/// The bridge's state across cycles.
struct Px4Bridge<'a, C: Clock> {
    link: MavLink,
    ground_station: Option<MavLink>,
    clock: &'a C,
    sensors: Sensors,
    schedule: Schedule,
    tracker: CommandTracker,
    motor_map: [usize; 8],
    rate_hz: f64,
    answer_within_ns: u64,
    unix_start_us: u64,
    figures: MavlinkFigures,
    /// The sample sent this cycle, for the log.
    sample: [f64; 12],
    /// Messages neither used nor forwarded (the tracker's stale commands
    /// are added to these in the figures).
    unused: u32,
    board_ids: (u8, u8),
    /// The schedule's `sensor` faults; `None` without.
    sensor_faults: Option<SensorFaults>,
}

impl<C: Clock> Px4Bridge<'_, C> {
    /// Cycle `state.cycle`: sensors out, the board's answer back.
    fn cycle(&mut self, state: &StateMessage) -> anyhow::Result<Option<WrenchMessage>> {
        let received_ns = self.clock.now_ns();
        let k = state.cycle;
        let truth = from_wire(&state.state);
        let [fx, fy, fz] = state.specific_force_mps2;
        let force = Vector3::new(fx, fy, fz);
        let sensor_usec = sensor_time_usec(k, self.rate_hz);
        let unix_usec = self.unix_start_us + sensor_usec;
        let deadline = self.clock.now_ns() + self.answer_within_ns.max(1);
        // Ground truth and GPS first: a board that acts on HIL_SENSOR then
        // has this cycle's of both.
        let due = self.schedule.due(k);
        if due.gps {
            let mut fix = self.sensors.gps(&truth);
            if let Some(f) = &mut self.sensor_faults {
                f.gps(k, &mut fix);
            }
            self.send(&messages::hil_gps(unix_usec, &fix), deadline)?;
            self.figures.gps_sent += 1;
        }
        if due.state_quaternion {
            let g = self.sensors.ground_truth(&truth, &force);
            self.send(&messages::hil_state_quaternion(unix_usec, &g), deadline)?;
            self.figures.state_quaternion_sent += 1;
        }
        if due.heartbeat {
            self.send(&messages::heartbeat(), deadline)?;
        }
        let mut imu = self.sensors.imu(&truth, &force);
        let fields = match &mut self.sensor_faults {
            Some(f) => f.imu(k, &mut imu, FIELDS_UPDATED),
            None => FIELDS_UPDATED,
        };
        self.sample = imu.logged();
        self.send(
            &messages::hil_sensor_with(sensor_usec, &imu, fields),
            deadline,
        )?;
        self.figures.sensor_sent += 1;
        let wait_until = if self.tracker.locked() {
            deadline
        } else {
            deadline.min(self.clock.now_ns() + io::clock::nanos(BOOT_WINDOW))
        };
        while !self.tracker.answered(k) {
            let Some(r) = self.link.receive_until(wait_until)? else {
                break;
            };
            self.handle(k, sensor_usec, &r, deadline)?;
        }
        self.forward_from_ground_station(deadline)?;
        Ok(self.answer(k, received_ns))
    }

    /// Sends `m` by `deadline`. A board that stops reading (a full
    /// pseudo-terminal or UART buffer) makes the write miss its deadline:
    /// that is counted (`late_sends`) and the cycle goes on, for the
    /// arbiter to judge what comes back; any other failure ends the bridge.
    fn send(&mut self, m: &MavMessage, deadline: u64) -> anyhow::Result<()> {
        match self.link.send(m, deadline) {
            Ok(_) => Ok(()),
            Err(io::serial::LinkError::WriteTimeout { .. }) => {
                self.figures.late_sends = self.figures.late_sends.saturating_add(1);
                Ok(())
            }
            Err(e) => {
                Err(e).with_context(|| format!("sending to the board on {}", self.link.describe()))
            }
        }
    }

    /// One message from the board.
    fn handle(
        &mut self,
        k: u64,
        sensor_usec: u64,
        r: &Received,
        deadline: u64,
    ) -> anyhow::Result<()> {
        let now = self.clock.now_ns();
        self.board_ids = (r.header.system_id as u8, r.header.component_id);
        match &r.message {
            Some(m @ MavMessage::HIL_ACTUATOR_CONTROLS(_)) => {
                self.figures.actuator_controls += 1;
                if let Some(c) = controls(m) {
                    let u = motors(&c, &self.motor_map);
                    self.tracker.take(k, sensor_usec, now, &c, u);
                }
                return Ok(());
            }
            Some(MavMessage::COMMAND_LONG(c)) => {
                self.figures.command_longs += 1;
                let (request, ack) = answer(c, self.board_ids);
                if let Request::SetInterval { id, interval_us } = request {
                    if self.schedule.set_interval(id, interval_us) {
                        return self.send(&ack, deadline);
                    }
                }
            }
            Some(MavMessage::HEARTBEAT(_)) => self.figures.heartbeats += 1,
            _ => {}
        }
        self.forward_to_ground_station(r, deadline)
    }

    /// Passes a board's frame on to the ground station, or counts it.
    fn forward_to_ground_station(&mut self, r: &Received, deadline: u64) -> anyhow::Result<()> {
        match &mut self.ground_station {
            Some(gcs) => {
                gcs.send_frame(r.bytes(), deadline)?;
                self.figures.to_ground_station += 1;
            }
            None => self.unused += 1,
        }
        Ok(())
    }

    /// Passes what the ground station sent on to the board (never waits).
    fn forward_from_ground_station(&mut self, deadline: u64) -> anyhow::Result<()> {
        let Some(gcs) = &mut self.ground_station else {
            return Ok(());
        };
        while let Some(r) = gcs.receive_until(0)? {
            self.link.send_frame(r.bytes(), deadline)?;
            self.figures.from_ground_station += 1;
        }
        Ok(())
    }

    /// The executive's message for cycle `k`, if the cycle has an answer.
    fn answer(&mut self, k: u64, received_ns: u64) -> Option<WrenchMessage> {
        let c = self.link.counts();
        self.figures.garbled = c.garbled();
        self.figures.ignored = self.unused.saturating_add(self.tracker.stale());
        let now = self.clock.now_ns();
        let (cycle, motors, age) = match self.tracker.answer(k) {
            Answer::Booting => (k, [0.0; 8], 0),
            Answer::Command(h) => (h.cycle, h.motors, now.saturating_sub(h.received_ns)),
            Answer::Silent => return None,
        };
        self.figures.command_age_ns = age;
        Some(WrenchMessage {
            cycle,
            status: status::MOTORS,
            state_received_ns: received_ns,
            sent_ns: now,
            motors,
            mavlink: self.figures,
            sample: self.sample,
            ..WrenchMessage::default()
        })
    }
}

/// Opens the board's link, waiting for it no longer than
/// `[mavlink] connect_timeout_s` (PX4 SITL connects when it starts), and
/// the ground station's.
fn open_links(
    spec: &MavlinkSpec,
    scenario: &Scenario,
    config: &Config,
) -> anyhow::Result<(MavLink, Option<MavLink>)> {
    let connect = config.mavlink.connect_timeout_s;
    let startup = Duration::from_secs_f64(connect);
    let link = spec
        .open(End::Host, io::clock::after(startup))
        .with_context(|| {
            format!("opening the board's link {spec} (waited up to [mavlink] connect_timeout_s = {connect} s)")
        })?;
    let gcs = scenario
        .mavlink
        .ground_station
        .map(|addr| {
            let spec = MavlinkSpec::Udp {
                addr: addr.to_string(),
            };
            spec.open(End::Host, io::clock::after(startup))
                .with_context(|| format!("opening the ground station's port {addr}"))
        })
        .transpose()?;
    Ok((link, gcs))
}

/// The controller process for a PX4 board: bridges until the executive
/// stops it.
pub fn controller(
    options: &RoleOptions,
    spec: &MavlinkSpec,
    config: &Config,
    scenario: &Scenario,
    stop: &AtomicBool,
    clock: &impl Clock,
) -> anyhow::Result<()> {
    let (link, ground_station) = open_links(spec, scenario, config)?;
    eprintln!("octohil controller: the board is on {}", link.describe());
    let mut ports = ControllerPorts::open(options, scenario)?;
    announce("controller", options)?;
    let exec = &config.executive;
    let (mode, answer_within_s) = if options.yield_wait {
        (Mode::Lockstep, exec.supervision_timeout_s)
    } else {
        (
            Mode::Newest,
            0.6 * exec.deadline_fraction / scenario.rate_hz,
        )
    };
    let m = &scenario.mavlink;
    let mut bridge = Px4Bridge {
        link,
        ground_station,
        clock,
        sensors: Sensors::new(m.sensors, scenario.seed),
        schedule: Schedule::new(scenario.rate_hz, m.gps_hz, m.state_quaternion_hz),
        tracker: CommandTracker::new(mode),
        motor_map: m.motor_map,
        rate_hz: scenario.rate_hz,
        answer_within_ns: io::clock::nanos(Duration::from_secs_f64(answer_within_s)),
        unix_start_us: crate::rt::host::unix_now_ns() / 1000,
        figures: MavlinkFigures::default(),
        sample: [0.0; 12],
        unused: 0,
        board_ids: io::mavlink::spec::AUTOPILOT_IDS,
        sensor_faults: SensorFaults::new(scenario),
    };
    ports.answer_each(stop, |state| bridge.cycle(state))
}
