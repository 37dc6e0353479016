//! The live view over the real Foxglove WebSocket protocol: a client
//! written here on `tungstenite`, offering the Foxglove SDK's subprotocol,
//! connects during a run, sees the log's channels advertised with their
//! schemas, subscribes, and receives every cycle after it joined, and the
//! one-off drawing although it joined after it was sent; a client that
//! stops reading is told what it missed, and `live_dropped` is exactly
//! that.

mod common;

use std::time::{Duration, Instant};

use base64::Engine as _;
use logs::schema::octohil::Cycle;
use prost::Message as _;
use serde_json::{json, Value};
use tungstenite::client::IntoClientRequest as _;
use tungstenite::Message;

const BASE64: base64::engine::GeneralPurpose = base64::engine::general_purpose::STANDARD;

/// An `/octohil/cycle` payload, as the log has it.
fn cycle_message(payload: &[u8]) -> Cycle {
    Cycle::decode(payload).expect("an octohil.Cycle")
}

type Socket = tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<std::net::TcpStream>>;

/// Connects to `url` offering the SDK's subprotocol, and checks it is taken.
fn connect(url: &str) -> Socket {
    let mut request = url.into_client_request().expect("request");
    request.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        "foxglove.sdk.v1".parse().expect("header"),
    );
    let (ws, response) = tungstenite::connect(request).expect("the live view accepts");
    assert_eq!(
        response
            .headers()
            .get("Sec-WebSocket-Protocol")
            .and_then(|v| v.to_str().ok()),
        Some("foxglove.sdk.v1")
    );
    ws
}

/// The channels advertised (possibly over several messages), once
/// `/octohil/cycle` is among them.
fn advertised(ws: &mut Socket) -> Vec<Value> {
    let mut channels: Vec<Value> = Vec::new();
    let give_up = Instant::now() + Duration::from_secs(5);
    while !channels.iter().any(|c| c["topic"] == "/octohil/cycle") {
        assert!(
            Instant::now() < give_up,
            "no /octohil/cycle advertised: {channels:?}"
        );
        if let Message::Text(t) = ws.read().expect("a message") {
            let v: Value = serde_json::from_str(&t).expect("JSON");
            if v["op"] == "advertise" {
                channels.extend(v["channels"].as_array().cloned().unwrap_or_default());
            }
        }
    }
    channels
}

/// Reads message data until 200 cycles (subscription 1) and the drawing
/// (subscription 2) came: the cycle numbers, and whether the drawing did.
fn receive(ws: &mut Socket) -> (Vec<u64>, bool) {
    let (mut cycles, mut scene) = (Vec::new(), false);
    let give_up = Instant::now() + Duration::from_secs(5);
    while cycles.len() < 200 || !scene {
        assert!(
            Instant::now() < give_up,
            "{} cycles, scene {scene}",
            cycles.len()
        );
        let Message::Binary(b) = ws.read().expect("a message") else {
            continue;
        };
        // Message data: opcode 1, subscription id, log time, payload.
        assert_eq!(b[0], 1);
        let sub = u32::from_le_bytes(b[1..5].try_into().expect("id"));
        match sub {
            1 => cycles.push(cycle_message(&b[13..]).cycle),
            2 => {
                let update = foxglove::messages::SceneUpdate::decode(&b[13..]).expect("a scene");
                scene = update.entities[0].id == "octorotor";
            }
            _ => panic!("subscription {sub}"),
        }
    }
    (cycles, scene)
}

/// Reads to the server's close: the cycle numbers of subscription 1, and
/// the status warnings. A connection cut inside a frame ends it too.
fn read_to_close(ws: &mut Socket) -> (Vec<u64>, Vec<String>) {
    let (mut cycles, mut warnings) = (Vec::new(), Vec::new());
    while let Ok(m) = ws.read() {
        match m {
            Message::Binary(b) if b[1..5] == [1, 0, 0, 0] => {
                cycles.push(cycle_message(&b[13..]).cycle);
            }
            Message::Text(t) => {
                let v: Value = serde_json::from_str(&t).expect("JSON");
                if v["op"] == "status" {
                    warnings.push(v["message"].as_str().unwrap_or("").to_string());
                }
            }
            Message::Close(_) => break,
            _ => {}
        }
    }
    (cycles, warnings)
}

/// Connects to `url` after `after_ms` and reads the channels advertised.
fn join(url: &str, after_ms: u64) -> (Socket, Vec<Value>) {
    std::thread::sleep(Duration::from_millis(after_ms));
    let mut ws = connect(url);
    let channels = advertised(&mut ws);
    (ws, channels)
}

/// The advertised channel of `topic`.
fn channel<'a>(channels: &'a [Value], topic: &str) -> &'a Value {
    channels
        .iter()
        .find(|c| c["topic"] == topic)
        .unwrap_or_else(|| panic!("{topic} not advertised: {channels:?}"))
}

/// `octohil run ARGS` and where its live view listens.
fn start(args: &[&str]) -> (std::process::Child, String) {
    let (child, line) = common::spawn_until(args, |l| l.contains("ws://"));
    let at = line.find("ws://").unwrap_or(0);
    (child, line[at..].trim().to_string())
}

#[test]
fn a_client_joining_a_run_sees_its_channels_and_every_cycle_after_it_joined() {
    let (child, url) = start(&[
        "run",
        "--duration",
        "4",
        "--live",
        "127.0.0.1:0",
        "--json",
        "--quiet",
    ]);
    // Join a moment after the start, when the one-off messages have gone.
    let (mut ws, channels) = join(&url, 500);
    let id = |topic: &str| channel(&channels, topic);
    for (topic, schema) in [
        ("/octohil/cycle", "octohil.Cycle"),
        ("/tf", "foxglove.FrameTransforms"),
        ("/octorotor", "foxglove.SceneUpdate"),
    ] {
        let c = id(topic);
        assert_eq!(c["schemaName"], schema);
        assert_eq!(c["encoding"], "protobuf");
        assert_eq!(c["schemaEncoding"], "protobuf");
        // The descriptors, in base64, define the message they name.
        let descriptors = BASE64
            .decode(c["schema"].as_str().expect("a schema"))
            .expect("base64");
        let pool = prost_reflect::DescriptorPool::decode(&descriptors[..]).expect("descriptors");
        assert!(pool.get_message_by_name(schema).is_some(), "{c}");
    }
    let subscribe = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": id("/octohil/cycle")["id"]},
        {"id": 2, "channelId": id("/octorotor")["id"]},
    ]});
    ws.send(Message::Text(subscribe.to_string().into()))
        .expect("subscribe");
    let (mut cycles, scene) = receive(&mut ws);
    assert!(
        scene,
        "the drawing was not sent to a client that joined late"
    );
    // A client that keeps reading gets every cycle from its first to the
    // run's last, and misses nothing.
    let (rest, warnings) = read_to_close(&mut ws);
    cycles.extend(rest);
    let first = cycles[0];
    let expected: Vec<u64> = (first..4000).collect();
    assert!(
        cycles == expected,
        "not every cycle from {first}: {} of them",
        cycles.len()
    );
    assert!(warnings.is_empty(), "{warnings:?}");
    let out = child.wait_with_output().expect("the run ends");
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["outcome"], "completed");
    assert_eq!(v["live_dropped"], 0, "{v}");
    for role in ["executive", "plant", "controller"] {
        assert_eq!(v["allocations"][role], 0, "{role}");
    }
}

#[test]
fn the_config_s_live_keys_serve_the_run_thinned_to_live_hz() {
    let config = common::temp("live-thinned.toml");
    std::fs::write(&config, "[logs]\nlive = \"127.0.0.1:0\"\nlive_hz = 100.0\n").expect("config");
    let config = config.to_str().expect("utf-8").to_string();
    let (child, url) = start(&[
        "run",
        "--duration",
        "4",
        "--config",
        &config,
        "--json",
        "--quiet",
    ]);
    let (mut ws, channels) = join(&url, 300);
    let id = |topic: &str| channel(&channels, topic)["id"].clone();
    let subscribe = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": id("/octohil/cycle")},
        {"id": 2, "channelId": id("/octorotor")},
    ]});
    ws.send(Message::Text(subscribe.to_string().into()))
        .expect("subscribe");
    let (cycles, _) = receive(&mut ws);
    // 100 Hz of a 1-kHz run: every tenth cycle, none skipped beyond that.
    assert!(
        cycles.windows(2).all(|w| w[1] - w[0] == 10),
        "not every tenth cycle: {cycles:?}"
    );
    let _ = ws.close(None);
    let out = child.wait_with_output().expect("the run ends");
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["cycles"], 4000, "the log keeps every cycle: {v}");
}

#[test]
fn a_client_that_stops_reading_costs_the_run_nothing_and_each_cycle_is_received_or_counted() {
    // As fast as possible, so the stream outruns the socket's buffers and
    // the client's queue: it fills and refuses, the writer goes on.
    let (child, url) = start(&[
        "run",
        "--afap",
        "--duration",
        "30",
        "--live",
        "127.0.0.1:0",
        "--json",
        "--quiet",
    ]);
    let mut ws = connect(&url);
    let channels = advertised(&mut ws);
    let subscribe = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": channel(&channels, "/octohil/cycle")["id"]},
    ]});
    ws.send(Message::Text(subscribe.to_string().into()))
        .expect("subscribe");
    // Not a byte read until the run is over; then all that reached the
    // socket, to the server's close (or the cut of a frame it abandoned).
    let out = child.wait_with_output().expect("the run ends");
    let (cycles, warnings) = read_to_close(&mut ws);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["outcome"], "completed");
    assert_eq!(v["cycles"], 30_000);
    assert_eq!(v["logger_dropped"], 0, "{v}");
    for role in ["executive", "plant", "controller"] {
        assert_eq!(v["allocations"][role], 0, "{role}");
    }
    let dropped = v["live_dropped"].as_u64().expect("live_dropped");
    assert!(dropped > 0, "a stalled client missed nothing? {v}");
    assert!(
        cycles.windows(2).all(|w| w[1] > w[0]),
        "out of order: {cycles:?}"
    );
    // Every cycle from the first it got is either received or counted.
    let first = cycles.first().copied().expect("a cycle before the stall");
    assert_eq!(
        cycles.len() as u64 + dropped,
        30_000 - first,
        "received {} from cycle {first}, dropped {dropped}",
        cycles.len()
    );
    // The warning queued behind a full socket may be cut with it: the
    // in-process test below holds the server to sending it.
    drop(warnings);
}

/// A live view in this process on any free port, unthinned, and the
/// writer's side of it for a test to feed by hand.
fn in_process_view() -> (executive::live::Live, Box<dyn logs::MessageTap>) {
    executive::live::Live::start(
        "127.0.0.1:0".parse().expect("address"),
        executive::live::Thinning::at_hz(None),
    )
    .expect("the live view starts")
}

/// A live view started here and fed by hand, as the log writer feeds it:
/// a client that stops reading misses what its queue cannot hold, is told
/// so once it reads again, and every message is either received or in
/// `live_dropped`.
#[test]
fn a_stalled_client_is_warned_and_its_losses_counted_exactly() {
    let (live, mut tap) = in_process_view();
    tap.channel("/octohil/run", logs::schema::schemas::RUN_INFO);
    tap.channel("/octohil/cycle", logs::schema::schemas::CYCLE);
    tap.message("/octohil/run", 0, b"{\"run\":1}");
    let mut ws = connect(&format!("ws://{}", live.address));
    let mut channels: Vec<Value> = Vec::new();
    while channels.len() < 2 {
        if let Message::Text(t) = ws.read().expect("advertise") {
            let v: Value = serde_json::from_str(&t).expect("JSON");
            if v["op"] == "advertise" {
                channels.extend(v["channels"].as_array().cloned().unwrap_or_default());
            }
        }
    }
    let subscribe = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": channel(&channels, "/octohil/cycle")["id"]},
        {"id": 2, "channelId": channel(&channels, "/octohil/run")["id"]},
    ]});
    ws.send(Message::Text(subscribe.to_string().into()))
        .expect("subscribe");
    // The run's message, kept for it, says the subscription is in.
    loop {
        if let Message::Binary(b) = ws.read().expect("the run message") {
            assert_eq!(b[1..5], [2, 0, 0, 0]);
            break;
        }
    }
    // 1-KiB messages, far more than the queue and the socket hold.
    let sent = 40_000u64;
    for k in 0..sent {
        let payload = Cycle {
            cycle: k,
            surface: vec![0.5; 125],
            ..Cycle::default()
        };
        tap.message("/octohil/cycle", k, &payload.encode_to_vec());
    }
    let reader = std::thread::spawn(move || read_to_close(&mut ws));
    let dropped = live.stop();
    let (cycles, warnings) = reader.join().expect("the reader");
    assert!(dropped > 0, "nothing dropped of {sent}");
    assert_eq!(cycles.len() as u64 + dropped, sent);
    assert!(cycles.windows(2).all(|w| w[1] > w[0]), "out of order");
    assert!(
        warnings.iter().any(|w| w.contains("dropped")),
        "no warning: {warnings:?}"
    );
}

/// Reads message data of subscription 1 until cycle `last` came: the
/// cycle payloads, in the order they came.
fn cycles_until(ws: &mut Socket, last: u64) -> Vec<Cycle> {
    let mut got: Vec<Cycle> = Vec::new();
    while got.last().map(|c| c.cycle) != Some(last) {
        let m = ws.read().expect("cycles before the read timeout");
        if let Message::Binary(b) = m {
            if b[1..5] == [1, 0, 0, 0] {
                got.push(cycle_message(&b[13..]));
            }
        }
    }
    got
}

#[test]
fn a_board_serves_each_run_live_as_it_sees_it() {
    use std::io::BufRead as _;
    let mut board = common::Board::start_with_stderr(
        "controller",
        "serial",
        &["--live", "127.0.0.1:0", "--quiet"],
        std::process::Stdio::piped(),
    );
    let stderr = board.child.stderr.take().expect("stderr");
    let mut lines = std::io::BufReader::new(stderr).lines();
    let line = lines
        .by_ref()
        .map(|l| l.expect("utf-8"))
        .find(|l| l.contains("ws://"))
        .expect("the board says where its live view is");
    std::thread::spawn(move || for _ in lines {});
    let url = line[line.find("ws://").unwrap_or(0)..].trim().to_string();
    let mut ws = connect(&url);
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_mut() {
        s.set_read_timeout(Some(Duration::from_secs(30)))
            .expect("timeout");
    }
    let link = board.link();
    let first = std::thread::spawn({
        let link = link.clone();
        move || common::afap_second_with("--controller-link", &link, &[])
    });
    // The board's channels appear with its first run.
    let channels = advertised(&mut ws);
    let subscribe = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": channel(&channels, "/octohil/cycle")["id"]},
        {"id": 2, "channelId": channel(&channels, "/octohil/run")["id"]},
    ]});
    ws.send(Message::Text(subscribe.to_string().into()))
        .expect("subscribe");
    let got = cycles_until(&mut ws, 999);
    let run = first.join().expect("the first run");
    assert_eq!(run["outcome"], "completed", "{run}");
    assert!(
        got.windows(2).all(|w| w[1].cycle > w[0].cycle),
        "cycles do not rise"
    );
    // The board's view: the state it was sent and the sliding variable it
    // computed, which a host's log of a simulated plant leaves out.
    let last = got.last().expect("a cycle");
    assert!(last.measured.is_some(), "{last:?}");
    assert_eq!(last.surface.len(), 6, "{last:?}");
    // A second run streams on the same channels, from cycle 0 again.
    let second =
        std::thread::spawn(move || common::afap_second_with("--controller-link", &link, &[]));
    let again = cycles_until(&mut ws, 999);
    assert_eq!(
        second.join().expect("the second run")["outcome"],
        "completed"
    );
    assert!(
        again.first().map(|c| c.cycle) < Some(500),
        "the second run's stream did not start near its beginning"
    );
}

/// The next status message's text.
fn next_status(ws: &mut Socket) -> String {
    loop {
        if let Message::Text(t) = ws.read().expect("a status") {
            let v: Value = serde_json::from_str(&t).expect("JSON");
            if v["op"] == "status" {
                assert_eq!(v["level"], 1, "a warning: {v}");
                return v["message"].as_str().unwrap_or("").to_string();
            }
        }
    }
}

#[test]
fn a_client_speaking_wrongly_is_refused_or_warned_and_served_on() {
    let (live, mut tap) = in_process_view();
    tap.channel("/octohil/cycle", logs::schema::schemas::CYCLE);
    let url = format!("ws://{}", live.address);
    // No Foxglove subprotocol offered: refused at the handshake, saying why.
    match tungstenite::connect(url.as_str()) {
        Err(tungstenite::Error::Http(r)) => {
            assert_eq!(r.status(), 400);
            let body =
                String::from_utf8_lossy(r.body().as_deref().unwrap_or_default()).into_owned();
            assert!(body.contains("foxglove.sdk.v1"), "{body}");
        }
        other => panic!("not refused: {:?}", other.map(|_| ())),
    }
    let mut ws = connect(&url);
    let channels = advertised(&mut ws);
    ws.send(Message::Text("not json".into())).expect("send");
    assert!(next_status(&mut ws).contains("not the protocol's"));
    let subscribe = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": 99},
        {"id": 2, "channelId": channel(&channels, "/octohil/cycle")["id"]},
    ]});
    ws.send(Message::Text(subscribe.to_string().into()))
        .expect("subscribe");
    assert!(next_status(&mut ws).contains("[99]"));
    // Still served: the good subscription (in before that warning was
    // sent) gets its message.
    tap.message("/octohil/cycle", 5, b"{\"cycle\":5}");
    loop {
        if let Message::Binary(b) = ws.read().expect("the message") {
            assert_eq!(b[1..5], [2, 0, 0, 0]);
            break;
        }
    }
    drop(ws);
    assert_eq!(live.stop(), 0);
}

#[test]
fn board_live_is_refused_where_it_has_nothing_to_show() {
    // The autopilot's flight is logged and served by the host.
    let out = common::octohil(&[
        "board",
        "--role",
        "autopilot",
        "--link",
        "mavlink+tcp:127.0.0.1:1",
        "--live",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr)
        .contains("--live is for the controller and plant roles"));
    // A rate with no live view to thin.
    let out = common::octohil(&[
        "board",
        "--role",
        "controller",
        "--link",
        "pty",
        "--live-hz",
        "50",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--live"));
}
