//! The recording and live-view flags every mode shares (`--mcap`,
//! `--foxglove`), with their help texts.

use std::path::PathBuf;

use clap::Args;

/// `--help` of `--mcap`, for every mode.
pub const MCAP_HELP: &str = "Also record every logged row as MCAP (Foxglove, PlotJuggler) \
    to this file, on this host's clock: topics /master, /slave, /task, /model, /link and \
    /jumps for the tick log, /master_log/... for the master board's packets. Written on its \
    own thread: the control tick never waits on it; rows that find its queue full are \
    dropped and counted at exit.";

/// `--help` of `--foxglove`, for every mode.
pub const FOXGLOVE_HELP: &str = "Serve a live view over the Foxglove WebSocket protocol on \
    ADDR:PORT (e.g. 127.0.0.1:8765; open it in Foxglove or PlotJuggler): the channels of \
    --mcap at the full rate and a 3-D scene on /scene at 50 Hz (the model's surfaces, the \
    hand, proxy and tool, the forces). The control tick never waits on it; a viewer that \
    falls behind gets fewer messages and is dropped when it stops reading.";

/// The recording and live-view flags of the two-site roles. The one-PC
/// flags declare the same two themselves: a struct flattened into the
/// optional one-PC flags makes clap miss that those were given.
#[derive(Debug, Args)]
pub struct LiveArgs {
    #[arg(long, value_name = "FILE.mcap", help = MCAP_HELP)]
    pub mcap: Option<PathBuf>,

    #[arg(long, value_name = "ADDR:PORT", help = FOXGLOVE_HELP)]
    pub foxglove: Option<String>,
}
