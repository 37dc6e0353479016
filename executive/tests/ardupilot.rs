//! ArduPilot SITL's JSON backend against the real run: `octohil run --afap`
//! with `--controller-link ardupilot+udp:127.0.0.1:PORT`, and this test
//! playing ArduPilot over loopback UDP with `io::ardupilot::ArdupilotClient`
//! (servo packets out, one JSON state back per packet, as SIM_JSON does).
//! One run goes through every phase, to keep the processes few: at rest,
//! a repeated frame, a servo packet lost, a reply lost, lift, a roll, and a
//! landing.

mod common;

use std::time::Duration;

use io::ardupilot::{ArdupilotClient, PhysicsState, ServoPacket};

use common::{spawn_until, temp};

const RATE_HZ: f64 = 400.0;
/// Frames the run lasts (6 s).
const CYCLES: u32 = 2400;

fn free_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

fn deadline(after: Duration) -> u64 {
    io::clock::after(after)
}

/// ArduPilot's side: the frame count it is on, its servo outputs.
struct Ardupilot {
    client: ArdupilotClient,
    frame: u32,
}

impl Ardupilot {
    fn packet(&self, pwm16: [u16; 8]) -> ServoPacket {
        let mut pwm = [0u16; 32];
        pwm[..8].copy_from_slice(&pwm16);
        ServoPacket {
            frame_rate: RATE_HZ as u16,
            frame_count: self.frame,
            channels: 16,
            pwm,
        }
    }

    /// Sends this frame's packet and takes the reply (none within `wait`:
    /// `None`).
    fn exchange(&mut self, pwm: [u16; 8], wait: Duration) -> Option<PhysicsState> {
        let p = self.packet(pwm);
        self.client.send(&p).expect("the packet is sent");
        self.client
            .receive_until(deadline(wait))
            .expect("a reply that decodes")
    }

    /// One frame: its packet out, its state back, the count moved on.
    fn step(&mut self, pwm: [u16; 8]) -> PhysicsState {
        let s = self
            .exchange(pwm, Duration::from_secs(5))
            .unwrap_or_else(|| panic!("no reply to frame {}", self.frame));
        self.frame += 1;
        s
    }
}

fn all(us: u16) -> [u16; 8] {
    [us; 8]
}

const PERIOD: f64 = 1.0 / RATE_HZ;

/// `octohil run --afap` in free flight with ArduPilot on `port`, once it
/// has bound the port and waits for the first packet.
fn start_run(port: u16) -> std::process::Child {
    let config = temp("ardupilot.toml");
    std::fs::write(
        &config,
        format!(
            "[scenario]\nkind = \"free\"\nrate_hz = {RATE_HZ:.1}\nduration_s = {:.1}\n",
            f64::from(CYCLES) / RATE_HZ
        ),
    )
    .expect("config written");
    let link = format!("ardupilot+udp:127.0.0.1:{port}");
    let config = config.display().to_string();
    let (run, _) = spawn_until(
        &[
            "run",
            "--afap",
            "--json",
            "--quiet",
            "--config",
            &config,
            "--controller-link",
            &link,
        ],
        |line| line.contains("waiting for ArduPilot"),
    );
    run
}

/// At rest on the ground for 100 frames: -g on FRD z, the position held,
/// one period a frame. The last state.
fn at_rest(ap: &mut Ardupilot) -> PhysicsState {
    let noise = plant::sensors::SensorNoise::MEMS;
    let first = ap.step(all(1000));
    assert_eq!(first.timestamp_s, 0.0);
    let mut last = first;
    for _ in 1..100 {
        last = ap.step(all(1000));
        assert!(
            (last.accel_body_mps2[2] + 9.81).abs() < 6.0 * noise.accel_mps2,
            "{last:?}"
        );
        assert!(
            last.position_ned_m.iter().all(|p| p.abs() < 1e-9),
            "{last:?}"
        );
    }
    assert!(
        (last.timestamp_s - 99.0 * PERIOD).abs() < 1e-12,
        "{}",
        last.timestamp_s
    );
    last
}

/// A repeated frame, a servo packet lost and a reply lost, after `last`.
fn repeats_and_losses(ap: &mut Ardupilot, last: &PhysicsState) -> PhysicsState {
    // A repeated frame is answered with the same state: nothing steps.
    ap.frame -= 1;
    let again = ap.step(all(1000));
    assert_eq!(
        &again, last,
        "the repeat's answer is the state already sent"
    );
    let next = ap.step(all(1000));
    assert!((next.timestamp_s - last.timestamp_s - PERIOD).abs() < 1e-12);

    // A servo packet lost on the way: ArduPilot waits; the run sends its
    // state again after [ardupilot] resend_after_s (0.25 s), well before
    // ArduPilot's own 1-s resend, and ArduPilot takes it as its reply.
    let resent = ap
        .client
        .receive_until(deadline(Duration::from_secs(2)))
        .expect("a reply that decodes")
        .expect("the run sends the state again after a silence");
    assert_eq!(resent, next);
    ap.frame += 1; // ArduPilot accepted it: its count moves on, skipping one.
    let after_loss = ap.step(all(1000));
    assert!((after_loss.timestamp_s - next.timestamp_s - PERIOD).abs() < 1e-12);

    // A reply lost on the way: ArduPilot sends the same packet again.
    let first_reply = ap
        .exchange(all(1000), Duration::from_secs(2))
        .expect("the first reply came");
    let repeat = ap.step(all(1000));
    assert_eq!(repeat, first_reply);
    repeat
}

/// Lift, a roll with the sign of OCTAQUAD X, then a landing that stops on
/// the ground by the run's last cycle.
fn lift_roll_land(ap: &mut Ardupilot, mut s: PhysicsState) {
    // Half command on every motor: 8 x 3.0 N against 12.6 N, it climbs.
    for _ in 0..100 {
        s = ap.step(all(1500));
    }
    assert!(
        s.position_ned_m[2] < -0.2,
        "climbed to {:?}",
        s.position_ned_m
    );
    assert!(s.velocity_ned_mps[2] < -1.0, "{:?}", s.velocity_ned_mps);

    // More thrust on the left (ArduPilot's motors 2, 3, 5, 8): it rolls
    // right, FRD roll rate positive, as OCTAQUAD X's roll factors say.
    let mut differential = all(1460);
    for m in [2, 3, 5, 8] {
        differential[m - 1] = 1540;
    }
    for _ in 0..20 {
        s = ap.step(differential);
    }
    assert!(s.gyro_radps[0] > 0.5, "roll rate {:?}", s.gyro_radps);
    assert!(
        s.gyro_radps[1].abs() < 0.2 * s.gyro_radps[0],
        "{:?}",
        s.gyro_radps
    );

    // Back to 1000 us: it falls, lands on its gear and stops there.
    let last_cycle = f64::from(CYCLES - 1) * PERIOD;
    while s.timestamp_s < last_cycle - 1e-9 {
        s = ap.step(all(1000));
    }
    assert!(
        s.position_ned_m[2].abs() < 1e-3,
        "ended at {:?}",
        s.position_ned_m
    );
    let speed = s.velocity_ned_mps.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(speed < 1e-3, "still moving at {speed} m/s");
    // The last packet answers the last cycle; then the run is done.
    let _ = ap.exchange(all(1000), Duration::from_secs(1));
}

#[test]
fn ardupilot_over_its_json_backend_rests_lifts_rolls_lands_and_survives_lost_datagrams() {
    let port = free_port();
    let run = start_run(port);
    let mut ap = Ardupilot {
        client: ArdupilotClient::connect(&format!("127.0.0.1:{port}")).expect("a client socket"),
        frame: 0,
    };
    let last = at_rest(&mut ap);
    let s = repeats_and_losses(&mut ap, &last);
    lift_roll_land(&mut ap, s);

    let out = run.wait_with_output().expect("the run ends");
    assert!(out.status.success(), "{:?}", out.status);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("run --json");
    let a = &json["ardupilot"];
    assert_eq!(a["repeated"], 2, "{a}");
    assert_eq!(a["lost"], 1, "{a}");
    assert_eq!(a["resent"], 1, "{a}");
    assert_eq!(a["garbled"], 0, "{a}");
    assert_eq!(a["channels"], 16, "{a}");
    assert_eq!(json["misses"]["fallback_applied"], 0, "{json}");
    assert_eq!(json["cycles"], u64::from(CYCLES), "{json}");
}
