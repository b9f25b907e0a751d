//! Reading a recording back: [`read_rows`] rebuilds the rows of one row
//! kind from its channels (the messages of one sequence number are one
//! row), decoded by the same serde form as the CSV logs, so a row read
//! from the MCAP equals the row read from the CSV written beside it;
//! [`channels`] lists what a file holds. A file cut short (a killed
//! process leaves no summary) is read up to its last whole record.

use std::collections::BTreeMap;
use std::path::Path;

use mcap::read::Options;
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::value::RawValue;
use serde_json::Value;

/// One channel of a recording, with its schema and message count.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    pub topic: String,
    /// The `row` metadata: the row kind of the channel's layout.
    pub row: Option<String>,
    pub schema_name: Option<String>,
    pub schema_encoding: Option<String>,
    pub message_encoding: String,
    pub messages: u64,
}

/// The messages of `path` in file order, to `each`; a file cut short ends
/// at its last whole record.
fn for_each_message(
    path: &Path,
    mut each: impl FnMut(&mcap::Message) -> Result<(), String>,
) -> Result<(), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    let stream = mcap::MessageStream::new_with_options(&bytes, Options::IgnoreEndMagic.into())
        .map_err(|e| format!("{}: not an MCAP file: {e}", path.display()))?;
    let mut read = 0u64;
    for m in stream {
        match m {
            Ok(m) => {
                read += 1;
                each(&m)?;
            }
            // A killed writer's last chunk is lost, as a CSV's last line.
            Err(_) if read > 0 => break,
            Err(e) => return Err(format!("{}: {e}", path.display())),
        }
    }
    Ok(())
}

/// The channels of the recording at `path`, in the order of their first
/// message.
pub fn channels(path: &Path) -> Result<Vec<ChannelInfo>, String> {
    let mut out: Vec<ChannelInfo> = Vec::new();
    let mut index: BTreeMap<u16, usize> = BTreeMap::new();
    for_each_message(path, |m| {
        let c = &m.channel;
        let i = *index.entry(c.id).or_insert_with(|| {
            out.push(ChannelInfo {
                topic: c.topic.clone(),
                row: c.metadata.get("row").cloned(),
                schema_name: c.schema.as_ref().map(|s| s.name.clone()),
                schema_encoding: c.schema.as_ref().map(|s| s.encoding.clone()),
                message_encoding: c.message_encoding.clone(),
                messages: 0,
            });
            out.len() - 1
        });
        out[i].messages += 1;
        Ok(())
    })?;
    Ok(out)
}

/// A message's fields as their JSON text: numbers are then parsed once,
/// by the CSV logs' own decoding, to the bits that were written.
type RawFields = BTreeMap<String, Box<RawValue>>;

/// One cell of a rebuilt row as CSV text: `null` is an empty cell where
/// the row type has one (`None`), else a number JSON cannot carry (NaN).
fn cell(v: Option<&RawValue>, nullable: bool) -> String {
    let text = v.map_or("null", RawValue::get);
    match text {
        "null" if nullable => String::new(),
        "null" => "NaN".to_string(),
        t if t.starts_with('"') => serde_json::from_str(t).unwrap_or_default(),
        t => t.to_string(),
    }
}

/// The rows of kind `row` in the recording at `path`, in order; none if
/// the file has no such channels.
pub fn read_rows<R: DeserializeOwned + Serialize + Default>(
    path: &Path,
    row: &str,
) -> Result<Vec<R>, String> {
    let mut merged: BTreeMap<u32, RawFields> = BTreeMap::new();
    for_each_message(path, |m| {
        let md = &m.channel.metadata;
        if md.get("row").map(String::as_str) != Some(row)
            || md.get("kind").map(String::as_str) != Some("row")
        {
            return Ok(());
        }
        let v: RawFields = serde_json::from_slice(&m.data)
            .map_err(|e| format!("{} {}: {e}", path.display(), m.channel.topic))?;
        merged.entry(m.sequence).or_default().extend(v);
        Ok(())
    })?;
    let default = match serde_json::to_value(R::default()) {
        Ok(Value::Object(m)) => m,
        _ => return Err("a recorded row must serialise as a struct".to_string()),
    };
    let header = csv::StringRecord::from(default.keys().map(String::as_str).collect::<Vec<_>>());
    merged
        .into_iter()
        .map(|(seq, m)| {
            let rec: csv::StringRecord = default
                .iter()
                .map(|(k, d)| cell(m.get(k).map(|v| &**v), d.is_null()))
                .collect();
            rec.deserialize(Some(&header))
                .map_err(|e| format!("{} row {seq}: {e}", path.display()))
        })
        .collect()
}
