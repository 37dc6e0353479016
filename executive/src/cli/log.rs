//! `octohil log`: work on log files themselves (`log recover`, `log cat`).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Subcommand};

use super::UsageError;

#[derive(Args, Debug)]
pub(crate) struct LogArgs {
    #[command(subcommand)]
    command: LogCommand,
}

#[derive(Subcommand, Debug)]
enum LogCommand {
    /// Write a complete, indexed copy of a log that was cut short (a killed
    /// run, a full disk): every schema, channel, message, metadata record
    /// and attachment up to the cut, and the whole messages of a chunk the
    /// cut went through. Any MCAP file is taken.
    Recover {
        /// The log as it is.
        input: PathBuf,
        /// Where the complete copy goes (replaced if it exists).
        output: PathBuf,
        /// Print what was recovered as one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Print a log's messages as text, for grep and jq: each decoded with
    /// the descriptors the file itself carries (the JSON of older logs as
    /// written), 64-bit integers as strings. A file cut short prints what
    /// it holds.
    Cat {
        /// The log.
        log: PathBuf,
        /// Only this topic (repeatable): `/octohil/cycle`, `/tf`, ...
        #[arg(long = "topic", value_name = "T")]
        topics: Vec<String>,
        /// One JSON object a line: topic, schema, sequence, log_time_ns and
        /// publish_time_ns (as strings), message.
        #[arg(long)]
        json: bool,
    },
}

pub(crate) fn log_command(args: &LogArgs) -> Result<ExitCode, UsageError> {
    match &args.command {
        LogCommand::Cat { log, topics, json } => cat(log, topics, *json),
        LogCommand::Recover {
            input,
            output,
            json,
        } => {
            if input == output {
                return Err(UsageError(anyhow::anyhow!(
                    "log recover: the output must be another file than the input ({})",
                    input.display()
                )));
            }
            let r = logs::recover::recover(input, output).map_err(|e| UsageError(e.into()))?;
            if *json {
                let text = serde_json::to_string(&r)
                    .map_err(|e| UsageError(anyhow::anyhow!("cannot encode the result: {e}")))?;
                println!("{text}");
            }
            eprintln!(
                "octohil: {} messages on {} channels into {} ({} from a chunk cut short, {} without a channel dropped), {} attachments, {} metadata records; the input {}",
                r.messages,
                r.channels,
                output.display(),
                r.from_partial_chunk,
                r.orphaned,
                r.attachments,
                r.metadata,
                if r.input_complete {
                    "was complete".to_string()
                } else {
                    format!("was cut after byte {}", r.readable_bytes)
                }
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// `log cat`: the messages of `log` on stdout, one a line.
fn cat(log: &Path, topics: &[String], json: bool) -> Result<ExitCode, UsageError> {
    let fail = |e: String| UsageError(anyhow::anyhow!("log {}: {e}", log.display()));
    let bytes = std::fs::read(log).map_err(|e| fail(e.to_string()))?;
    let wanted = |topic: &str| topics.is_empty() || topics.iter().any(|t| t == topic);
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let mut start: Option<u64> = None;
    let mut closed = false;
    let read = logs::text::messages(&bytes, wanted, |m| {
        let t0 = *start.get_or_insert(m.log_time_ns);
        let line = if json {
            m.to_json().to_string()
        } else {
            let at = m.log_time_ns.saturating_sub(t0) as f64 / 1e9;
            format!("{at:12.6} s  {}  {}", m.topic, m.value)
        };
        // A reader that stops early (`| head`) ends the listing, quietly.
        writeln!(out, "{line}").map_err(|e| {
            closed = e.kind() == std::io::ErrorKind::BrokenPipe;
            e.to_string()
        })
    });
    let read = match read {
        Err(_) if closed => return Ok(ExitCode::SUCCESS),
        r => r.map_err(fail)?,
    };
    if out.flush().is_err() {
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(t) = topics.iter().find(|t| !read.topics.contains(t)) {
        return Err(fail(format!(
            "no topic {t}; the log has {}",
            read.topics.join(", ")
        )));
    }
    if !read.whole {
        eprintln!(
            "octohil: {} was cut short (a killed run?): the messages above are those before the cut; `octohil log recover` makes a complete copy",
            log.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
