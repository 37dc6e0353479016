//! The part of the Foxglove WebSocket protocol the live view speaks, as
//! pure functions from messages to bytes and back: the subprotocol chosen
//! at the handshake, the server's JSON messages (`serverInfo`,
//! `advertise`, `status`), the client's it acts on (`subscribe`,
//! `unsubscribe`), and the binary message-data frame.
//!
//! Owns the wire shapes and nothing else: no socket, no clock, no state.
//! The protocol is Foxglove's (`foxglove.websocket.v1`, which the SDK's
//! `foxglove.sdk.v1` extends with operations the live view does not use);
//! the tests below hold the shapes to the published spec
//! (`foxglove/ws-protocol`, `docs/spec.md`). No capability is announced, so
//! `supportedEncodings` is left out, as the spec says for a server that
//! takes no client data.

use base64::engine::general_purpose::STANDARD as BASE64;
use base64::Engine as _;
use serde::Deserialize;
use serde_json::json;

/// The subprotocols the live view accepts, in the order it prefers them.
pub const SUBPROTOCOLS: [&str; 2] = ["foxglove.sdk.v1", "foxglove.websocket.v1"];

/// The opcode of a message-data frame (server to client, binary).
pub const MESSAGE_DATA: u8 = 0x01;

/// Bytes before the payload in a message-data frame: opcode, subscription
/// id (u32), log time (u64), little-endian.
pub const MESSAGE_DATA_HEADER: usize = 13;

/// The subprotocol to answer a client that offered `offered` (the
/// `Sec-WebSocket-Protocol` header, comma-separated), if it offered one the
/// live view speaks.
#[must_use]
pub fn choose_subprotocol(offered: &str) -> Option<&'static str> {
    let offered: Vec<&str> = offered.split(',').map(str::trim).collect();
    SUBPROTOCOLS.into_iter().find(|p| offered.contains(p))
}

/// A channel as the live view advertises it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelInfo {
    /// The channel's id, unique in the server's life.
    pub id: u64,
    /// Its topic.
    pub topic: &'static str,
    /// Its schema: the message's name and the descriptors that define it.
    pub schema: logs::schema::Schema,
}

/// The `serverInfo` message every client is sent first.
#[must_use]
pub fn server_info(name: &str, session_id: &str) -> String {
    json!({
        "op": "serverInfo",
        "name": name,
        "capabilities": [],
        "metadata": {},
        "sessionId": session_id,
    })
    .to_string()
}

/// An `advertise` message for `channels` (protobuf messages, their descriptors in base64).
#[must_use]
pub fn advertise(channels: &[ChannelInfo]) -> String {
    let channels: Vec<_> = channels
        .iter()
        .map(|c| {
            json!({
                "id": c.id,
                "topic": c.topic,
                "encoding": logs::schema::MESSAGE_ENCODING,
                "schemaName": c.schema.name,
                // The protocol carries a binary schema as base64.
                "schema": BASE64.encode(c.schema.data),
                "schemaEncoding": logs::schema::SCHEMA_ENCODING,
            })
        })
        .collect();
    json!({ "op": "advertise", "channels": channels }).to_string()
}

/// The level of a `status` message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatusLevel {
    /// Something worth knowing.
    Info = 0,
    /// Something lost or wrong that the stream goes on past.
    Warning = 1,
}

/// A `status` message, which Foxglove shows among its problems.
#[must_use]
pub fn status(level: StatusLevel, message: &str) -> String {
    json!({ "op": "status", "level": level as u8, "message": message }).to_string()
}

/// The message-data frame of `payload` for subscription `subscription`,
/// logged at `log_time_ns`.
#[must_use]
pub fn message_data(subscription: u32, log_time_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut frame = Vec::with_capacity(MESSAGE_DATA_HEADER + payload.len());
    frame.push(MESSAGE_DATA);
    frame.extend_from_slice(&subscription.to_le_bytes());
    frame.extend_from_slice(&log_time_ns.to_le_bytes());
    frame.extend_from_slice(payload);
    frame
}

/// What a client asked for, of what the live view acts on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ClientRequest {
    /// Subscribe: each pair is (the client's subscription id, a channel id).
    Subscribe(Vec<(u32, u64)>),
    /// Unsubscribe these subscription ids.
    Unsubscribe(Vec<u32>),
    /// A well-formed operation the live view does not offer (parameters,
    /// services, client channels): ignored, as the protocol allows for
    /// capabilities a server did not announce.
    Other(String),
}

/// Why a client's text message could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ProtocolError {
    /// Not JSON, or not the shape its `op` has.
    #[error("a client message that is not the protocol's: {0}")]
    Malformed(#[from] serde_json::Error),
}

#[derive(Deserialize)]
struct Op<'a> {
    op: &'a str,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Subscription {
    id: u32,
    channel_id: u64,
}

#[derive(Deserialize)]
struct Subscribe {
    subscriptions: Vec<Subscription>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Unsubscribe {
    subscription_ids: Vec<u32>,
}

/// Reads a client's text message.
///
/// # Errors
/// [`ProtocolError::Malformed`] when it is not JSON with an `op`, or a
/// `subscribe` or `unsubscribe` without its fields.
pub fn parse_client(text: &str) -> Result<ClientRequest, ProtocolError> {
    let op: Op<'_> = serde_json::from_str(text)?;
    Ok(match op.op {
        "subscribe" => {
            let s: Subscribe = serde_json::from_str(text)?;
            ClientRequest::Subscribe(
                s.subscriptions
                    .into_iter()
                    .map(|s| (s.id, s.channel_id))
                    .collect(),
            )
        }
        "unsubscribe" => {
            let u: Unsubscribe = serde_json::from_str(text)?;
            ClientRequest::Unsubscribe(u.subscription_ids)
        }
        other => ClientRequest::Other(other.to_string()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use serde_json::Value;

    proptest! {
        #[test]
        fn any_text_is_a_request_or_an_error_never_a_panic(text in ".{0,200}") {
            let _ = parse_client(&text);
        }

        #[test]
        fn a_subscribe_written_by_a_client_reads_back_as_its_pairs(
            pairs in proptest::collection::vec((any::<u32>(), any::<u64>()), 0..20)
        ) {
            let subscriptions: Vec<_> = pairs
                .iter()
                .map(|(id, ch)| json!({"id": id, "channelId": ch}))
                .collect();
            let text = json!({"op": "subscribe", "subscriptions": subscriptions}).to_string();
            prop_assert_eq!(parse_client(&text).ok(), Some(ClientRequest::Subscribe(pairs)));
        }
    }

    fn parsed(s: &str) -> Value {
        serde_json::from_str(s).expect("JSON")
    }

    #[test]
    fn the_sdk_s_subprotocol_is_preferred_and_the_open_one_accepted() {
        assert_eq!(
            choose_subprotocol("foxglove.websocket.v1, foxglove.sdk.v1"),
            Some("foxglove.sdk.v1")
        );
        assert_eq!(
            choose_subprotocol("foxglove.websocket.v1"),
            Some("foxglove.websocket.v1")
        );
        assert_eq!(choose_subprotocol("chat, superchat"), None);
        assert_eq!(choose_subprotocol(""), None);
    }

    #[test]
    fn a_message_data_frame_is_opcode_id_time_payload_little_endian() {
        let frame = message_data(0x0403_0201, 0x0C0B_0A09_0807_0605, b"{}");
        assert_eq!(
            frame,
            [1, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, b'{', b'}']
        );
    }

    #[test]
    fn server_messages_have_the_spec_s_fields() {
        let info = parsed(&server_info("octohil", "42"));
        assert_eq!(info["op"], "serverInfo");
        assert_eq!(info["name"], "octohil");
        assert_eq!(info["capabilities"], Value::Array(Vec::new()));
        assert_eq!(info["sessionId"], "42");
        let channel = ChannelInfo {
            id: 7,
            topic: "/tf",
            schema: logs::schema::Schema {
                name: "foxglove.FrameTransforms",
                data: &[1, 2, 255],
            },
        };
        let ad = parsed(&advertise(std::slice::from_ref(&channel)));
        assert_eq!(ad["op"], "advertise");
        let c = &ad["channels"][0];
        assert_eq!(c["id"], 7);
        assert_eq!(c["topic"], "/tf");
        assert_eq!(c["encoding"], "protobuf");
        assert_eq!(c["schemaName"], "foxglove.FrameTransforms");
        assert_eq!(c["schema"], "AQL/", "the descriptors in base64");
        assert_eq!(c["schemaEncoding"], "protobuf");
        let s = parsed(&status(StatusLevel::Warning, "slow"));
        assert_eq!(
            (s["op"].clone(), s["level"].clone()),
            ("status".into(), 1.into())
        );
    }

    #[test]
    fn client_requests_are_read_and_bad_ones_refused() {
        let sub =
            r#"{"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":9,"channelId":1}]}"#;
        assert_eq!(
            parse_client(sub).expect("subscribe"),
            ClientRequest::Subscribe(vec![(0, 3), (9, 1)])
        );
        let unsub = r#"{"op":"unsubscribe","subscriptionIds":[9]}"#;
        assert_eq!(
            parse_client(unsub).expect("unsubscribe"),
            ClientRequest::Unsubscribe(vec![9])
        );
        assert_eq!(
            parse_client(r#"{"op":"getParameters","parameterNames":[]}"#).expect("other"),
            ClientRequest::Other("getParameters".to_string())
        );
        for bad in [
            "not json",
            r#"{"subscriptions":[]}"#,
            r#"{"op":"subscribe"}"#,
            r#"{"op":"subscribe","subscriptions":[{"id":-1,"channelId":3}]}"#,
            r#"{"op":"unsubscribe","subscriptionIds":"9"}"#,
        ] {
            assert!(parse_client(bad).is_err(), "{bad}");
        }
    }
}
