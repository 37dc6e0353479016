//! Why a configuration cannot be used: unreadable, not this schema, or a
//! value out of range, each naming the file and, where there is one, the
//! key.

use std::path::PathBuf;

/// A configuration that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {file}: {error}")]
    Read {
        /// The file.
        file: PathBuf,
        /// Why (in the message, so not also a `source`: `{:#}` would say it twice).
        error: std::io::Error,
    },
    /// The file is not valid TOML for this schema (unknown key, wrong type).
    #[error("config file {file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message, with the line, the key and the reason.
        message: String,
    },
    /// A value is out of range.
    #[error("config {file}: key `{key}`: {reason}")]
    Invalid {
        /// The file (or `<defaults>` / `<command line>`).
        file: String,
        /// The dotted key.
        key: String,
        /// Why the value is refused.
        reason: String,
    },
}
