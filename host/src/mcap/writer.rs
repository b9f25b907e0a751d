//! The MCAP file writer: [`Recording`] holds one file and any number of
//! row streams (one [`Layout`] each). A stream's channels are created with
//! its first row, their schemas derived from the row type's default row
//! and that first row ([`super::schema`]); each row is then one JSON
//! message per topic (sequence = the row's index in its stream, log and
//! publish time = the row's time column), and a message on `/jumps` when
//! one of the layout's jump columns changed.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;
use serde::Serialize;
use serde_json::{Map, Value};

use super::layout::{Layout, JUMPS};
use super::schema::object_schema;

/// A stream of one [`Recording`], as [`Recording::add_stream`] returned it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamId(usize);

/// One channel of a stream and the columns its messages carry.
struct Channel {
    id: u16,
    columns: Vec<String>,
}

/// One stream: its layout, its default row, and its channels once the
/// first row came.
struct Stream {
    layout: &'static Layout,
    default: Map<String, Value>,
    channels: Vec<Channel>,
    jumps: Option<Channel>,
    last_jump: Vec<Value>,
    rows: u32,
}

/// An MCAP file being written.
pub struct Recording {
    w: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    streams: Vec<Stream>,
}

/// Row `row` as a JSON object (a row type that is not a struct is refused).
fn row_object<R: Serialize>(row: &R) -> Result<Map<String, Value>, String> {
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

impl Recording {
    /// Create the file at `path` (an error names it).
    pub fn create(path: &Path) -> Result<Self, String> {
        let err = |e: &dyn std::fmt::Display| format!("recording {}: {e}", path.display());
        let f = File::create(path).map_err(|e| err(&e))?;
        let w = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(concat!("mmt ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(1 << 16, f))
            .map_err(|e| err(&e))?;
        Ok(Self {
            w,
            path: path.to_owned(),
            streams: Vec::new(),
        })
    }

    /// A stream of rows `R` recorded as `layout` says.
    pub fn add_stream<R: Serialize + Default>(
        &mut self,
        layout: &'static Layout,
    ) -> Result<StreamId, String> {
        let default = row_object(&R::default())?;
        let last_jump = layout
            .jumps
            .iter()
            .map(|c| default.get(*c).cloned().unwrap_or(Value::Null))
            .collect();
        self.streams.push(Stream {
            layout,
            default,
            channels: Vec::new(),
            jumps: None,
            last_jump,
            rows: 0,
        });
        Ok(StreamId(self.streams.len() - 1))
    }

    fn err(&self, e: impl std::fmt::Display) -> String {
        format!("recording {}: {e}", self.path.display())
    }

    /// Add the channel `topic` of stream `s` carrying `columns`, its schema
    /// from the default row and `first`.
    fn add_channel(
        &mut self,
        s: usize,
        topic: &str,
        columns: Vec<String>,
        first: &Map<String, Value>,
    ) -> Result<Channel, String> {
        let layout = self.streams[s].layout;
        let name = layout.schema_name(topic);
        let schema = object_schema(&name, &columns, &[&self.streams[s].default, first]);
        let schema_id = self
            .w
            .add_schema(&name, "jsonschema", &schema)
            .map_err(|e| self.err(e))?;
        let kind = if topic == JUMPS { "event" } else { "row" };
        let meta = BTreeMap::from([
            ("row".to_string(), layout.row.to_string()),
            ("kind".to_string(), kind.to_string()),
        ]);
        let id = self
            .w
            .add_channel(schema_id, &layout.full_topic(topic), "json", &meta)
            .map_err(|e| self.err(e))?;
        Ok(Channel { id, columns })
    }

    /// The channels of stream `s`, from its first row.
    fn open_stream(&mut self, s: usize, first: &Map<String, Value>) -> Result<(), String> {
        let layout = self.streams[s].layout;
        let mut by_topic: Vec<(&str, Vec<String>)> = Vec::new();
        for c in self.streams[s].default.keys() {
            if c == layout.time {
                continue;
            }
            let t = layout.topic_of(c);
            match by_topic.iter_mut().find(|(n, _)| *n == t) {
                Some((_, cols)) => cols.push(c.clone()),
                None => by_topic.push((t, vec![c.clone()])),
            }
        }
        let with_time = |mut cols: Vec<String>| {
            cols.insert(0, layout.time.to_string());
            cols
        };
        for (topic, cols) in by_topic {
            let ch = self.add_channel(s, topic, with_time(cols), first)?;
            self.streams[s].channels.push(ch);
        }
        if !layout.jumps.is_empty() {
            let cols = layout.jumps.iter().map(|c| c.to_string()).collect();
            let ch = self.add_channel(s, JUMPS, with_time(cols), first)?;
            self.streams[s].jumps = Some(ch);
        }
        Ok(())
    }

    /// Write one message of `columns` of `row` on channel `id`.
    fn message(
        &mut self,
        ch: (u16, &[String]),
        row: &Map<String, Value>,
        (sequence, log_time): (u32, u64),
    ) -> Result<(), String> {
        let mut m = Map::new();
        for c in ch.1 {
            m.insert(c.clone(), row.get(c).cloned().unwrap_or(Value::Null));
        }
        let data = serde_json::to_vec(&Value::Object(m)).map_err(|e| self.err(e))?;
        let header = MessageHeader {
            channel_id: ch.0,
            sequence,
            log_time,
            publish_time: log_time,
        };
        self.w
            .write_to_known_channel(&header, &data)
            .map_err(|e| self.err(e))
    }

    /// Record `row` on stream `id`.
    pub fn write<R: Serialize>(&mut self, id: StreamId, row: &R) -> Result<(), String> {
        let s = id.0;
        let row = row_object(row).map_err(|e| self.err(e))?;
        if self.streams[s].channels.is_empty() {
            self.open_stream(s, &row)?;
        }
        let layout = self.streams[s].layout;
        let t = row.get(layout.time).and_then(Value::as_f64).unwrap_or(0.0);
        let stamp = (self.streams[s].rows, nanos(t));
        let channels = std::mem::take(&mut self.streams[s].channels);
        let written = channels
            .iter()
            .try_for_each(|c| self.message((c.id, &c.columns), &row, stamp));
        self.streams[s].channels = channels;
        written?;
        let now: Vec<Value> = layout
            .jumps
            .iter()
            .map(|c| row.get(*c).cloned().unwrap_or(Value::Null))
            .collect();
        if now != self.streams[s].last_jump {
            if let Some(j) = self.streams[s].jumps.take() {
                let written = self.message((j.id, &j.columns), &row, stamp);
                self.streams[s].jumps = Some(j);
                written?;
            }
            self.streams[s].last_jump = now;
        }
        self.streams[s].rows += 1;
        Ok(())
    }

    /// Write the summary and close the file.
    pub fn finish(mut self) -> Result<(), String> {
        self.w.finish().map_err(|e| self.err(e))?;
        let path = self.path;
        self.w
            .into_inner()
            .flush()
            .map_err(|e| format!("recording {}: {e}", path.display()))
    }
}
