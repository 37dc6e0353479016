//! `octohil campaign`: a grid of `sim` runs from a campaign file, split
//! into shards that any scheduler (Slurm's job arrays, or one machine) can
//! run apart, and merged back into one result that does not depend on how
//! it was split.
//!
//! - [`plan`]: the file, its axes, each run's number, parameters and
//!   configuration, the shards (pure);
//! - [`figures`]: which of `sim --json`'s numbers a run reports (pure);
//! - [`line`]: a run's line in a shard file;
//! - [`shard`]: running a shard's runs on threads and writing its file so
//!   that a killed shard leaves a whole file or none (the adapter);
//! - [`merge`]: shard files into the campaign's result, each run exactly
//!   once, and the statistics over each grid point's seeds (pure).
//!
//! A run is the loop `sim` flies, in this process: no role processes, no
//! shared memory, no log.

pub mod figures;
pub mod line;
pub mod merge;
pub mod plan;
pub mod shard;

pub use figures::Figure;
pub use plan::{Campaign, Shard};

use crate::config::ConfigError;

/// Why a campaign cannot be planned, run or merged.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A file could not be read or written.
    #[error("{what} {path}: {error}")]
    Io {
        /// What was being done.
        what: &'static str,
        /// The file or folder.
        path: std::path::PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// The campaign file is not valid TOML for this schema.
    #[error("campaign file {file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// An axis is wrong.
    #[error("campaign axis `{axis}`: {why}")]
    Axis {
        /// The axis's name.
        axis: String,
        /// Why.
        why: String,
    },
    /// A figure the campaign asks for does not exist.
    #[error("campaign figure `{name}` is not one of sim --json's figures: {known}")]
    Figure {
        /// The name asked for.
        name: String,
        /// Those there are.
        known: String,
    },
    /// The base configuration, or a value on it, is refused.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The shard files do not make the whole campaign once.
    #[error("{0}")]
    Merge(String),
}
