//! The ArduPilot JSON link over real loopback UDP: a servo packet from
//! ArduPilot's end to the engine, garbage in between counted and skipped,
//! and the engine's JSON reply back to the packet's sender.

use std::net::UdpSocket;
use std::time::Duration;

use io::ardupilot::{
    ArdupilotClient, ArdupilotLink, ArdupilotSpec, PacketError, PhysicsState, ReplyBuffer,
    ServoPacket, SERVO_MAGIC_32,
};
use io::clock::{after, monotonic_ns};

fn loopback() -> ArdupilotLink {
    let spec: ArdupilotSpec = "ardupilot+udp:127.0.0.1:0".parse().expect("spec");
    ArdupilotLink::bind(&spec).expect("binds loopback")
}

fn client_of(link: &ArdupilotLink) -> ArdupilotClient {
    let to = link.local_addr().expect("bound").to_string();
    ArdupilotClient::connect(&to).expect("connects")
}

fn servos(frame_count: u32, channels: u8) -> ServoPacket {
    let mut pwm = [0u16; 32];
    for (i, p) in pwm.iter_mut().take(usize::from(channels)).enumerate() {
        *p = 1100 + 10 * i as u16;
    }
    ServoPacket {
        frame_rate: 1200,
        frame_count,
        channels,
        pwm,
    }
}

/// The next servo packet `link` takes, within two seconds.
fn next_packet(link: &mut ArdupilotLink) -> ServoPacket {
    link.receive_until(after(Duration::from_secs(2)))
        .expect("up")
        .expect("the packet arrives")
}

fn state(t: f64) -> PhysicsState {
    PhysicsState {
        timestamp_s: t,
        gyro_radps: [0.01, -0.02, 1e-7],
        accel_body_mps2: [0.1, -0.05, -9.80665],
        position_ned_m: [1.5, -2.25, -10.0],
        velocity_ned_mps: [0.5, 0.0, -0.0],
        quaternion: [0.996_194_698_091_745_5, 0.0, 0.0, 0.087_155_742_747_658_17],
    }
}

#[test]
fn a_servo_packet_goes_in_and_the_state_comes_back_to_its_sender() {
    let mut link = loopback();
    assert!(
        link.describe().contains("ArduPilot JSON"),
        "{}",
        link.describe()
    );
    assert!(
        link.describe().contains("127.0.0.1:"),
        "{}",
        link.describe()
    );
    let mut client = client_of(&link);

    // Nobody has sent yet: nothing to reply to, and nothing arrives.
    assert!(!link.reply(b"\n{}\n").expect("no error"));
    assert_eq!(link.peer(), None);
    let start = monotonic_ns();
    let deadline = after(Duration::from_millis(30));
    assert!(link.receive_until(deadline).expect("up").is_none());
    assert!(monotonic_ns() >= deadline && monotonic_ns() - start < 2_000_000_000);
    assert!(link.receive_until(0).expect("up").is_none(), "a poll");

    // Garbage from the client and from a stranger, then a real packet.
    client.send_bytes(b"hello").expect("sent");
    let mut wrong_magic = [0u8; 72];
    servos(1, 32).encode(&mut wrong_magic);
    wrong_magic[..2].copy_from_slice(&0x4242u16.to_le_bytes());
    client.send_bytes(&wrong_magic).expect("sent");
    let stranger = UdpSocket::bind("127.0.0.1:0").expect("a socket");
    stranger
        .send_to(&[0u8; 40], link.local_addr().expect("bound"))
        .expect("sent");
    let packet = servos(7, 16);
    client.send(&packet).expect("sent");

    let got = next_packet(&mut link);
    assert_eq!(got, packet);
    assert_eq!(got.frame_count, 7);
    assert_eq!(&got.pwm[..3], &[1100, 1110, 1120]);
    assert_eq!(link.garbled(), 3);
    assert!(matches!(
        link.last_garble(),
        Some(PacketError::Magic { .. })
    ));
    assert_eq!(link.peer(), client.local_addr());

    let mut out = ReplyBuffer::default();
    let reply = state(0.0025).encode(&mut out).expect("finite");
    assert!(link.reply(reply).expect("sent"));
    assert_eq!(link.dropped_sends(), 0);
    let back = client
        .receive_until(after(Duration::from_secs(2)))
        .expect("a good reply")
        .expect("the reply arrives");
    assert_eq!(back, state(0.0025));
    assert_eq!(back.velocity_ned_mps[2].to_bits(), (-0.0f64).to_bits());

    // A 32-channel packet the same way; nothing more is queued for either.
    let packet = servos(8, 32);
    client.send(&packet).expect("sent");
    let got = next_packet(&mut link);
    assert_eq!((got.channels, got.pwm[31]), (32, 1100 + 310));
    assert!(link.receive_until(0).expect("up").is_none());
    assert!(client
        .receive_until(after(Duration::from_millis(20)))
        .expect("up")
        .is_none());
    assert_eq!(link.garbled(), 3);
    assert_ne!(SERVO_MAGIC_32, 0x4242);
}

#[test]
fn a_reply_that_does_not_decode_is_an_error_at_the_client() {
    let mut link = loopback();
    let mut client = client_of(&link);
    client.send(&servos(0, 16)).expect("sent");
    link.receive_until(after(Duration::from_secs(2)))
        .expect("up")
        .expect("the packet arrives");
    assert!(link.reply(b"\n{\"timestamp\":NaN}\n").expect("sent"));
    let e = client
        .receive_until(after(Duration::from_secs(2)))
        .expect_err("not a reply");
    assert!(matches!(e, io::ardupilot::ArdupilotError::Reply(_)), "{e}");
}

#[test]
fn a_busy_port_is_an_open_error_naming_the_address() {
    let link = loopback();
    let addr = link.local_addr().expect("bound").to_string();
    let spec = ArdupilotSpec { addr: addr.clone() };
    let e = ArdupilotLink::bind(&spec).err().expect("the port is taken");
    assert!(e.to_string().contains(&addr), "{e}");
}
