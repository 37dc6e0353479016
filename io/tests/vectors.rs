//! The test vectors of `io/test-vectors.json`: the exact bytes of every
//! octolink message kind, in f64 and f32 where it carries numbers, as a
//! message, as a serial frame, as CAN transfers (classic and FD) and as
//! SLCAN lines. A board author checks an implementation against the file;
//! this test checks the file against the code, both ways: the code encodes
//! each message to the file's bytes, and decodes the file's bytes (every
//! framing) back to the message. So the file cannot drift from the code.
//!
//! `OCTOHIL_WRITE_VECTORS=1 cargo test -p io --test vectors` rewrites the
//! file from the code (then review the diff: it is the protocol changing).

use std::path::PathBuf;

use io::link::can::{split_message, CanKind, Reassembler, BOARD_NODE, HOST_NODE};
use io::link::message::{Hello, HelloAck, HelloStatus, VERSION};
use io::link::serial::{encode_frame, FrameDecoder, MAX_ENCODED_FRAME};
use io::link::slcan::{self, Line, LineDecoder, MAX_LINE};
use io::link::{Body, Message, Precision, Role, StateBody, TimeBlock, WrenchBody};
use serde_json::{json, Value};

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex"))
        .collect()
}

/// Host to board, or board to host: it fixes the CAN node ids.
#[derive(Clone, Copy)]
enum Direction {
    ToBoard,
    ToHost,
}

fn state(precision: Precision, true_state: bool, fallback: bool) -> Message {
    Message {
        cycle: 7,
        precision,
        fallback,
        body: Body::State(StateBody {
            time: TimeBlock {
                rx_ns: 1_000_000_123,
                tx_ns: 1_000_050_456,
            },
            position: [1.5, -2.25, 20.0],
            attitude: [0.5, 0.5, -0.5, 0.5],
            velocity: [0.125, 0.0, -3.0],
            angular_velocity: [0.0, 0.25, -0.125],
            true_state,
        }),
    }
}

fn wrench(precision: Precision, extended: bool) -> Message {
    Message {
        cycle: 7,
        precision,
        fallback: false,
        body: Body::Wrench(WrenchBody {
            time: TimeBlock {
                rx_ns: 2_000_000_000,
                tx_ns: 2_000_012_500,
            },
            wrench: [0.5, -0.25, 12.5, 0.0, 0.0009765625, -0.001953125],
            extended: extended.then_some((
                [0.5, -0.25, 130.0, 0.0, 0.0009765625, -2.5],
                [0.125, 0.0, -1.0, 0.0, 0.0, 3.0],
            )),
        }),
    }
}

fn hello(precision: Precision) -> Hello {
    Hello {
        version: VERSION,
        role: Role::Controller,
        precision,
        rate_mhz: 1_000_000,
        planned_cycles: 20_000,
        session: 0x1234_5678,
    }
}

/// Every vector: a name, its direction and the message.
fn messages() -> Vec<(String, Direction, Message)> {
    let mut v = vec![
        (
            "hello_f64".to_string(),
            Direction::ToBoard,
            Message::outside_cycles(Body::Hello(hello(Precision::F64))),
        ),
        (
            "hello_f32".to_string(),
            Direction::ToBoard,
            Message::outside_cycles(Body::Hello(hello(Precision::F32))),
        ),
        (
            "hello_ack_accepted".to_string(),
            Direction::ToHost,
            Message::outside_cycles(Body::HelloAck(HelloAck::answering(
                &hello(Precision::F64),
                Role::Controller,
                HelloStatus::Accepted,
            ))),
        ),
        (
            "hello_ack_refused_rate".to_string(),
            Direction::ToHost,
            Message::outside_cycles(Body::HelloAck(HelloAck::answering(
                &hello(Precision::F32),
                Role::Controller,
                HelloStatus::Rate,
            ))),
        ),
    ];
    for (p, name) in [(Precision::F64, "f64"), (Precision::F32, "f32")] {
        v.push((
            format!("state_{name}"),
            Direction::ToBoard,
            state(p, false, false),
        ));
        v.push((
            format!("state_fallback_{name}"),
            Direction::ToBoard,
            state(p, false, true),
        ));
        v.push((
            format!("state_true_{name}"),
            Direction::ToHost,
            state(p, true, false),
        ));
        v.push((
            format!("wrench_{name}"),
            Direction::ToHost,
            wrench(p, false),
        ));
        v.push((
            format!("wrench_extended_{name}"),
            Direction::ToHost,
            wrench(p, true),
        ));
    }
    v.extend([
        (
            "heartbeat".to_string(),
            Direction::ToBoard,
            Message::outside_cycles(Body::Heartbeat {
                clock_ns: 3_000_000_000,
                status: 1,
            }),
        ),
        (
            "time_sync".to_string(),
            Direction::ToBoard,
            Message {
                cycle: 2,
                ..Message::outside_cycles(Body::TimeSync { t1: 4_000_000_000 })
            },
        ),
        (
            "time_sync_reply".to_string(),
            Direction::ToHost,
            Message {
                cycle: 2,
                ..Message::outside_cycles(Body::TimeSyncReply {
                    t1: 4_000_000_000,
                    t2: 9_000_000_100,
                    t3: 9_000_000_900,
                })
            },
        ),
        (
            "bye_complete".to_string(),
            Direction::ToBoard,
            Message::outside_cycles(Body::Bye { reason: 0 }),
        ),
    ]);
    v
}

/// The CAN frames of `m` as `{"id", "data"}`, and the SLCAN lines of the
/// classic frames.
fn can(m: &Message, kind: CanKind, dir: Direction) -> (Vec<Value>, Vec<String>) {
    let (source, destination) = match dir {
        Direction::ToBoard => (HOST_NODE, BOARD_NODE),
        Direction::ToHost => (BOARD_NODE, HOST_NODE),
    };
    let (mut frames, mut lines) = (Vec::new(), Vec::new());
    split_message(m, kind, source, destination, |id, data| {
        frames.push(json!({"id": format!("{id:08x}"), "data": hex(data)}));
        let mut line = [0u8; MAX_LINE];
        if let Some(n) = slcan::encode_frame(id, data, &mut line) {
            lines.push(String::from_utf8_lossy(&line[..n]).replace('\r', "\\r"));
        }
    })
    .expect("encodes");
    (frames, lines)
}

/// The message's fields, as a board author reads them.
fn describe(m: &Message) -> Value {
    use io::link::message::flags;
    let f = m.flags();
    let names: Vec<&str> = [
        (flags::F32, "F32"),
        (flags::TRUE_STATE, "TRUE_STATE"),
        (flags::FALLBACK, "FALLBACK"),
        (flags::EXTENDED, "EXTENDED"),
    ]
    .iter()
    .filter(|(bit, _)| f & bit != 0)
    .map(|(_, n)| *n)
    .collect();
    let role = |r: Role| match r {
        Role::Controller => json!({"value": 1, "name": "controller"}),
        Role::Plant => json!({"value": 2, "name": "plant"}),
    };
    let (kind, body) = match &m.body {
        Body::Hello(h) => (
            (1, "HELLO"),
            json!({"version": h.version, "role": role(h.role), "precision_bytes": h.precision.width(),
                   "rate_mhz": h.rate_mhz, "planned_cycles": h.planned_cycles, "session": h.session}),
        ),
        Body::HelloAck(a) => (
            (2, "HELLO_ACK"),
            json!({"version": a.version, "role": role(a.role), "precision_bytes": a.precision.width(),
                   "session": a.session, "status": {"value": a.status.to_u8(), "name": format!("{:?}", a.status)}}),
        ),
        Body::State(s) => (
            (3, "STATE"),
            json!({"rx_ns": s.time.rx_ns, "tx_ns": s.time.tx_ns, "position_m": s.position,
                   "attitude_wxyz": s.attitude, "velocity_body_mps": s.velocity,
                   "angular_velocity_body_radps": s.angular_velocity}),
        ),
        Body::Wrench(w) => {
            let mut b = json!({"rx_ns": w.time.rx_ns, "tx_ns": w.time.tx_ns, "wrench": w.wrench});
            if let Some((u, s)) = w.extended {
                b["unsaturated"] = json!(u);
                b["surface"] = json!(s);
            }
            ((4, "WRENCH"), b)
        }
        Body::Heartbeat { clock_ns, status } => (
            (5, "HEARTBEAT"),
            json!({"clock_ns": clock_ns, "status": status}),
        ),
        Body::TimeSync { t1 } => ((6, "TIME_SYNC"), json!({"t1": t1})),
        Body::TimeSyncReply { t1, t2, t3 } => (
            (7, "TIME_SYNC_REPLY"),
            json!({"t1": t1, "t2": t2, "t3": t3}),
        ),
        Body::Bye { reason } => ((8, "BYE"), json!({"reason": reason})),
    };
    json!({"kind": kind.0, "kind_name": kind.1, "flags": names, "cycle": m.cycle, "body": body})
}

/// The vector of one message, from the code.
fn vector(name: &str, dir: Direction, m: &Message) -> Value {
    let mut raw = [0u8; 256];
    let n = m.encode(&mut raw).expect("encodes");
    let mut frame = [0u8; MAX_ENCODED_FRAME];
    let f = encode_frame(m, &mut frame).expect("frames");
    let (classic, slcan_lines) = can(m, CanKind::Classic, dir);
    let (fd, _) = can(m, CanKind::Fd, dir);
    json!({
        "name": name,
        "direction": match dir { Direction::ToBoard => "host to board", Direction::ToHost => "board to host" },
        "message": describe(m),
        "message_hex": hex(&raw[..n]),
        "serial_frame_hex": hex(&frame[..f]),
        "can_classic": classic,
        "can_fd": fd,
        "slcan_lines": slcan_lines,
    })
}

/// The worked attitude example: a quarter turn about body z.
fn attitude() -> Value {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    json!({
        "about": "q_{B/I} is a Hamilton quaternion (w, x, y, z) with w >= 0 that rotates body axes into inertial ones: v_I = R(q) v_B, and the body velocity a STATE carries is v_B = R(q)^T v_I",
        "q_wxyz": [h, 0.0, 0.0, h],
        "R_rows": [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        "velocity_body_mps": [1.0, 0.0, 0.0],
        "velocity_inertial_mps": [0.0, 1.0, 0.0],
    })
}

fn generated() -> Value {
    let vectors: Vec<Value> = messages()
        .iter()
        .map(|(name, dir, m)| vector(name, *dir, m))
        .collect();
    json!({
        "about": "octolink v1 test vectors (io/PROTOCOL.md). Bytes are lowercase hex; CAN ids are 29-bit, as 8 hex digits; SLCAN lines end in \\r (written here as the two characters backslash r). Regenerate with OCTOHIL_WRITE_VECTORS=1 cargo test -p io --test vectors.",
        "version": VERSION,
        "host_node": HOST_NODE,
        "board_node": BOARD_NODE,
        "vectors": vectors,
        "attitude": attitude(),
    })
}

fn file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("test-vectors.json")
}

fn on_file() -> Value {
    if std::env::var("OCTOHIL_WRITE_VECTORS").as_deref() == Ok("1") {
        let text = serde_json::to_string_pretty(&generated()).expect("json") + "\n";
        std::fs::write(file(), text).expect("write the vectors");
    }
    let text = std::fs::read_to_string(file()).expect("io/test-vectors.json exists");
    serde_json::from_str(&text).expect("the vectors file is JSON")
}

#[test]
fn the_code_encodes_every_message_to_the_files_bytes() {
    let file = on_file();
    let code = generated();
    let (a, b) = (
        file["vectors"].as_array().expect("vectors"),
        code["vectors"].as_array().expect("vectors"),
    );
    assert_eq!(a.len(), b.len(), "as many vectors as messages");
    for (f, c) in a.iter().zip(b) {
        assert_eq!(f, c, "vector {}", c["name"]);
    }
    assert_eq!(
        file, code,
        "the rest of the file (attitude, nodes, version)"
    );
}

#[test]
fn the_files_bytes_decode_to_the_message_in_every_framing() {
    let file = on_file();
    let wanted = messages();
    for (v, (name, _, m)) in file["vectors"]
        .as_array()
        .expect("vectors")
        .iter()
        .zip(&wanted)
    {
        assert_eq!(v["name"], name.as_str());
        let raw = unhex(v["message_hex"].as_str().expect("hex"));
        assert_eq!(Message::decode(&raw).as_ref(), Ok(m), "{name}: message");
        // Serial: the frame through the byte-at-a-time decoder.
        let mut d = FrameDecoder::new();
        let got: Vec<_> = unhex(v["serial_frame_hex"].as_str().expect("hex"))
            .into_iter()
            .filter_map(|b| d.push(b))
            .collect();
        assert_eq!(got, [Ok(*m)], "{name}: serial frame");
        // CAN, classic and FD: the frames through a reassembler.
        for key in ["can_classic", "can_fd"] {
            let mut r = Reassembler::new();
            let got: Vec<_> = v[key]
                .as_array()
                .expect("frames")
                .iter()
                .filter_map(|f| r.push(&unhex(f["data"].as_str().expect("data"))))
                .collect();
            assert_eq!(got, [Ok(*m)], "{name}: {key}");
        }
        // SLCAN: each line parses to the classic frame beside it.
        let lines = v["slcan_lines"].as_array().expect("lines");
        let classic = v["can_classic"].as_array().expect("frames");
        assert_eq!(lines.len(), classic.len());
        for (line, frame) in lines.iter().zip(classic) {
            let text = line.as_str().expect("line").replace("\\r", "\r");
            let mut d = LineDecoder::new();
            let parsed: Vec<_> = text.bytes().filter_map(|b| d.push(b)).collect();
            let data = unhex(frame["data"].as_str().expect("data"));
            let id = u32::from_str_radix(frame["id"].as_str().expect("id"), 16).expect("id");
            let mut bytes = [0u8; 8];
            bytes[..data.len()].copy_from_slice(&data);
            assert_eq!(
                parsed,
                [Ok(Line::Frame {
                    id,
                    extended: true,
                    len: data.len() as u8,
                    data: bytes
                })],
                "{name}: SLCAN line {text:?}"
            );
        }
    }
}
