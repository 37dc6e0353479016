//! The `octohil` subcommands: each one's arguments and its handler, in a
//! file of its own. A handler parses what it was given into the library's
//! types, calls the library, and prints; the decisions are the library's.
//!
//! Exit codes: 0 a completed run; 1 a diverged run, or a `run` stopped by
//! its policy, a dead role, divergence or a failed start (a board that
//! would not answer); 2 a usage or configuration error (and any other
//! failure, such as an unwritable trace); 130 and 143 a `run` stopped by
//! SIGINT and SIGTERM.

pub(crate) mod batch;
pub(crate) mod bench;
pub(crate) mod board;
pub(crate) mod campaign;
pub(crate) mod config;
pub(crate) mod conform;
pub(crate) mod log;
pub(crate) mod replay;
pub(crate) mod report;
pub(crate) mod role;
pub(crate) mod run;
pub(crate) mod sim;

use anyhow::Context as _;
use clap::Args;
use std::path::PathBuf;

use executive::config::{Config, FormulationName, LawName, NoisePreset, Overrides, Scenario};
use executive::report::TraceWriter;

/// One `--fault`: a scheduled fault in the grammar of
/// `config::fault_spec` (`rotor:3:0@5`, `wind:0,3,0:moderate@2-12`), or
/// `run`'s testing switch of the controller process (`nan@K`, ...).
#[derive(Clone, Debug)]
pub(crate) enum FaultFlag {
    /// A `[[faults]]` entry.
    Scheduled(executive::config::FaultEntry),
    /// The controller process misbehaves once.
    Process(executive::run::role::options::Fault),
}

impl std::str::FromStr for FaultFlag {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        use executive::config::fault_spec::{is_fault_spec, parse_fault_spec};
        if is_fault_spec(s) {
            parse_fault_spec(s).map(Self::Scheduled)
        } else {
            s.parse().map(Self::Process).map_err(|e: String| {
                format!("{e}; a scheduled fault is rotor:R:EFFICIENCY@AT[-UNTIL], wind:VX,VY,VZ[:SEVERITY]@AT[-UNTIL], sensor:NAME:MODE[:VALUE]@AT[-UNTIL] or link:controller@AT[-UNTIL]")
            })
        }
    }
}

/// The scheduled faults of `flags`.
pub(crate) fn scheduled(flags: &[FaultFlag]) -> Vec<executive::config::FaultEntry> {
    flags
        .iter()
        .filter_map(|f| match f {
            FaultFlag::Scheduled(e) => Some(e.clone()),
            FaultFlag::Process(_) => None,
        })
        .collect()
}

/// A reader that closes the pipe (`octohil report --json | head`) ends the
/// process as it ends `cat`, by SIGPIPE's default action, instead of a
/// panic in `println!` (Rust ignores SIGPIPE). Only for the commands that
/// print and own nothing that a signal must not cut short.
#[allow(unsafe_code)] // signal(2): setting a disposition, no handler code
pub(crate) fn quiet_on_closed_stdout() {
    use nix::sys::signal::{signal, SigHandler, Signal};
    // SAFETY: at the start of main, before any thread exists; the default
    // action needs no handler code.
    let _ = unsafe { signal(Signal::SIGPIPE, SigHandler::SigDfl) };
}

/// A failure that is the user's to fix: exit code 2.
#[derive(Debug)]
pub(crate) struct UsageError(pub(crate) anyhow::Error);

/// The configuration key each flag of [`RunOptions`] (and, for `run`,
/// of `RunArgs`) overrides: the help shows that key's embedded default,
/// so a default is written once, in `config::schema`.
const FLAG_KEYS: &[(&str, &str)] = &[
    ("controller", "controller.law"),
    ("noise", "scenario.noise"),
    ("seed", "scenario.seed"),
    ("formulation", "scenario.formulation"),
    ("rate", "scenario.rate_hz"),
    ("duration", "scenario.duration_s"),
];

/// [`FLAG_KEYS`] of `run` alone.
const RUN_FLAG_KEYS: &[(&str, &str)] = &[
    ("plant_substeps", "scenario.plant_substeps"),
    ("policy", "executive.policy"),
    ("stop_after", "executive.stop_after"),
    ("priority", "executive.priority"),
    ("link_precision", "executive.link_precision"),
    ("spin_us", "executive.spin_us"),
    ("poll_us", "executive.poll_us"),
];

/// `command` with each overriding flag's help ending in `[default: V,
/// or the config's KEY]`, V read from the embedded defaults.
fn with_config_defaults(mut command: clap::Command) -> clap::Command {
    let shown = executive::config::shown_defaults();
    let names: Vec<String> = command
        .get_subcommands()
        .map(|c| c.get_name().to_string())
        .collect();
    for name in names {
        command = command.mut_subcommand(&name, |mut sub| {
            let takes_run_options = sub.get_arguments().any(|a| a.get_id() == "config");
            let mut keys: Vec<&(&str, &str)> = Vec::new();
            if takes_run_options {
                keys.extend(FLAG_KEYS);
            }
            if name == "run" {
                keys.extend(RUN_FLAG_KEYS);
            }
            for &&(flag, key) in &keys {
                let has = sub.get_arguments().any(|a| a.get_id() == flag);
                let Some(value) = has.then(|| shown(key)).flatten() else {
                    continue;
                };
                sub = sub.mut_arg(flag, |a| {
                    let help = a.get_help().map(ToString::to_string).unwrap_or_default();
                    a.help(format!("{help} [default: {value}, or the config's {key}]"))
                });
            }
            sub
        });
    }
    command
}

/// The command line, parsed with [`with_config_defaults`]'s help; exits
/// as clap does on a usage error or `--help`.
pub(crate) fn parse<T: clap::Parser>() -> T {
    let matches = with_config_defaults(T::command()).get_matches();
    T::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
}

/// Options every scenario run takes; each overrides the configuration file.
#[derive(Args, Debug, Clone, Default)]
pub(crate) struct RunOptions {
    /// Control law.
    #[arg(long, value_enum)]
    pub(crate) controller: Option<LawName>,
    /// Measurement noise preset.
    #[arg(long, value_enum)]
    pub(crate) noise: Option<NoisePreset>,
    /// Noise seed.
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// How the plant and the controller carry the pose.
    #[arg(long, value_enum)]
    pub(crate) formulation: Option<FormulationName>,
    /// Control and integration rate in Hz.
    #[arg(long)]
    pub(crate) rate: Option<f64>,
    /// Run length in seconds.
    #[arg(long)]
    pub(crate) duration: Option<f64>,
    /// TOML file overriding the embedded defaults (see `octohil config --print-default`).
    #[arg(long, value_name = "FILE")]
    pub(crate) config: Option<PathBuf>,
}

impl RunOptions {
    /// The flags of this group as overrides of the file.
    pub(crate) fn overrides(&self) -> Overrides {
        Overrides {
            law: self.controller,
            noise: self.noise,
            seed: self.seed,
            formulation: self.formulation,
            rate_hz: self.rate,
            duration_s: self.duration,
            ..Overrides::default()
        }
    }

    /// The file (or the defaults), not yet overridden, and its name.
    pub(crate) fn load(&self) -> anyhow::Result<(Config, String)> {
        Ok(match &self.config {
            Some(path) => (Config::load(path)?, path.display().to_string()),
            None => (Config::default(), "<defaults>".to_string()),
        })
    }

    /// The configuration: the file (or defaults) with the flags applied.
    pub(crate) fn config(&self) -> anyhow::Result<(Config, String)> {
        let (mut config, source) = self.load()?;
        self.overrides().apply(&mut config);
        Ok((config, source))
    }

    /// The checked scenario of [`Self::config`] for `octohil board`
    /// (`Config::board_scenario`), `faults` after the file's.
    pub(crate) fn board_scenario(
        &self,
        faults: Vec<executive::config::FaultEntry>,
    ) -> anyhow::Result<Scenario> {
        let (mut config, source) = self.config()?;
        config.faults.extend(faults);
        Ok(config.board_scenario(&format!("{source} (with command-line flags)"))?)
    }
}

/// Creates the `--trace` file, if one was asked for.
pub(crate) fn open_trace(
    path: Option<&std::path::Path>,
    free_flight: bool,
) -> Result<Option<TraceWriter>, UsageError> {
    path.map(|p| {
        TraceWriter::create(p, free_flight)
            .with_context(|| format!("cannot create trace file {}", p.display()))
            .map_err(UsageError)
    })
    .transpose()
}

/// Flushes the trace and reports the first write error, if any.
pub(crate) fn finish_trace(
    trace: Option<TraceWriter>,
    path: Option<&std::path::Path>,
) -> Result<(), UsageError> {
    if let (Some(t), Some(p)) = (trace, path) {
        t.finish()
            .with_context(|| format!("cannot write trace file {}", p.display()))
            .map_err(UsageError)?;
    }
    Ok(())
}
