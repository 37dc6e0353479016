//! `octohil board --role autopilot`: a stand-in for PX4 on a MAVLink link,
//! for the tests and for trying the MAVLink path without a board. It
//! connects as PX4 does (TCP client, or the board's end of a serial line or
//! pseudo-terminal), says `HEARTBEAT`, asks for `HIL_STATE_QUATERNION` on
//! every sample with `SET_MESSAGE_INTERVAL`, and answers each `HIL_SENSOR`
//! with a `HIL_ACTUATOR_CONTROLS` stamped with that sample's time, as PX4
//! SITL does in lockstep. What it commands is [`flight`]'s; this is the
//! adapter.
//!
//! It flies on the ground truth only: a stand-in, not an estimator.

pub mod flight;

use std::time::Duration;

use anyhow::Context as _;
use io::mavlink::common::{
    HilActuatorControlsFlags, MavAutopilot, MavCmd, MavModeFlag, MavState, MavType,
    COMMAND_LONG_DATA, HEARTBEAT_DATA, HIL_ACTUATOR_CONTROLS_DATA, HIL_STATE_QUATERNION_DATA,
};
use io::mavlink::{MavLink, MavMessage, MavlinkSpec};
use io::serial::{End, LinkError};
use plant::nalgebra::{Quaternion, Vector3};

use self::flight::{Flight, Output, Phase, Truth};
use crate::config::Scenario;
use crate::px4::session::HIL_STATE_QUATERNION_ID;

/// The home point, from the first ground truth.
#[derive(Clone, Copy, Debug)]
struct Home {
    lat_e7: i32,
    lon_e7: i32,
    alt_mm: i32,
}

impl Home {
    /// The NED position of a ground-truth fix relative to home [m], by the
    /// plant's own flat-earth projection (`plant::sensors::Home`) undone.
    fn ned(&self, lat_e7: i32, lon_e7: i32, alt_mm: i32) -> Vector3<f64> {
        let deg = |e7: i32| f64::from(e7) * 1e-7;
        let home = plant::sensors::Home {
            latitude_deg: deg(self.lat_e7),
            longitude_deg: deg(self.lon_e7),
            altitude_m: f64::from(self.alt_mm) / 1000.0,
        };
        let (north, east) = home.north_east_m(deg(lat_e7), deg(lon_e7));
        Vector3::new(north, east, -f64::from(alt_mm - self.alt_mm) / 1000.0)
    }
}

fn truth(home: &Home, s: &HIL_STATE_QUATERNION_DATA) -> Truth {
    let q = s.attitude_quaternion.map(f64::from);
    let cm = |v: i16| f64::from(v) / 100.0;
    Truth {
        position: home.ned(s.lat, s.lon, s.alt),
        velocity: Vector3::new(cm(s.vx), cm(s.vy), cm(s.vz)),
        attitude: Quaternion::new(q[0], q[1], q[2], q[3]),
        rates: Vector3::new(s.rollspeed, s.pitchspeed, s.yawspeed).map(f64::from),
    }
}

/// The autopilot's `HEARTBEAT`.
fn heartbeat(armed: bool) -> MavMessage {
    let mut mode = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if armed {
        mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_OCTOROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
        base_mode: mode,
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// PX4's request for ground truth on every sample.
fn ask_for_ground_truth() -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        param1: HIL_STATE_QUATERNION_ID as f32,
        param2: 1000.0,
        ..Default::default()
    })
}

/// The controls of one answer: PX4's output i is the model rotor `map[i]`.
fn controls(time_usec: u64, o: &Output, map: &[usize; 8]) -> MavMessage {
    let mut c = HIL_ACTUATOR_CONTROLS_DATA {
        time_usec,
        flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
        mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
        ..Default::default()
    };
    if o.armed {
        c.mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        for (i, &rotor) in map.iter().enumerate() {
            c.controls[i] = o.motors[rotor] as f32;
        }
    }
    MavMessage::HIL_ACTUATOR_CONTROLS(c)
}

/// How the stand-in misbehaves, for the tests of the bridge.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Misbehaviour {
    /// Say nothing until this sensor time, as PX4 does while it boots [s].
    pub boot_s: f64,
    /// Fall silent from this sensor time on [s].
    pub silent_after_s: Option<f64>,
    /// Before every n-th answer, send noise and a damaged copy of it.
    pub garble_every: u32,
}

/// Sends `m` damaged (a payload bit flipped, so its checksum fails) after a
/// few bytes of noise.
fn send_garbled(link: &mut MavLink, m: &MavMessage) -> anyhow::Result<()> {
    use io::mavlink::frame::{write_v2, MAX_FRAME};
    let mut frame = [0u8; MAX_FRAME];
    let header = io::mavlink::MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    let n = write_v2(&mut frame, header, m);
    frame[12] ^= 0x10;
    let deadline = io::clock::after(Duration::from_secs(1));
    link.send_frame(&[0x55, 0x00, 0xFD], deadline)?;
    link.send_frame(&frame[..n], deadline)?;
    Ok(())
}

fn send(link: &mut MavLink, m: &MavMessage) -> anyhow::Result<()> {
    link.send(m, io::clock::after(Duration::from_secs(1)))?;
    Ok(())
}

/// The stand-in between messages.
struct StandIn {
    link: MavLink,
    flight: Flight,
    map: [usize; 8],
    misbehaviour: Misbehaviour,
    home: Option<Home>,
    latest: Option<Truth>,
    last_t: Option<f64>,
    phase: Phase,
    answers: u32,
    /// Whether the last `HIL_GPS` had a fix; `None` before the first.
    gps_fix: Option<bool>,
}

impl StandIn {
    /// Says when the receiver's fix comes and goes, as PX4's `GPS` checks
    /// would, at the last sample's sensor time (`HIL_GPS` is stamped in
    /// Unix time); the stand-in does not fly on it.
    fn gps(&mut self, fix_type: u8) {
        let fixed = fix_type > 0;
        if self.gps_fix.replace(fixed) != Some(fixed) {
            let t = self.last_t.unwrap_or(0.0);
            let what = if fixed { "GPS fix" } else { "GPS fix lost" };
            eprintln!("octohil autopilot: t = {t:.3} s: {what}");
        }
    }

    /// Answers one `HIL_SENSOR` stamped `time_usec`.
    fn sample(&mut self, time_usec: u64) -> anyhow::Result<()> {
        let t = time_usec as f64 / 1e6;
        let m = self.misbehaviour;
        if t < m.boot_s || m.silent_after_s.is_some_and(|after| t >= after) {
            return Ok(());
        }
        let dt = self.last_t.map_or(0.0, |l| (t - l).max(0.0));
        self.last_t = Some(t);
        let out = match &self.latest {
            Some(truth) => self.flight.step(t, dt, truth),
            None => Output {
                armed: false,
                motors: [0.0; 8],
            },
        };
        if self.flight.phase() != self.phase {
            self.phase = self.flight.phase();
            eprintln!("octohil autopilot: t = {t:.3} s: {}", self.phase.as_str());
        }
        let answer = controls(time_usec, &out, &self.map);
        self.answers += 1;
        if m.garble_every > 0 && self.answers.is_multiple_of(m.garble_every) {
            send_garbled(&mut self.link, &answer)?;
        }
        send(&mut self.link, &answer)?;
        // A heartbeat a second of sensor time.
        if time_usec % 1_000_000 <= (dt * 1e6) as u64 {
            send(&mut self.link, &heartbeat(out.armed))?;
        }
        Ok(())
    }
}

/// Flies the mission on `spec` until the simulator closes the link.
pub fn run(
    spec: &MavlinkSpec,
    scenario: &Scenario,
    connect_within: Duration,
    misbehaviour: Misbehaviour,
) -> anyhow::Result<()> {
    let mut link = spec
        .open(End::Board, io::clock::after(connect_within))
        .with_context(|| format!("connecting to the simulator on {spec}"))?;
    // A script waits for this line to find a pseudo-terminal's path.
    println!("autopilot on {}", link.describe());
    let body = &scenario.plant.body;
    let inertia = Vector3::new(
        body.inertia[(0, 0)],
        body.inertia[(1, 1)],
        body.inertia[(2, 2)],
    );
    send(&mut link, &heartbeat(false))?;
    send(&mut link, &ask_for_ground_truth())?;
    let mut s = StandIn {
        link,
        flight: Flight::new(scenario.rotors, body.mass, inertia, scenario.plant.gravity),
        map: scenario.mavlink.motor_map,
        misbehaviour,
        home: None,
        latest: None,
        last_t: None,
        phase: Phase::Waiting,
        answers: 0,
        gps_fix: None,
    };
    loop {
        let r = match s
            .link
            .receive_until(io::clock::after(Duration::from_millis(200)))
        {
            Ok(Some(r)) => r,
            Ok(None) => continue,
            Err(LinkError::Disconnected { .. }) => break,
            Err(e) => return Err(e).context("the simulator's link"),
        };
        match r.message {
            Some(MavMessage::HIL_STATE_QUATERNION(q)) => {
                let h = *s.home.get_or_insert(Home {
                    lat_e7: q.lat,
                    lon_e7: q.lon,
                    alt_mm: q.alt,
                });
                s.latest = Some(truth(&h, &q));
            }
            Some(MavMessage::HIL_SENSOR(m)) if m.id == 0 => s.sample(m.time_usec)?,
            Some(MavMessage::HIL_GPS(g)) => s.gps(g.fix_type),
            _ => {}
        }
    }
    eprintln!(
        "octohil autopilot: the simulator closed the link ({})",
        s.phase.as_str()
    );
    Ok(())
}
