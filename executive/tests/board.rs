//! A flight board in the loop, for real: `octohil board` on a new
//! pseudo-terminal, `octohil run --controller-link serial:<its path>`, and
//! everything between them (the bridge process, octolink frames, the pty).

mod common;

use std::process::Stdio;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use common::{json, octohil, succeeded, temp, Board};

/// Real-time runs share two CPUs: one at a time.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

#[test]
fn on_a_terminal_a_board_keeps_a_status_line_of_its_runs_and_answers() {
    let _one = serial();
    let (stderr, reader) = common::terminal();
    let board = Board::start_with_stderr("controller", "serial", &[], stderr);
    let v = common::afap_second_with("--controller-link", &board.link(), &[]);
    assert_eq!(v["outcome"], "completed");
    // A redraw after the run's last answer, then the board goes.
    std::thread::sleep(Duration::from_millis(700));
    drop(board);
    let drawn = reader.join().expect("reader");
    assert!(
        drawn.contains("board controller on /dev/pts/") && drawn.contains("| runs 1 | answered "),
        "no status line: {drawn:?}"
    );
    // Every state of the 1000 cycles was answered by the last redraw (a
    // state asked again is answered again, so more is possible).
    let last: u64 = drawn
        .rsplit("answered ")
        .next()
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("a count after the last \"answered\"");
    assert!(last >= 1000, "answered {last}: {drawn:?}");
}

#[test]
fn over_a_pty_with_f64_the_trace_equals_sim_byte_for_byte() {
    let _one = serial();
    trace_equals_sim(&Board::start(&[]));
}

#[test]
fn over_slcan_on_a_pty_with_f64_the_trace_equals_sim_byte_for_byte() {
    let _one = serial();
    trace_equals_sim(&Board::start_on("slcan", &[]));
}

fn trace_equals_sim(board: &Board) {
    let name = board.scheme;
    let (link_csv, sim_csv) = (
        temp(&format!("board-{name}-f64.csv")),
        temp(&format!("board-{name}-sim.csv")),
    );
    let v = common::afap_json(
        "2",
        &[
            "--controller-link",
            &board.link(),
            "--trace",
            link_csv.to_str().expect("utf-8"),
        ],
    );
    assert_eq!(v["outcome"], "completed");
    assert_eq!(v["misses"]["fallback_applied"], 0);
    let b = common::sim_trace(&sim_csv, &["--duration", "2"]);
    let a = std::fs::read(&link_csv).expect("run trace");
    assert!(a.len() > 100_000, "a trace of 2000 rows");
    assert!(a == b, "the trace over the board differs from sim's");
    // The board serves the next run too.
    let again = common::afap_json("0.2", &["--controller-link", &board.link()]);
    assert_eq!(again["outcome"], "completed");
}

/// `t,rx,ry,rz,px,py,pz,...` rows as numbers.
fn rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .expect("trace")
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().expect("number")).collect())
        .collect()
}

#[test]
fn over_a_pty_with_f32_the_run_stays_within_the_documented_tolerance() {
    let _one = serial();
    let board = Board::start(&[]);
    let (link_csv, sim_csv) = (temp("board-f32.csv"), temp("board-f32-sim.csv"));
    let v = common::afap_json(
        "5",
        &[
            "--controller-link",
            &board.link(),
            "--link-precision",
            "f32",
            "--trace",
            link_csv.to_str().expect("utf-8"),
        ],
    );
    let s = succeeded(&[
        "sim",
        "--duration",
        "5",
        "--json",
        "--trace",
        sim_csv.to_str().expect("utf-8"),
    ]);
    // io/PROTOCOL.md: metrics within 1 %, trajectory within 1 mm and 1e-3.
    for (group, key) in [
        ("position", "steady_state_error_m"),
        ("position", "force_variance_sum"),
        ("attitude", "torque_variance_sum"),
        ("position", "settling_time_s"),
    ] {
        let (a, b) = (
            v[group][key].as_f64().expect(key),
            s[group][key].as_f64().expect(key),
        );
        assert!((a - b).abs() <= 0.01 * b.abs(), "{group}.{key}: {a} vs {b}");
    }
    let (a, b) = (rows(&link_csv), rows(&sim_csv));
    assert_eq!(a.len(), b.len());
    let mut differs = false;
    for (x, y) in a.iter().zip(&b) {
        for i in 1..=3 {
            assert!(
                (x[i] - y[i]).abs() <= 1e-3,
                "position error at t = {}",
                x[0]
            );
            assert!(
                (x[i + 3] - y[i + 3]).abs() <= 1e-3,
                "MRP error at t = {}",
                x[0]
            );
        }
        differs |= x != y;
    }
    assert!(
        differs,
        "f32 numbers were not rounded: the link did not carry them"
    );
}

#[test]
fn in_real_time_over_an_unpaced_pty_the_scenario_flies_at_1_khz() {
    let _one = serial();
    flies_in_real_time(&Board::start(&[]));
}

#[test]
fn in_real_time_over_slcan_on_an_unpaced_pty_the_scenario_flies_at_1_khz() {
    let _one = serial();
    flies_in_real_time(&Board::start_on("slcan", &[]));
}

fn flies_in_real_time(board: &Board) {
    let log = temp(&format!("board-rt-{}.mcap", board.scheme));
    let log_arg = log.to_str().expect("utf-8");
    let out = octohil(&[
        "run",
        "--duration",
        "3",
        "--json",
        "--log",
        log_arg,
        "--controller-link",
        &board.link(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    assert_eq!(v["outcome"], "completed");
    assert_eq!(v["cycles"], 3000);
    let answered = v["timing"]["round_trip"]["count"].as_u64().expect("count");
    let fallbacks = v["misses"]["fallback_applied"].as_u64().expect("count");
    assert_eq!(
        answered + fallbacks,
        3000,
        "every cycle is answered or counted"
    );
    // How many made their deadline is the host's speed, not this code's
    // behaviour: on this 2-vCPU VM it ranged from 2900 alone to 1060 under
    // a noisy neighbour in CI, so it is shown, not judged (the link's speed
    // is `cargo bench --bench link`'s). The behaviour is above, and that
    // answers do arrive in time over the real-time path.
    eprintln!("{answered} of 3000 cycles answered in time");
    assert!(answered > 0, "no cycle answered in time");
}

#[test]
fn a_board_that_dies_mid_run_is_detected_and_the_run_stops_cleanly() {
    let _one = serial();
    let mut board = Board::start(&[]);
    let mut run = common::command()
        .args([
            "run",
            "--duration",
            "30",
            "--json",
            "--controller-link",
            &board.link(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run starts");
    // Killed once the run says the board is ready, and a little into the
    // flight, however long a busy host takes to get there.
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let stderr = run.stderr.take().expect("stderr");
    let reader = std::thread::spawn(move || {
        let mut all = String::new();
        for line in std::io::BufRead::lines(std::io::BufReader::new(stderr)).map_while(Result::ok) {
            if line.contains("ready") {
                let _ = ready_tx.send(());
            }
            all.push_str(&line);
            all.push('\n');
        }
        all
    });
    ready_rx
        .recv_timeout(Duration::from_secs(120))
        .expect("the run gets the board ready");
    std::thread::sleep(Duration::from_millis(300));
    board.child.kill().expect("kill the board");
    let _ = board.child.wait();
    let killed = Instant::now();
    let out = loop {
        if run.try_wait().expect("wait").is_some() {
            break run.wait_with_output().expect("output");
        }
        assert!(
            killed.elapsed() < Duration::from_secs(10),
            "the run hangs on a dead board"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(out.status.code(), Some(1));
    let v = json(&out);
    assert_eq!(v["stop_reason"], "controller_exited");
    let stderr = reader.join().expect("the stderr reader");
    assert!(
        stderr.contains("other end is gone") || stderr.contains("could not be written"),
        "the reason is said: {stderr}"
    );
}

/// A run against a board broken with `fault` at cycle 50: its output, and
/// how long it took.
fn run_against_a_broken_board(fault: &str, run_args: &[&str]) -> (std::process::Output, Duration) {
    let board = Board::start(&["--fault", fault]);
    let link = board.link();
    let mut args = vec![
        "run",
        "--duration",
        "30",
        "--json",
        "--controller-link",
        &link,
    ];
    args.extend_from_slice(run_args);
    let start = Instant::now();
    let out = octohil(&args);
    (out, start.elapsed())
}

#[test]
fn a_board_that_hangs_in_lockstep_stops_the_run_after_the_supervision_timeout() {
    let _one = serial();
    // Lockstep waits each cycle up to the supervision timeout (1 s): a
    // board that hung while the line stayed up used to cost every cycle
    // that wait, 30 000 s for this run. The pty stays open; only silence
    // tells.
    let (out, took) = run_against_a_broken_board("hang", &["--afap"]);
    let v = json(&out);
    assert_eq!(out.status.code(), Some(1), "{v}");
    assert_eq!(v["stop_reason"], "controller_exited", "{v}");
    let cycles = v["cycles"].as_u64().expect("cycles");
    assert!((50..60).contains(&cycles), "stopped at cycle {cycles}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("has sent nothing for") && stderr.contains("supervision timeout is 1.0 s"),
        "the reason is said: {stderr}"
    );
    // The answers before it were applied; what took the time was the one
    // timeout and the stop, not a crawl.
    assert!(took < Duration::from_secs(20), "took {took:?}");
}

#[test]
fn a_board_that_says_bye_mid_run_stops_the_run_at_once_with_its_reason() {
    let _one = serial();
    let (out, _) = run_against_a_broken_board("bye", &[]);
    let v = json(&out);
    assert_eq!(out.status.code(), Some(1), "{v}");
    assert_eq!(v["stop_reason"], "controller_exited", "{v}");
    let cycles = v["cycles"].as_u64().expect("cycles");
    // The BYE comes in place of the answer to cycle 50; the executive
    // notices the bridge's exit within a few cycles.
    assert!(cycles < 1000, "stopped at cycle {cycles}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("the peer ended the session (BYE reason 2"),
        "the reason is said: {stderr}"
    );
}

#[test]
fn no_board_on_the_path_is_a_clear_error_not_a_hang() {
    let _one = serial();
    // A pty with nobody answering on the other side.
    let silent = io::serial::Port::open_pty().expect("pty");
    let config = temp("short-startup.toml");
    std::fs::write(&config, "[executive]\nstartup_timeout_s = 1.0\n").expect("config");
    let start = Instant::now();
    let out = octohil(&[
        "run",
        "--duration",
        "1",
        "--config",
        config.to_str().expect("utf-8"),
        "--controller-link",
        &format!("serial:{}", silent.path()),
    ]);
    assert!(!out.status.success());
    assert!(start.elapsed() < Duration::from_secs(15));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no board answered"), "{stderr}");
}

#[test]
fn a_failed_handshake_still_prints_one_json_object_and_exits_as_a_stopped_run() {
    let _one = serial();
    let silent = io::serial::Port::open_pty().expect("pty");
    let config = temp("short-startup-json.toml");
    std::fs::write(&config, "[executive]\nstartup_timeout_s = 1.0\n").expect("config");
    let log = temp("failed-start.mcap");
    let out = octohil(&[
        "run",
        "--json",
        "--duration",
        "1",
        "--config",
        config.to_str().expect("utf-8"),
        "--log",
        log.to_str().expect("utf-8"),
        "--controller-link",
        &format!("serial:{}", silent.path()),
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "a stopped run, not a usage error"
    );
    let v = json(&out);
    assert_eq!(v["outcome"], "stopped");
    assert_eq!(v["stop_reason"], "startup_failed");
    assert_eq!(v["cycles"], 0);
    assert!(
        v["error"]
            .as_str()
            .is_some_and(|e| e.contains("controller")),
        "{v}"
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no board answered"), "{stderr}");
    // The log of a run that never started still reads back.
    let read = octohil(&["report", log.to_str().expect("utf-8"), "--json"]);
    assert!(
        read.status.success(),
        "{}",
        String::from_utf8_lossy(&read.stderr)
    );
    assert_eq!(json(&read)["cycles"], 0);
}

#[test]
fn the_toml_names_a_plant_link_as_it_names_a_controller_link() {
    let bad = temp("bad-plant-link.toml");
    std::fs::write(&bad, "[executive]\nplant_link = \"usb:/dev/x\"\n").expect("config");
    let out = octohil(&["run", "--config", bad.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("executive.plant_link") && stderr.contains("unknown kind"),
        "{stderr}"
    );
}

#[test]
fn a_paced_link_refuses_a_rate_it_cannot_carry_and_flies_one_it_can() {
    let _one = serial();
    let board = Board::start(&["--link-pace", "--rate", "250"]);
    // f64 at 1 kHz on a line held to 921600 baud: refused before starting.
    let out = octohil(&[
        "run",
        "--duration",
        "1",
        "--controller-link",
        &board.link(),
        "--link-pace",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("132 bytes/cycle to the board, 76 back"),
        "{stderr}"
    );
    assert!(stderr.contains("cannot carry 1000 Hz"), "{stderr}");
    assert!(stderr.contains("--link-precision f32"), "{stderr}");
    assert!(stderr.contains("--plant-substeps"), "{stderr}");
    // f32 at 250 Hz with four plant steps per cycle is under the limit it
    // names (400 Hz), with room for a loaded test machine, and flies.
    let v = succeeded(&[
        "run",
        "--duration",
        "2",
        "--rate",
        "250",
        "--plant-substeps",
        "4",
        "--json",
        "--controller-link",
        &board.link(),
        "--link-pace",
        "--link-precision",
        "f32",
    ]);
    assert_eq!(v["outcome"], "completed");
    let answered = v["timing"]["link_round_trip"]["count"]
        .as_u64()
        .expect("count");
    // Shown, not judged, as above (207 to 480 of 500 seen on this host).
    eprintln!("{answered} of 500 cycles answered in time");
    assert!(answered > 0, "no cycle answered in time");
    // The paced line's time shows in the link's round trip: 132 bytes at
    // 92160 bytes/s is 1.43 ms.
    let p50 = v["timing"]["link_round_trip"]["p50_us"]
        .as_f64()
        .expect("p50");
    assert!(p50 > 1400.0, "a paced exchange took only {p50} us");
}

#[test]
fn the_toml_names_the_link_with_the_same_grammar() {
    let _one = serial();
    let board = Board::start(&[]);
    let config = temp("link.toml");
    std::fs::write(
        &config,
        format!(
            "[executive]\ncontroller_link = \"{}\"\nlink_precision = \"f32\"\n",
            board.link()
        ),
    )
    .expect("config");
    let v = common::afap_json("0.5", &["--config", config.to_str().expect("utf-8")]);
    assert_eq!(v["link"]["precision"], "f32");
    assert_eq!(v["link"]["spec"], board.link() + "@921600");
    let bad = temp("bad-link.toml");
    std::fs::write(&bad, "[executive]\ncontroller_link = \"usb:/dev/x\"\n").expect("config");
    let out = octohil(&["run", "--config", bad.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("executive.controller_link") && stderr.contains("unknown kind"),
        "{stderr}"
    );
}

#[test]
fn a_board_standing_for_the_plant_flies_the_same_trace_as_sim_and_in_real_time() {
    let _one = serial();
    let board = Board::start_as("plant", "serial", &[]);
    let (link_csv, sim_csv) = (temp("plant-board.csv"), temp("plant-board-sim.csv"));
    let v = common::afap_second_with(
        "--plant-link",
        &board.link(),
        &["--trace", link_csv.to_str().expect("utf-8")],
    );
    assert_eq!(v["outcome"], "completed");
    let sim = common::sim_trace(&sim_csv, &["--duration", "1"]);
    let a = std::fs::read(&link_csv).expect("run trace");
    assert!(a == sim, "the plant board's trace differs from sim's");
    // In real time, the board's states come back every cycle.
    let rt = succeeded(&[
        "run",
        "--duration",
        "1",
        "--json",
        "--plant-link",
        &board.link(),
    ]);
    assert_eq!(rt["outcome"], "completed");
    assert_eq!(rt["cycles"], 1000);
    assert_eq!(rt["allocations"]["plant"], 0);
    // The plant link's exchange and counts are measured and reported.
    assert_eq!(rt["plant_link"]["counts"]["crc"], 0);
    assert_eq!(rt["timing"]["plant_link_round_trip"]["count"], 1000);
    assert!(rt["link"].is_null(), "no controller link in this run");
}

#[test]
fn a_plant_board_flies_its_own_fault_schedule_as_sim_flies_it() {
    let _one = serial();
    let fault = "rotor:3:0@0.5";
    let board = Board::start_as("plant", "serial", &["--fault", fault]);
    let link_csv = temp("plant-board-fault.csv");
    let v = common::afap_second_with(
        "--plant-link",
        &board.link(),
        &["--trace", link_csv.to_str().expect("utf-8")],
    );
    assert_eq!(v["outcome"], "completed");
    let sim_trace = |name: &str, extra: &[&str]| {
        let csv = temp(name);
        let mut args = vec!["--duration", "1"];
        args.extend_from_slice(extra);
        common::sim_trace(&csv, &args)
    };
    let board_trace = std::fs::read(&link_csv).expect("run trace");
    assert!(
        board_trace == sim_trace("plant-board-fault-sim.csv", &["--fault", fault]),
        "the plant board's faulty flight differs from sim's with the same fault"
    );
    assert!(
        board_trace != sim_trace("plant-board-nofault-sim.csv", &[]),
        "the board's rotor fault changed nothing"
    );
}

#[test]
fn a_board_is_refused_a_scheduled_fault_it_has_nothing_to_apply_to() {
    for (role, fault, says) in [
        ("controller", "rotor:1:0@1", "does not fly one"),
        ("plant", "sensor:gps:loss@1", "only sensor:pose"),
        ("plant", "link:controller@1", "the host's"),
        ("plant", "rotor:9:0@1", "faults[0].rotor"),
    ] {
        let out = octohil(&[
            "board",
            "--role",
            role,
            "--link",
            "serial:pty",
            "--fault",
            fault,
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{role} {fault}: {stderr}");
        assert!(stderr.contains(says), "{role} {fault}: {stderr}");
    }
}
