//! MCAP recordings of the logged rows, for Foxglove and PlotJuggler: the
//! rows of the CSV logs (any serde row type: the host's tick rows, the
//! master log's packet rows, hil-sim's samples) split into typed channels
//! by column name, one JSON message per row and channel, time-stamped on
//! the run's clock (the row's time column), with a `jsonschema` schema
//! derived from the row type itself, so a column added to a row appears
//! in the recording without a change here.
//!
//! - [`layout`]: which columns go to which topic (`/master`, `/slave`,
//!   `/task`, `/model`, `/link`; `/jumps` an event per model jump);
//! - [`schema`]: a channel's JSON schema from serialised sample rows;
//! - [`split`]: a row into its channels' messages (file and live view);
//! - [`writer`]: the file writer ([`Recording`]), one call per row;
//! - [`recorder`]: the writer on its own thread behind a bounded queue,
//!   for the 1 kHz loops (the tick never waits; overflow is counted);
//! - [`reader`]: rows read back from a recording, and what it holds;
//! - [`rows`]: the layouts of `mmt-host`'s two logs.

pub mod layout;
pub mod reader;
pub mod recorder;
pub mod rows;
pub mod schema;
pub mod split;
pub mod writer;

pub use layout::Layout;
pub use reader::{channels, read_rows, ChannelInfo};
pub use recorder::{RecordStats, Recorder};
pub use writer::{Recording, StreamId};
