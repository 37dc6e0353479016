//! The command line's short form of a `[[faults]]` entry (`--fault SPEC`,
//! repeatable), parsed into the same [`FaultEntry`] the TOML gives, so
//! both are checked by one rule set:
//!
//! - `rotor:R:EFFICIENCY@AT[-UNTIL]`: model rotor R (1-8) at that share of
//!   its thrust from AT to UNTIL seconds (`rotor:3:0@5`: rotor 3 stops at
//!   5 s);
//! - `wind:VX,VY,VZ[:SEVERITY]@AT[-UNTIL]`: a steady wind (inertial, m/s)
//!   with Dryden turbulence `light`, `moderate` or `severe`
//!   (`wind:0,3,0:moderate@2-12`);
//! - `sensor:NAME:MODE[:VALUE]@AT[-UNTIL]`: a sensor reading wrong
//!   (`sensor:gps:loss@5-8`, `sensor:gyro:bias:0.05@2`);
//! - `link:controller[:DELAY_MS]@AT[-UNTIL]`: the controller's link cut,
//!   or slowed by DELAY_MS (`link:controller@0.8-1`,
//!   `link:controller:5@1-2`).

use super::schema::{FaultEntry, FaultWhat};

/// True when `s` is in this grammar (the other `--fault` forms are the
/// controller process's testing switch).
#[must_use]
pub fn is_fault_spec(s: &str) -> bool {
    ["rotor:", "wind:", "sensor:", "link:"]
        .iter()
        .any(|p| s.starts_with(p))
}

fn number(what: &str, s: &str, spec: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| format!("`{spec}`: {what} `{s}` is not a number"))
}

/// A name of one of the schema's enums, spelt as in the file.
fn name<T: clap::ValueEnum>(what: &str, s: &str, spec: &str) -> Result<T, String> {
    T::from_str(s, false).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| Some(v.to_possible_value()?.get_name().to_string()))
            .collect();
        format!("`{spec}`: {what} `{s}` is not one of {}", names.join(", "))
    })
}

/// `SPEC` as a schedule entry (checked further as any entry is).
pub fn parse_fault_spec(spec: &str) -> Result<FaultEntry, String> {
    let (what, when) = spec
        .rsplit_once('@')
        .ok_or_else(|| format!("`{spec}`: expected KIND:...@AT[-UNTIL]"))?;
    let (at, until_s) = match when.split_once('-') {
        Some((a, u)) => (a, Some(number("the end", u, spec)?)),
        None => (when, None),
    };
    let at_s = number("the start", at, spec)?;
    let (kind, rest) = what.split_once(':').unwrap_or((what, ""));
    // An optional last field after a colon: `wind:V[:SEVERITY]`, ...
    let (head, tail) = match rest.split_once(':') {
        Some((h, t)) => (h, Some(t)),
        None => (rest, None),
    };
    let what = match kind {
        "rotor" => {
            let e = tail.ok_or_else(|| format!("`{spec}`: expected rotor:R:EFFICIENCY@AT"))?;
            FaultWhat::Rotor {
                rotor: head
                    .parse::<u8>()
                    .map_err(|_| format!("`{spec}`: rotor `{head}` is not a rotor number 1-8"))?,
                efficiency: number("the efficiency", e, spec)?,
            }
        }
        "wind" => {
            let parts: Vec<&str> = head.split(',').collect();
            let [x, y, z] = parts.as_slice() else {
                return Err(format!(
                    "`{spec}`: expected the wind as VX,VY,VZ, got `{head}`"
                ));
            };
            FaultWhat::Wind {
                velocity_mps: [
                    number("the wind's x", x, spec)?,
                    number("the wind's y", y, spec)?,
                    number("the wind's z", z, spec)?,
                ],
                turbulence: tail.map(|t| name("turbulence", t, spec)).transpose()?,
            }
        }
        "sensor" => {
            let (mode, value) = match tail.map(|t| t.split_once(':').unwrap_or((t, ""))) {
                Some((m, "")) => (m, None),
                Some((m, v)) => (m, Some(number("the value", v, spec)?)),
                None => ("", None),
            };
            FaultWhat::Sensor {
                sensor: name("sensor", head, spec)?,
                mode: name("mode", mode, spec)?,
                value,
            }
        }
        "link" => FaultWhat::Link {
            link: name("link", head, spec)?,
            delay_ms: tail.map(|d| number("the delay", d, spec)).transpose()?,
        },
        _ => {
            return Err(format!(
                "`{spec}`: a fault is rotor:..., wind:..., sensor:... or link:..."
            ))
        }
    };
    Ok(FaultEntry {
        at_s,
        until_s,
        what,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{LinkName, SensorMode, SensorName, TurbulenceName};

    #[test]
    fn the_readmes_examples_parse() {
        let parsed = |spec: &str| parse_fault_spec(spec).expect(spec);
        let entry = |at_s, until_s, what| FaultEntry {
            at_s,
            until_s,
            what,
        };
        let rotor = FaultWhat::Rotor {
            rotor: 3,
            efficiency: 0.0,
        };
        assert_eq!(parsed("rotor:3:0@5"), entry(5.0, None, rotor));
        let wind = |turbulence| FaultWhat::Wind {
            velocity_mps: [0.0, 3.0, 0.0],
            turbulence,
        };
        assert_eq!(
            parsed("wind:0,3,0:moderate@2-12"),
            entry(2.0, Some(12.0), wind(Some(TurbulenceName::Moderate)))
        );
        assert_eq!(parsed("wind:0,3,0@0"), entry(0.0, None, wind(None)));
        assert!(is_fault_spec("rotor:1:0.5@1") && !is_fault_spec("nan@100"));
        let sensor = |sensor, mode, value| FaultWhat::Sensor {
            sensor,
            mode,
            value,
        };
        assert_eq!(
            parsed("sensor:gps:loss@5-8"),
            entry(
                5.0,
                Some(8.0),
                sensor(SensorName::Gps, SensorMode::Loss, None)
            )
        );
        assert_eq!(
            parsed("sensor:gyro:bias:0.05@2"),
            entry(
                2.0,
                None,
                sensor(SensorName::Gyro, SensorMode::Bias, Some(0.05))
            )
        );
        let link = |delay_ms| FaultWhat::Link {
            link: LinkName::Controller,
            delay_ms,
        };
        assert_eq!(
            parsed("link:controller:5@1-2"),
            entry(1.0, Some(2.0), link(Some(5.0)))
        );
        assert_eq!(
            parsed("link:controller@0.8-1"),
            entry(0.8, Some(1.0), link(None))
        );
    }

    #[test]
    fn bad_specs_say_what_is_wrong() {
        for (spec, says) in [
            ("rotor:3:0", "@AT"),
            ("rotor:x:0@1", "rotor `x`"),
            ("rotor:3@1", "rotor:R:EFFICIENCY"),
            ("wind:1,2@1", "VX,VY,VZ"),
            ("wind:1,2,3:stormy@1", "stormy"),
            ("rotor:3:0@a", "the start"),
            ("rain:1@1", "sensor:... or link:..."),
            ("sensor:lidar:loss@1", "lidar"),
            ("sensor:gyro:stuck@1", "stuck"),
            ("sensor:gyro@1", "mode ``"),
            ("link:radio@1", "radio"),
        ] {
            let e = parse_fault_spec(spec).expect_err(spec);
            assert!(e.contains(says), "{spec}: {e}");
        }
    }
}
