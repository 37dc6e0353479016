//! How an ArduPilot JSON link is named: `ardupilot+udp:[HOST:]PORT`.
//!
//! - `ardupilot+udp`: every interface, port [`DEFAULT_PORT`] (SITL's
//!   `SIM_OUT_PORT`, where instance 0 sends);
//! - `ardupilot+udp:PORT`: every interface, that port (instance `n` sends to
//!   9002 + 10 n);
//! - `ardupilot+udp:HOST:PORT`: that address as it is (`127.0.0.1:9002`,
//!   `[::1]:9002`).
//!
//! The engine binds the address and answers whoever sends servo packets;
//! ArduPilot's end ([`super::ArdupilotClient`]) sends to it.

use std::fmt;
use std::str::FromStr;

/// The port ArduPilot SITL instance 0 sends servo packets to.
pub const DEFAULT_PORT: u16 = 9002;

const GRAMMAR: &str = "ardupilot+udp:[HOST:]PORT";

/// An ArduPilot JSON link, as named.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArdupilotSpec {
    /// `HOST:PORT` to bind.
    pub addr: String,
}

impl Default for ArdupilotSpec {
    fn default() -> Self {
        Self {
            addr: format!("0.0.0.0:{DEFAULT_PORT}"),
        }
    }
}

/// A name that is not an ArduPilot link.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("link `{spec}`: {why}; expected {GRAMMAR}")]
pub struct BadArdupilotSpec {
    /// The name given.
    pub spec: String,
    /// What is wrong with it.
    pub why: &'static str,
}

impl FromStr for ArdupilotSpec {
    type Err = BadArdupilotSpec;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = |why| BadArdupilotSpec {
            spec: s.to_string(),
            why,
        };
        let after = s
            .strip_prefix("ardupilot")
            .ok_or_else(|| bad("an ArduPilot link starts with `ardupilot+udp`"))?;
        let rest = match after.strip_prefix("+udp") {
            Some("") => return Ok(Self::default()),
            Some(r) => r.strip_prefix(':'),
            None => None,
        }
        .ok_or_else(|| bad("ArduPilot's JSON backend speaks UDP only"))?;
        let port_of = |p: &str| {
            if p.is_empty() || !p.bytes().all(|c| c.is_ascii_digit()) {
                return Err(bad("the port is not a number"));
            }
            p.parse::<u16>().map_err(|_| bad("the port is over 65535"))
        };
        match rest.rsplit_once(':') {
            None => Ok(Self {
                addr: format!("0.0.0.0:{}", port_of(rest)?),
            }),
            Some(("", _)) => Err(bad("the host is empty")),
            Some((_, p)) => {
                port_of(p)?;
                Ok(Self {
                    addr: rest.to_string(),
                })
            }
        }
    }
}

impl fmt::Display for ArdupilotSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ardupilot+udp:{}", self.addr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn addr(s: &str) -> Result<String, BadArdupilotSpec> {
        s.parse::<ArdupilotSpec>().map(|a| a.addr)
    }

    #[test]
    fn names_parse_with_their_defaults_and_print_back() {
        assert_eq!(addr("ardupilot+udp").as_deref(), Ok("0.0.0.0:9002"));
        assert_eq!(addr("ardupilot+udp:9012").as_deref(), Ok("0.0.0.0:9012"));
        assert_eq!(
            addr("ardupilot+udp:127.0.0.1:9002").as_deref(),
            Ok("127.0.0.1:9002")
        );
        assert_eq!(
            addr("ardupilot+udp:[::1]:9002").as_deref(),
            Ok("[::1]:9002")
        );
        assert_eq!(
            addr("ardupilot+udp:localhost:0").as_deref(),
            Ok("localhost:0")
        );
        for s in [
            "ardupilot+udp",
            "ardupilot+udp:9012",
            "ardupilot+udp:127.0.0.1:9",
        ] {
            let spec: ArdupilotSpec = s.parse().expect(s);
            assert_eq!(spec.to_string().parse::<ArdupilotSpec>(), Ok(spec.clone()));
        }
        assert_eq!(
            ArdupilotSpec::default().to_string(),
            "ardupilot+udp:0.0.0.0:9002"
        );
    }

    #[test]
    fn bad_names_say_why_and_give_the_grammar() {
        for (s, says) in [
            ("ardupilot+tcp:9002", "UDP only"),
            ("serial:/dev/x", "starts with"),
            ("ardupilot", "UDP only"),
            ("ardupilot+udpx", "UDP only"),
            ("ardupilot+udp:", "not a number"),
            ("ardupilot+udp:host", "not a number"),
            ("ardupilot+udp:127.0.0.1:", "not a number"),
            ("ardupilot+udp:127.0.0.1:+9", "not a number"),
            ("ardupilot+udp:99999", "over 65535"),
            ("ardupilot+udp::9002", "host is empty"),
        ] {
            let e = s.parse::<ArdupilotSpec>().expect_err(s).to_string();
            assert!(e.contains(says), "{s}: {e}");
            assert!(e.contains("ardupilot+udp:[HOST:]PORT"), "{s}: {e}");
        }
    }
}
