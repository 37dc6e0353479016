//! The `octohil` command line, run as a user runs it: JSON shape, exit codes,
//! byte-identical traces, errors that name the file and the key.

mod common;

use common::{json, octohil, succeeded, temp};

#[test]
fn sim_json_has_the_documented_keys() {
    let v = succeeded(&["sim", "--json", "--duration", "2"]);
    assert_eq!(v["controller"], "fdsm");
    assert_eq!(v["noise"], "default");
    assert_eq!(v["seed"], 2025);
    assert_eq!(v["formulation"], "twistor");
    assert_eq!(v["cycles"], 2000);
    assert_eq!(v["rate_hz"], 1000.0);
    assert_eq!(v["duration_s"], 2.0);
    assert_eq!(v["outcome"], "completed");
    for key in [
        "overshoot_m",
        "settling_time_s",
        "settling_time_5pct_s",
        "steady_state_error_m",
        "force_variance_sum",
    ] {
        assert!(v["position"].get(key).is_some(), "position.{key}");
    }
    for key in [
        "overshoot",
        "settling_time_s",
        "settling_time_5pct_s",
        "steady_state_error",
        "torque_variance_sum",
    ] {
        assert!(v["attitude"].get(key).is_some(), "attitude.{key}");
    }
    assert_eq!(v["force_variance"].as_array().map(Vec::len), Some(3));
    assert_eq!(v["torque_variance"].as_array().map(Vec::len), Some(3));
}

#[test]
fn same_seed_gives_byte_identical_traces_and_another_seed_does_not() {
    let (a, b, c) = (temp("a.csv"), temp("b.csv"), temp("c.csv"));
    for (path, seed) in [(&a, "7"), (&b, "7"), (&c, "8")] {
        let out = octohil(&[
            "sim",
            "--duration",
            "1",
            "--seed",
            seed,
            "--trace",
            path.to_str().expect("utf-8 path"),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let (ta, tb, tc) = (
        std::fs::read(&a).expect("trace a"),
        std::fs::read(&b).expect("trace b"),
        std::fs::read(&c).expect("trace c"),
    );
    assert_eq!(ta, tb, "same seed, same bytes");
    assert_ne!(ta, tc, "another seed, other noise");
    let text = String::from_utf8(ta).expect("utf-8");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,rx,ry,rz,px,py,pz,fx,fy,fz,tx,ty,tz"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 1000);
    assert!(rows[0].starts_with("0.0000000000000000e0,"), "{}", rows[0]);
    assert_eq!(rows[999].split(',').count(), 13);
}

#[test]
fn noise_free_traces_do_not_depend_on_the_seed() {
    let (a, b) = (temp("off-a.csv"), temp("off-b.csv"));
    for (path, seed) in [(&a, "1"), (&b, "2")] {
        let out = octohil(&[
            "sim",
            "--noise",
            "off",
            "--duration",
            "0.5",
            "--seed",
            seed,
            "--trace",
            path.to_str().expect("utf-8 path"),
        ]);
        assert!(out.status.success());
    }
    assert_eq!(std::fs::read(&a).expect("a"), std::fs::read(&b).expect("b"));
}

#[test]
fn a_diverged_run_exits_1_and_reports_the_cycle() {
    let cfg = temp("diverge.toml");
    std::fs::write(
        &cfg,
        "[controller.fdsm]\ncosh = \"literal\"\nk2 = 10.0\nk3 = 10.0\n",
    )
    .expect("write config");
    let out = octohil(&["sim", "--json", "--config", cfg.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(1));
    let v = json(&out);
    assert_eq!(v["outcome"], "diverged");
    assert!(v["diverged_at_cycle"].as_u64().is_some_and(|c| c > 0));
}

#[test]
fn config_errors_name_the_file_and_the_key_and_exit_2() {
    let cfg = temp("typo.toml");
    std::fs::write(&cfg, "[controller.fdsm]\nk_one = 5.0\n").expect("write config");
    let out = octohil(&["sim", "--config", cfg.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("typo.toml") && err.contains("k_one"), "{err}");

    std::fs::write(&cfg, "[scenario]\nrate_hz = -5.0\n").expect("write config");
    let out = octohil(&["sim", "--config", cfg.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("typo.toml") && err.contains("scenario.rate_hz"),
        "{err}"
    );

    let out = octohil(&["sim", "--config", "/nonexistent/octohil.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let out = octohil(&["sim", "--controller", "mpc"]);
    assert_eq!(out.status.code(), Some(2));
    let out = octohil(&["sim", "--rate", "0"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn printed_defaults_are_a_valid_config_that_reproduces_the_default_run() {
    let out = octohil(&["config", "--print-default"]);
    assert!(out.status.success());
    let cfg = temp("default.toml");
    std::fs::write(&cfg, &out.stdout).expect("write defaults");
    let with_file = octohil(&[
        "sim",
        "--json",
        "--duration",
        "1",
        "--config",
        cfg.to_str().expect("utf-8"),
    ]);
    let without = octohil(&["sim", "--json", "--duration", "1"]);
    let (mut a, mut b) = (json(&with_file), json(&without));
    for v in [&mut a, &mut b] {
        let o = v.as_object_mut().expect("object");
        o.remove("wall_time_s");
        o.remove("realtime_factor");
        // Resident memory is the process's, not the run's: it varies.
        let rss = o.remove("peak_rss_kib").and_then(|r| r.as_u64());
        assert!(rss.is_some_and(|kib| kib > 0), "peak_rss_kib: {rss:?}");
    }
    assert_eq!(a, b);
}

#[test]
fn sweep_json_rows_carry_the_paper_ids() {
    let v = succeeded(&["sweep", "--json", "--duration", "1", "--noise", "off"]);
    let rows = v["rows"].as_array().expect("rows");
    let ids: Vec<&str> = rows.iter().filter_map(|r| r["id"].as_str()).collect();
    for id in [
        "original",
        "k1=1",
        "k1=10",
        "k2=10",
        "k2=50",
        "k3=1",
        "k3=10",
        "a=20",
        "a=1",
        "b=0.01",
        "b=1",
        "k3=5",
        "k3=20",
        "alpha=0.3",
        "alpha=0.7",
        "surface_gain=1",
        "cosh=literal",
    ] {
        assert!(ids.contains(&id), "row {id}");
    }
    assert_eq!(rows[1]["params"]["k1"], 1.0);
    assert_eq!(rows[0]["metrics"]["controller"], "fdsm");
}

#[test]
fn compare_runs_four_controllers_at_two_noise_levels() {
    let out = octohil(&["compare", "--json", "--duration", "1"]);
    assert!(out.status.success());
    let v = json(&out);
    let rows = v["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 8);
    let pairs: Vec<(String, String)> = rows
        .iter()
        .map(|r| {
            (
                r["id"].as_str().unwrap_or("").to_string(),
                r["params"]["noise"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect();
    assert!(pairs.contains(&("pd".into(), "off".into())));
    assert!(pairs.contains(&("fsm".into(), "default".into())));
}

#[test]
fn report_of_a_sim_log_equals_the_sim_metrics_to_the_last_bit() {
    let log = temp("sim.mcap");
    let sim = octohil(&[
        "sim",
        "--json",
        "--duration",
        "3",
        "--log",
        log.to_str().expect("utf-8"),
    ]);
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let report = octohil(&["report", log.to_str().expect("utf-8"), "--json"]);
    assert!(
        report.status.success(),
        "{}",
        String::from_utf8_lossy(&report.stderr)
    );
    let (a, b) = (json(&sim), json(&report));
    for key in [
        "position",
        "attitude",
        "force_variance",
        "torque_variance",
        "cycles",
        "controller",
        "noise",
        "seed",
    ] {
        assert_eq!(a[key], b[key], "{key}");
    }
    assert_eq!(b["complete_file"], true);
    assert_eq!(a["log"], log.to_str().expect("utf-8"));
}

#[test]
fn report_refuses_a_file_that_is_not_a_log() {
    let bad = temp("not-a-log.mcap");
    std::fs::write(&bad, b"hello").expect("write");
    let out = octohil(&["report", bad.to_str().expect("utf-8"), "--json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not-a-log.mcap"));
}

#[test]
fn report_overlays_several_logs_and_writes_the_seven_plots() {
    let (a, b) = (temp("fdsm.mcap"), temp("pd.mcap"));
    let (a_arg, b_arg) = (a.to_str().expect("utf-8"), b.to_str().expect("utf-8"));
    let fdsm = succeeded(&["sim", "--duration", "1", "--json", "--log", a_arg]);
    let pd = succeeded(&[
        "sim",
        "--duration",
        "1",
        "--controller",
        "pd",
        "--json",
        "--log",
        b_arg,
    ]);
    let plots = temp("plots");
    let out = octohil(&[
        "report",
        a_arg,
        b_arg,
        "--json",
        "--plots",
        plots.to_str().expect("utf-8"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let both: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("one JSON array of reports");
    let both = both.as_array().expect("an array for several logs");
    assert_eq!(both.len(), 2);
    for (run, report) in [(&fdsm, &both[0]), (&pd, &both[1])] {
        assert_eq!(run["controller"], report["controller"]);
        for key in ["position", "attitude", "force_variance", "torque_variance"] {
            assert_eq!(run[key], report[key], "{key}");
        }
        assert!(report.get("timing").is_none(), "sim logs measure no timing");
    }
    for name in [
        "fig5_trajectory.png",
        "fig6_relative_position.png",
        "fig7_relative_mrp.png",
        "fig8_control_force.png",
        "fig9_control_torque.png",
        "fig10_axis_thrust.png",
        "latency_percentiles.png",
    ] {
        let bytes = std::fs::read(plots.join(name)).expect(name);
        assert!(bytes.starts_with(b"\x89PNG"), "{name} is a PNG");
    }
}

#[test]
fn a_missing_log_is_one_clear_error_said_once() {
    let out = octohil(&["report", "/nonexistent/run.mcap"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("No such file").count(), 1, "{stderr}");
    let out = octohil(&["run", "--config", "/nonexistent/octohil.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("No such file").count(), 1, "{stderr}");
}

#[test]
fn the_help_says_what_the_tool_does_now() {
    let out = octohil(&["--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("real-time executive"), "{help}");
    assert!(!help.contains("(next)"), "{help}");
}

#[test]
fn a_reader_that_closes_the_pipe_ends_a_printing_command_quietly() {
    use std::os::unix::process::ExitStatusExt as _;
    for args in [
        &["config", "--print-default"][..],
        &["sim", "--duration", "0.1", "--json"],
    ] {
        let (reader, writer) = std::io::pipe().expect("a pipe");
        drop(reader); // `| head` that has already gone
        let out = common::command()
            .args(args)
            .stdout(writer)
            .stderr(std::process::Stdio::piped())
            .output()
            .expect("octohil starts");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_eq!(out.status.signal(), Some(13), "{args:?}: SIGPIPE, as cat");
    }
}
