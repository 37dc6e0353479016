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

impl BoardRole {
    /// The protocol's role.
    pub(crate) fn role(self) -> io::link::Role {
        match self {
            Self::Controller => io::link::Role::Controller,
            Self::Plant => io::link::Role::Plant,
        }
    }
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
    /// Testing: be a broken board, to see `octohil conform` catch it.
    #[arg(long, value_enum)]
    fault: Option<executive::board::BoardFault>,
    /// Hold writes to the byte rate of the link's nominal baud.
    #[arg(long)]
    link_pace: bool,
}

pub(crate) fn board_command(args: &BoardArgs) -> Result<ExitCode, UsageError> {
    let scenario = args.run.scenario().map_err(UsageError)?;
    let options = executive::board::BoardOptions {
        role: args.role.role(),
        link: args.link.clone(),
        extended: args.extended,
        pace: args.link_pace,
        fault: args.fault,
    };
    match executive::board::board_main(&options, &scenario) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!("octohil board: {e:#}");
            Ok(ExitCode::from(1))
        }
    }
}
