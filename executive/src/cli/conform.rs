//! `octohil conform`: test a board someone else wrote against the spec.

use std::process::ExitCode;

use anyhow::Context as _;
use clap::Args;

use executive::config::LinkPrecision;
use executive::conform::{conform, ConformOptions};
use executive::rt::MonotonicClock;

use super::board::BoardRole;
use super::UsageError;

#[derive(Args, Debug)]
pub(crate) struct ConformArgs {
    /// The board's link: serial:PATH[@BAUD], slcan:PATH[@BAUD][:BITRATE], can:IFACE[:fd].
    #[arg(long, value_name = "LINK")]
    link: io::spec::LinkSpec,
    /// The side of the loop the board plays.
    #[arg(long, value_enum, default_value = "controller")]
    role: BoardRole,
    /// Number width of the run.
    #[arg(long, value_enum, default_value = "f64")]
    precision: LinkPrecision,
    /// Cycles of the lockstep check.
    #[arg(long, value_name = "N", default_value_t = 100)]
    cycles: u32,
    /// The loop rate announced in HELLO [Hz] (the board may refuse others).
    #[arg(long, value_name = "HZ", default_value_t = 1000.0)]
    rate: f64,
    /// Hold writes to the link's nominal baud.
    #[arg(long)]
    link_pace: bool,
    /// Print one JSON object: {"board","checks":[{"name","passed","detail"}],"passed"}.
    #[arg(long)]
    json: bool,
}

/// Exit 0 when every check passes, 1 when one fails, 2 when the board
/// cannot be talked to at all (or the arguments are wrong).
pub(crate) fn conform_command(args: &ConformArgs) -> Result<ExitCode, UsageError> {
    let Some(role) = args.role.role() else {
        return Err(UsageError(anyhow::anyhow!(
            "conform tests octolink boards (--role controller or plant)"
        )));
    };
    if args.link.mavlink().is_some() {
        return Err(UsageError(anyhow::anyhow!(
            "conform tests octolink boards; a MAVLink link is not one"
        )));
    }
    let options = ConformOptions {
        link: args.link.clone(),
        role,
        precision: args.precision.into(),
        cycles: args.cycles.max(1),
        rate_hz: args.rate,
        pace: args.link_pace,
    };
    let report = conform(&options, &MonotonicClock).map_err(|e| UsageError(e.into()))?;
    if args.json {
        let json = serde_json::to_string(&report)
            .context("cannot encode the report")
            .map_err(UsageError)?;
        println!("{json}");
    } else {
        print!("{}", report.to_table());
    }
    Ok(if report.passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
