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

use io::link::can::{split_message, CanKind, Reassembler, TransferError, BOARD_NODE, HOST_NODE};
use io::link::message::{Hello, HelloAck, HelloStatus, VERSION};
use io::link::serial::{
    encode_damaged_frame, encode_frame, frame_bytes, FrameCounts, FrameDecoder, FrameError,
    MAX_ENCODED_FRAME,
};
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

/// The wrench a host sends a plant board: the one applied over the cycle
/// before, sent first (so `rx_ns` is 0).
fn wrench_to_plant(precision: Precision, fallback: bool) -> Message {
    Message {
        cycle: 7,
        precision,
        fallback,
        body: Body::Wrench(WrenchBody {
            time: TimeBlock {
                rx_ns: 0,
                tx_ns: 5_000_000_250,
            },
            wrench: [0.0, 0.125, 12.5, -0.0009765625, 0.0, 0.5],
            extended: None,
        }),
    }
}

fn outside(body: Body) -> Message {
    Message::outside_cycles(body)
}

type Vector = (String, Direction, Message);

/// Every vector: a name, its direction and the message.
fn messages() -> Vec<Vector> {
    let mut v = handshake();
    v.extend(cycles());
    v.extend(outside_the_cycles());
    v
}

/// The handshake's vectors.
fn handshake() -> Vec<Vector> {
    vec![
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
            "hello_plant_f64".to_string(),
            Direction::ToBoard,
            outside(Body::Hello(Hello {
                role: Role::Plant,
                ..hello(Precision::F64)
            })),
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
            // A board may mark its ack F32 when f32 was asked.
            "hello_ack_accepted_f32_flag".to_string(),
            Direction::ToHost,
            Message {
                precision: Precision::F32,
                ..outside(Body::HelloAck(HelloAck::answering(
                    &hello(Precision::F32),
                    Role::Controller,
                    HelloStatus::Accepted,
                )))
            },
        ),
        (
            // A plant board asked to be the controller: its own role, 2.
            "hello_ack_refused_role".to_string(),
            Direction::ToHost,
            outside(Body::HelloAck(HelloAck::answering(
                &hello(Precision::F64),
                Role::Plant,
                HelloStatus::Role,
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
    ]
}

/// The cycles' vectors, in both precisions.
fn cycles() -> Vec<Vector> {
    let mut v = Vec::new();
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
        v.push((
            format!("wrench_to_plant_{name}"),
            Direction::ToBoard,
            wrench_to_plant(p, false),
        ));
        v.push((
            format!("wrench_to_plant_fallback_{name}"),
            Direction::ToBoard,
            wrench_to_plant(p, true),
        ));
    }
    v
}

/// The vectors of the messages outside the cycles, the handshake's aside.
fn outside_the_cycles() -> Vec<Vector> {
    vec![
        (
            "heartbeat".to_string(),
            Direction::ToBoard,
            Message::outside_cycles(Body::Heartbeat {
                clock_ns: 3_000_000_000,
                status: 1,
            }),
        ),
        (
            "heartbeat_idle".to_string(),
            Direction::ToHost,
            outside(Body::Heartbeat {
                clock_ns: 6_000_000_000,
                status: 0,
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
        (
            "bye_stopped".to_string(),
            Direction::ToBoard,
            outside(Body::Bye { reason: 1 }),
        ),
        (
            "bye_error".to_string(),
            Direction::ToHost,
            outside(Body::Bye { reason: 2 }),
        ),
    ]
}

/// The message of the vector `name`.
fn named(name: &str) -> (Direction, Message) {
    messages()
        .into_iter()
        .find(|(n, _, _)| n == name)
        .map(|(_, d, m)| (d, m))
        .unwrap_or_else(|| panic!("no vector {name}"))
}

fn serial_frame(m: &Message) -> Vec<u8> {
    let mut frame = [0u8; MAX_ENCODED_FRAME];
    let n = encode_frame(m, &mut frame).expect("frames");
    frame[..n].to_vec()
}

/// What a serial decoder makes of `bytes`: each frame's result by name.
fn serial_results(bytes: &[u8]) -> (Vec<String>, FrameCounts) {
    let mut d = FrameDecoder::new();
    let results = bytes
        .iter()
        .filter_map(|&b| d.push(b))
        .map(|r| match r {
            Ok(_) => "ok",
            Err(FrameError::Oversize) => "oversize",
            Err(FrameError::Framing) => "framing",
            Err(FrameError::Crc) => "crc",
            Err(FrameError::Malformed(_)) => "malformed",
        })
        .map(str::to_string)
        .collect();
    (results, d.counts())
}

/// What one reassembler makes of `frames` (data only): each ended
/// transfer's or broken frame's result by name, and the counts it maps to.
fn can_results(frames: &[Vec<u8>]) -> (Vec<String>, FrameCounts) {
    let mut r = Reassembler::new();
    let mut counts = FrameCounts::default();
    let results = frames
        .iter()
        .filter_map(|f| r.push(f))
        .map(|x| match x {
            Ok(_) => {
                counts.ok += 1;
                "ok"
            }
            Err(e) => {
                counts.reject_transfer(e);
                match e {
                    TransferError::Empty => "empty",
                    TransferError::OutOfOrder => "out_of_order",
                    TransferError::Toggle => "toggle",
                    TransferError::TransferId => "transfer_id",
                    TransferError::TooLong => "too_long",
                    TransferError::Crc => "crc",
                    TransferError::Malformed(_) => "malformed",
                }
            }
        })
        .map(str::to_string)
        .collect();
    (results, counts)
}

fn counts_json(c: &FrameCounts) -> Value {
    json!({"ok": c.ok, "crc": c.crc, "framing": c.framing, "oversize": c.oversize, "malformed": c.malformed})
}

/// Damaged input: (name, what it is, the input as serial bytes or CAN
/// frames, the good message after it, and the results a decoder must
/// report, by hand: the code is held to them).
struct Damaged {
    name: &'static str,
    about: &'static str,
    input: Input,
    then: &'static str,
    results: &'static [&'static str],
}

enum Input {
    Serial(Vec<u8>),
    /// Classic CAN frames (id, data), host to board.
    Can(Vec<(u32, Vec<u8>)>),
}

fn classic_frames(m: &Message) -> Vec<(u32, Vec<u8>)> {
    let mut frames = Vec::new();
    split_message(m, CanKind::Classic, HOST_NODE, BOARD_NODE, |id, data| {
        frames.push((id, data.to_vec()));
    })
    .expect("splits");
    frames
}

fn damaged() -> Vec<Damaged> {
    let (_, state) = named("state_f64");
    let (_, heartbeat) = named("heartbeat");
    let (_, to_plant) = named("wrench_to_plant_f64");
    let mut flipped = [0u8; MAX_ENCODED_FRAME];
    let n = encode_damaged_frame(&state, &mut flipped).expect("frames");
    let mut cut = serial_frame(&to_plant);
    // Five bytes lost on the line just before the delimiter.
    cut.drain(cut.len() - 6..cut.len() - 1);
    let mut short = [0u8; 64];
    let mut raw = [0u8; 64];
    let len = heartbeat.encode(&mut raw).expect("encodes");
    let k = frame_bytes(&raw[..len - 1], &mut short).expect("frames");
    let mut lost = classic_frames(&to_plant);
    lost.remove(1);
    let mut bad_crc = classic_frames(&to_plant);
    bad_crc[2].1[3] ^= 0x10;
    vec![
        Damaged {
            name: "serial_crc_flipped",
            about: "state_f64's frame with bit 0 of its CRC-32C flipped (re-encoded, so the COBS is valid)",
            input: Input::Serial(flipped[..n].to_vec()),
            then: "heartbeat",
            results: &["crc", "ok"],
        },
        Damaged {
            name: "serial_truncated_frame",
            about: "wrench_to_plant_f64's frame with the 5 bytes before its delimiter lost on the line: its last COBS code then points past the end",
            input: Input::Serial(cut),
            then: "heartbeat",
            results: &["framing", "ok"],
        },
        Damaged {
            name: "serial_truncated_message",
            about: "a heartbeat one byte short, framed with a CRC-32C of its own (a sender's bug): the CRC holds, the length is wrong",
            input: Input::Serial(short[..k].to_vec()),
            then: "heartbeat",
            results: &["malformed", "ok"],
        },
        Damaged {
            name: "serial_too_short",
            about: "a frame of three bytes: fewer than the 4 of a CRC after COBS",
            input: Input::Serial(vec![0x04, 0x11, 0x22, 0x33, 0x00]),
            then: "heartbeat",
            results: &["framing", "ok"],
        },
        Damaged {
            name: "can_classic_frame_lost",
            about: "wrench_to_plant_f64's classic transfer without its second frame: the third repeats the first's toggle (the transfer is dropped), and each later frame continues no transfer",
            input: Input::Can(lost),
            then: "wrench_to_plant_f64",
            results: &[
                "toggle", "out_of_order", "out_of_order", "out_of_order", "out_of_order",
                "out_of_order", "out_of_order", "out_of_order", "out_of_order", "ok",
            ],
        },
        Damaged {
            name: "can_classic_transfer_crc",
            about: "wrench_to_plant_f64's classic transfer with one bit flipped in its third frame: every frame is in order, the transfer's CRC-16 fails",
            input: Input::Can(bad_crc),
            then: "wrench_to_plant_f64",
            results: &["crc", "ok"],
        },
    ]
}

/// A damaged input's vector, its results from the code.
fn damaged_vector(d: &Damaged) -> Value {
    let (_, then) = named(d.then);
    let (mut input, results, counts) = match &d.input {
        Input::Serial(bytes) => {
            let mut all = bytes.clone();
            all.extend(serial_frame(&then));
            let (results, counts) = serial_results(&all);
            (
                json!({"serial_hex": hex(bytes), "then_serial_hex": hex(&serial_frame(&then))}),
                results,
                counts,
            )
        }
        Input::Can(frames) => {
            let then_frames = classic_frames(&then);
            let data: Vec<Vec<u8>> = frames
                .iter()
                .chain(&then_frames)
                .map(|(_, d)| d.clone())
                .collect();
            let (results, counts) = can_results(&data);
            let as_json = |fs: &[(u32, Vec<u8>)]| -> Vec<Value> {
                fs.iter()
                    .map(|(id, d)| json!({"id": format!("{id:08x}"), "data": hex(d)}))
                    .collect()
            };
            (
                json!({"can_classic": as_json(frames), "then_can_classic": as_json(&then_frames)}),
                results,
                counts,
            )
        }
    };
    assert_eq!(results, d.results, "{}: what the decoder reports", d.name);
    input["name"] = json!(d.name);
    input["about"] = json!(d.about);
    input["then"] = json!(d.then);
    input["results"] = json!(results);
    input["counts"] = counts_json(&counts);
    input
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
        "about": "octolink v1 test vectors (io/PROTOCOL.md). Bytes are lowercase hex; CAN ids are 29-bit, as 8 hex digits; SLCAN lines end in \\r (written here as the two characters backslash r). `damaged` is input a receiver must refuse, each with the results its decoder reports (one per frame, or per CAN frame that ends or breaks a transfer), the counts they go to, and the good message after it, which must decode. Regenerate with OCTOHIL_WRITE_VECTORS=1 cargo test -p io --test vectors.",
        "version": VERSION,
        "host_node": HOST_NODE,
        "board_node": BOARD_NODE,
        "vectors": vectors,
        "damaged": damaged().iter().map(damaged_vector).collect::<Vec<_>>(),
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

#[test]
fn the_files_damaged_input_is_refused_as_it_says_and_the_next_message_decodes() {
    let file = on_file();
    let damaged = file["damaged"].as_array().expect("damaged");
    assert_eq!(damaged.len(), self::damaged().len());
    for v in damaged {
        let name = v["name"].as_str().expect("name");
        let (_, then) = named(v["then"].as_str().expect("then"));
        let frames = |key: &str| -> Vec<Vec<u8>> {
            v[key]
                .as_array()
                .expect("frames")
                .iter()
                .map(|f| unhex(f["data"].as_str().expect("data")))
                .collect()
        };
        let (results, counts) = if let Some(bytes) = v["serial_hex"].as_str() {
            let mut all = unhex(bytes);
            all.extend(unhex(v["then_serial_hex"].as_str().expect("then")));
            // The message after the damage is whole.
            let mut d = FrameDecoder::new();
            let last = all.iter().filter_map(|&b| d.push(b)).last();
            assert_eq!(last, Some(Ok(then)), "{name}: in step again");
            serial_results(&all)
        } else {
            let mut all = frames("can_classic");
            all.extend(frames("then_can_classic"));
            let mut r = Reassembler::new();
            let last = all.iter().filter_map(|f| r.push(f)).last();
            assert_eq!(last, Some(Ok(then)), "{name}: in step again");
            can_results(&all)
        };
        let want: Vec<String> = v["results"]
            .as_array()
            .expect("results")
            .iter()
            .map(|r| r.as_str().expect("result").to_string())
            .collect();
        assert_eq!(results, want, "{name}");
        assert_eq!(counts_json(&counts), v["counts"], "{name}: counts");
        assert_ne!(
            want.first().map(String::as_str),
            Some("ok"),
            "{name}: refused"
        );
    }
}

/// The lockstep limits `io/PROTOCOL.md` ("Link budget") quotes are the
/// ones `io::spec` computes (and `octohil run` prints), rounded down.
#[test]
fn the_specs_lockstep_limits_are_the_codes() {
    let text =
        std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("PROTOCOL.md"))
            .expect("io/PROTOCOL.md");
    let text = text.split_whitespace().collect::<Vec<_>>().join(" ");
    let link: io::spec::LinkSpec = "serial:/dev/ttyACM0@921600".parse().expect("spec");
    let limit = |p| {
        let b = link.budget(p, Role::Controller).expect("budget");
        b.max_hz(0.8).floor()
    };
    let said = format!(
        "the lockstep limit at 921600 baud is {} Hz for f64 and {} Hz for f32",
        limit(Precision::F64),
        limit(Precision::F32)
    );
    assert!(text.contains(&said), "io/PROTOCOL.md should say: {said}");
}
