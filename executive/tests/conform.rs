//! `octohil conform` against `octohil board`: the emulator passes every
//! check over serial and SLCAN, in both roles and both precisions, and a
//! board broken on purpose fails the check named for its fault and no
//! other. Each pair (board, conform) has a pseudo-terminal of its own, so
//! they run side by side.

mod common;

use std::process::Stdio;

use common::{command, json, Board};
use serde_json::Value;

/// `conform --json` against `board`: its exit code and its object.
fn conform(board: &Board, role: &str, precision: &str) -> (Option<i32>, Value) {
    let out = command()
        .args(["conform", "--json", "--link", &board.link()])
        .args(["--role", role, "--precision", precision])
        .output()
        .expect("octohil conform runs");
    (out.status.code(), json(&out))
}

const CHECKS: [&str; 11] = [
    "handshake",
    "refuses_the_other_role",
    "refuses_another_version",
    "time_sync",
    "lockstep",
    "fallback_accepted",
    "corrupted_frame",
    "repeated_cycle",
    "skipped_cycle",
    "bye",
    "host_silence",
];

fn failed(v: &Value) -> Vec<String> {
    v["checks"]
        .as_array()
        .expect("checks")
        .iter()
        .filter(|c| c["passed"] != true)
        .map(|c| format!("{}: {}", c["name"], c["detail"]))
        .collect()
}

#[test]
fn the_emulator_passes_every_check_in_every_link_role_and_precision() {
    let mut runs = Vec::new();
    for scheme in ["serial", "slcan"] {
        for role in ["controller", "plant"] {
            for precision in ["f64", "f32"] {
                runs.push(std::thread::spawn(move || {
                    let board = Board::start_as(role, scheme, &[]);
                    let (code, v) = conform(&board, role, precision);
                    (format!("{scheme} {role} {precision}"), code, v)
                }));
            }
        }
    }
    for run in runs {
        let (what, code, v) = run.join().expect("a conform run");
        assert_eq!(failed(&v), Vec::<String>::new(), "{what}");
        assert_eq!(code, Some(0), "{what}");
        assert_eq!(v["passed"], true);
        let names: Vec<&str> = v["checks"]
            .as_array()
            .expect("checks")
            .iter()
            .map(|c| c["name"].as_str().expect("name"))
            .collect();
        assert_eq!(names, CHECKS, "{what}: every check, in order");
        assert_eq!(v["board"]["version"], 1);
        assert_eq!(v["board"]["role"], what.split(' ').nth(1).expect("role"));
        assert_eq!(
            v["board"]["precision"],
            what.split(' ').nth(2).expect("precision")
        );
    }
}

#[test]
fn a_broken_board_fails_the_check_named_for_its_fault_and_only_that_one() {
    let faults = [
        ("crc", "lockstep"),
        ("cycle", "lockstep"),
        ("precision", "lockstep"),
        ("no-time-sync", "time_sync"),
        ("ignore-silence", "host_silence"),
        ("ack-precision", "handshake"),
        ("lose-once", "lockstep"),
    ];
    let runs: Vec<_> = faults
        .into_iter()
        .map(|(fault, check)| {
            std::thread::spawn(move || {
                let board = Board::start_as("controller", "serial", &["--fault", fault]);
                let (code, v) = conform(&board, "controller", "f64");
                (fault, check, code, v)
            })
        })
        .collect();
    for run in runs {
        let (fault, check, code, v) = run.join().expect("a conform run");
        let failed = failed(&v);
        assert_eq!(failed.len(), 1, "--fault {fault}: {failed:?}");
        assert!(
            failed[0].starts_with(&format!("\"{check}\"")),
            "--fault {fault}: {failed:?}"
        );
        assert_eq!(code, Some(1), "--fault {fault}");
        assert_eq!(v["passed"], false);
    }
}

#[test]
fn with_nobody_on_the_link_conform_says_so_and_exits_2() {
    let silent = io::serial::Port::open_pty().expect("pty");
    let out = command()
        .args(["conform", "--link", &format!("serial:{}", silent.path())])
        .output()
        .expect("octohil conform runs");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no board answered"), "{stderr}");
}

#[test]
fn socketcan_boards_conform_where_the_kernel_has_vcan() {
    let spec: io::spec::LinkSpec = "can:vcan0".parse().expect("spec");
    if let Err(e) = spec.open(io::serial::End::Host) {
        assert!(
            std::env::var("OCTOHIL_REQUIRE_VCAN").as_deref() != Ok("1"),
            "OCTOHIL_REQUIRE_VCAN=1 and no vcan0: {e}"
        );
        eprintln!("SKIPPED: conform over SocketCAN needs vcan0: {e}");
        return;
    }
    for link in ["can:vcan0", "can:vcan0:fd"] {
        let mut child = command()
            .args(["board", "--role", "controller", "--link", link])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("octohil board starts");
        std::thread::sleep(std::time::Duration::from_millis(300));
        let out = command()
            .args(["conform", "--json", "--link", link])
            .output()
            .expect("octohil conform runs");
        let _ = child.kill();
        let _ = child.wait();
        let v = json(&out);
        assert_eq!(failed(&v), Vec::<String>::new(), "{link}");
    }
}
