//! The controller process when the controller is ArduPilot SITL through
//! its JSON backend: a bridge between the executive's shared memory and
//! ArduPilot's UDP socket.
//!
//! Opening waits (`[ardupilot] connect_timeout_s`) for ArduPilot's first
//! servo packet, so the run starts when ArduPilot is ready. Per cycle k:
//! the state of cycle k (true: the pose noise does not act on a board; its
//! IMU has its own) goes to ArduPilot as the reply to its newest servo
//! packet; then the next new frame carries the motor commands for cycle k.
//! A packet of the frame already answered gets the same state again. In
//! lockstep (`--afap`) the cycle waits up to the supervision timeout, and
//! after `[ardupilot] resend_after_s` of silence sends the state again (a
//! datagram lost either way would otherwise cost ArduPilot's own 1-s
//! resend). In real time it waits for the executive's deadline; a frame that
//! comes later is counted `late` and applies to the next cycle unless a
//! newer one does. What decides is `crate::ardupilot`; this is the adapter.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::Context as _;
use io::ardupilot::{ArdupilotLink, ArdupilotSpec, ReplyBuffer, ServoPacket};
use io::wire::{status, StateMessage, WrenchMessage};
use plant::nalgebra::Vector3;
use plant::sensors::Sensors;

use super::options::RoleOptions;
use super::ports::{announce, ControllerPorts};
use crate::ardupilot::session::{Arrival, Frames};
use crate::ardupilot::{motors_from_pwm, physics_state};
use crate::config::{ArdupilotSettings, Config, Scenario};
use crate::cycle::convert::from_wire;
use crate::cycle::faults::SensorFaults;
use crate::rt::Clock;

/// How the bridge waits for a cycle's frame.
#[derive(Clone, Copy, Debug)]
enum Wait {
    /// Lockstep: up to `limit_ns`, the state sent again every `resend_ns`.
    Lockstep { limit_ns: u64, resend_ns: u64 },
    /// Real time: up to `within_ns` after the state arrived.
    Realtime { within_ns: u64 },
}

/// The bridge's state across cycles.
struct ArdupilotBridge<'a, C: Clock> {
    link: ArdupilotLink,
    clock: &'a C,
    sensors: Sensors,
    settings: ArdupilotSettings,
    rate_hz: f64,
    wait: Wait,
    frames: Frames,
    reply: ReplyBuffer,
    /// The newest frame's packet has had no reply yet.
    owed: bool,
    /// In real time: the newest late frame's commands, for the next cycle.
    held: Option<[f64; 8]>,
    /// The sample sent this cycle, for the log.
    sample: [f64; 12],
    /// The schedule's `sensor` faults (gyro and accel); `None` without.
    sensor_faults: Option<SensorFaults>,
}

impl<C: Clock> ArdupilotBridge<'_, C> {
    /// Cycle `state.cycle`: the state out, the frame that answers it back.
    fn cycle(&mut self, state: &StateMessage) -> anyhow::Result<Option<WrenchMessage>> {
        let received_ns = self.clock.now_ns();
        let k = state.cycle;
        let truth = from_wire(&state.state);
        let [fx, fy, fz] = state.specific_force_mps2;
        let mut imu = self.sensors.imu(&truth, &Vector3::new(fx, fy, fz));
        if let Some(f) = &mut self.sensor_faults {
            // Loss is refused for ArduPilot when the schedule is checked.
            f.imu(k, &mut imu, 0);
        }
        self.sample = imu.logged();
        physics_state(k, self.rate_hz, &truth, &imu)
            .encode(&mut self.reply)
            .map_err(|e| {
                anyhow::anyhow!("cycle {k}: {e}; ArduPilot is sent finite numbers only")
            })?;
        if !self.owed {
            self.catch_late()?;
        }
        if self.owed {
            self.send_reply()?;
        }
        let motors = self.answer(received_ns)?.or_else(|| self.held.take());
        Ok(motors.map(|m| self.message(k, received_ns, m)))
    }

    /// Sends the state in the buffer to ArduPilot; the newest frame is
    /// answered.
    fn send_reply(&mut self) -> anyhow::Result<()> {
        self.link
            .reply(self.reply.as_bytes())
            .with_context(|| format!("replying to ArduPilot on {}", self.link.describe()))?;
        self.owed = false;
        Ok(())
    }

    /// In real time, frames that came after the last cycle's deadline: the
    /// newest one's commands are held for this cycle, and it is owed this
    /// cycle's state.
    fn catch_late(&mut self) -> anyhow::Result<()> {
        while let Some(p) = self.link.receive_until(0)? {
            if let Some(m) = self.arrive(&p)? {
                self.frames.late();
                self.held = Some(m);
            }
        }
        Ok(())
    }

    /// One packet: the commands of a new frame (owed a reply), or the
    /// state again for a repeated one.
    fn arrive(&mut self, p: &ServoPacket) -> anyhow::Result<Option<[f64; 8]>> {
        match self.frames.arrive(p) {
            Arrival::Repeat => {
                self.send_reply()?;
                Ok(None)
            }
            Arrival::New | Arrival::Restart => {
                self.owed = true;
                Ok(Some(motors_from_pwm(&p.pwm, &self.settings)))
            }
        }
    }

    /// Waits for the frame that answers this cycle's state.
    fn answer(&mut self, since_ns: u64) -> anyhow::Result<Option<[f64; 8]>> {
        let (limit, resend) = match self.wait {
            Wait::Lockstep {
                limit_ns,
                resend_ns,
            } => (since_ns + limit_ns, resend_ns),
            Wait::Realtime { within_ns } => (since_ns + within_ns, u64::MAX),
        };
        let mut quiet_until = since_ns.saturating_add(resend);
        loop {
            let until = limit.min(quiet_until);
            match self.link.receive_until(until)? {
                Some(p) => {
                    if let Some(m) = self.arrive(&p)? {
                        return Ok(Some(m));
                    }
                }
                None if until >= limit => return Ok(None),
                None => {
                    // Silence in lockstep: the reply or the packet was lost.
                    self.link.reply(self.reply.as_bytes()).with_context(|| {
                        format!("resending to ArduPilot on {}", self.link.describe())
                    })?;
                    self.frames.resent();
                    quiet_until = self.clock.now_ns().saturating_add(resend);
                }
            }
        }
    }

    fn message(&self, k: u64, received_ns: u64, motors: [f64; 8]) -> WrenchMessage {
        WrenchMessage {
            cycle: k,
            status: status::MOTORS,
            state_received_ns: received_ns,
            sent_ns: self.clock.now_ns(),
            motors,
            ardupilot: self.frames.figures(self.link.garbled()),
            sample: self.sample,
            ..WrenchMessage::default()
        }
    }
}

/// The controller process for ArduPilot SITL: bridges until the executive
/// stops it.
pub fn controller(
    options: &RoleOptions,
    spec: &ArdupilotSpec,
    config: &Config,
    scenario: &Scenario,
    stop: &AtomicBool,
    clock: &impl Clock,
) -> anyhow::Result<()> {
    let settings = scenario.ardupilot;
    let mut link = ArdupilotLink::bind(spec).with_context(|| format!("opening {spec}"))?;
    eprintln!(
        "octohil controller: waiting for ArduPilot on {} (up to {} s)",
        link.describe(),
        settings.connect_timeout_s
    );
    let connect = io::clock::after(Duration::from_secs_f64(settings.connect_timeout_s));
    let first = link.receive_until(connect)?.with_context(|| {
        format!(
            "ArduPilot sent no servo packet to {} within [ardupilot] connect_timeout_s = {} s (start it with --model JSON)",
            link.describe(),
            settings.connect_timeout_s
        )
    })?;
    let mut frames = Frames::default();
    frames.arrive(&first);
    let mut ports = ControllerPorts::open(options, scenario)?;
    announce("controller", options)?;
    let exec = &config.executive;
    let wait = if options.yield_wait {
        Wait::Lockstep {
            limit_ns: io::clock::nanos(Duration::from_secs_f64(exec.supervision_timeout_s)),
            resend_ns: io::clock::nanos(Duration::from_secs_f64(settings.resend_after_s)),
        }
    } else {
        Wait::Realtime {
            within_ns: io::clock::nanos(Duration::from_secs_f64(
                0.6 * exec.deadline_fraction / scenario.rate_hz,
            )),
        }
    };
    let mut bridge = ArdupilotBridge {
        link,
        clock,
        sensors: Sensors::new(scenario.mavlink.sensors, scenario.seed),
        settings,
        rate_hz: scenario.rate_hz,
        wait,
        frames,
        reply: ReplyBuffer::default(),
        owed: true,
        held: None,
        sample: [0.0; 12],
        sensor_faults: SensorFaults::new(scenario),
    };
    ports.answer_each(stop, |state| bridge.cycle(state))
}
