//! `octohil campaign`: plan, run a shard of, and merge a grid of `sim`
//! runs (README, "Campaigns").

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Args, Subcommand};
use executive::campaign::{self, Campaign, Shard};

use super::UsageError;

#[derive(Args, Debug)]
pub(crate) struct CampaignArgs {
    #[command(subcommand)]
    command: CampaignCommand,
}

#[derive(Subcommand, Debug)]
enum CampaignCommand {
    /// Count the runs and show each axis, running nothing.
    Plan {
        /// The campaign file (TOML).
        file: PathBuf,
        /// One JSON object: `campaign`, `runs`, `axes`, `figures`.
        #[arg(long)]
        json: bool,
    },
    /// Fly one shard's runs and write DIR/shard-I-of-N.jsonl (whole, or not
    /// at all if stopped).
    Run {
        /// The campaign file (TOML).
        file: PathBuf,
        /// Which shard: the runs n with n mod N = I.
        #[arg(long, value_name = "I/N", default_value = "0/1")]
        shard: Shard,
        /// The folder for the shard file (made if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Worker threads [default: the number of cores].
        #[arg(long, value_name = "J")]
        jobs: Option<usize>,
        /// Also write each run's MCAP log, LOGS/run-N.mcap (as `sim --log`
        /// writes one; some 9 MB a 20-s run) [default: no logs].
        #[arg(long, value_name = "LOGS")]
        logs: Option<PathBuf>,
    },
    /// Check that DIR holds every run once and print each grid point's
    /// figures over its seeds, then every run (exit 1 if runs are missing).
    Merge {
        /// The folder the shards wrote.
        dir: PathBuf,
        /// One JSON object: `campaign`, `runs`, `points`, `table`.
        #[arg(long)]
        json: bool,
        /// Also write every run as CSV to FILE.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
    },
}

pub(crate) fn campaign_command(args: &CampaignArgs) -> Result<ExitCode, UsageError> {
    let usage = |e: campaign::CampaignError| UsageError(e.into());
    match &args.command {
        CampaignCommand::Plan { file, json } => {
            let c = campaign::load(file).map_err(usage)?;
            print!("{}", plan_text(&c, *json).map_err(UsageError)?);
            Ok(ExitCode::SUCCESS)
        }
        CampaignCommand::Run {
            file,
            shard,
            out,
            jobs,
            logs,
        } => {
            let c = campaign::load(file).map_err(usage)?;
            let threads =
                jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let bar = executive::batch::runs_bar(shard.runs(c.runs()).count() as u64);
            let s = campaign::shard::run_shard(&c, *shard, out, (threads, logs.as_deref()), |_| {
                if let Some(b) = &bar {
                    b.inc(1);
                }
            })
            .map_err(usage)?;
            if let Some(b) = bar {
                b.finish_and_clear();
            }
            eprintln!(
                "octohil campaign: shard {shard}: {} runs ({} could not fly) in {:.2} s on {} threads, {:.1} runs/s per thread: {}",
                s.runs,
                s.errors,
                s.wall_s,
                s.threads,
                s.runs_per_s_per_thread(),
                s.path.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        CampaignCommand::Merge { dir, json, csv } => merge(dir, *json, csv.as_deref()),
    }
}

fn merge(
    dir: &std::path::Path,
    json: bool,
    csv: Option<&std::path::Path>,
) -> Result<ExitCode, UsageError> {
    let folder = campaign::read_folder(dir).map_err(|e| UsageError(e.into()))?;
    let merged = match campaign::merge::merge(&folder) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("octohil campaign merge: {}: {e}", dir.display());
            return Ok(ExitCode::from(1));
        }
    };
    if let Some(path) = csv {
        std::fs::write(path, merged.to_csv())
            .with_context(|| format!("cannot write {}", path.display()))
            .map_err(UsageError)?;
    }
    if json {
        let text = serde_json::to_string(&merged)
            .context("cannot encode the result")
            .map_err(UsageError)?;
        println!("{text}");
    } else {
        print!("{}", merged.to_text());
    }
    Ok(ExitCode::SUCCESS)
}

/// `plan`'s output.
fn plan_text(c: &Campaign, json: bool) -> anyhow::Result<String> {
    if json {
        let axes: Vec<serde_json::Value> = c
            .axes
            .iter()
            .map(|a| {
                serde_json::json!({
                    "name": a.name,
                    "key": a.key,
                    "values": a.values.iter().map(campaign::line::json_of).collect::<Vec<_>>(),
                })
            })
            .collect();
        let figures: Vec<&str> = c.figures.iter().map(|f| f.0).collect();
        let v = serde_json::json!({ "campaign": c.hash, "runs": c.runs(), "axes": axes, "figures": figures });
        return Ok(serde_json::to_string(&v)? + "\n");
    }
    let mut o = format!("campaign {}: {} runs", c.hash, c.runs());
    let sizes: Vec<String> = c
        .axes
        .iter()
        .map(|a| format!("{} ({})", a.name, a.values.len()))
        .collect();
    if !sizes.is_empty() {
        o += &format!(" = {}", sizes.join(" x "));
    }
    o += "\n";
    for a in &c.axes {
        let values: Vec<String> = a.values.iter().map(ToString::to_string).collect();
        o += &format!("  {:<28} {}\n", a.name, values.join(", "));
    }
    let figures: Vec<&str> = c.figures.iter().map(|f| f.0).collect();
    o += &format!("  figures: {}\n", figures.join(", "));
    Ok(o)
}
