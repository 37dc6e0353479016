//! `octohil log`: work on log files themselves (`log recover`).

use std::path::PathBuf;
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
}

pub(crate) fn log_command(args: &LogArgs) -> Result<ExitCode, UsageError> {
    match &args.command {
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
