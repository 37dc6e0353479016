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

use super::schema::{FaultEntry, FaultKindName, LinkName, SensorMode, SensorName, TurbulenceName};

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

/// `SPEC` as a schedule entry (checked further as any entry is).
pub fn parse_fault_spec(spec: &str) -> Result<FaultEntry, String> {
    let (what, when) = spec
        .rsplit_once('@')
        .ok_or_else(|| format!("`{spec}`: expected KIND:...@AT[-UNTIL]"))?;
    let (at, until) = match when.split_once('-') {
        Some((a, u)) => (a, Some(number("the end", u, spec)?)),
        None => (when, None),
    };
    let at_s = number("the start", at, spec)?;
    let mut entry = FaultEntry {
        kind: FaultKindName::Rotor,
        at_s,
        until_s: until,
        rotor: None,
        efficiency: None,
        velocity_mps: None,
        turbulence: None,
        sensor: None,
        mode: None,
        value: None,
        link: None,
        delay_ms: None,
    };
    if let Some(rest) = what.strip_prefix("rotor:") {
        let (r, e) = rest
            .split_once(':')
            .ok_or_else(|| format!("`{spec}`: expected rotor:R:EFFICIENCY@AT"))?;
        entry.rotor = Some(
            r.parse::<u8>()
                .map_err(|_| format!("`{spec}`: rotor `{r}` is not a rotor number 1-8"))?,
        );
        entry.efficiency = Some(number("the efficiency", e, spec)?);
    } else if let Some(rest) = what.strip_prefix("wind:") {
        entry.kind = FaultKindName::Wind;
        let (v, severity) = match rest.split_once(':') {
            Some((v, s)) => (v, Some(s)),
            None => (rest, None),
        };
        let parts: Vec<&str> = v.split(',').collect();
        let [x, y, z] = parts.as_slice() else {
            return Err(format!(
                "`{spec}`: expected the wind as VX,VY,VZ, got `{v}`"
            ));
        };
        entry.velocity_mps = Some([
            number("the wind's x", x, spec)?,
            number("the wind's y", y, spec)?,
            number("the wind's z", z, spec)?,
        ]);
        entry.turbulence = severity
            .map(|s| match s {
                "light" => Ok(TurbulenceName::Light),
                "moderate" => Ok(TurbulenceName::Moderate),
                "severe" => Ok(TurbulenceName::Severe),
                other => Err(format!(
                    "`{spec}`: turbulence `{other}` is not light, moderate or severe"
                )),
            })
            .transpose()?;
    } else if let Some(rest) = what.strip_prefix("sensor:") {
        entry.kind = FaultKindName::Sensor;
        sensor_spec(rest, spec, &mut entry)?;
    } else if let Some(rest) = what.strip_prefix("link:") {
        entry.kind = FaultKindName::Link;
        let (name, delay) = match rest.split_once(':') {
            Some((n, d)) => (n, Some(number("the delay", d, spec)?)),
            None => (rest, None),
        };
        entry.link = Some(match name {
            "controller" => LinkName::Controller,
            "plant" => LinkName::Plant,
            other => return Err(format!("`{spec}`: link `{other}` is not controller")),
        });
        entry.delay_ms = delay;
    } else {
        return Err(format!(
            "`{spec}`: a fault is rotor:..., wind:..., sensor:... or link:..."
        ));
    }
    Ok(entry)
}

/// `NAME:MODE[:VALUE]` of a `sensor:` spec into `entry`.
fn sensor_spec(rest: &str, spec: &str, entry: &mut FaultEntry) -> Result<(), String> {
    let mut parts = rest.splitn(3, ':');
    let name = parts.next().unwrap_or_default();
    entry.sensor = Some(match name {
        "gyro" => SensorName::Gyro,
        "accel" => SensorName::Accel,
        "mag" => SensorName::Mag,
        "baro" => SensorName::Baro,
        "gps" => SensorName::Gps,
        "pose" => SensorName::Pose,
        other => {
            return Err(format!(
                "`{spec}`: sensor `{other}` is not gyro, accel, mag, baro, gps or pose"
            ))
        }
    });
    let mode = parts.next().unwrap_or_default();
    entry.mode = Some(match mode {
        "bias" => SensorMode::Bias,
        "noise" => SensorMode::Noise,
        "freeze" => SensorMode::Freeze,
        "loss" => SensorMode::Loss,
        other => {
            return Err(format!(
                "`{spec}`: mode `{other}` is not bias, noise, freeze or loss"
            ))
        }
    });
    entry.value = parts
        .next()
        .map(|v| number("the value", v, spec))
        .transpose()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_readmes_examples_parse() {
        let r = parse_fault_spec("rotor:3:0@5").expect("rotor");
        assert_eq!(
            (r.kind, r.rotor, r.efficiency, r.at_s, r.until_s),
            (FaultKindName::Rotor, Some(3), Some(0.0), 5.0, None)
        );
        let w = parse_fault_spec("wind:0,3,0:moderate@2-12").expect("wind");
        assert_eq!(w.kind, FaultKindName::Wind);
        assert_eq!(w.velocity_mps, Some([0.0, 3.0, 0.0]));
        assert_eq!(w.turbulence, Some(TurbulenceName::Moderate));
        assert_eq!((w.at_s, w.until_s), (2.0, Some(12.0)));
        let calm = parse_fault_spec("wind:-1.5,0,0@0").expect("steady");
        assert_eq!(calm.turbulence, None);
        assert!(is_fault_spec("rotor:1:0.5@1") && !is_fault_spec("nan@100"));
        let g = parse_fault_spec("sensor:gps:loss@5-8").expect("gps loss");
        assert_eq!(
            (g.sensor, g.mode, g.value),
            (Some(SensorName::Gps), Some(SensorMode::Loss), None)
        );
        let b = parse_fault_spec("sensor:gyro:bias:0.05@2").expect("gyro bias");
        assert_eq!(b.value, Some(0.05));
        let slow = parse_fault_spec("link:controller:5@1-2").expect("delay");
        assert_eq!(
            (slow.link, slow.delay_ms),
            (Some(LinkName::Controller), Some(5.0))
        );
        let l = parse_fault_spec("link:controller@0.8-1").expect("cut");
        assert_eq!(
            (l.kind, l.link, l.until_s),
            (FaultKindName::Link, Some(LinkName::Controller), Some(1.0))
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
            ("link:radio@1", "radio"),
        ] {
            let e = parse_fault_spec(spec).expect_err(spec);
            assert!(e.contains(says), "{spec}: {e}");
        }
    }
}
