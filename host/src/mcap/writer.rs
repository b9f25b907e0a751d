//! The MCAP file writer: [`Recording`] holds one file and any number of
//! row streams (one [`Layout`] each, split by [`super::split`]). Each
//! message's sequence is the row's index in its stream, its log and
//! publish time the row's time column; each channel carries its layout's
//! `row` kind and its `kind` (`row` or `event`) as metadata, for readers.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;
use serde::Serialize;

use super::layout::Layout;
use super::split::{row_object, Splitter};

/// A stream of one [`Recording`], as [`Recording::add_stream`] returned it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamId(usize);

/// One stream: its splitter and the file's ids of its channels.
struct Stream {
    split: Splitter,
    ids: Vec<u16>,
}

/// An MCAP file being written.
pub struct Recording {
    w: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    streams: Vec<Stream>,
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
        self.streams.push(Stream {
            split: Splitter::new::<R>(layout)?,
            ids: Vec::new(),
        });
        Ok(StreamId(self.streams.len() - 1))
    }

    fn err(&self, e: impl std::fmt::Display) -> String {
        format!("recording {}: {e}", self.path.display())
    }

    /// The file's channels of stream `s` not added yet.
    fn add_channels(&mut self, s: usize) -> Result<(), String> {
        let specs = self.streams[s].split.channels().to_vec();
        for ch in &specs[self.streams[s].ids.len()..] {
            let schema_id = self
                .w
                .add_schema(&ch.schema_name, "jsonschema", &ch.schema)
                .map_err(|e| self.err(e))?;
            let meta = BTreeMap::from([
                ("row".to_string(), ch.row.to_string()),
                ("kind".to_string(), ch.kind.to_string()),
            ]);
            let id = self
                .w
                .add_channel(schema_id, &ch.topic, "json", &meta)
                .map_err(|e| self.err(e))?;
            self.streams[s].ids.push(id);
        }
        Ok(())
    }

    /// Record `row` on stream `id`.
    pub fn write<R: Serialize>(&mut self, id: StreamId, row: &R) -> Result<(), String> {
        let s = id.0;
        let row = row_object(row).map_err(|e| self.err(e))?;
        let split = self.streams[s].split.split(&row);
        if self.streams[s].ids.len() < self.streams[s].split.channels().len() {
            self.add_channels(s)?;
        }
        for (ch, data) in &split.messages {
            let header = MessageHeader {
                channel_id: self.streams[s].ids[*ch],
                sequence: split.sequence,
                log_time: split.log_time_ns,
                publish_time: split.log_time_ns,
            };
            self.w
                .write_to_known_channel(&header, data)
                .map_err(|e| self.err(e))?;
        }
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
