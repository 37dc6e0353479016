//! The commented default file that `octohil config --print-default`
//! prints, written from the schema's declarations alone: the sections,
//! keys and comments from their [`Section`](super::keys::Section) tables,
//! the values from their `Default`s. Parsing it gives [`Config::default`]
//! (a test holds this).

use serde_json::Value;

use super::keys::{FAULTS_EXAMPLE, PREAMBLE};
use super::schema::{Config, SECTIONS};

/// The value at a dotted path of the serialised defaults.
fn lookup<'a>(defaults: &'a Value, path: &str) -> &'a Value {
    path.split('.').fold(defaults, |v, part| &v[part])
}

/// A default as it is written in TOML.
fn toml_value(v: &Value) -> String {
    match v {
        Value::Number(n) => match (n.is_f64(), n.as_f64()) {
            (true, Some(x)) => format!("{x:?}"),
            _ => n.to_string(),
        },
        Value::Array(items) => {
            let items: Vec<String> = items.iter().map(toml_value).collect();
            format!("[{}]", items.join(", "))
        }
        Value::String(_) | Value::Bool(_) => v.to_string(),
        Value::Null | Value::Object(_) => String::new(),
    }
}

/// Comment lines: a doc line as a declaration's `///` gives it (one
/// leading space), or as written.
fn comment(o: &mut String, lines: &[&str]) {
    for line in lines {
        let line = line.strip_prefix(' ').unwrap_or(line);
        o.push_str(&format!("# {line}\n"));
    }
}

/// The embedded defaults, serialised once, as a lookup of a dotted key's
/// value as a person reads it (a string without its quotes), for the
/// command line's help; `None` for a key unset by default.
pub fn shown_defaults() -> impl Fn(&str) -> Option<String> {
    let defaults = serde_json::to_value(Config::default()).unwrap_or(Value::Null);
    move |key| match lookup(&defaults, key) {
        Value::String(s) => Some(s.clone()),
        Value::Null | Value::Object(_) => None,
        v => Some(toml_value(v)),
    }
}

/// The embedded defaults as a commented TOML file.
#[must_use]
pub fn default_toml() -> String {
    let defaults = serde_json::to_value(Config::default()).unwrap_or(Value::Null);
    let mut o = String::new();
    comment(&mut o, PREAMBLE);
    for section in SECTIONS {
        o.push_str(&format!("\n[{}]\n", section.name));
        comment(&mut o, section.doc);
        if !section.doc.is_empty() {
            o.push('\n');
        }
        let values = lookup(&defaults, section.name);
        for key in section.keys {
            comment(&mut o, key.doc);
            let line = match key.unset_example {
                Some(example) => match example.strip_prefix('=') {
                    Some(path) => {
                        format!("# {} = {}", key.name, toml_value(lookup(&defaults, path)))
                    }
                    None => format!("# {} = {example}", key.name),
                },
                None => format!("{} = {}", key.name, toml_value(&values[key.name])),
            };
            o.push_str(&line);
            if let Some(asks) = key.rule.asks() {
                let each = if line.ends_with(']') { "each " } else { "" };
                o.push_str(&format!("  # {each}{asks}"));
            }
            o.push('\n');
        }
    }
    o.push('\n');
    comment(&mut o, FAULTS_EXAMPLE);
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    /// Every leaf of the serialised defaults as `section.key`, and every
    /// section (an object holding leaves).
    fn schema_keys(
        v: &Value,
        path: &str,
        keys: &mut BTreeSet<String>,
        sections: &mut BTreeSet<String>,
    ) {
        let Value::Object(map) = v else { return };
        for (name, value) in map {
            let full = if path.is_empty() {
                name.clone()
            } else {
                format!("{path}.{name}")
            };
            if value.is_object() {
                schema_keys(value, &full, keys, sections);
            } else {
                sections.insert(path.to_string());
                keys.insert(full);
            }
        }
    }

    #[test]
    fn the_table_and_the_schema_have_the_same_sections_and_keys() {
        let defaults = serde_json::to_value(Config::default()).expect("serialisable");
        let (mut keys, mut sections) = (BTreeSet::new(), BTreeSet::new());
        schema_keys(&defaults, "", &mut keys, &mut sections);
        let table: BTreeSet<String> = SECTIONS
            .iter()
            .flat_map(|s| s.keys.iter().map(move |k| format!("{}.{}", s.name, k.name)))
            .collect();
        assert_eq!(
            table, keys,
            "a key documented but not in the schema, or the other way"
        );
        let table_sections: BTreeSet<String> =
            SECTIONS.iter().map(|s| s.name.to_string()).collect();
        assert_eq!(table_sections, sections);
        assert_eq!(
            table.len(),
            SECTIONS.iter().map(|s| s.keys.len()).sum::<usize>(),
            "no key twice"
        );
    }

    #[test]
    fn a_key_with_a_default_prints_it_and_an_unset_one_prints_its_example() {
        let defaults = serde_json::to_value(Config::default()).expect("serialisable");
        for s in SECTIONS {
            for k in s.keys {
                let v = &lookup(&defaults, s.name)[k.name];
                assert_eq!(
                    v.is_null(),
                    k.unset_example.is_some(),
                    "{}.{}",
                    s.name,
                    k.name
                );
            }
        }
        let text = default_toml();
        assert!(
            text.contains("\nrate_hz = 1000.0  # in (0, 1000000]\n"),
            "{text}"
        );
        assert!(text.contains("\nseed = 2025\n"), "{text}");
        assert!(text.contains("\n# mass_kg = 1.282  # finite, > 0\n"));
        assert!(text.contains("\n# plant_link = \"serial:"));
    }

    #[test]
    fn printed_defaults_parse_back_to_the_defaults() {
        let text = default_toml();
        let parsed = Config::parse(&text, "<defaults>").expect("defaults parse");
        assert_eq!(parsed, Config::default());
    }
}
