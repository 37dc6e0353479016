//! `octohil replay`: logs of an `--afap` run, a real-time run and a run with
//! a controller board over a pseudo-terminal reproduce their true states to
//! the last bit with nothing but the log, and a log edited to change one
//! applied wrench is caught at the cycle after it.

mod common;

use std::sync::Mutex;

use common::{json, octohil, succeeded, temp, Board};
use prost::Message as _;
use serde_json::Value;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn path(p: &std::path::Path) -> &str {
    p.to_str().expect("utf-8")
}

/// A 1-s `run --afap` logged to `log`.
fn afap_log(log: &std::path::Path) -> Value {
    common::afap_json("1", &["--log", path(log)])
}

/// `replay LOG --json`: its exit code and object.
fn replay(log: &std::path::Path, extra: &[&str]) -> (Option<i32>, Value) {
    let mut args = vec!["replay", path(log), "--json"];
    args.extend_from_slice(extra);
    let out = octohil(&args);
    (out.status.code(), json(&out))
}

#[test]
fn an_afap_run_replays_bit_for_bit_with_its_trace_and_metrics() {
    let _one = serial();
    let (log, run_csv, replay_csv) = (
        temp("replay-afap.mcap"),
        temp("replay-afap-run.csv"),
        temp("replay-afap-replay.csv"),
    );
    let v = common::afap_json("2", &["--log", path(&log), "--trace", path(&run_csv)]);
    let (code, r) = replay(&log, &["--trace", path(&replay_csv)]);
    assert_eq!(code, Some(0), "{r}");
    assert_eq!(r["replay"]["identical"], true, "{r}");
    assert_eq!(r["replay"]["cycles"], 2000);
    assert!(r["replay"]["first_difference"].is_null());
    // The sim keys of the replayed run are the run's own.
    for key in [
        "position",
        "attitude",
        "force_variance",
        "torque_variance",
        "outcome",
    ] {
        assert_eq!(r[key], v[key], "{key}");
    }
    let (a, b) = (
        std::fs::read(&run_csv).expect("run trace"),
        std::fs::read(&replay_csv).expect("replay trace"),
    );
    assert!(a == b, "the replayed trace differs from the run's");
    // What the controller saw is in the log by default; what replay
    // recomputes (the project's own law's sliding variable) is not.
    let read = logs::RunLog::read(&log).expect("the log");
    for c in &read.cycles {
        assert!(
            c.measured.is_some() && c.surface.is_none(),
            "cycle {}",
            c.cycle
        );
        if let Some(u) = c.unsaturated {
            assert_ne!(u, c.wrench, "cycle {}: kept although equal", c.cycle);
        }
    }
}

#[test]
fn a_real_time_run_and_a_board_run_replay_with_no_peer_attached() {
    let _one = serial();
    let log = temp("replay-realtime.mcap");
    let v = succeeded(&["run", "--duration", "1", "--json", "--log", path(&log)]);
    let (code, r) = replay(&log, &[]);
    assert_eq!(code, Some(0), "{r}");
    assert_eq!(r["replay"]["identical"], true);
    assert_eq!(r["replay"]["cycles"], v["cycles"]);
    // The board's answers stand in for the board, which is gone by now.
    let log = temp("replay-board.mcap");
    {
        let board = Board::start(&[]);
        common::afap_second_with("--controller-link", &board.link(), &["--log", path(&log)]);
    }
    // A board's sliding variable is its own: kept.
    let read = logs::RunLog::read(&log).expect("the board's log");
    assert!(read.cycles.iter().all(|c| c.surface.is_some()));
    let (code, r) = replay(&log, &[]);
    assert_eq!(code, Some(0), "{r}");
    assert_eq!(
        (
            r["replay"]["identical"].as_bool(),
            r["replay"]["cycles"].as_u64()
        ),
        (Some(true), Some(1000))
    );
}

#[test]
fn on_a_terminal_a_replay_keeps_a_status_line() {
    let _one = serial();
    let log = temp("replay-terminal.mcap");
    afap_log(&log);
    let (stderr, reader) = common::terminal();
    let out = common::command()
        .args(["replay", path(&log), "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(stderr)
        .output()
        .expect("replay runs");
    assert!(out.status.success());
    let drawn = reader.join().expect("reader");
    assert!(
        drawn.contains(" of 1000 cycles"),
        "no status line: {drawn:?}"
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["replay"]["identical"], true);
}

#[test]
fn the_measured_states_replay_draws_again_are_those_the_plant_process_drew() {
    let _one = serial();
    // `[logs] measured` keeps what the plant process sent the controller,
    // which a default log leaves for replay to draw again from the seed.
    let (config, log) = (temp("replay-measured.toml"), temp("replay-measured.mcap"));
    std::fs::write(&config, "[logs]\nmeasured = true\n").expect("config");
    succeeded(&[
        "run",
        "--duration",
        "1",
        "--config",
        path(&config),
        "--json",
        "--log",
        path(&log),
    ]);
    let read = logs::RunLog::read(&log).expect("the log");
    assert!(read.cycles.iter().all(|c| c.measured.is_some()));
    let (_, scenario) = executive::replay::scenario_of(&read).expect("scenario");
    let mut stripped = read.cycles.clone();
    for c in &mut stripped {
        c.measured = None;
    }
    let drawn = executive::replay::measured_states(&scenario, &stripped);
    assert_eq!(drawn.len(), read.cycles.len());
    for (c, m) in read.cycles.iter().zip(&drawn) {
        let logged = c.measured.expect("kept");
        let q = &m.attitude;
        let again = [
            &<[f64; 3]>::from(m.position)[..],
            &[q.w, q.i, q.j, q.k],
            &<[f64; 3]>::from(m.velocity),
            &<[f64; 3]>::from(m.angular_velocity),
        ]
        .concat();
        let kept = [
            &logged.position[..],
            &logged.attitude,
            &logged.velocity,
            &logged.angular_velocity,
        ]
        .concat();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&again), bits(&kept), "cycle {}", c.cycle);
    }
    // And the noise is there to be drawn: the measured state is not the truth.
    let first = read.cycles[1].measured.expect("kept");
    assert_ne!(first.position, read.cycles[1].vehicle.position);
}

/// A copy of `log` whose applied wrench of cycle `k` has `dz` added to f_z.
fn edited(log: &std::path::Path, out: &std::path::Path, k: u32, dz: f64) {
    let bytes = std::fs::read(log).expect("the log");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(out).expect("create"),
    ))
    .expect("writer");
    let mut channels = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        let id = *channels.entry(m.channel.id).or_insert_with(|| {
            let schema = m.channel.schema.as_ref().map_or(0, |s| {
                w.add_schema(&s.name, &s.encoding, &s.data).expect("schema")
            });
            w.add_channel(
                schema,
                &m.channel.topic,
                &m.channel.message_encoding,
                &m.channel.metadata,
            )
            .expect("channel")
        });
        let mut data = m.data.into_owned();
        if m.channel.topic == "/octohil/cycle" && m.sequence == k {
            let mut c = logs::schema::octohil::Cycle::decode(&data[..]).expect("a cycle");
            c.wrench[2] += dz;
            data = c.encode_to_vec();
        }
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        w.write_to_known_channel(&header, &data).expect("write");
    }
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("complete");
    let _ = summary;
    let info = logs::RunLog::read(log).expect("the log reads");
    for (name, metadata) in info.metadata {
        w.write_metadata(&mcap::records::Metadata { name, metadata })
            .expect("metadata");
    }
    w.finish().expect("finish");
}

#[test]
fn one_changed_wrench_is_reported_at_the_cycle_after_it() {
    let _one = serial();
    let (log, changed) = (temp("replay-edit.mcap"), temp("replay-edited.mcap"));
    afap_log(&log);
    edited(&log, &changed, 500, 0.5);
    let (code, r) = replay(&changed, &[]);
    assert_eq!(code, Some(1), "a difference exits 1: {r}");
    let d = &r["replay"]["first_difference"];
    assert_eq!(r["replay"]["identical"], false);
    assert_eq!(
        (d["cycle"].as_u64(), d["wrench_cycle"].as_u64()),
        (Some(501), Some(500)),
        "{d}"
    );
    assert!(d["position_m"].as_f64().is_some_and(|x| x > 0.0), "{d}");
    // The untouched copy of the same log replays clean: the edit is the cause.
    let (code, _) = replay(&log, &[]);
    assert_eq!(code, Some(0));
}

#[test]
fn a_plant_board_s_log_and_what_is_no_log_are_refused_with_the_reason() {
    let _one = serial();
    let log = temp("replay-plant-board.mcap");
    {
        let board = Board::start_as("plant", "serial", &[]);
        let link = board.link();
        common::afap_json("0.5", &["--plant-link", &link, "--log", path(&log)]);
    }
    let out = octohil(&["replay", path(&log)]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("the plant of this run was a board"), "{err}");
    // Its recorded states still hold the controller to its answers.
    let (code, r) = replay(&log, &["--open-loop"]);
    assert_eq!(code, Some(0), "{r}");
    assert_eq!(r["open_loop"]["identical"], true, "{r}");
    let junk = temp("replay-junk.mcap");
    std::fs::write(&junk, b"not a log").expect("write");
    let out = octohil(&["replay", path(&junk)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not MCAP"));
}

#[test]
fn open_loop_holds_a_controller_to_the_recorded_answers_and_refly_is_sim_with_another_law() {
    let _one = serial();
    let log = temp("replay-open-loop.mcap");
    afap_log(&log);
    // The law that flew the run gives back every recorded wrench.
    let (code, r) = replay(&log, &["--open-loop"]);
    assert_eq!(code, Some(0), "{r}");
    let o = &r["open_loop"];
    assert_eq!(
        (o["identical"].as_bool(), o["compared"].as_u64()),
        (Some(true), Some(1000)),
        "{o}"
    );
    assert_eq!(o["max_force_n"], 0.0);
    // Another law does not, and says by how much.
    let (code, r) = replay(&log, &["--open-loop", "--controller", "pd"]);
    assert_eq!(code, Some(1), "{r}");
    let o = &r["open_loop"];
    assert_eq!(
        (r["controller"].as_str(), o["identical"].as_bool()),
        (Some("pd"), Some(false))
    );
    assert!(o["max_force_n"].as_f64().is_some_and(|d| d > 0.0), "{o}");
    // Re-flying with another law is sim of the log's scenario with it.
    let (code, r) = replay(&log, &["--controller", "lsm"]);
    assert_eq!(code, Some(0), "{r}");
    let sim = succeeded(&["sim", "--duration", "1", "--controller", "lsm", "--json"]);
    for key in ["position", "attitude", "force_variance", "controller"] {
        assert_eq!(r[key], sim[key], "{key}");
    }
}
