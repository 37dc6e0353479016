//! What a role process is told on its command line: the run it belongs
//! to, its real-time settings, its link (when a board stands behind it),
//! an emulated link, and a fault to inject (for the supervision tests).

use crate::cycle::emulation::LinkEmulation;
use crate::rt::RealtimeRequest;

/// A fault the controller injects on purpose, for the supervision tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// Send a NaN force.
    Nan,
    /// Send a force far outside the limits.
    OutOfLimit,
    /// Sleep this long before answering [ms].
    Sleep(u64),
    /// Exit with status 3 without answering.
    Exit,
    /// Kill itself with SIGKILL without answering.
    Kill,
}

/// A fault at one cycle: `KIND@CYCLE`, KIND one of `nan`, `out-of-limit`,
/// `sleep:MS`, `exit`, `kill`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// What.
    pub kind: FaultKind,
    /// When.
    pub cycle: u64,
}

impl std::str::FromStr for Fault {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (kind, cycle) = s
            .split_once('@')
            .ok_or_else(|| format!("`{s}`: expected KIND@CYCLE"))?;
        let cycle = cycle
            .parse()
            .map_err(|_| format!("`{cycle}`: the cycle must be a non-negative integer"))?;
        let kind = match kind {
            "nan" => FaultKind::Nan,
            "out-of-limit" => FaultKind::OutOfLimit,
            "exit" => FaultKind::Exit,
            "kill" => FaultKind::Kill,
            other => match other.strip_prefix("sleep:").map(str::parse) {
                Some(Ok(ms)) => FaultKind::Sleep(ms),
                _ => {
                    return Err(format!(
                        "`{other}`: expected nan, out-of-limit, sleep:MS, exit or kill"
                    ))
                }
            },
        };
        Ok(Self { kind, cycle })
    }
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.kind {
            FaultKind::Nan => write!(f, "nan@{}", self.cycle),
            FaultKind::OutOfLimit => write!(f, "out-of-limit@{}", self.cycle),
            FaultKind::Sleep(ms) => write!(f, "sleep:{ms}@{}", self.cycle),
            FaultKind::Exit => write!(f, "exit@{}", self.cycle),
            FaultKind::Kill => write!(f, "kill@{}", self.cycle),
        }
    }
}

/// What every role is told on its command line.
#[derive(Clone, Debug)]
pub struct RoleOptions {
    /// The run's id: the iceoryx2 namespace.
    pub run_id: String,
    /// The executive's pid: the role exits when it is no longer the parent.
    pub parent_pid: u32,
    /// Real-time settings of the role's cycle thread.
    pub realtime: RealtimeRequest,
    /// A fault to inject (controller only).
    pub fault: Option<Fault>,
    /// Wait by yielding (the executive's `--afap` mode).
    pub yield_wait: bool,
    /// Which process of its role this is, from 1 (the controller writes the
    /// wrench channel of its generation).
    pub generation: u32,
    /// The controller is a flight board behind this link: this process
    /// bridges shared memory and the link instead of running the law.
    pub link: Option<io::spec::LinkSpec>,
    /// Number width on the link.
    pub link_precision: io::link::Precision,
    /// Hold the link to its nominal baud.
    pub link_pace: bool,
    /// An emulated link on the shared-memory path (controller only).
    pub emulation: Option<LinkEmulation>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_and_print_back() {
        for s in [
            "nan@5",
            "out-of-limit@0",
            "sleep:20@100",
            "exit@7",
            "kill@9",
        ] {
            let f: Fault = s.parse().expect("valid fault");
            assert_eq!(f.to_string(), s);
        }
        assert!("nan".parse::<Fault>().is_err());
        assert!("boom@3".parse::<Fault>().is_err());
        assert!("sleep:x@3".parse::<Fault>().is_err());
    }
}
