//! Shard files into the campaign's result: every run exactly once (or an
//! error naming what is missing or twice), each grid point's figures over
//! its seeds, and the table of all runs. Pure, and blind to how the
//! campaign was split: the result of N shards is byte for byte the result
//! of one.
//!
//! Statistics over a point's seeds skip the runs where a figure is null
//! (never settled); `n` says how many it had. The percentiles interpolate
//! linearly between the sorted values (Hyndman and Fan's type 7, what
//! numpy's `percentile` does by default).

use std::fmt::Write as _;

use serde::Serialize;
use serde_json::Value;

use super::line::{Ordered, RunLine};
use super::CampaignError;
use crate::table::{Column, Table};

/// A run in the merged table: its line without the shard that wrote it.
#[derive(Clone, Debug, Serialize)]
pub struct TableRow {
    /// The run's number.
    pub run: u64,
    /// Each axis's value.
    pub params: Ordered<Value>,
    /// `completed` or `diverged`; absent on an error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outcome: Option<String>,
    /// The figures; absent on an error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub figures: Option<Ordered<Value>>,
    /// Why the run could not fly.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// One figure over a point's seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    /// Runs that had the figure.
    pub n: u64,
    /// The median.
    pub median: Option<f64>,
    /// The 5th percentile.
    pub p5: Option<f64>,
    /// The 95th percentile.
    pub p95: Option<f64>,
    /// The least.
    pub min: Option<f64>,
    /// The greatest.
    pub max: Option<f64>,
}

impl Stats {
    fn of(mut values: Vec<f64>) -> Self {
        values.sort_by(f64::total_cmp);
        let at = |p: f64| {
            let last = values.len().checked_sub(1)?;
            let h = p * last as f64;
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(last);
            Some(values[lo] + (h - lo as f64) * (values[hi] - values[lo]))
        };
        Self {
            n: values.len() as u64,
            median: at(0.5),
            p5: at(0.05),
            p95: at(0.95),
            min: values.first().copied(),
            max: values.last().copied(),
        }
    }
}

/// A grid point: the runs whose parameters other than the seed agree.
#[derive(Clone, Debug, Serialize)]
pub struct Point {
    /// The parameters, without the seed.
    pub params: Ordered<Value>,
    /// Its runs' seeds, in run order (empty when the campaign has none).
    pub seeds: Vec<Value>,
    /// How many of its runs ended each way (`error` for those that did not fly).
    pub outcomes: Ordered<u64>,
    /// Each figure over the seeds.
    pub figures: Ordered<Stats>,
}

/// A whole campaign's result.
#[derive(Clone, Debug, Serialize)]
pub struct Merged {
    /// The campaign's hash.
    pub campaign: String,
    /// How many runs it has.
    pub runs: u64,
    /// The grid points, in the order of their first run.
    pub points: Vec<Point>,
    /// Every run, in number order.
    pub table: Vec<TableRow>,
}

/// What a folder holds: each shard file's name and text, and the names of
/// partial files (shards stopped before they finished).
#[derive(Clone, Debug, Default)]
pub struct Folder {
    /// `(file name, contents)` of each `shard-I-of-N.jsonl`.
    pub shards: Vec<(String, String)>,
    /// Names of `.shard-I-of-N.jsonl.partial` files.
    pub partials: Vec<String>,
}

impl Folder {
    /// `; stopped before they finished ...: NAMES` when there are partial
    /// files, else nothing: the tail of a merge's error.
    fn partials_note(&self) -> String {
        if self.partials.is_empty() {
            String::new()
        } else {
            format!(
                "; stopped before they finished (run them again): {}",
                self.partials.join(", ")
            )
        }
    }
}

fn fail(why: String) -> CampaignError {
    CampaignError::Merge(why)
}

/// The runs of `lines`, checked to be one campaign, each run once.
fn whole(folder: &Folder) -> Result<Vec<RunLine>, CampaignError> {
    let mut lines: Vec<(String, RunLine)> = Vec::new();
    for (name, text) in &folder.shards {
        for (i, l) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let line: RunLine = serde_json::from_str(l).map_err(|e| {
                fail(format!(
                    "{name}, line {}: not a campaign run's line: {e}",
                    i + 1
                ))
            })?;
            lines.push((name.clone(), line));
        }
    }
    let Some((first_name, first)) = lines.first().cloned() else {
        return Err(fail(format!(
            "no runs: the folder has no shard-I-of-N.jsonl with a line in it{}",
            folder.partials_note()
        )));
    };
    for (name, l) in &lines {
        if (l.campaign.as_str(), l.runs) != (first.campaign.as_str(), first.runs) {
            return Err(fail(format!(
                "{name} holds campaign {} ({} runs) and {first_name} campaign {} ({} runs): a folder holds one campaign's shards",
                l.campaign, l.runs, first.campaign, first.runs
            )));
        }
    }
    let mut by_run: Vec<Option<(String, RunLine)>> = vec![None; first.runs as usize];
    for (name, l) in lines {
        let slot = by_run.get_mut(l.run as usize).ok_or_else(|| {
            fail(format!(
                "{name}: run {} of a campaign of {}",
                l.run, first.runs
            ))
        })?;
        if let Some((other, _)) = slot {
            return Err(fail(format!("run {} is in both {other} and {name}", l.run)));
        }
        *slot = Some((name, l));
    }
    let missing: Vec<u64> = (0..first.runs)
        .filter(|&n| by_run[n as usize].is_none())
        .collect();
    if !missing.is_empty() {
        return Err(fail(missing_message(folder, &missing, &by_run)));
    }
    Ok(by_run.into_iter().flatten().map(|(_, l)| l).collect())
}

/// Which runs are missing, and the shard files that would hold them.
fn missing_message(
    folder: &Folder,
    missing: &[u64],
    by_run: &[Option<(String, RunLine)>],
) -> String {
    let shown: Vec<String> = missing.iter().take(20).map(u64::to_string).collect();
    let more = if missing.len() > 20 { ", ..." } else { "" };
    let mut counts: Vec<u64> = by_run.iter().flatten().map(|(_, l)| l.shard[1]).collect();
    counts.sort_unstable();
    counts.dedup();
    let absent: Vec<String> = counts
        .iter()
        .flat_map(|&n| (0..n).map(move |i| (i, n)))
        .map(|(i, n)| format!("shard-{i}-of-{n}.jsonl"))
        .filter(|f| !folder.shards.iter().any(|(name, _)| name == f))
        .collect();
    let mut m = format!(
        "{} of {} runs missing: {}{more}",
        missing.len(),
        by_run.len(),
        shown.join(", ")
    );
    if !absent.is_empty() {
        let _ = write!(m, "; absent: {}", absent.join(", "));
    }
    m + &folder.partials_note()
}

/// Merges a folder's shards.
pub fn merge(folder: &Folder) -> Result<Merged, CampaignError> {
    let lines = whole(folder)?;
    let (campaign, runs) = (lines[0].campaign.clone(), lines[0].runs);
    let mut groups: Vec<(Ordered<Value>, Vec<&RunLine>)> = Vec::new();
    for l in &lines {
        let key = Ordered(
            l.params
                .0
                .iter()
                .filter(|(k, _)| k != "seed")
                .cloned()
                .collect(),
        );
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, runs)) => runs.push(l),
            None => groups.push((key, vec![l])),
        }
    }
    let points = groups
        .into_iter()
        .map(|(params, runs)| point(params, &runs))
        .collect();
    let table = lines
        .into_iter()
        .map(|l| TableRow {
            run: l.run,
            params: l.params,
            outcome: l.outcome,
            figures: l.figures,
            error: l.error,
        })
        .collect();
    Ok(Merged {
        campaign,
        runs,
        points,
        table,
    })
}

fn point(params: Ordered<Value>, runs: &[&RunLine]) -> Point {
    let seeds = runs
        .iter()
        .filter_map(|l| {
            l.params
                .0
                .iter()
                .find(|(k, _)| k == "seed")
                .map(|(_, v)| v.clone())
        })
        .collect();
    let mut outcomes: Vec<(String, u64)> = Vec::new();
    for l in runs {
        let o = l.outcome.clone().unwrap_or_else(|| "error".to_string());
        match outcomes.iter_mut().find(|(k, _)| *k == o) {
            Some((_, n)) => *n += 1,
            None => outcomes.push((o, 1)),
        }
    }
    let names: Vec<String> = runs
        .iter()
        .find_map(|l| l.figures.as_ref())
        .map(|f| f.0.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    let figures = names
        .into_iter()
        .enumerate()
        .map(|(i, name)| {
            let values = runs
                .iter()
                .filter_map(|l| l.figures.as_ref()?.0.get(i)?.1.as_f64())
                .collect();
            (name, Stats::of(values))
        })
        .collect();
    Point {
        params,
        seeds,
        outcomes: Ordered(outcomes),
        figures: Ordered(figures),
    }
}

fn num(x: Option<f64>) -> String {
    x.map_or_else(|| "-".to_string(), |v| format!("{v:.6e}"))
}

fn value(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn params_text(p: &Ordered<Value>) -> String {
    let parts: Vec<String> =
        p.0.iter()
            .map(|(k, v)| format!("{k} = {}", value(v)))
            .collect();
    if parts.is_empty() {
        "(the base)".to_string()
    } else {
        parts.join(", ")
    }
}

impl Merged {
    /// The result as text: each point's statistics, then every run.
    #[must_use]
    pub fn to_text(&self) -> String {
        let mut o = String::new();
        let _ = writeln!(
            o,
            "campaign {}: {} runs, {} grid points",
            self.campaign,
            self.runs,
            self.points.len()
        );
        for (i, p) in self.points.iter().enumerate() {
            let seeds: Vec<String> = p.seeds.iter().map(value).collect();
            let outcomes: Vec<String> = p
                .outcomes
                .0
                .iter()
                .map(|(k, n)| format!("{k} {n}"))
                .collect();
            let _ = writeln!(o, "\npoint {}: {}", i + 1, params_text(&p.params));
            let _ = writeln!(
                o,
                "  seeds: {}; {}",
                if seeds.is_empty() {
                    "-".into()
                } else {
                    seeds.join(", ")
                },
                outcomes.join(", ")
            );
            let spread = |header| Column::right(header).gap(1).width(13);
            let mut figures = Table::new([
                Column::left("figure").gap(2).width(30),
                Column::right("n").gap(1).width(3),
                spread("median"),
                spread("p5"),
                spread("p95"),
                spread("min"),
                spread("max"),
            ]);
            for (name, s) in &p.figures.0 {
                figures.row([
                    name.clone(),
                    s.n.to_string(),
                    num(s.median),
                    num(s.p5),
                    num(s.p95),
                    num(s.min),
                    num(s.max),
                ]);
            }
            o.push_str(&figures.text());
        }
        let _ = writeln!(
            o,
            "\nruns (run, parameters, outcome; every figure is in --json and --csv)"
        );
        for r in &self.table {
            let end = r.error.as_deref().map_or_else(
                || r.outcome.clone().unwrap_or_default(),
                |e| format!("error: {e}"),
            );
            let _ = writeln!(o, "  {:>6}  {}  {end}", r.run, params_text(&r.params));
        }
        o
    }

    /// Every run as CSV: `run`, the axes, `outcome`, `error`, the figures.
    #[must_use]
    pub fn to_csv(&self) -> String {
        let Some(first) = self.table.first() else {
            return String::new();
        };
        let quote = |s: &str| {
            if s.contains([',', '"', '\n']) {
                format!("\"{}\"", s.replace('"', "\"\""))
            } else {
                s.to_string()
            }
        };
        let figure_names: Vec<String> = self
            .table
            .iter()
            .find_map(|r| r.figures.as_ref())
            .map(|f| f.0.iter().map(|(k, _)| k.clone()).collect())
            .unwrap_or_default();
        let mut header = vec!["run".to_string()];
        header.extend(first.params.0.iter().map(|(k, _)| quote(k)));
        header.extend(["outcome".to_string(), "error".to_string()]);
        header.extend(figure_names.iter().map(|k| quote(k)));
        let mut o = header.join(",") + "\n";
        for r in &self.table {
            let mut row = vec![r.run.to_string()];
            row.extend(r.params.0.iter().map(|(_, v)| quote(&value(v))));
            row.push(r.outcome.clone().unwrap_or_default());
            row.push(quote(r.error.as_deref().unwrap_or_default()));
            for i in 0..figure_names.len() {
                // As sim --json writes the number; nothing for a null.
                let v = r.figures.as_ref().and_then(|f| f.0.get(i)).map(|(_, v)| v);
                row.push(
                    v.filter(|v| v.is_number())
                        .map(Value::to_string)
                        .unwrap_or_default(),
                );
            }
            o += &(row.join(",") + "\n");
        }
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(run: u64, shard: [u64; 2], k1: f64, seed: u64, x: Option<f64>) -> String {
        let x = x.map_or(Value::Null, Value::from);
        let l = RunLine {
            campaign: "c0ffee".into(),
            runs: 4,
            shard,
            run,
            params: Ordered(vec![
                ("controller.fdsm.k1".into(), serde_json::json!(k1)),
                ("seed".into(), serde_json::json!(seed)),
            ]),
            outcome: Some("completed".into()),
            figures: Some(Ordered(vec![("position.overshoot_m".into(), x)])),
            error: None,
        };
        serde_json::to_string(&l).expect("encodes") + "\n"
    }

    fn one_shard() -> Folder {
        let text = [
            line(0, [0, 1], 4.0, 1, Some(1.0)),
            line(1, [0, 1], 4.0, 2, Some(3.0)),
            line(2, [0, 1], 5.0, 1, None),
            line(3, [0, 1], 5.0, 2, Some(7.0)),
        ]
        .concat();
        Folder {
            shards: vec![("shard-0-of-1.jsonl".into(), text)],
            partials: vec![],
        }
    }

    #[test]
    fn points_gather_their_seeds_and_skip_a_missing_figure() {
        let m = merge(&one_shard()).expect("merges");
        assert_eq!(m.points.len(), 2);
        let s = &m.points[0].figures.0[0].1;
        assert_eq!(
            (s.n, s.median, s.min, s.max),
            (2, Some(2.0), Some(1.0), Some(3.0))
        );
        assert_eq!(s.p5, Some(1.0 + 0.05 * 2.0));
        let s = &m.points[1].figures.0[0].1;
        assert_eq!((s.n, s.median), (1, Some(7.0)));
        assert_eq!(
            m.points[0].seeds,
            [serde_json::json!(1), serde_json::json!(2)]
        );
    }

    #[test]
    fn two_shards_merge_to_the_bytes_one_does() {
        let two = Folder {
            shards: vec![
                (
                    "shard-1-of-2.jsonl".into(),
                    [
                        line(1, [1, 2], 4.0, 2, Some(3.0)),
                        line(3, [1, 2], 5.0, 2, Some(7.0)),
                    ]
                    .concat(),
                ),
                (
                    "shard-0-of-2.jsonl".into(),
                    [
                        line(0, [0, 2], 4.0, 1, Some(1.0)),
                        line(2, [0, 2], 5.0, 1, None),
                    ]
                    .concat(),
                ),
            ],
            partials: vec![],
        };
        let (a, b) = (merge(&one_shard()).expect("one"), merge(&two).expect("two"));
        assert_eq!(
            serde_json::to_string(&a).ok(),
            serde_json::to_string(&b).ok()
        );
        assert_eq!(a.to_text(), b.to_text());
        assert_eq!(a.to_csv(), b.to_csv());
    }

    #[test]
    fn a_missing_shard_a_run_twice_and_another_campaign_are_named() {
        let half = Folder {
            shards: vec![(
                "shard-0-of-2.jsonl".into(),
                [
                    line(0, [0, 2], 4.0, 1, Some(1.0)),
                    line(2, [0, 2], 5.0, 1, None),
                ]
                .concat(),
            )],
            partials: vec![".shard-1-of-2.jsonl.partial".into()],
        };
        let e = merge(&half).expect_err("refused").to_string();
        assert!(e.contains("2 of 4 runs missing: 1, 3"), "{e}");
        assert!(e.contains("absent: shard-1-of-2.jsonl"), "{e}");
        assert!(e.contains(".shard-1-of-2.jsonl.partial"), "{e}");
        let mut twice = one_shard();
        twice
            .shards
            .push(("shard-0-of-2.jsonl".into(), line(2, [0, 2], 5.0, 1, None)));
        let e = merge(&twice).expect_err("refused").to_string();
        assert!(e.contains("run 2 is in both"), "{e}");
        let mut other = one_shard();
        other.shards.push((
            "shard-0-of-3.jsonl".into(),
            line(0, [0, 3], 4.0, 1, None).replace("c0ffee", "beef"),
        ));
        let e = merge(&other).expect_err("refused").to_string();
        assert!(
            e.contains("campaign beef") && e.contains("one campaign"),
            "{e}"
        );
        let e = merge(&Folder::default()).expect_err("refused").to_string();
        assert!(e.contains("no runs"), "{e}");
    }
}
