//! What io/PROTOCOL.md promises a board written from it alone, held over
//! real processes and links: `octohil board` broken on purpose (`--fault`)
//! on a new pseudo-terminal, and `octohil run` against it.
//!
//! - an ack that accepts another precision than the one asked is refused,
//!   with a clear error;
//! - a `WRENCH` whose `F32` flag disagrees with the session is refused,
//!   counted (`malformed`) and not applied;
//! - a lockstep wait longer than the board's 2-s liveness keeps the
//!   session (the host repeats its request every 100 ms), and one lost
//!   answer costs a repeat, not the supervision timeout;
//! - a refused handshake's reason reaches `run --json`'s `error`.

mod common;

use std::sync::Mutex;

use common::{json, octohil, temp, Board};

/// Runs share two CPUs: one at a time.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A configuration whose supervision timeout (3 s) is longer than a
/// board's 2-s liveness timeout.
fn long_supervision() -> String {
    let path = temp("supervision-3s.toml");
    std::fs::write(&path, "[executive]\nsupervision_timeout_s = 3.0\n").expect("config");
    path.to_str().expect("utf-8").to_string()
}

/// The stderr of a run, as text.
fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn an_ack_that_accepts_another_precision_than_asked_is_refused_with_a_clear_error() {
    let _one = serial();
    let board = Board::start(&["--fault", "ack-precision"]);
    let out = common::afap("0.2", &["--controller-link", &board.link()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["stop_reason"], "startup_failed", "{v}");
    assert_eq!(v["cycles"], 0);
    let error = v["error"].as_str().expect("an error");
    assert!(
        error.contains("echoes f32 numbers where f64 was asked")
            && error.contains("the host refuses the session"),
        "{error}"
    );
}

#[test]
fn a_wrench_in_the_wrong_precision_is_refused_counted_and_not_applied() {
    let _one = serial();
    // Every answer to cycle 50 (the repeats too) goes out marked F32 in an
    // f64 session.
    let board = Board::start(&["--fault", "precision"]);
    let v = common::afap_json("1", &["--controller-link", &board.link()]);
    assert_eq!(v["outcome"], "completed", "{v}");
    // Not applied: cycle 50 got the fallback, as a cycle without an answer.
    assert_eq!(v["misses"]["fallback_applied"], 1, "{v}");
    let counts = &v["link"]["counts"];
    assert!(
        counts["malformed"].as_u64().expect("malformed") >= 1,
        "counted: {counts}"
    );
    assert_eq!(counts["lost"], 1, "{counts}");
    assert_eq!(counts["crc"], 0, "{counts}");
}

#[test]
fn one_lost_answer_under_afap_costs_a_repeat_not_the_session() {
    let _one = serial();
    // The first answer to cycle 50 never reaches the host (a plant board's
    // true state). With a 3-s supervision timeout a host that only waited
    // would be silent for 3 s, and the board would end the session after 2.
    let config = long_supervision();
    let sim_csv = temp("lose-once-sim.csv");
    common::sim_trace(&sim_csv, &["--duration", "1"]);
    for (role, flag, json_key) in [
        ("controller", "--controller-link", "link"),
        ("plant", "--plant-link", "plant_link"),
    ] {
        let board = Board::start_as(role, "serial", &["--fault", "lose-once"]);
        let link_csv = temp(&format!("lose-once-{role}.csv"));
        let out = common::afap(
            "1",
            &[
                "--config",
                &config,
                flag,
                &board.link(),
                "--trace",
                link_csv.to_str().expect("utf-8"),
            ],
        );
        assert!(out.status.success(), "{role}: {}", stderr(&out));
        let v = json(&out);
        assert_eq!(v["outcome"], "completed", "{role}: {v}");
        assert_eq!(v["misses"]["fallback_applied"], 0, "{role}: {v}");
        assert_eq!(v[json_key]["counts"]["lost"], 0, "{role}: {v}");
        assert_eq!(
            v["allocations"][role], 0,
            "{role}: the repeat allocates nothing"
        );
        let said = stderr(&out);
        assert!(said.contains("requests repeated 1;"), "{role}: {said}");
        assert!(
            !said.contains("the peer ended the session"),
            "{role}: {said}"
        );
        // The repeat's answer is the one the board computed once: the loop
        // flew exactly as `sim` does.
        assert!(
            std::fs::read(&link_csv).expect("run trace")
                == std::fs::read(&sim_csv).expect("sim trace"),
            "{role}: the trace differs from sim's"
        );
    }
}

#[test]
fn a_board_that_ends_a_session_after_2_s_of_silence_keeps_one_through_a_3_s_lockstep_wait() {
    let _one = serial();
    // Cycle 50 is never answered (a HEARTBEAT comes in its place): the
    // host waits out its whole 3-s supervision timeout on it, and the
    // board, which ends a session after 2 s without hearing the host,
    // must still be in it afterwards.
    let board_stderr = temp("withhold-board.stderr");
    let file = std::fs::File::create(&board_stderr).expect("stderr file");
    let board = Board::start_with_stderr(
        "controller",
        "serial",
        &["--fault", "withhold"],
        file.into(),
    );
    let out = common::afap(
        "1",
        &[
            "--config",
            &long_supervision(),
            "--controller-link",
            &board.link(),
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["outcome"], "completed", "{v}");
    assert_eq!(v["cycles"], 1000);
    assert_eq!(v["misses"]["fallback_applied"], 1, "{v}");
    assert!(
        !stderr(&out).contains("the peer ended the session"),
        "{}",
        stderr(&out)
    );
    drop(board);
    let said = std::fs::read_to_string(&board_stderr).expect("the board's stderr");
    assert!(!said.contains("the host went silent"), "{said}");
    assert!(said.contains("run 1 over"), "{said}");
}

#[test]
fn a_refused_handshake_says_why_in_run_json_error() {
    let _one = serial();
    // The boards run at 1000 Hz (their configuration); the run asks 500.
    for (role, flag) in [
        ("controller", "--controller-link"),
        ("plant", "--plant-link"),
    ] {
        let board = Board::start_as(role, "serial", &[]);
        let out = octohil(&[
            "run",
            "--afap",
            "--duration",
            "0.2",
            "--rate",
            "500",
            "--json",
            flag,
            &board.link(),
        ]);
        assert_eq!(out.status.code(), Some(1), "{role}: {}", stderr(&out));
        let v = json(&out);
        assert_eq!(v["stop_reason"], "startup_failed", "{role}: {v}");
        let error = v["error"].as_str().expect("an error");
        assert!(
            error.contains(&format!("the {role} process could not start"))
                && error.contains("refuses the rate 500 Hz"),
            "{role}: {error}"
        );
        assert!(!error.contains("ExitStatus"), "{role}: {error}");
    }
}
