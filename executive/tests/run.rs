//! `octohil run` with its real processes and real iceoryx2: determinism
//! against `sim`, process hygiene, isolation of concurrent runs, and the
//! supervision of faults (a killed, late or lying controller; SIGTERM and
//! SIGKILL of the executive).
//!
//! Every test takes one lock, so real-time runs never overlap on the 2 vCPUs
//! of the CI machine. No test asserts timing figures: the host's jitter is
//! measured by the benchmark, against cyclictest, not here.

mod common;

use std::path::PathBuf;
use std::process::{Child, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use common::{json, octohil, succeeded, temp};
use serde_json::Value;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn events(v: &Value, kind: &str) -> Vec<u64> {
    v["events"]
        .as_array()
        .expect("events")
        .iter()
        .filter(|e| e["kind"] == kind)
        .filter_map(|e| e["cycle"].as_u64())
        .collect()
}

fn alive(pid: u64) -> bool {
    // A zombie is dead for our purpose: its parent has not reaped it yet.
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => stat.split_whitespace().nth(2).is_none_or(|s| s != "Z"),
        Err(_) => false,
    }
}

fn role_pids(v: &Value, role: &str) -> Vec<u64> {
    v["processes"]
        .as_array()
        .expect("processes")
        .iter()
        .filter(|p| p["role"] == role)
        .filter_map(|p| p["pid"].as_u64())
        .collect()
}

#[test]
fn afap_trace_equals_sim_trace_for_every_controller_with_and_without_noise() {
    let _one = serial();
    for controller in ["fdsm", "lsm", "fsm", "pd"] {
        for noise in ["off", "default"] {
            let (run_csv, sim_csv) = (
                temp(&format!("run-{controller}-{noise}.csv")),
                temp(&format!("sim-{controller}-{noise}.csv")),
            );
            let common = [
                "--duration",
                "3",
                "--controller",
                controller,
                "--noise",
                noise,
            ];
            let run = octohil(
                &[
                    &["run", "--afap", "--trace", run_csv.to_str().expect("utf-8")][..],
                    &common,
                ]
                .concat(),
            );
            assert!(
                run.status.success(),
                "{}",
                String::from_utf8_lossy(&run.stderr)
            );
            let sim = octohil(
                &[
                    &["sim", "--trace", sim_csv.to_str().expect("utf-8")][..],
                    &common,
                ]
                .concat(),
            );
            assert!(sim.status.success());
            let (a, b) = (
                std::fs::read(&run_csv).expect("run trace"),
                std::fs::read(&sim_csv).expect("sim trace"),
            );
            assert_eq!(a.len(), b.len(), "{controller} {noise}: trace lengths");
            assert!(
                a == b,
                "{controller} with noise {noise}: run --afap and sim traces differ"
            );
        }
    }
}

#[test]
fn roles_are_separate_processes_and_none_is_left_after_the_run() {
    let _one = serial();
    let v = common::afap_json("1", &[]);
    assert_eq!(v["outcome"], "completed");
    assert_eq!(v["mode"], "afap");
    let exec = role_pids(&v, "executive");
    let (plant, controller) = (role_pids(&v, "plant"), role_pids(&v, "controller"));
    assert_eq!((exec.len(), plant.len(), controller.len()), (1, 1, 1));
    assert!(exec[0] != plant[0] && plant[0] != controller[0] && exec[0] != controller[0]);
    for pid in plant.iter().chain(&controller) {
        assert!(!alive(*pid), "pid {pid} outlived the run");
    }
}

#[test]
fn two_runs_at_once_do_not_cross_talk() {
    let _one = serial();
    let paths: Vec<PathBuf> = (0..2)
        .map(|i| temp(&format!("concurrent-{i}.csv")))
        .collect();
    let children: Vec<Child> = paths
        .iter()
        .zip(["11", "12"])
        .map(|(p, seed)| {
            common::command()
                .args([
                    "run",
                    "--afap",
                    "--duration",
                    "3",
                    "--seed",
                    seed,
                    "--trace",
                    p.to_str().expect("utf-8"),
                ])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("octohil starts")
        })
        .collect();
    for mut c in children {
        assert!(c.wait().expect("run ends").success());
    }
    for (p, seed) in paths.iter().zip(["11", "12"]) {
        let sim_csv = temp(&format!("concurrent-sim-{seed}.csv"));
        let sim = common::sim_trace(&sim_csv, &["--duration", "3", "--seed", seed]);
        assert!(
            std::fs::read(p).expect("run trace") == sim,
            "seed {seed}: a concurrent run saw the other's messages"
        );
    }
}

#[test]
fn no_cycle_path_allocates_after_warm_up() {
    let _one = serial();
    for mode in [&["--afap"][..], &[][..]] {
        let out = octohil(&[&["run", "--duration", "1", "--json"][..], mode].concat());
        assert!(out.status.success());
        let v = json(&out);
        let a = &v["allocations"];
        // Each process counts its own cycle thread after 10 warm-up cycles.
        for role in ["executive", "plant", "controller"] {
            assert_eq!(
                a[role], 0,
                "{role} allocated on its cycle path ({mode:?}): {a}"
            );
        }
    }
}

#[test]
fn a_killed_controller_is_detected_promptly_and_respawned_control_resumes() {
    let _one = serial();
    let v = succeeded(&[
        "run",
        "--duration",
        "4",
        "--fault",
        "kill@1000",
        "--respawn",
        "--json",
    ]);
    assert_eq!(v["outcome"], "completed");
    let exited = events(&v, "controller_exited");
    assert_eq!(exited.len(), 1, "{}", v["events"]);
    // Detected within a few cycles: usually within two, but the supervisor's
    // wait on the child is an ordinary thread, and on this shared 2-vCPU VM
    // its wake-up has taken 5 cycles (one CI run in several). This is not a
    // latency measurement: the bound only says the loop does not run on
    // for long with a dead controller.
    assert!(
        exited[0] >= 1000 && exited[0] <= 1050,
        "detected at cycle {}",
        exited[0]
    );
    let respawned = events(&v, "controller_respawned");
    assert_eq!(respawned.len(), 1, "{}", v["events"]);
    assert!(!events(&v, "fallback_applied").is_empty());
    assert!(v["misses"]["fallback_applied"]
        .as_u64()
        .is_some_and(|n| n >= 1));
    assert_eq!(role_pids(&v, "controller").len(), 2);
    // Control resumed and the vehicle is back on the target.
    let sse = v["position"]["steady_state_error_m"]
        .as_f64()
        .expect("completed run has an SSE");
    assert!(sse < 1e-3, "steady-state error {sse} m after the respawn");
    for pid in role_pids(&v, "controller")
        .iter()
        .chain(&role_pids(&v, "plant"))
    {
        assert!(!alive(*pid), "pid {pid} outlived the run");
    }
}

#[test]
fn without_respawn_a_dead_controller_stops_the_run_cleanly() {
    let _one = serial();
    let out = octohil(&["run", "--duration", "3", "--fault", "exit@500", "--json"]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    assert_eq!(v["outcome"], "stopped");
    assert_eq!(v["stop_reason"], "controller_exited");
    // The exit is seen by the supervisor thread (normal priority) through
    // waitpid; on a loaded 2-vCPU host that can take a few milliseconds.
    let exited = events(&v, "controller_exited");
    assert!(
        exited.first().is_some_and(|&k| (500..=510).contains(&k)),
        "{}",
        v["events"]
    );
    let cycles = v["cycles"].as_u64().expect("cycles");
    assert!((500..=510).contains(&cycles), "{cycles} cycles recorded");
}

#[test]
fn a_late_controller_gives_counted_misses_and_the_hold_policy() {
    let _one = serial();
    let v = succeeded(&[
        "run",
        "--duration",
        "2",
        "--fault",
        "sleep:30@500",
        "--json",
    ]);
    let late = v["misses"]["controller_late"].as_u64().expect("misses");
    // 30 ms asleep at 1 kHz: about 30 cycles without an answer.
    assert!(late >= 20, "{late} late cycles");
    assert!(v["misses"]["fallback_applied"].as_u64().expect("misses") >= late);
    assert!(
        events(&v, "fallback_applied").contains(&500),
        "{}",
        v["events"]
    );
    assert!(!events(&v, "control_resumed").is_empty());
    assert_eq!(v["policy"], "hold");
}

#[test]
fn a_nan_wrench_is_rejected_and_never_applied() {
    let _one = serial();
    let (run_csv, sim_csv) = (temp("nan-run.csv"), temp("nan-sim.csv"));
    let out = octohil(&[
        "run",
        "--afap",
        "--duration",
        "1",
        "--fault",
        "nan@300",
        "--json",
        "--trace",
        run_csv.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success());
    let v = json(&out);
    assert_eq!(v["misses"]["non_finite"], 1);
    assert_eq!(events(&v, "wrench_rejected"), vec![300]);
    let trace = std::fs::read_to_string(&run_csv).expect("trace");
    assert!(
        !trace.contains("NaN") && !trace.contains("nan"),
        "a NaN reached the plant"
    );
    // Cycle 300 applied the held wrench of cycle 299.
    let rows: Vec<&str> = trace.lines().skip(1).collect();
    let wrench = |row: &str| row.split(',').skip(7).collect::<Vec<_>>().join(",");
    assert_eq!(wrench(rows[300]), wrench(rows[299]));
    let sim_trace =
        String::from_utf8(common::sim_trace(&sim_csv, &["--duration", "1"])).expect("a text trace");
    let sim_rows: Vec<&str> = sim_trace.lines().skip(1).collect();
    assert_eq!(rows[..300], sim_rows[..300], "identical up to the fault");
}

fn spawn_run(args: &[&str]) -> (Child, Vec<u64>) {
    // "octohil: run ID: plant pid N, controller pid M"
    let (child, line) = common::spawn_until(args, |l| l.contains("plant pid"));
    let pids: Vec<u64> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .filter_map(|s| s.parse::<u64>().ok())
        .collect();
    let n = pids.len();
    (child, pids[n - 2..].to_vec())
}

#[test]
fn sigterm_of_the_executive_ends_with_a_summary_and_no_children() {
    let _one = serial();
    let (child, pids) = spawn_run(&["run", "--duration", "30", "--json"]);
    std::thread::sleep(Duration::from_millis(1500));
    let pid = nix::unistd::Pid::from_raw(i32::try_from(child.id()).expect("pid"));
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM).expect("signal");
    let out = child.wait_with_output().expect("run ends");
    assert_eq!(out.status.code(), Some(143));
    let v = json(&out);
    assert_eq!(v["stop_reason"], "sigterm");
    assert_eq!(v["outcome"], "stopped");
    assert!(v["cycles"].as_u64().is_some_and(|c| c > 500 && c < 30_000));
    for p in pids {
        assert!(!alive(p), "pid {p} outlived the executive");
    }
}

#[test]
fn after_sigkill_of_the_executive_its_children_exit_within_a_second_and_a_new_run_starts() {
    let _one = serial();
    let (mut child, pids) = spawn_run(&["run", "--duration", "30"]);
    std::thread::sleep(Duration::from_millis(1000));
    child.kill().expect("SIGKILL");
    let _ = child.wait();
    let deadline = Instant::now() + Duration::from_secs(1);
    while pids.iter().any(|&p| alive(p)) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    for p in &pids {
        assert!(
            !alive(*p),
            "pid {p} still alive 1 s after the executive was killed"
        );
    }
    let out = common::afap("0.5", &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(json(&out)["outcome"], "completed");
}

#[test]
fn an_out_of_limit_wrench_is_rejected() {
    let _one = serial();
    let out = octohil(&[
        "run",
        "--afap",
        "--duration",
        "1",
        "--fault",
        "out-of-limit@200",
        "--json",
    ]);
    assert!(out.status.success());
    let v = json(&out);
    assert_eq!(v["misses"]["out_of_limit"], 1);
    assert_eq!(events(&v, "wrench_rejected"), vec![200]);
}

#[test]
fn a_dead_plant_stops_the_run_cleanly() {
    let _one = serial();
    let (child, pids) = spawn_run(&["run", "--duration", "30", "--json"]);
    std::thread::sleep(Duration::from_millis(1000));
    let plant = nix::unistd::Pid::from_raw(i32::try_from(pids[0]).expect("pid"));
    nix::sys::signal::kill(plant, nix::sys::signal::Signal::SIGKILL).expect("signal");
    let out = child.wait_with_output().expect("run ends");
    assert_eq!(out.status.code(), Some(1));
    let v = json(&out);
    assert_eq!(v["stop_reason"], "plant_lost");
    assert_eq!(v["outcome"], "stopped");
    assert!(!alive(pids[1]), "the controller outlived the run");
}

#[test]
fn every_cycle_is_in_the_log_and_report_gives_the_run_metrics() {
    let _one = serial();
    let log = temp("afap.mcap");
    let out = common::afap("2", &["--log", log.to_str().expect("utf-8")]);
    assert!(out.status.success());
    let v = json(&out);
    assert_eq!(v["logger_dropped"], 0);
    let report = octohil(&["report", log.to_str().expect("utf-8"), "--json"]);
    assert!(
        report.status.success(),
        "{}",
        String::from_utf8_lossy(&report.stderr)
    );
    let r = json(&report);
    assert_eq!(r["cycles"], 2000, "one record per cycle");
    assert_eq!(r["mode"], "afap");
    common::assert_same(&v, &r, &common::REPRODUCED);
}

#[test]
fn report_reproduces_a_real_time_runs_timing_misses_and_events() {
    let _one = serial();
    let log = temp("realtime.mcap");
    let log_arg = log.to_str().expect("utf-8");
    // A late controller, so there are misses and events to reproduce.
    let v = succeeded(&[
        "run",
        "--duration",
        "1",
        "--json",
        "--log",
        log_arg,
        "--fault",
        "sleep:5@300",
    ]);
    assert_eq!(v["log"], log_arg);
    let r = succeeded(&["report", log_arg, "--json"]);
    assert_eq!(r["mode"], "realtime");
    assert_eq!(r["complete_file"], true);
    common::assert_same(&v, &r, &common::REPRODUCED);
    assert!(v["timing"]["wakeup"]["count"]
        .as_u64()
        .is_some_and(|n| n > 0));
    assert!(v["misses"]["controller_late"]
        .as_u64()
        .is_some_and(|n| n > 0));
    let kinds = |x: &Value| -> Vec<String> {
        x["events"]
            .as_array()
            .expect("events")
            .iter()
            .map(|e| format!("{}@{}", e["kind"], e["cycle"]))
            .collect()
    };
    assert_eq!(kinds(&v), kinds(&r), "the log has the run's events");
}

#[test]
fn sigint_finishes_the_log_properly() {
    let _one = serial();
    let log = temp("sigint.mcap");
    let log_arg = log.to_str().expect("utf-8");
    let (child, _pids) = spawn_run(&["run", "--duration", "30", "--json", "--log", log_arg]);
    std::thread::sleep(Duration::from_millis(1500));
    let pid = nix::unistd::Pid::from_raw(i32::try_from(child.id()).expect("pid"));
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGINT).expect("signal");
    let out = child.wait_with_output().expect("run ends");
    assert_eq!(out.status.code(), Some(130));
    let v = json(&out);
    let r = succeeded(&["report", log_arg, "--json"]);
    assert_eq!(r["complete_file"], true, "summary and indexes written");
    assert_eq!(r["cycles"], v["cycles"]);
    assert_eq!(r["timing"], v["timing"]);
    let last = r["events"]
        .as_array()
        .and_then(|e| e.last())
        .expect("events");
    assert_eq!(last["kind"], "stopped");
    assert_eq!(last["detail"], "sigint");
}

#[test]
fn a_log_of_a_killed_run_is_readable_up_to_its_last_complete_chunk() {
    let _one = serial();
    let log = temp("killed.mcap");
    let (mut child, _pids) = spawn_run(&[
        "run",
        "--duration",
        "30",
        "--log",
        log.to_str().expect("utf-8"),
    ]);
    std::thread::sleep(Duration::from_millis(3500));
    child.kill().expect("SIGKILL");
    let _ = child.wait();
    std::thread::sleep(Duration::from_millis(200));
    let report = octohil(&["report", log.to_str().expect("utf-8"), "--json"]);
    assert!(
        report.status.success(),
        "{}",
        String::from_utf8_lossy(&report.stderr)
    );
    let r = json(&report);
    let cycles = r["cycles"].as_u64().expect("cycles");
    // Chunks close every second of log time: after three seconds of running
    // at least the first second is on disk.
    assert!((1000..30_000).contains(&cycles), "{cycles} cycles readable");
    assert_eq!(r["complete_file"], false);
    // The file grew by whole records: it ends exactly at a record's end,
    // which a streaming reader (Foxglove's) reads to the end without error.
    let bytes = std::fs::read(&log).expect("the log");
    assert_eq!(whole_records_end(&bytes), bytes.len(), "a record cut short");
    // And log recover makes it a complete file with every cycle.
    let fixed = temp("killed-recovered.mcap");
    let out = octohil(&[
        "log",
        "recover",
        log.to_str().expect("utf-8"),
        fixed.to_str().expect("utf-8"),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let recovered = json(&out);
    assert_eq!(recovered["input_complete"], false);
    let report = json(&octohil(&[
        "report",
        fixed.to_str().expect("utf-8"),
        "--json",
    ]));
    assert_eq!(report["cycles"].as_u64(), Some(cycles));
    assert_eq!(report["complete_file"], true);
}

/// Where the last whole top-level record of an MCAP file ends.
fn whole_records_end(bytes: &[u8]) -> usize {
    let mut at = 8; // the magic
    while let Some(len) = bytes
        .get(at + 1..at + 9)
        .and_then(|b| b.try_into().ok())
        .map(u64::from_le_bytes)
        .and_then(|l| usize::try_from(l).ok())
    {
        match (at + 9).checked_add(len) {
            Some(end) if end <= bytes.len() => at = end,
            _ => break,
        }
    }
    at
}

#[test]
fn an_emulated_link_delays_and_loses_answers_repeatably() {
    let _one = serial();
    let run = |extra: &[&str]| {
        let mut args = vec!["run", "--afap", "--duration", "1", "--json"];
        args.extend_from_slice(extra);
        succeeded(&args)
    };
    // 10 ms at 1 kHz: the first 10 cycles have no command old enough.
    let delayed = run(&["--link-delay", "10"]);
    assert_eq!(delayed["misses"]["controller_late"], 10);
    assert_eq!(delayed["misses"]["fallback_applied"], 10);
    let plain = run(&[]);
    assert_ne!(
        delayed["position"], plain["position"],
        "a delayed loop flies differently"
    );
    // Loss: about the asked share, and the same draws every time.
    let lossy = run(&["--link-loss", "0.1", "--link-jitter", "3"]);
    let lost = lossy["misses"]["controller_late"].as_u64().expect("count");
    assert!((50..=150).contains(&lost), "{lost} of 1000 lost at p = 0.1");
    let again = run(&["--link-loss", "0.1", "--link-jitter", "3"]);
    assert_eq!(lossy["position"], again["position"]);
    assert_eq!(lossy["misses"], again["misses"]);
    // Bad values are refused before anything starts.
    let out = octohil(&["run", "--link-loss", "1.5"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--link-loss"));
}

#[test]
fn every_formulation_runs_as_separate_processes_and_says_which_ran() {
    let _one = serial();
    for formulation in ["dual-quaternion", "newton-euler"] {
        let (run_csv, sim_csv) = (
            temp(&format!("run-{formulation}.csv")),
            temp(&format!("sim-{formulation}.csv")),
        );
        let common = ["--duration", "2", "--formulation", formulation, "--json"];
        let run = succeeded(
            &[
                &["run", "--afap", "--trace", run_csv.to_str().expect("utf-8")][..],
                &common,
            ]
            .concat(),
        );
        let sim = succeeded(
            &[
                &["sim", "--trace", sim_csv.to_str().expect("utf-8")][..],
                &common,
            ]
            .concat(),
        );
        assert_eq!(run["formulation"], formulation);
        assert_eq!(sim["formulation"], formulation);
        let (a, b) = (
            std::fs::read(&run_csv).expect("run trace"),
            std::fs::read(&sim_csv).expect("sim trace"),
        );
        assert!(a == b, "{formulation}: run --afap and sim traces differ");
        // And it is not the twistor loop under another name.
        let twistor = temp(&format!("sim-twistor-vs-{formulation}.csv"));
        assert!(common::sim_trace(&twistor, &["--duration", "2"]) != a);
    }
    let bad = octohil(&["sim", "--formulation", "euler-angles"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("newton-euler"));
}

#[test]
fn the_text_summary_names_priority_and_cpu_in_words() {
    let _one = serial();
    let out = octohil(&["run", "--afap", "--duration", "0.1", "--cpu", "0"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("mode afap"))
        .unwrap_or_else(|| panic!("no mode line in {text}"));
    assert!(!line.contains("Some(") && !line.contains("None"), "{line}");
    assert!(line.contains("on CPU 0"), "{line}");
}

#[test]
fn a_spinning_release_reports_its_window_allocates_nothing_and_refuses_half_a_period() {
    let _one = serial();
    let v = succeeded(&["run", "--json", "--duration", "0.5", "--spin-us", "100"]);
    assert_eq!(v["outcome"], "completed");
    assert_eq!(v["spin"]["window_us"], 100);
    let share = v["spin"]["spin_share"].as_f64().expect("share");
    assert!(
        share > 0.0 && share <= 0.11,
        "at most the window's share: {share}"
    );
    for role in ["executive", "plant", "controller"] {
        assert_eq!(v["allocations"][role], 0, "{role}");
    }
    // Without the flag nothing spins.
    let v = succeeded(&["run", "--json", "--duration", "0.2"]);
    assert_eq!(v["spin"]["window_us"], 0);
    assert_eq!(v["spin"]["spin_share"], 0.0);
    let out = octohil(&["run", "--duration", "0.2", "--spin-us", "500"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("executive.spin_us") && stderr.contains("half the period"),
        "{stderr}"
    );
}

/// Two CPUs or more: polled hops put the executive on a CPU of its own.
fn cpus() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
}

#[test]
fn polled_hops_move_the_executive_apart_allocate_nothing_and_wake_a_respawned_controller() {
    let _one = serial();
    let quiet = [
        "run",
        "--json",
        "--duration",
        "1",
        "--spin-us",
        "100",
        "--poll-us",
        "50",
    ];
    if cpus() < 2 {
        let out = octohil(&quiet);
        assert_eq!(out.status.code(), Some(2), "one CPU: refused");
        return;
    }
    let v = succeeded(&quiet);
    assert_eq!(v["outcome"], "completed");
    assert_eq!(v["poll"]["window_us"], 50);
    for role in ["executive", "plant", "controller"] {
        assert_eq!(v["allocations"][role], 0, "{role}");
    }
    // The roles on the last CPU, the executive on the next one round.
    assert_eq!(v["realtime"]["affinity"].as_u64(), Some(0));
    // (A respawn makes the plant's notifier allocate as it connects to the
    // new controller's listener, polled or not: that run is not held to
    // zero allocations.)
    let v = succeeded(&[
        "run",
        "--json",
        "--duration",
        "4",
        "--spin-us",
        "100",
        "--poll-us",
        "50",
        "--fault",
        "kill@1000",
        "--respawn",
    ]);
    assert_eq!(v["outcome"], "completed");
    // A new controller waits for its first state on its event: the release
    // after it came up says to wake it, so control resumes at once. Without
    // that its wait would sit out 100-ms timeouts with every state polled
    // past it, and the fallback would last to the end of the run.
    let respawned = events(&v, "controller_respawned");
    assert_eq!(respawned.len(), 1, "{}", v["events"]);
    let resumed: Vec<u64> = events(&v, "control_resumed")
        .into_iter()
        .filter(|&k| k >= respawned[0])
        .collect();
    assert!(
        resumed.first().is_some_and(|&k| k <= respawned[0] + 50),
        "control resumed at {resumed:?} after the respawn at {}",
        respawned[0]
    );
    let sse = v["position"]["steady_state_error_m"]
        .as_f64()
        .expect("completed run has an SSE");
    assert!(sse < 1e-3, "steady-state error {sse} m after the respawn");
}

#[test]
fn under_polled_hops_a_hung_controller_costs_the_executive_only_its_windows() {
    let _one = serial();
    if cpus() < 2 {
        return;
    }
    let cpu_of = |v: &Value, role: &str| -> f64 {
        v["processes"]
            .as_array()
            .expect("processes")
            .iter()
            .find(|p| p["role"] == role)
            .and_then(|p| p["cpu_time_s"].as_f64())
            .expect("the executive's CPU time")
    };
    // The controller stopped (SIGSTOP) for 2.5 s of a 4-s run at 250 Hz:
    // the executive polls 50 us after each release, then waits for the
    // deadline (3.2 ms) in the kernel. Had its poll run to the deadline, the
    // hang alone would cost it 625 x 3.15 ms, about 2 s of CPU; bounded, it
    // costs 625 x 50 us. The rate is 250 Hz so that the executive's own
    // work in this unoptimised build (about 0.1 ms a cycle, mostly the log's
    // compression) stays far below the bound at every cycle count.
    let (child, pids) = spawn_run(&[
        "run",
        "--json",
        "--duration",
        "4",
        "--rate",
        "250",
        "--poll-us",
        "50",
        "--policy",
        "safe",
    ]);
    let controller = nix::unistd::Pid::from_raw(i32::try_from(pids[1]).expect("pid"));
    std::thread::sleep(Duration::from_millis(700));
    nix::sys::signal::kill(controller, nix::sys::signal::Signal::SIGSTOP).expect("SIGSTOP");
    std::thread::sleep(Duration::from_millis(2500));
    nix::sys::signal::kill(controller, nix::sys::signal::Signal::SIGCONT).expect("SIGCONT");
    let out = child.wait_with_output().expect("the run ends");
    let v = json(&out);
    let late = v["misses"]["controller_late"].as_u64().expect("late count");
    assert!(late >= 500, "the hang shows as late cycles: {late}");
    let cpu = cpu_of(&v, "executive");
    assert!(
        cpu < 1.5,
        "the executive used {cpu:.2} s of CPU in a 4-s run with the controller hung for 2.5 s"
    );
}

/// `octohil run ARGS` with stderr on a new pseudo-terminal: what it drew
/// there, and its stdout.
fn run_on_a_terminal(args: &[&str]) -> (String, Vec<u8>) {
    let (stderr, reader) = common::terminal();
    let child = common::command()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(stderr)
        .spawn()
        .expect("octohil starts");
    let out = child.wait_with_output().expect("the run ends");
    assert!(out.status.success(), "the run failed");
    (reader.join().expect("reader"), out.stdout)
}

#[test]
fn on_a_terminal_a_run_keeps_a_status_line_and_quiet_or_a_pipe_keeps_none() {
    let _one = serial();
    let (drawn, stdout) = run_on_a_terminal(&["run", "--duration", "1.5", "--json"]);
    assert!(
        drawn.contains("cycle ") && drawn.contains(" of 1500 | late "),
        "no status line on the terminal: {drawn:?}"
    );
    assert!(drawn.contains("| log "), "{drawn:?}");
    // --json on stdout is untouched by it.
    let v: Value = serde_json::from_slice(&stdout).expect("one JSON object");
    assert_eq!(v["outcome"], "completed");
    let (drawn, _) = run_on_a_terminal(&["run", "--duration", "0.5", "--quiet"]);
    assert!(
        !drawn.contains(" of 500 | late "),
        "--quiet drew: {drawn:?}"
    );
    // Not a terminal: nothing of it in the captured stderr.
    let out = octohil(&["run", "--duration", "0.5"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains(" | late "));
}
