//! A campaign file and the runs it stands for: the axes in their order,
//! each run's number and parameters, the shard a run belongs to, and the
//! configuration it flies. Pure: the caller reads the files; nothing here
//! runs, prints or touches the clock.
//!
//! **The numbering** (README, "Campaigns"): the runs are the product of
//! the axes taken in this order: `laws`, `formulations`, the `[axes]` keys
//! in the order the file writes them, and `seeds` last, so one grid point's
//! seeds are consecutive runs. Run 0 takes every axis's first value; the
//! last axis changes fastest. Shard `I/N` holds the runs `n` with
//! `n mod N = I`, so laws and gains of different cost spread evenly.

use serde::Deserialize;

use super::{CampaignError, Figure};
use crate::config::{Config, FormulationName, LawName};

/// What the file says, before it is checked.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CampaignFile {
    base: Option<String>,
    laws: Option<Vec<LawName>>,
    formulations: Option<Vec<FormulationName>>,
    figures: Option<Vec<String>>,
    #[serde(default)]
    axes: std::collections::BTreeMap<toml::Spanned<String>, AxisValues>,
}

/// An axis's values as written: a list, or a range.
#[derive(Debug, Deserialize)]
#[serde(untagged, deny_unknown_fields)]
enum AxisValues {
    /// `[4.0, 5.0]`
    List(Vec<toml::Value>),
    /// `{ from = 30.0, to = 40.0, steps = 3 }`: evenly spaced, both ends in.
    Steps { from: f64, to: f64, steps: u32 },
    /// `{ from = 1, to = 4 }`: every integer, both ends in.
    Integers { from: i64, to: i64 },
}

/// One axis of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// As the results name it: `law`, `formulation`, `seed` or the key.
    pub name: String,
    /// The dotted configuration key it sets.
    pub key: String,
    /// Its values, in order.
    pub values: Vec<toml::Value>,
}

/// A checked campaign.
#[derive(Clone, Debug)]
pub struct Campaign {
    /// What ties a result to this campaign: a hash of the campaign file's
    /// bytes and its base's (16 hex digits).
    pub hash: String,
    /// The configuration every run starts from.
    pub base: Config,
    /// The axes in numbering order.
    pub axes: Vec<Axis>,
    /// The figures each run reports.
    pub figures: Vec<Figure>,
}

/// A shard of a campaign: `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// From 0.
    pub index: u64,
    /// At least 1.
    pub count: u64,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("expected I/N with 0 <= I < N (such as 0/4), got `{s}`");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<u64>().map_err(|_| bad())?,
            n.trim().parse::<u64>().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(format!(
                "shard {index}/{count} is out of range: the index runs from 0 to N-1"
            ));
        }
        Ok(Self { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// The whole campaign as one shard.
    pub const WHOLE: Self = Self { index: 0, count: 1 };

    /// The shard's file name in the output folder.
    #[must_use]
    pub fn file_name(&self) -> String {
        format!("shard-{}-of-{}.jsonl", self.index, self.count)
    }

    /// The numbers of its runs, of a campaign of `runs`.
    pub fn runs(self, runs: u64) -> impl Iterator<Item = u64> {
        (self.index..runs).step_by(self.count as usize)
    }
}

/// FNV-1a, 64 bits: a stable name for the files' bytes, not a security
/// hash (it tells campaigns apart, nobody forges one).
fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for &b in part.iter().chain(&[0xff]) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// The values of a range or list, `name` naming it in errors.
fn values(name: &str, v: AxisValues) -> Result<Vec<toml::Value>, CampaignError> {
    let bad = |why: String| CampaignError::Axis {
        axis: name.to_string(),
        why,
    };
    let out = match v {
        AxisValues::List(list) => list,
        AxisValues::Steps { from, to, steps } => {
            if !(from.is_finite() && to.is_finite()) || steps == 0 || (steps == 1 && from != to) {
                return Err(bad(format!(
                    "a range needs finite ends and steps >= 1 (1 only when from = to), got from = {from}, to = {to}, steps = {steps}"
                )));
            }
            (0..steps)
                .map(|i| {
                    let x = if steps == 1 {
                        from
                    } else {
                        from + (to - from) * f64::from(i) / f64::from(steps - 1)
                    };
                    toml::Value::Float(x)
                })
                .collect()
        }
        AxisValues::Integers { from, to } => {
            if to < from || to - from >= 10_000_000 {
                return Err(bad(format!(
                    "an integer range runs from `from` up to `to` (at most 10^7 values), got {from} to {to}"
                )));
            }
            (from..=to).map(toml::Value::Integer).collect()
        }
    };
    if out.is_empty() {
        return Err(bad("has no values".to_string()));
    }
    Ok(out)
}

impl Campaign {
    /// Parses and checks a campaign file's `text`; `base` is its base
    /// configuration file's text and name, if it names one (the caller
    /// reads it: see [`Self::base_file`]).
    pub fn parse(
        text: &str,
        file: &str,
        base: Option<(&str, &str)>,
    ) -> Result<Self, CampaignError> {
        let f = read(text, file)?;
        let base_config = match base {
            Some((text, name)) => Config::parse(text, name)?,
            None => Config::default(),
        };
        let mut axes = Vec::new();
        if let Some(laws) = f.laws {
            axes.push(spelled("laws", "law", "controller.law", &laws)?);
        }
        if let Some(forms) = f.formulations {
            axes.push(spelled(
                "formulations",
                "formulation",
                "scenario.formulation",
                &forms,
            )?);
        }
        let mut written: Vec<_> = f.axes.into_iter().collect();
        written.sort_by_key(|(k, _)| k.span().start);
        let mut seeds = None;
        for (key, v) in written {
            let key = key.into_inner();
            let vals = values(&key, v)?;
            match key.as_str() {
                "seeds" => seeds = Some(axis("seed", "scenario.seed", vals)?),
                "law" | "controller.law" | "formulation" | "scenario.formulation" => {
                    return Err(CampaignError::Axis {
                        axis: key,
                        why: "the laws and formulations are the file's `laws` and `formulations` lists".into(),
                    })
                }
                "seed" | "scenario.seed" => {
                    return Err(CampaignError::Axis {
                        axis: key,
                        why: "the seeds are the `seeds` axis".into(),
                    })
                }
                _ => axes.push(axis(&key, &key, vals)?),
            }
        }
        axes.extend(seeds);
        let figures = match f.figures {
            None => Figure::ALL.to_vec(),
            Some(names) => names
                .iter()
                .map(|n| Figure::named(n))
                .collect::<Result<_, _>>()?,
        };
        let c = Self {
            hash: format!(
                "{:016x}",
                fnv1a(&[text.as_bytes(), base.map_or(&b""[..], |b| b.0.as_bytes())])
            ),
            base: base_config,
            axes,
            figures,
        };
        c.check_axes()?;
        Ok(c)
    }

    /// The base configuration file a campaign's `text` names, if any, as
    /// written (relative to the campaign file).
    pub fn base_file(text: &str, file: &str) -> Result<Option<String>, CampaignError> {
        Ok(read(text, file)?.base)
    }

    /// The number of runs: the product of the axes' lengths.
    #[must_use]
    pub fn runs(&self) -> u64 {
        self.axes.iter().map(|a| a.values.len() as u64).product()
    }

    /// Run `n`'s value index on each axis (the last axis fastest).
    fn indices(&self, mut n: u64) -> Vec<usize> {
        let mut out = vec![0; self.axes.len()];
        for (i, a) in self.axes.iter().enumerate().rev() {
            let len = a.values.len() as u64;
            out[i] = (n % len) as usize;
            n /= len;
        }
        out
    }

    /// Run `n`'s parameters: each axis's name and value.
    #[must_use]
    pub fn params(&self, n: u64) -> Vec<(String, toml::Value)> {
        self.axes
            .iter()
            .zip(self.indices(n))
            .map(|(a, i)| (a.name.clone(), a.values[i].clone()))
            .collect()
    }

    /// Run `n`'s configuration: the base with its parameters set.
    pub fn config(&self, n: u64) -> Result<Config, CampaignError> {
        let mut table = toml::Value::try_from(&self.base).map_err(|e| CampaignError::Axis {
            axis: "(base)".into(),
            why: e.to_string(),
        })?;
        for (a, i) in self.axes.iter().zip(self.indices(n)) {
            set(&mut table, &a.key, a.values[i].clone()).map_err(|why| CampaignError::Axis {
                axis: a.name.clone(),
                why,
            })?;
        }
        table
            .try_into()
            .map_err(|e: toml::de::Error| CampaignError::Axis {
                axis: self
                    .axes
                    .iter()
                    .map(|a| a.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                why: e.message().to_string(),
            })
    }

    /// Each axis's every value alone on the base must make a configuration
    /// whose scenario checks: a bad key or value is named before anything
    /// runs.
    fn check_axes(&self) -> Result<(), CampaignError> {
        for a in &self.axes {
            for v in &a.values {
                let one = Self {
                    axes: vec![Axis {
                        values: vec![v.clone()],
                        ..a.clone()
                    }],
                    ..self.clone()
                };
                let config = one.config(0)?;
                config
                    .scenario(&format!("campaign axis `{}` = {v}", a.name))
                    .map_err(CampaignError::Config)?;
            }
        }
        Ok(())
    }
}

fn read(text: &str, file: &str) -> Result<CampaignFile, CampaignError> {
    toml::from_str(text).map_err(|e| CampaignError::Parse {
        file: file.to_string(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// The axis of a `laws` or `formulations` list (`list` names it in
/// errors), its values as the configuration file spells them.
fn spelled<T: serde::Serialize>(
    list: &str,
    name: &str,
    key: &str,
    values: &[T],
) -> Result<Axis, CampaignError> {
    let values = values
        .iter()
        .map(toml::Value::try_from)
        .collect::<Result<_, _>>()
        .map_err(|e| CampaignError::Axis {
            axis: list.into(),
            why: e.to_string(),
        })?;
    axis(name, key, values)
}

fn axis(name: &str, key: &str, values: Vec<toml::Value>) -> Result<Axis, CampaignError> {
    if values.is_empty() {
        return Err(CampaignError::Axis {
            axis: name.to_string(),
            why: "has no values".into(),
        });
    }
    Ok(Axis {
        name: name.to_string(),
        key: key.to_string(),
        values,
    })
}

/// Sets the dotted `key` (`controller.fdsm.k1`, `faults[0].at_s`) of a
/// serialised configuration. The key must exist there, or be an optional
/// key of a `[[faults]]` entry (which the serialised form leaves out when
/// unset); a float key takes an integer as the float it is.
fn set(table: &mut toml::Value, key: &str, value: toml::Value) -> Result<(), String> {
    let unknown =
        || format!("`{key}` is not a configuration key (see `octohil config --print-default`)");
    let mut at = table;
    let parts: Vec<&str> = key.split('.').collect();
    let in_faults = parts.first().is_some_and(|p| p.starts_with("faults["));
    for (depth, part) in parts.iter().enumerate() {
        let (name, index) = match part.split_once('[') {
            Some((n, i)) => {
                let i = i.strip_suffix(']').and_then(|i| i.parse::<usize>().ok());
                (n, Some(i.ok_or_else(unknown)?))
            }
            None => (*part, None),
        };
        let last = depth + 1 == parts.len();
        let t = at.as_table_mut().ok_or_else(unknown)?;
        if last && index.is_none() {
            let value = match (t.get(name), value) {
                (Some(toml::Value::Float(_)), toml::Value::Integer(i)) => {
                    toml::Value::Float(i as f64)
                }
                (Some(_), v) => v,
                (None, v) if in_faults => v,
                (None, _) => return Err(unknown()),
            };
            t.insert(name.to_string(), value);
            return Ok(());
        }
        at = t.get_mut(name).ok_or_else(unknown)?;
        if let Some(i) = index {
            at = at
                .as_array_mut()
                .and_then(|a| a.get_mut(i))
                .ok_or_else(|| format!("`{key}`: the base has no such entry"))?;
        }
    }
    Err(unknown())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRID: &str = r#"
laws = ["fdsm", "lsm"]
[axes]
"controller.fdsm.k2" = { from = 30.0, to = 40.0, steps = 3 }
seeds = { from = 1, to = 4 }
"controller.fdsm.k1" = [4.0, 5]
"#;

    #[test]
    fn the_runs_are_the_product_of_the_axes_in_the_documented_order() {
        let c = Campaign::parse(GRID, "grid.toml", None).expect("parses");
        let names: Vec<_> = c.axes.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(
            names,
            ["law", "controller.fdsm.k2", "controller.fdsm.k1", "seed"],
            "laws first, the file's axes as written, seeds last"
        );
        assert_eq!(c.runs(), 2 * 3 * 2 * 4);
        let p = c.params(0);
        assert_eq!(p[0].1.as_str(), Some("fdsm"));
        assert_eq!(p[3].1.as_integer(), Some(1));
        // The last axis fastest: run 1 is the next seed, run 4 the next k1.
        assert_eq!(c.params(1)[3].1.as_integer(), Some(2));
        assert_eq!(c.params(4)[2].1.as_integer(), Some(5), "as written");
        assert_eq!(c.params(4)[3].1.as_integer(), Some(1));
        let last = c.params(c.runs() - 1);
        assert_eq!(last[0].1.as_str(), Some("lsm"));
        assert_eq!(last[1].1.as_float(), Some(40.0));
        assert_eq!(c.params(8)[1].1.as_float(), Some(35.0));
    }

    #[test]
    fn a_run_flies_the_base_with_its_parameters_set() {
        let c = Campaign::parse(GRID, "grid.toml", None).expect("parses");
        let n = c.runs() - 1;
        let config = c.config(n).expect("config");
        assert_eq!(config.controller.law, LawName::Lsm);
        assert_eq!(config.controller.fdsm.k2, 40.0);
        assert_eq!(config.controller.fdsm.k1, 5.0, "an integer on a float key");
        assert_eq!(config.scenario.seed, 4);
        let mut expected = Config::default();
        expected.controller.law = LawName::Lsm;
        expected.controller.fdsm.k2 = 40.0;
        expected.controller.fdsm.k1 = 5.0;
        expected.scenario.seed = 4;
        assert_eq!(config, expected, "nothing else changes");
    }

    #[test]
    fn shards_split_the_runs_exactly_once_and_refuse_an_index_out_of_range() {
        for count in 1..7 {
            let mut seen = [0; 24];
            for index in 0..count {
                for n in (Shard { index, count }).runs(24) {
                    seen[n as usize] += 1;
                }
            }
            assert!(seen.iter().all(|&s| s == 1), "{count} shards");
        }
        assert!("3/3"
            .parse::<Shard>()
            .expect_err("refused")
            .contains("out of range"));
        assert!("1/0".parse::<Shard>().is_err());
        assert!("x".parse::<Shard>().is_err());
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
    }

    #[test]
    fn bad_axes_are_named() {
        let err = |text: &str| {
            Campaign::parse(text, "c.toml", None)
                .expect_err("refused")
                .to_string()
        };
        let e = err("[axes]\n\"controller.fdsm.k9\" = [1.0]\n");
        assert!(
            e.contains("controller.fdsm.k9") && e.contains("not a configuration key"),
            "{e}"
        );
        let e = err("[axes]\n\"controller.fdsm.k1\" = []\n");
        assert!(
            e.contains("controller.fdsm.k1") && e.contains("no values"),
            "{e}"
        );
        let e = err("[axes]\nseeds = { from = 4, to = 1 }\n");
        assert!(e.contains("seeds"), "{e}");
        let e = err("[axes]\n\"scenario.rate_hz\" = [-5.0]\n");
        assert!(e.contains("scenario.rate_hz"), "{e}");
        let e = err("[axes]\n\"controller.fdsm.k1\" = [\"four\"]\n");
        assert!(e.contains("controller.fdsm.k1"), "{e}");
        let e = err("lawz = [\"fdsm\"]\n");
        assert!(e.contains("lawz"), "{e}");
        let e = err("figures = [\"position.nothing\"]\n");
        assert!(e.contains("position.nothing"), "{e}");
    }

    #[test]
    fn the_hash_follows_the_files_bytes() {
        let a = Campaign::parse(GRID, "a", None).expect("a");
        let b = Campaign::parse(&format!("{GRID}\n"), "b", None).expect("b");
        let c =
            Campaign::parse(GRID, "c", Some(("[scenario]\nseed = 3\n", "base.toml"))).expect("c");
        assert_eq!(
            a.hash,
            Campaign::parse(GRID, "again", None).expect("again").hash
        );
        assert_ne!(a.hash, b.hash);
        assert_ne!(a.hash, c.hash);
        assert_eq!(a.hash.len(), 16);
    }

    #[test]
    fn a_fault_parameter_is_an_axis() {
        let base = "[[faults]]\nkind = \"rotor\"\nat_s = 5.0\nrotor = 1\nefficiency = 0.0\n";
        let text = "[axes]\n\"faults[0].at_s\" = [2.0, 3.0]\n\"faults[0].until_s\" = [6.0]\n";
        let c = Campaign::parse(text, "c", Some((base, "base.toml"))).expect("parses");
        let config = c.config(1).expect("config");
        assert_eq!(config.faults[0].at_s, 3.0);
        assert_eq!(config.faults[0].until_s, Some(6.0));
        let e = Campaign::parse(
            "[axes]\n\"faults[1].at_s\" = [2.0]\n",
            "c",
            Some((base, "b")),
        )
        .expect_err("refused")
        .to_string();
        assert!(
            e.contains("faults[1].at_s") && e.contains("no such entry"),
            "{e}"
        );
    }
}
