//! The run configuration: a typed, defaulted schema checked at load.
//!
//! - [`schema`]: every section and key, declared once each: type, default,
//!   rule and doc, from which the serde types, the defaults, the commented
//!   file and the range checks all come;
//! - [`keys`]: the macros that declaration is written with, and the
//!   table's types;
//! - `default_file`: that file (`octohil config --print-default`);
//! - `validate`: every value checked, with errors that name the file, the
//!   key and the reason, and the conversion into a [`Scenario`];
//! - [`Overrides`]: the command line's values over the file's, in one place;
//! - [`ConfigError`], [`Scenario`].
//!
//! It must not run anything.

mod default_file;
mod error;
pub mod fault_spec;
pub mod keys;
mod overrides;
mod scenario;
pub mod schema;
mod validate;

pub use default_file::{default_toml, shown_defaults};
pub use error::ConfigError;
pub use overrides::Overrides;
pub use scenario::{ArdupilotSettings, Fault, FaultEffect, MavlinkSettings, Scenario};
pub use schema::*;
