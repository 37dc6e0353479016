//! Running a shard: its runs on threads in this process, each the loop
//! `sim` flies, their lines written to the shard's file in run order.
//!
//! The file appears whole or not at all: the lines go to a hidden
//! `.shard-I-of-N.jsonl.partial` beside it, which is synced and renamed
//! over the shard's name only after the last line. A shard killed on the
//! way leaves the partial file (a restart writes it again from the start)
//! and no shard file, so a merge names its runs as missing.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::line::{json_of, Ordered, RunLine};
use super::{Campaign, CampaignError, Shard};
use crate::report::RunReport;

/// What a shard did.
#[derive(Clone, Debug)]
pub struct ShardSummary {
    /// The file written.
    pub path: PathBuf,
    /// Runs flown.
    pub runs: u64,
    /// Of them, runs that could not fly (their line holds the error).
    pub errors: u64,
    /// Wall time, start to the file's rename [s].
    pub wall_s: f64,
    /// Worker threads.
    pub threads: usize,
}

impl ShardSummary {
    /// Runs a second per worker thread.
    #[must_use]
    pub fn runs_per_s_per_thread(&self) -> f64 {
        self.runs as f64 / self.wall_s / self.threads as f64
    }
}

/// Flies run `n` of `c` and reports it as its line; with `logs`, its MCAP
/// log goes to `logs/run-N.mcap` (as `sim --log` writes one).
#[must_use]
pub fn fly(c: &Campaign, shard: Shard, n: u64, logs: Option<&Path>) -> RunLine {
    let mut line = RunLine {
        campaign: c.hash.clone(),
        runs: c.runs(),
        shard: [shard.index, shard.count],
        run: n,
        params: Ordered(
            c.params(n)
                .iter()
                .map(|(k, v)| (k.clone(), json_of(v)))
                .collect(),
        ),
        outcome: None,
        figures: None,
        error: None,
    };
    let built = c.config(n).and_then(|config| {
        let scenario = config.scenario(&format!("campaign run {n}"))?;
        Ok((config, scenario))
    });
    let (config, scenario) = match built {
        Ok(b) => b,
        Err(e) => {
            line.error = Some(e.to_string());
            return line;
        }
    };
    let log = match logs.map(|dir| {
        let path = dir.join(format!("run-{n}.mcap"));
        crate::logging::OfflineLog::open(&path, &scenario, &config)
            .map_err(|e| format!("log {}: {e}", path.display()))
    }) {
        Some(Err(e)) => {
            line.error = Some(e);
            return line;
        }
        Some(Ok(l)) => Some(l),
        None => None,
    };
    let start = Instant::now();
    let result = crate::sim::run(&scenario, |record| {
        if let Some(l) = &log {
            l.push(record);
        }
    });
    let report = RunReport::of_run(&scenario, &result, start.elapsed().as_secs_f64());
    if let Some(l) = log {
        if let Err(e) = l.finish(report.to_json().ok()) {
            line.error = Some(format!("log of run {n}: {e}"));
        }
    }
    match serde_json::to_value(&report) {
        Ok(json) => {
            line.outcome = json["outcome"].as_str().map(str::to_string);
            line.figures = Some(Ordered(
                c.figures
                    .iter()
                    .map(|f| (f.0.to_string(), f.of(&json)))
                    .collect(),
            ));
        }
        Err(e) => line.error = Some(format!("the run's report does not encode: {e}")),
    }
    line
}

fn io(what: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> CampaignError {
    let path = path.to_path_buf();
    move |error| CampaignError::Io { what, path, error }
}

/// Flies `shard`'s runs of `c` on `threads` threads and writes
/// `dir/shard-I-of-N.jsonl` (and with `logs`, each run's log there);
/// `progress` hears each finished run.
pub fn run_shard(
    c: &Campaign,
    shard: Shard,
    dir: &Path,
    (threads, logs): (usize, Option<&Path>),
    mut progress: impl FnMut(u64),
) -> Result<ShardSummary, CampaignError> {
    std::fs::create_dir_all(dir).map_err(io("cannot create the folder", dir))?;
    if let Some(l) = logs {
        std::fs::create_dir_all(l).map_err(io("cannot create the folder", l))?;
    }
    let path = dir.join(shard.file_name());
    let partial = dir.join(format!(".{}.partial", shard.file_name()));
    let file = std::fs::File::create(&partial).map_err(io("cannot create", &partial))?;
    let mut out = std::io::BufWriter::new(file);
    let runs: Vec<u64> = shard.runs(c.runs()).collect();
    let start = Instant::now();
    // Lines are written in run order: the ones that finish early wait here.
    let mut waiting: BTreeMap<usize, RunLine> = BTreeMap::new();
    let (mut next, mut errors, mut failed) = (0, 0, None);
    crate::batch::in_parallel(
        runs.len(),
        threads,
        |i| fly(c, shard, runs[i], logs),
        |i, line| {
            waiting.insert(i, line);
            while let Some(line) = waiting.remove(&next) {
                errors += u64::from(line.error.is_some());
                let written = serde_json::to_writer(&mut out, &line)
                    .map_err(std::io::Error::from)
                    .and_then(|()| out.write_all(b"\n"));
                if let Err(e) = written {
                    failed.get_or_insert(e);
                }
                progress(line.run);
                next += 1;
            }
        },
    );
    if let Some(e) = failed {
        return Err(io("cannot write", &partial)(e));
    }
    let file = out
        .into_inner()
        .map_err(|e| io("cannot write", &partial)(e.into_error()))?;
    file.sync_all().map_err(io("cannot sync", &partial))?;
    std::fs::rename(&partial, &path).map_err(io("cannot rename into place", &path))?;
    // The rename lasts through a crash once the folder is synced too.
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(ShardSummary {
        path,
        runs: runs.len() as u64,
        errors,
        wall_s: start.elapsed().as_secs_f64(),
        threads: threads.clamp(1, runs.len().max(1)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::Figure;

    #[test]
    fn every_figure_is_a_number_of_sim_json_and_every_number_of_it_a_figure_or_the_hosts() {
        let text = "[scenario]\nduration_s = 3.0\n";
        let c = Campaign::parse("", "c", Some((text, "base.toml"))).expect("parses");
        let scenario = c
            .config(0)
            .expect("config")
            .scenario("t")
            .expect("scenario");
        let result = crate::sim::run(&scenario, |_| {});
        let json = serde_json::to_value(RunReport::of_run(&scenario, &result, 1.0)).expect("json");
        for f in Figure::ALL {
            let v = f.of(&json);
            assert_eq!(v.is_number(), f.0 != "diverged_at_cycle", "{}: {v:?}", f.0);
        }
        // Every number sim --json prints is a figure, the run's identity or
        // the host's.
        let not_figures = [
            "seed",
            "planned_cycles",
            "rate_hz",
            "duration_s",
            "wall_time_s",
            "realtime_factor",
            "peak_rss_kib",
        ];
        fn leaves(v: &serde_json::Value, at: String, out: &mut Vec<String>) {
            match v {
                serde_json::Value::Object(o) => {
                    for (k, v) in o {
                        let p = if at.is_empty() {
                            k.clone()
                        } else {
                            format!("{at}.{k}")
                        };
                        leaves(v, p, out);
                    }
                }
                serde_json::Value::Array(a) => {
                    for (i, v) in a.iter().enumerate() {
                        leaves(v, format!("{at}[{i}]"), out);
                    }
                }
                serde_json::Value::Number(_) => out.push(at),
                _ => {}
            }
        }
        let mut numbers = Vec::new();
        leaves(&json, String::new(), &mut numbers);
        for n in numbers {
            assert!(
                not_figures.contains(&n.as_str()) || Figure::ALL.iter().any(|f| f.0 == n),
                "{n} is a number of sim --json that no figure names"
            );
        }
        let line = fly(&c, Shard::WHOLE, 0, None);
        assert_eq!(line.outcome.as_deref(), Some("completed"));
        let figures = line.figures.expect("figures").0;
        assert_eq!(figures.len(), Figure::ALL.len());
        assert_eq!(figures[0], ("cycles".to_string(), serde_json::json!(3000)));
    }

    #[test]
    fn a_run_whose_values_make_no_valid_configuration_has_its_error_on_its_line() {
        // Each value is valid alone; the pair is not (the run is shorter
        // than one cycle at 1 Hz).
        let text =
            "[axes]\n\"scenario.rate_hz\" = [1000.0, 1.0]\n\"scenario.duration_s\" = [20.0, 0.4]\n";
        let c = Campaign::parse(text, "c", None).expect("parses");
        let line = fly(&c, Shard::WHOLE, 3, None);
        assert!(line.error.is_some() && line.figures.is_none(), "{line:?}");
    }
}
