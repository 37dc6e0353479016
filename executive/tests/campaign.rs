//! `octohil campaign` as a user (or a Slurm array) drives it: plan, shards
//! run apart and merged, a shard missing or killed, bad input, and each
//! run's figures against `sim --json`'s for the same parameters.

mod common;

use common::{json, octohil, temp};
use serde_json::Value;

/// A 2 x 3 x 4-seed campaign of 2-s runs in its own folder; its path.
fn grid(name: &str) -> String {
    let dir = temp(name);
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::write(dir.join("base.toml"), "[scenario]\nduration_s = 2.0\n").expect("base");
    let file = dir.join("grid.toml");
    std::fs::write(
        &file,
        "base = \"base.toml\"\nlaws = [\"fdsm\", \"lsm\"]\n[axes]\n\"controller.fdsm.k2\" = { from = 30.0, to = 40.0, steps = 3 }\nseeds = { from = 1, to = 4 }\n",
    )
    .expect("campaign");
    file.display().to_string()
}

fn ok(args: &[&str]) -> std::process::Output {
    let out = octohil(args);
    assert!(
        out.status.success(),
        "octohil {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// `campaign merge ARGS`, which must refuse (exit 1): its stderr and
/// its stdout.
fn merge_refused(args: &[&str]) -> (String, Vec<u8>) {
    let out = octohil(&[&["campaign", "merge"][..], args].concat());
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    (stderr, out.stdout)
}

/// `campaign merge DIR` as its JSON, text and CSV bytes.
fn merged(dir: &str) -> (Vec<u8>, Vec<u8>, Vec<u8>) {
    let csv = format!("{dir}.csv");
    let j = ok(&["campaign", "merge", dir, "--json", "--csv", &csv]).stdout;
    let t = ok(&["campaign", "merge", dir]).stdout;
    (j, t, std::fs::read(&csv).expect("csv"))
}

#[test]
fn three_shards_merge_to_the_bytes_of_one_and_a_missing_shard_is_named() {
    let file = grid("grid-shards");
    let plan = json(&ok(&["campaign", "plan", &file, "--json"]));
    assert_eq!(plan["runs"], 24);
    let names: Vec<&str> = plan["axes"]
        .as_array()
        .expect("axes")
        .iter()
        .filter_map(|a| a["name"].as_str())
        .collect();
    assert_eq!(names, ["law", "controller.fdsm.k2", "seed"]);
    let (one, three) = (temp("grid-one"), temp("grid-three"));
    let (one, three) = (one.to_str().expect("utf-8"), three.to_str().expect("utf-8"));
    ok(&["campaign", "run", &file, "--out", one, "--jobs", "2"]);
    for i in 0..3 {
        let shard = format!("{i}/3");
        ok(&[
            "campaign", "run", &file, "--shard", &shard, "--out", three, "--jobs", "1",
        ]);
    }
    let (a, b) = (merged(one), merged(three));
    assert!(a.0 == b.0, "the JSON differs");
    assert!(a.1 == b.1, "the text differs");
    assert!(a.2 == b.2, "the CSV differs");
    let m: Value = serde_json::from_slice(&a.0).expect("JSON");
    assert_eq!(m["runs"], 24);
    assert_eq!(m["points"].as_array().map(Vec::len), Some(6));
    assert_eq!(m["table"].as_array().map(Vec::len), Some(24));
    assert_eq!(m["points"][0]["seeds"], serde_json::json!([1, 2, 3, 4]));
    let stats = &m["points"][0]["figures"]["position.steady_state_error_m"];
    assert_eq!(stats["n"], 4);
    assert!(stats["min"].as_f64() <= stats["median"].as_f64());
    assert!(stats["median"].as_f64() <= stats["max"].as_f64());
    // A shard deleted: its runs and its file are named, and nothing printed.
    std::fs::remove_file(format!("{three}/shard-1-of-3.jsonl")).expect("remove");
    let (stderr, stdout) = merge_refused(&[three, "--json"]);
    assert!(stdout.is_empty());
    assert!(
        stderr.contains("8 of 24 runs missing: 1, 4, 7,"),
        "{stderr}"
    );
    assert!(stderr.contains("absent: shard-1-of-3.jsonl"), "{stderr}");
}

#[test]
fn each_runs_figures_are_what_sim_json_prints_for_its_parameters() {
    let file = grid("grid-sim");
    let dir = temp("grid-sim-out");
    let dir = dir.to_str().expect("utf-8");
    ok(&["campaign", "run", &file, "--out", dir]);
    let m: Value =
        serde_json::from_slice(&ok(&["campaign", "merge", dir, "--json"]).stdout).expect("JSON");
    for run in [0, 9, 23] {
        let row = &m["table"][run];
        let p = &row["params"];
        let config = temp(&format!("grid-sim-{run}.toml"));
        std::fs::write(
            &config,
            format!(
                "[scenario]\nduration_s = 2.0\nseed = {}\n[controller]\nlaw = {}\n[controller.fdsm]\nk2 = {}\n",
                p["seed"], p["law"], p["controller.fdsm.k2"]
            ),
        )
        .expect("config");
        let sim = json(&ok(&[
            "sim",
            "--json",
            "--config",
            config.to_str().expect("utf-8"),
        ]));
        assert_eq!(row["outcome"], sim["outcome"]);
        let figures = row["figures"].as_object().expect("figures");
        assert_eq!(figures.len(), 22);
        for (name, value) in figures {
            let mut at = &sim;
            for part in name.split('.') {
                at = match part.split_once('[') {
                    Some((n, i)) => {
                        &at[n][i.trim_end_matches(']').parse::<usize>().expect("index")]
                    }
                    None => &at[part],
                };
            }
            assert_eq!(value, at, "run {run}: {name}");
        }
    }
}

#[test]
fn a_shard_killed_mid_run_leaves_no_shard_file_and_the_merge_says_so() {
    let dir = temp("grid-killed");
    std::fs::create_dir_all(&dir).expect("dir");
    // Enough 20-s runs on one thread that the shard is still writing when
    // it is killed, however fast the host.
    let file = dir.join("long.toml");
    std::fs::write(&file, "[axes]\nseeds = { from = 1, to = 2000 }\n").expect("campaign");
    let (file, out) = (file.to_str().expect("utf-8"), dir.join("out"));
    let out_s = out.to_str().expect("utf-8");
    let mut child = common::command()
        .args(["campaign", "run", file, "--out", out_s, "--jobs", "1"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("starts");
    let partial = out.join(".shard-0-of-1.jsonl.partial");
    let started = std::time::Instant::now();
    // Its first lines reach the partial file (the writer's buffer is 8 KiB,
    // some fifteen lines).
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) == 0 {
        assert!(started.elapsed().as_secs() < 120, "no line was written");
        assert!(
            child.try_wait().expect("wait").is_none(),
            "the shard ended before it was killed"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().expect("kill");
    child.wait().expect("wait");
    assert!(
        !out.join("shard-0-of-1.jsonl").exists(),
        "a partial shard file"
    );
    let (stderr, _) = merge_refused(&[out_s]);
    assert!(stderr.contains(".shard-0-of-1.jsonl.partial"), "{stderr}");
}

#[test]
fn bad_campaigns_and_folders_are_named() {
    let dir = temp("grid-bad");
    std::fs::create_dir_all(&dir).expect("dir");
    let refused = |text: &str, says: &[&str]| {
        let file = dir.join("bad.toml");
        std::fs::write(&file, text).expect("write");
        let out = octohil(&["campaign", "plan", file.to_str().expect("utf-8")]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text}: {stderr}");
        for s in says {
            assert!(stderr.contains(s), "{text}: {stderr}");
        }
    };
    refused(
        "[axes]\n\"controller.fdsm.kk\" = [1.0]\n",
        &["controller.fdsm.kk", "not a configuration key"],
    );
    refused(
        "[axes]\n\"controller.fdsm.k1\" = []\n",
        &["controller.fdsm.k1", "no values"],
    );
    refused("base = \"missing.toml\"\n", &["missing.toml"]);
    let file = grid("grid-bad-shard");
    let out = octohil(&["campaign", "run", &file, "--shard", "4/4", "--out", "x"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("out of range"), "{stderr}");
    // Another campaign's shard in the folder.
    let out_dir = dir.join("mixed");
    let out_s = out_dir.to_str().expect("utf-8");
    ok(&["campaign", "run", &file, "--shard", "0/2", "--out", out_s]);
    let other = dir.join("other.toml");
    std::fs::write(&other, "[axes]\nseeds = [1, 2]\n").expect("other");
    ok(&[
        "campaign",
        "run",
        other.to_str().expect("utf-8"),
        "--shard",
        "1/2",
        "--out",
        out_s,
    ]);
    let (stderr, _) = merge_refused(&[out_s]);
    assert!(stderr.contains("one campaign's shards"), "{stderr}");
}

#[test]
fn asked_for_logs_each_run_leaves_one_that_reports_its_figures() {
    let file = grid("grid-logs");
    let (out, logs) = (temp("grid-logs-out"), temp("grid-logs-mcap"));
    let (out, logs) = (out.to_str().expect("utf-8"), logs.to_str().expect("utf-8"));
    ok(&[
        "campaign", "run", &file, "--shard", "5/8", "--out", out, "--logs", logs,
    ]);
    // Shard 5 of 8 of the 24 runs: 5, 13, 21, and no other log.
    let mut names: Vec<String> = std::fs::read_dir(logs)
        .expect("the logs")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .collect();
    names.sort();
    assert_eq!(names, ["run-13.mcap", "run-21.mcap", "run-5.mcap"]);
    let line: Value = serde_json::from_str(
        std::fs::read_to_string(format!("{out}/shard-5-of-8.jsonl"))
            .expect("shard")
            .lines()
            .nth(1)
            .expect("run 13"),
    )
    .expect("a line");
    assert_eq!(line["run"], 13);
    let report = json(&ok(&["report", &format!("{logs}/run-13.mcap"), "--json"]));
    assert_eq!(report["seed"], line["params"]["seed"]);
    assert_eq!(
        report["position"]["steady_state_error_m"],
        line["figures"]["position.steady_state_error_m"]
    );
    assert_eq!(
        report["force_variance"][2],
        line["figures"]["force_variance[2]"]
    );
}
