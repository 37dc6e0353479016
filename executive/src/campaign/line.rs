//! One line of a shard file: a run's number, parameters and figures (or
//! its error), tagged with the campaign's hash, its size and the shard
//! that wrote it. The keys of `params` and `figures` keep the campaign's
//! order, so a reader sees the grid as the file wrote it.

use serde::de::{MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A JSON object whose keys keep their order.
#[derive(Clone, Debug, PartialEq)]
pub struct Ordered<V>(pub Vec<(String, V)>);

impl<V: Serialize> Serialize for Ordered<V> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de, V: Deserialize<'de>> Deserialize<'de> for Ordered<V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct InOrder<V>(std::marker::PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for InOrder<V> {
            type Value = Ordered<V>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Ordered<V>, A::Error> {
                let mut out = Vec::new();
                while let Some(entry) = map.next_entry()? {
                    out.push(entry);
                }
                Ok(Ordered(out))
            }
        }
        d.deserialize_map(InOrder(std::marker::PhantomData))
    }
}

/// A run's line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunLine {
    /// The campaign's hash.
    pub campaign: String,
    /// How many runs the campaign has.
    pub runs: u64,
    /// The shard that wrote it: index, count.
    pub shard: [u64; 2],
    /// The run's number.
    pub run: u64,
    /// Each axis's value.
    pub params: Ordered<serde_json::Value>,
    /// `completed` or `diverged`, as `sim --json` says; absent on an error.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outcome: Option<String>,
    /// The figures, each the number `sim --json` prints (null where the
    /// run has none); absent on an error.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub figures: Option<Ordered<serde_json::Value>>,
    /// Why the run could not fly (a configuration its values make invalid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// A TOML value as JSON: numbers, strings, booleans and arrays of them.
#[must_use]
pub fn json_of(v: &toml::Value) -> serde_json::Value {
    use serde_json::Value as J;
    match v {
        toml::Value::String(s) => J::String(s.clone()),
        toml::Value::Integer(i) => J::from(*i),
        toml::Value::Float(x) => serde_json::Number::from_f64(*x).map_or(J::Null, J::Number),
        toml::Value::Boolean(b) => J::Bool(*b),
        toml::Value::Array(a) => J::Array(a.iter().map(json_of).collect()),
        other => J::String(other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_reads_back_with_its_keys_in_order() {
        let line = RunLine {
            campaign: "00ff".into(),
            runs: 24,
            shard: [1, 3],
            run: 7,
            params: Ordered(vec![
                ("law".into(), serde_json::json!("lsm")),
                ("controller.fdsm.k1".into(), serde_json::json!(4.0)),
                ("seed".into(), serde_json::json!(2)),
            ]),
            outcome: Some("completed".into()),
            figures: Some(Ordered(vec![
                ("z".into(), serde_json::json!(1.5)),
                ("a".into(), serde_json::Value::Null),
            ])),
            error: None,
        };
        let text = serde_json::to_string(&line).expect("encodes");
        assert!(text.find("\"law\"") < text.find("\"seed\""), "{text}");
        assert!(text.find("\"z\"") < text.find("\"a\""), "{text}");
        assert!(!text.contains("error"), "{text}");
        let back: RunLine = serde_json::from_str(&text).expect("decodes");
        assert_eq!(back, line);
    }
}
