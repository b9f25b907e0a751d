//! A row into its channels' messages, for the file writer and the live
//! server alike: the channels of a stream (topic, `jsonschema` schema,
//! columns) are made with its first row, their schemas derived from the
//! row type's default row and that first row ([`super::schema`]); each row
//! is then one JSON object per topic (the time column first), and one on
//! `/jumps` when a jump column changed.

use serde::Serialize;
use serde_json::{Map, Value};

use super::layout::{Layout, JUMPS};
use super::schema::object_schema;

/// One channel of a stream.
#[derive(Debug, Clone)]
pub struct ChannelSpec {
    /// The full topic (the layout's prefix and the topic).
    pub topic: String,
    pub schema_name: String,
    /// The `jsonschema` text.
    pub schema: Vec<u8>,
    /// `row` for the signal topics (one message per row), `event` for
    /// `/jumps`.
    pub kind: &'static str,
    /// The layout's row kind.
    pub row: &'static str,
    pub(crate) columns: Vec<String>,
}

/// One row, split: the messages by channel index, with its time stamp and
/// its index in the stream.
pub struct Split {
    pub log_time_ns: u64,
    pub sequence: u32,
    pub messages: Vec<(usize, Vec<u8>)>,
}

/// A stream's channels and the state of its jump columns.
pub struct Splitter {
    layout: &'static Layout,
    default: Map<String, Value>,
    channels: Vec<ChannelSpec>,
    jumps: Option<usize>,
    last_jump: Vec<Value>,
    rows: u32,
}

/// Row `row` as a JSON object (a row type that is not a struct is refused).
pub fn row_object<R: Serialize>(row: &R) -> Result<Map<String, Value>, String> {
    match serde_json::to_value(row) {
        Ok(Value::Object(m)) => Ok(m),
        Ok(_) => Err("a recorded row must serialise as a struct".to_string()),
        Err(e) => Err(e.to_string()),
    }
}

/// Nanoseconds of `t_s` seconds on the run's clock (0 before its start).
fn nanos(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}

impl Splitter {
    /// The splitter of rows `R` laid out by `layout`.
    pub fn new<R: Serialize + Default>(layout: &'static Layout) -> Result<Self, String> {
        let default = row_object(&R::default())?;
        let last_jump = Self::jump_values(layout, &default);
        Ok(Self {
            layout,
            default,
            channels: Vec::new(),
            jumps: None,
            last_jump,
            rows: 0,
        })
    }

    fn jump_values(layout: &Layout, row: &Map<String, Value>) -> Vec<Value> {
        layout
            .jumps
            .iter()
            .map(|c| row.get(*c).cloned().unwrap_or(Value::Null))
            .collect()
    }

    /// The channels, made with the first row (none before it).
    pub fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }

    fn channel(
        &self,
        topic: &str,
        columns: Vec<String>,
        first: &Map<String, Value>,
    ) -> ChannelSpec {
        let l = self.layout;
        let schema_name = l.schema_name(topic);
        let schema = object_schema(&schema_name, &columns, &[&self.default, first]);
        ChannelSpec {
            topic: l.full_topic(topic),
            schema_name,
            schema,
            kind: if topic == JUMPS { "event" } else { "row" },
            row: l.row,
            columns,
        }
    }

    fn open(&mut self, first: &Map<String, Value>) {
        let l = self.layout;
        let mut by_topic: Vec<(&str, Vec<String>)> = vec![];
        for c in self.default.keys().filter(|c| *c != l.time) {
            let t = l.topic_of(c);
            match by_topic.iter_mut().find(|(n, _)| *n == t) {
                Some((_, cols)) => cols.push(c.clone()),
                None => by_topic.push((t, vec![c.clone()])),
            }
        }
        let with_time = |mut cols: Vec<String>| {
            cols.insert(0, l.time.to_string());
            cols
        };
        for (topic, cols) in by_topic {
            let ch = self.channel(topic, with_time(cols), first);
            self.channels.push(ch);
        }
        if !l.jumps.is_empty() {
            let cols = with_time(l.jumps.iter().map(|c| c.to_string()).collect());
            let ch = self.channel(JUMPS, cols, first);
            self.channels.push(ch);
            self.jumps = Some(self.channels.len() - 1);
        }
    }

    fn message(&self, ch: usize, row: &Map<String, Value>) -> Vec<u8> {
        let mut m = Map::new();
        for c in &self.channels[ch].columns {
            m.insert(c.clone(), row.get(c).cloned().unwrap_or(Value::Null));
        }
        Value::Object(m).to_string().into_bytes()
    }

    /// The messages of `row` (the channels are made first if this is the
    /// stream's first row).
    pub fn split(&mut self, row: &Map<String, Value>) -> Split {
        if self.channels.is_empty() {
            self.open(row);
        }
        let t = row.get(self.layout.time).and_then(Value::as_f64);
        let mut messages: Vec<(usize, Vec<u8>)> = (0..self.channels.len())
            .filter(|i| Some(*i) != self.jumps)
            .map(|i| (i, self.message(i, row)))
            .collect();
        let now = Self::jump_values(self.layout, row);
        if now != self.last_jump {
            if let Some(j) = self.jumps {
                messages.push((j, self.message(j, row)));
            }
            self.last_jump = now;
        }
        let split = Split {
            log_time_ns: nanos(t.unwrap_or(0.0)),
            sequence: self.rows,
            messages,
        };
        self.rows = self.rows.wrapping_add(1);
        split
    }
}
