//! `octohil conform`: a conformance suite for board firmware. It plays the
//! host against a board someone else wrote, over any link, and checks the
//! board against `io/PROTOCOL.md`, one named check at a time.
//!
//! Owns the order of the checks and the report; the host's moves are
//! [`host`]'s and each check's verdict is [`checks`]'. Every check after the
//! handshake runs on a fresh session; `bye` and `host_silence` run last,
//! since `conform` cannot restart someone else's board.

pub mod checks;
pub mod host;

use std::fmt::Write as _;
use std::time::Duration;

use io::link::host::{Dropped, HelloError};
use io::link::message::{HelloStatus, VERSION};
use io::link::{Precision, Role};
use io::serial::{End, LinkError};
use io::spec::LinkSpec;
use serde::Serialize;

use self::host::Host;
use crate::rt::Clock;
use crate::table::{Column, Table};

/// What to test.
#[derive(Clone, Debug)]
pub struct ConformOptions {
    /// The board's link.
    pub link: LinkSpec,
    /// The role asked of the board.
    pub role: Role,
    /// The precision of the run.
    pub precision: Precision,
    /// Cycles of the lockstep check.
    pub cycles: u32,
    /// The rate announced [Hz].
    pub rate_hz: f64,
    /// Hold writes to the link's nominal baud.
    pub pace: bool,
}

/// What the board's `HELLO_ACK` said.
#[derive(Clone, Debug, Serialize)]
pub struct BoardJson {
    /// Its protocol version.
    pub version: u16,
    /// The role it took.
    pub role: &'static str,
    /// The precision it echoed.
    pub precision: &'static str,
    /// The session id it echoed.
    pub session: u32,
    /// Its status, by name.
    pub status: String,
}

/// One check's result.
#[derive(Clone, Debug, Serialize)]
pub struct CheckJson {
    /// The check.
    pub name: &'static str,
    /// Whether the board did what the spec says.
    pub passed: bool,
    /// What was seen.
    pub detail: String,
}

/// The report: `{"board","checks","passed"}`.
#[derive(Clone, Debug, Serialize)]
pub struct ConformReport {
    /// What the first `HELLO_ACK` said.
    pub board: BoardJson,
    /// Every check, in order.
    pub checks: Vec<CheckJson>,
    /// Every check passed.
    pub passed: bool,
}

/// Why `conform` could not test the board at all (exit 2).
#[derive(Debug, thiserror::Error)]
pub enum ConformError {
    /// The link would not open.
    #[error("cannot open {0}: {1}")]
    Open(String, String),
    /// No `HELLO_ACK` came to the first `HELLO`.
    #[error("no board answered HELLO on {0} within 8 s")]
    NoBoard(String),
    /// What came to the first `HELLO` was all dropped (another session's
    /// acks, acks with a disagreeing `F32` flag, other messages).
    #[error("no board answered HELLO on {0} within 8 s with a HELLO_ACK the host could take; it dropped {1}")]
    Dropped(String, Dropped),
    /// The link failed during the first handshake.
    #[error("link {0}: {1}")]
    Link(String, LinkError),
}

/// Runs every check against the board on `options.link`.
pub fn conform(
    options: &ConformOptions,
    clock: &impl Clock,
) -> Result<ConformReport, ConformError> {
    let mut link = options
        .link
        .open(End::Host)
        .map_err(|e| ConformError::Open(options.link.to_string(), e.to_string()))?;
    if options.pace {
        link.set_pace(options.link.baud());
    }
    let rate_mhz = (options.rate_hz * 1000.0).round() as u32;
    let mut host = Host::new(
        link.as_mut(),
        clock,
        options.role,
        options.precision,
        rate_mhz,
        options.cycles.max(1),
    );
    let path = options.link.to_string();
    let ack = match host
        .hello(options.role, VERSION, Duration::from_secs(8))
        .map_err(|e| ConformError::Link(path.clone(), e))?
    {
        Ok(ack) => ack,
        Err(HelloError::Unanswered { dropped, .. }) if !dropped.is_empty() => {
            return Err(ConformError::Dropped(path, dropped))
        }
        Err(_) => return Err(ConformError::NoBoard(path)),
    };
    let board = BoardJson {
        version: ack.version,
        role: ack.role.as_str(),
        precision: ack.precision.as_str(),
        session: ack.session,
        status: format!("{:?}", ack.status),
    };
    let other = match options.role {
        Role::Controller => Role::Plant,
        Role::Plant => Role::Controller,
    };
    let mut results = vec![(
        "handshake",
        checks::handshake(&ack, options.role, options.precision),
    )];
    let mut run = |name, check: &mut dyn FnMut(&mut Host<'_, _>) -> checks::Verdict| {
        results.push((name, check(&mut host)));
    };
    run("refuses_the_other_role", &mut |h| {
        checks::refuses(h, other, VERSION, HelloStatus::Role)
    });
    run("refuses_another_version", &mut |h| {
        checks::refuses(h, options.role, VERSION + 1, HelloStatus::Version)
    });
    run("time_sync", &mut checks::time_sync);
    run("lockstep", &mut |h| checks::lockstep(h, options.cycles));
    run("fallback_accepted", &mut checks::fallback);
    run("corrupted_frame", &mut checks::corrupted);
    run("repeated_cycle", &mut checks::repeated);
    run("skipped_cycle", &mut checks::skipped);
    run("bye", &mut checks::bye);
    run("host_silence", &mut checks::silence);
    let checks: Vec<CheckJson> = results
        .into_iter()
        .map(|(name, v)| {
            let passed = v.is_ok();
            CheckJson {
                name,
                passed,
                detail: v.unwrap_or_else(|e| e),
            }
        })
        .collect();
    let passed = checks.iter().all(|c| c.passed);
    Ok(ConformReport {
        board,
        checks,
        passed,
    })
}

impl ConformReport {
    /// The readable table.
    #[must_use]
    pub fn to_table(&self) -> String {
        let mut o = String::new();
        let b = &self.board;
        let _ = writeln!(
            o,
            "board: version {}, role {}, precision {}, session {} ({})",
            b.version, b.role, b.precision, b.session, b.status
        );
        let mut checks = Table::new([
            Column::left("check").width(26),
            Column::left("").width(6),
            Column::left("detail"),
        ]);
        for c in &self.checks {
            let mark = if c.passed { "pass" } else { "FAIL" };
            checks.row([c.name.to_string(), mark.to_string(), c.detail.clone()]);
        }
        o.push_str(&checks.text());
        let _ = writeln!(
            o,
            "{}",
            if self.passed {
                "every check passed"
            } else {
                "some checks failed"
            }
        );
        o
    }
}
