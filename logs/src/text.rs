//! A log's messages as text (`octohil log cat`): each decoded with the
//! descriptors its own file carries, so any protobuf channel reads, ours,
//! Foxglove's or another program's, and a JSON channel (the logs written
//! before issue 22) as it was written.
//!
//! Owns that decoding and its JSON form: protobuf's canonical JSON mapping
//! (64-bit integers as strings, so a browser or `jq` loses no digit; other
//! numbers as numbers), with the `.proto` field names. Pure: bytes in, text
//! out; the command prints it.

use std::collections::BTreeMap;

use prost_reflect::{DescriptorPool, DynamicMessage, MessageDescriptor, SerializeOptions};
use serde_json::Value;

use crate::reader::walk;

/// One message of a log, decoded.
#[derive(Clone, Debug, PartialEq)]
pub struct TextMessage {
    /// Its topic.
    pub topic: String,
    /// Its schema's name.
    pub schema: String,
    /// Its sequence (the cycle number on per-cycle channels).
    pub sequence: u32,
    /// Its log time [ns since the Unix epoch].
    pub log_time_ns: u64,
    /// Its publish time [ns since the Unix epoch].
    pub publish_time_ns: u64,
    /// Its content.
    pub value: Value,
}

impl TextMessage {
    /// The message as one JSON object: its header's fields, times as
    /// strings, and `message`.
    #[must_use]
    pub fn to_json(&self) -> Value {
        serde_json::json!({
            "topic": self.topic,
            "schema": self.schema,
            "sequence": self.sequence,
            "log_time_ns": self.log_time_ns.to_string(),
            "publish_time_ns": self.publish_time_ns.to_string(),
            "message": self.value,
        })
    }
}

/// How one channel's messages are turned into text.
enum Decoder {
    Protobuf(MessageDescriptor),
    Json,
}

/// Integers beyond 2^53 (what a JSON number holds exactly in a browser) as
/// strings, in a JSON message of an old log.
fn wide_integers_as_strings(v: &mut Value) {
    match v {
        Value::Number(n) => {
            let wide = n.as_u64().is_some_and(|x| x > 1 << 53)
                || n.as_i64().is_some_and(|x| x < -(1 << 53));
            if wide {
                *v = Value::String(n.to_string());
            }
        }
        Value::Array(items) => items.iter_mut().for_each(wide_integers_as_strings),
        Value::Object(map) => map.values_mut().for_each(wide_integers_as_strings),
        _ => {}
    }
}

/// The decoder of a schema record, or why there is none.
fn decoder(name: &str, encoding: &str, data: &[u8], channel: &str) -> Result<Decoder, String> {
    match (channel, encoding) {
        ("protobuf", "protobuf") => {
            let pool = DescriptorPool::decode(data)
                .map_err(|e| format!("schema {name}: its descriptors do not decode: {e}"))?;
            pool.get_message_by_name(name)
                .map(Decoder::Protobuf)
                .ok_or_else(|| format!("schema {name}: not a message of its own descriptors"))
        }
        ("json", _) => Ok(Decoder::Json),
        (c, s) => Err(format!(
            "schema {name}: a {c:?} channel with a {s:?} schema is not one this reader knows"
        )),
    }
}

/// What a pass over a log found besides its messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Read {
    /// The file was read to its end (false: cut short or damaged, and the
    /// messages before the cut were handed over).
    pub whole: bool,
    /// Every channel's topic, wanted or not, in file order.
    pub topics: Vec<String>,
}

/// Every message of the log in `bytes` whose topic `wanted` accepts, in
/// file order, handed to `each`; a file cut short gives what it holds.
pub fn messages(
    bytes: &[u8],
    wanted: impl Fn(&str) -> bool,
    mut each: impl FnMut(TextMessage) -> Result<(), String>,
) -> Result<Read, String> {
    let mut topics = Vec::new();
    let mut schemas: BTreeMap<u16, (String, String, Vec<u8>)> = BTreeMap::new();
    let mut channels: BTreeMap<u16, (String, String, Decoder)> = BTreeMap::new();
    let options = SerializeOptions::new()
        .use_proto_field_name(true)
        .skip_default_fields(false);
    walk(bytes, |record| {
        match record {
            mcap::records::Record::Schema { header, data } => {
                let data = data.into_owned();
                schemas.insert(header.id, (header.name, header.encoding, data));
            }
            mcap::records::Record::Channel(c) => {
                let (name, encoding, data) = schemas
                    .get(&c.schema_id)
                    .ok_or_else(|| format!("channel {} before its schema", c.topic))?;
                let d = decoder(name, encoding, data, &c.message_encoding)?;
                if !topics.contains(&c.topic) {
                    topics.push(c.topic.clone());
                }
                channels.insert(c.id, (c.topic, name.clone(), d));
            }
            mcap::records::Record::Message { header, data } => {
                let (topic, schema, decoder) = channels
                    .get(&header.channel_id)
                    .ok_or_else(|| format!("message on unknown channel {}", header.channel_id))?;
                if !wanted(topic) {
                    return Ok(());
                }
                let bad = |e: String| format!("{topic} message {}: {e}", header.sequence);
                let value = match decoder {
                    Decoder::Protobuf(d) => {
                        let m = DynamicMessage::decode(d.clone(), &data[..])
                            .map_err(|e| bad(e.to_string()))?;
                        m.serialize_with_options(serde_json::value::Serializer, &options)
                            .map_err(|e| bad(e.to_string()))?
                    }
                    Decoder::Json => {
                        let mut v: Value =
                            serde_json::from_slice(&data).map_err(|e| bad(e.to_string()))?;
                        wide_integers_as_strings(&mut v);
                        v
                    }
                };
                each(TextMessage {
                    topic: topic.clone(),
                    schema: schema.clone(),
                    sequence: header.sequence,
                    log_time_ns: header.log_time,
                    publish_time_ns: header.publish_time,
                    value,
                })?;
            }
            _ => {}
        }
        Ok(())
    })
    .map(|whole| Read { whole, topics })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wide_integers_become_strings_and_the_rest_stay_numbers() {
        let mut v = serde_json::json!({"t": 1_797_864_373_774_613_339u64, "k": 7, "x": [-1.5]});
        wide_integers_as_strings(&mut v);
        assert_eq!(v["t"], "1797864373774613339");
        assert_eq!(v["k"], 7);
        assert_eq!(v["x"][0], -1.5);
    }

    #[test]
    fn a_schema_that_is_not_in_its_descriptors_is_refused_by_name() {
        let e = decoder(
            "octohil.Nothing",
            "protobuf",
            crate::schema::OCTOHIL_DESCRIPTORS,
            "protobuf",
        )
        .err()
        .expect("no such message");
        assert!(e.contains("octohil.Nothing"), "{e}");
        assert!(decoder("x", "ros2msg", b"", "cdr").is_err());
    }
}
