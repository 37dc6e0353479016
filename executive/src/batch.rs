//! `octohil sweep` and `octohil compare`: many scenario runs, spread over the
//! cores, reported next to the paper's figures.
//!
//! Owns the lists of rows (Table 4's parameter changes, the four controllers
//! of Tables 5-6), running them in parallel, and the markdown and JSON
//! outputs. Each row is an ordinary `sim` run of a changed configuration.

use std::fmt::Write as _;
use std::io::IsTerminal as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use serde::Serialize;
use serde_json::{json, Value};

use crate::config::{Config, ConfigError, CoshReading, LawName, NoisePreset};
use crate::paper::PaperTables;
use crate::report::RunReport;
use crate::sim;

/// One row to run.
#[derive(Clone, Debug)]
pub struct Row {
    /// Row id (the paper's, e.g. `original`, `k1=1`, `fdsm`).
    pub id: String,
    /// What the row changes, for the JSON.
    pub params: Value,
    /// The configuration it runs.
    pub config: Config,
}

/// One row's result.
#[derive(Clone, Debug, Serialize)]
pub struct RowResult {
    /// Row id.
    pub id: String,
    /// The row's parameters.
    pub params: Value,
    /// The `sim --json` object of the run.
    pub metrics: RunReport,
}

/// The FDSM parameters of a configuration, for the JSON.
fn fdsm_params(c: &Config) -> Value {
    let f = &c.controller.fdsm;
    json!({
        "k1": f.k1, "k2": f.k2, "k3": f.k3, "a": f.a, "b": f.b, "alpha": f.alpha,
        "surface_gain": f.surface_gain, "cosh": f.cosh, "pow_mode": f.pow_mode,
        "noise": c.scenario.noise.as_str(),
    })
}

/// Table 4's rows (one FDSM parameter changed at a time from `base`), then
/// the extra rows: k3 = 5 and 20, α = 0.3 and 0.7, surface gain 1, and the
/// literal cosh term.
#[must_use]
pub fn sweep_rows(base: &Config) -> Vec<Row> {
    let mut base = base.clone();
    base.controller.law = LawName::Fdsm;
    type Change = fn(&mut Config);
    let changes: [(&str, Change); 17] = [
        ("original", |_| {}),
        ("k1=1", |c| c.controller.fdsm.k1 = 1.0),
        ("k1=10", |c| c.controller.fdsm.k1 = 10.0),
        ("k2=10", |c| c.controller.fdsm.k2 = 10.0),
        ("k2=50", |c| c.controller.fdsm.k2 = 50.0),
        ("k3=1", |c| c.controller.fdsm.k3 = 1.0),
        ("k3=10", |c| c.controller.fdsm.k3 = 10.0),
        ("a=20", |c| c.controller.fdsm.a = 20.0),
        ("a=1", |c| c.controller.fdsm.a = 1.0),
        ("b=0.01", |c| c.controller.fdsm.b = 0.01),
        ("b=1", |c| c.controller.fdsm.b = 1.0),
        ("k3=5", |c| c.controller.fdsm.k3 = 5.0),
        ("k3=20", |c| c.controller.fdsm.k3 = 20.0),
        ("alpha=0.3", |c| c.controller.fdsm.alpha = 0.3),
        ("alpha=0.7", |c| c.controller.fdsm.alpha = 0.7),
        ("surface_gain=1", |c| c.controller.fdsm.surface_gain = 1.0),
        ("cosh=literal", |c| {
            c.controller.fdsm.cosh = CoshReading::Literal
        }),
    ];
    changes
        .into_iter()
        .map(|(id, change)| {
            let mut config = base.clone();
            change(&mut config);
            Row {
                id: id.to_string(),
                params: fdsm_params(&config),
                config,
            }
        })
        .collect()
}

/// The four controllers (Tables 5-6) at each noise preset in `noise`.
#[must_use]
pub fn compare_rows(base: &Config, noise: &[NoisePreset]) -> Vec<Row> {
    let mut rows = Vec::new();
    for &n in noise {
        for law in LawName::ALL {
            let mut config = base.clone();
            config.controller.law = law;
            config.scenario.noise = n;
            rows.push(Row {
                id: law.as_str().to_string(),
                params: json!({ "controller": law.as_str(), "noise": n.as_str(), "seed": config.scenario.seed }),
                config,
            });
        }
    }
    rows
}

/// A bar of `runs` runs on stderr, when stderr is a terminal (sweeps,
/// comparisons and campaign shards alike).
#[must_use]
pub fn runs_bar(runs: u64) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(runs);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed}")
    {
        bar.set_style(style);
    }
    Some(bar)
}

/// Runs every row on `threads` worker threads; results keep the rows' order.
/// `source` names the configuration in errors.
pub fn run_rows(rows: &[Row], threads: usize, source: &str) -> Result<Vec<RowResult>, ConfigError> {
    let scenarios = rows
        .iter()
        .map(|r| r.config.scenario(&format!("{source} (row {})", r.id)))
        .collect::<Result<Vec<_>, _>>()?;
    let progress = runs_bar(rows.len() as u64);
    let mut results: Vec<Option<RowResult>> = vec![None; rows.len()];
    in_parallel(
        rows.len(),
        threads,
        |i| {
            let scenario = &scenarios[i];
            let start = Instant::now();
            let result = sim::run(scenario, |_| {});
            RowResult {
                id: rows[i].id.clone(),
                params: rows[i].params.clone(),
                metrics: RunReport::of_run(scenario, &result, start.elapsed().as_secs_f64()),
            }
        },
        |i, row| {
            results[i] = Some(row);
            if let Some(bar) = &progress {
                bar.inc(1);
            }
        },
    );
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    Ok(results.into_iter().flatten().collect())
}

/// Calls `work(i)` for each `i` in `0..count` on `threads` worker threads
/// (at least one), and hands each result to `done` on the calling thread
/// as it comes, in the order they finish.
pub fn in_parallel<T: Send>(
    count: usize,
    threads: usize,
    work: impl Fn(usize) -> T + Sync,
    mut done: impl FnMut(usize, T),
) {
    let next = AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, count.max(1)) {
            let tx = tx.clone();
            let (next, work) = (&next, &work);
            scope.spawn(move || loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= count || tx.send((i, work(i))).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for (i, t) in rx {
            done(i, t);
        }
    });
}

/// The `--json` object: `{"rows": [...]}`.
pub fn to_json(results: &[RowResult]) -> serde_json::Result<String> {
    #[derive(Serialize)]
    struct Rows<'a> {
        rows: &'a [RowResult],
    }
    serde_json::to_string(&Rows { rows: results })
}

fn cell(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) => format!("{v:.digits$}"),
        None => "N/A".to_string(),
    }
}

fn cell_e(x: Option<f64>) -> String {
    match x {
        Some(v) => format!("{v:.3e}"),
        None => "N/A".to_string(),
    }
}

/// The sweep as a markdown table, each row next to Table 4's.
#[must_use]
pub fn sweep_markdown(results: &[RowResult], paper: &PaperTables) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "| row | source | pos OS (m) | pos ST (s) | pos SSE (m) | AFV (N²) | att OS | att ST (s) | ATV (×1e-3 N²m²) | outcome |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|---|---|---|");
    for r in results {
        let m = &r.metrics.metrics;
        let _ = writeln!(
            o,
            "| {} | octohil | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.id,
            cell(Some(m.position.overshoot_m), 4),
            cell(m.position.settling_time_s, 3),
            cell_e(m.position.steady_state_error_m),
            cell(Some(m.position.force_variance_sum), 2),
            cell(Some(m.attitude.overshoot), 4),
            cell(m.attitude.settling_time_s, 3),
            cell(Some(m.attitude.torque_variance_sum * 1e3), 4),
            r.metrics.outcome().unwrap_or("-"),
        );
        if let Some(p) = paper.sensitivity.rows.get(&r.id) {
            let g = |i: usize| p.get(i).copied().flatten();
            let _ = writeln!(
                o,
                "| {} | paper | {} | {} | {} | {} | {} | {} | {} | |",
                r.id,
                cell(g(0), 4),
                cell(g(1), 3),
                cell(g(2), 3),
                cell(g(3), 2),
                cell(g(4), 4),
                cell(g(5), 3),
                cell(g(6), 4),
            );
        }
    }
    o
}

/// The comparison as a markdown table, each controller next to Tables 5-6.
#[must_use]
pub fn compare_markdown(results: &[RowResult], paper: &PaperTables) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "| controller | noise | source | var fx | var fy | var fz | var τ1 | var τ2 | var τ3 | pos ST (s) | pos SSE (m) | att ST (s) | att SSE | outcome |"
    );
    let _ = writeln!(
        o,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in results {
        let m = &r.metrics.metrics;
        let (f, t) = (m.force_variance, m.torque_variance);
        let _ = writeln!(
            o,
            "| {} | {} | octohil | {:.4} | {:.4} | {:.4} | {:.5} | {:.5} | {:.5} | {} | {} | {} | {} | {} |",
            r.id,
            r.metrics.run.noise,
            f[0],
            f[1],
            f[2],
            t[0],
            t[1],
            t[2],
            cell(m.position.settling_time_s, 3),
            cell_e(m.position.steady_state_error_m),
            cell(m.attitude.settling_time_s, 3),
            cell_e(m.attitude.steady_state_error),
            r.metrics.outcome().unwrap_or("-"),
        );
        // The paper's Tables 5-6 are with measurement noise.
        if r.metrics.run.noise != "off" {
            if let (Some(pf), Some(pt)) = (
                paper.force_variance.rows.get(&r.id),
                paper.torque_variance.rows.get(&r.id),
            ) {
                let g =
                    |v: &Vec<Option<f64>>, i: usize, d: usize| cell(v.get(i).copied().flatten(), d);
                let _ = writeln!(
                    o,
                    "| {} | (paper) | paper | {} | {} | {} | {} | {} | {} | | | | | |",
                    r.id,
                    g(pf, 0, 4),
                    g(pf, 1, 4),
                    g(pf, 2, 4),
                    g(pt, 0, 5),
                    g(pt, 1, 5),
                    g(pt, 2, 5),
                );
            }
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_rows_change_one_parameter_each() {
        let rows = sweep_rows(&Config::default());
        let base = Config::default();
        assert_eq!(rows[0].id, "original");
        assert_eq!(rows[0].config, base);
        for r in &rows[1..] {
            if r.id != "k3=10" {
                assert_ne!(r.config, base, "row {} changes nothing", r.id);
            }
        }
        let ids: Vec<_> = rows.iter().map(|r| r.id.as_str()).collect();
        let paper = PaperTables::load().expect("embedded tables");
        for id in paper.sensitivity.rows.keys() {
            assert!(ids.contains(&id.as_str()), "paper row {id} missing");
        }
    }

    #[test]
    fn compare_rows_cover_every_controller_at_every_noise() {
        let rows = compare_rows(
            &Config::default(),
            &[NoisePreset::Off, NoisePreset::Default],
        );
        assert_eq!(rows.len(), 8);
        assert_eq!(rows[0].config.controller.law, LawName::Fdsm);
        assert_eq!(rows[7].config.scenario.noise, NoisePreset::Default);
    }
}
