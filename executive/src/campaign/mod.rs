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

/// Reads the campaign file at `path` and the base it names (relative to
/// the file's folder).
pub fn load(path: &std::path::Path) -> Result<Campaign, CampaignError> {
    let read = |p: &std::path::Path| {
        std::fs::read_to_string(p).map_err(|error| CampaignError::Io {
            what: "cannot read",
            path: p.to_path_buf(),
            error,
        })
    };
    let name = path.display().to_string();
    let text = read(path)?;
    let base = match Campaign::base_file(&text, &name)? {
        Some(b) => {
            let at = path.parent().unwrap_or(std::path::Path::new(".")).join(b);
            Some((read(&at)?, at.display().to_string()))
        }
        None => None,
    };
    Campaign::parse(
        &text,
        &name,
        base.as_ref().map(|(t, n)| (t.as_str(), n.as_str())),
    )
}

/// What the folder `dir` holds of a campaign: its shard files and the
/// partial files of shards that were stopped.
pub fn read_folder(dir: &std::path::Path) -> Result<merge::Folder, CampaignError> {
    let io = |error| CampaignError::Io {
        what: "cannot read the folder",
        path: dir.to_path_buf(),
        error,
    };
    let mut folder = merge::Folder::default();
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(Result::ok)
        .filter_map(|e| e.file_name().into_string().ok())
        .collect();
    names.sort();
    for name in names {
        let shard = name
            .strip_prefix("shard-")
            .and_then(|n| n.strip_suffix(".jsonl"))
            .is_some_and(|n| n.split_once("-of-").is_some());
        if shard {
            let path = dir.join(&name);
            let text = std::fs::read_to_string(&path).map_err(|error| CampaignError::Io {
                what: "cannot read",
                path,
                error,
            })?;
            folder.shards.push((name, text));
        } else if name.starts_with(".shard-") && name.ends_with(".partial") {
            folder.partials.push(name);
        }
    }
    Ok(folder)
}
