//! `octohil board`: the flight-board emulator.

use std::process::ExitCode;

use clap::Args;

use super::{RunOptions, UsageError};

/// The board's role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum BoardRole {
    /// The board runs the control law.
    Controller,
    /// The board stands for the vehicle.
    Plant,
}

#[derive(Args, Debug)]
pub(crate) struct BoardArgs {
    #[command(flatten)]
    run: RunOptions,
    /// The side of the loop the board plays.
    #[arg(long, value_enum)]
    role: BoardRole,
    /// serial:PATH[@BAUD] or pty (a new pseudo-terminal).
    #[arg(long, value_name = "LINK")]
    link: io::spec::LinkSpec,
    /// Also send the unsaturated wrench and the sliding variable (more bytes).
    #[arg(long)]
    extended: bool,
    /// Hold writes to the byte rate of the link's nominal baud.
    #[arg(long)]
    link_pace: bool,
}

pub(crate) fn board_command(args: &BoardArgs) -> Result<ExitCode, UsageError> {
    let scenario = args.run.scenario().map_err(UsageError)?;
    let options = executive::board::BoardOptions {
        role: match args.role {
            BoardRole::Controller => io::link::Role::Controller,
            BoardRole::Plant => io::link::Role::Plant,
        },
        link: args.link.clone(),
        extended: args.extended,
        pace: args.link_pace,
    };
    match executive::board::board_main(&options, &scenario) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!("octohil board: {e:#}");
            Ok(ExitCode::from(1))
        }
    }
}
