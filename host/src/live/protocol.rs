//! The part of the Foxglove WebSocket protocol (subprotocol
//! `foxglove.websocket.v1`) the live view speaks: the server's `serverInfo`
//! and `advertise` text messages, the binary message-data frame, and the
//! client's `subscribe` and `unsubscribe`.

use serde::Deserialize;
use serde_json::json;

use crate::mcap::split::ChannelSpec;

/// The WebSocket subprotocol.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// Opcode of a binary message-data frame.
const MESSAGE_DATA: u8 = 0x01;

/// `serverInfo`, the first message to every client.
pub fn server_info(name: &str) -> String {
    json!({
        "op": "serverInfo",
        "name": name,
        "capabilities": [],
        "supportedEncodings": [],
        "metadata": {},
    })
    .to_string()
}

/// A channel as the protocol advertises it.
#[derive(Debug, Clone)]
pub struct LiveChannel {
    pub id: u32,
    pub spec: ChannelSpec,
}

/// `advertise` of `channels`.
pub fn advertise(channels: &[LiveChannel]) -> String {
    let list: Vec<_> = channels
        .iter()
        .map(|c| {
            json!({
                "id": c.id,
                "topic": c.spec.topic,
                "encoding": "json",
                "schemaName": c.spec.schema_name,
                "schema": String::from_utf8_lossy(&c.spec.schema),
                "schemaEncoding": "jsonschema",
            })
        })
        .collect();
    json!({ "op": "advertise", "channels": list }).to_string()
}

/// The binary frame of one message for subscription `sub`: opcode,
/// subscription id (u32), log time in ns (u64), payload; little endian.
pub fn message_data(sub: u32, log_time_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut f = Vec::with_capacity(13 + payload.len());
    f.push(MESSAGE_DATA);
    f.extend_from_slice(&sub.to_le_bytes());
    f.extend_from_slice(&log_time_ns.to_le_bytes());
    f.extend_from_slice(payload);
    f
}

/// A client's request.
#[derive(Debug, Deserialize)]
#[serde(tag = "op")]
pub enum ClientOp {
    #[serde(rename = "subscribe")]
    Subscribe { subscriptions: Vec<SubscriptionOp> },
    #[serde(rename = "unsubscribe")]
    Unsubscribe {
        #[serde(rename = "subscriptionIds")]
        subscription_ids: Vec<u32>,
    },
}

/// One subscription of a `subscribe`: the client's id for it and the
/// channel.
#[derive(Debug, Deserialize)]
pub struct SubscriptionOp {
    pub id: u32,
    #[serde(rename = "channelId")]
    pub channel_id: u32,
}

/// A client's text message, if it is a request this server serves (others,
/// for capabilities it does not announce, are ignored).
pub fn client_op(text: &str) -> Option<ClientOp> {
    serde_json::from_str(text).ok()
}
