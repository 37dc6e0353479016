//! `octohil config`: the default file, and checking one.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use executive::config::{default_toml, Config};

use super::UsageError;

#[derive(Args, Debug)]
pub(crate) struct ConfigArgs {
    /// Print the embedded defaults as a commented TOML file.
    #[arg(long)]
    print_default: bool,
    /// Check a configuration file and report the first problem.
    #[arg(long, value_name = "FILE")]
    check: Option<PathBuf>,
}

pub(crate) fn config_command(args: &ConfigArgs) -> Result<ExitCode, UsageError> {
    if let Some(path) = &args.check {
        Config::load(path).map_err(|e| UsageError(e.into()))?;
        eprintln!("{}: ok", path.display());
        return Ok(ExitCode::SUCCESS);
    }
    if args.print_default {
        print!("{}", default_toml());
        return Ok(ExitCode::SUCCESS);
    }
    Err(UsageError(anyhow::anyhow!(
        "say what to do: `octohil config --print-default` or `octohil config --check FILE`"
    )))
}
