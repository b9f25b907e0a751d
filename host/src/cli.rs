//! The command line of `mmt-host`, one parser for every mode: the one-PC
//! flags bare (`mmt-host --master PORT --slave PORT ...`) or after `local`,
//! and the roles `slave-site`, `master-site` and `keygen`.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::local::LocalArgs;
use crate::site::master::MasterSiteArgs;
use crate::site::slave::SlaveSiteArgs;

/// Model-mediated teleoperation host: runs the slave-side controller (model
/// estimation and task execution, or a classical baseline) at 1 kHz between
/// a master board and a slave board on serial ports, with an optional
/// artificial delay each way. Prints a status line every second to stderr
/// and a `summary` line at exit; Ctrl-C stops cleanly.
///
/// With both boards on this PC, give the one-PC flags (or `local` and the
/// same flags); with the boards at two sites, run `slave-site` next to the
/// robot and `master-site` next to the haptic device.
#[derive(Debug, Parser)]
#[command(
    name = "mmt-host",
    version,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,

    #[command(flatten)]
    pub local: Option<LocalArgs>,
}

/// The modes other than the bare one-PC flags.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write a new key pair for this site: the private key to FILE (mode
    /// 0600; never overwrites) and the public key to FILE.pub, and print the
    /// public key. Run it on each site; give each site the other's public
    /// key as --peer-key. Private keys never leave their site.
    Keygen {
        /// Where to write the private key.
        file: PathBuf,
    },
    /// Run next to the robot: the slave controller (model estimation, task
    /// execution) and the slave board on a serial port, reached by the master
    /// site over UDP. Open ADDR:PORT (UDP, inbound) in the firewall.
    SlaveSite(SlaveSiteArgs),
    /// Run next to the haptic device: relays the master board's task packets
    /// to the slave site and the models back; the master board's handshake
    /// parameters come from the slave site. Needs outbound UDP to the peer.
    MasterSite(MasterSiteArgs),
    /// Both boards on this PC (the default mode): `mmt-host local --master
    /// PORT --slave PORT ...` is the same as `mmt-host --master PORT --slave
    /// PORT ...`.
    Local(LocalArgs),
}

/// Run the mode the command line chose.
pub fn run(cli: Cli) -> Result<(), String> {
    match (cli.command, cli.local) {
        (Some(Command::Keygen { file }), _) => crate::site::keygen(&file),
        (Some(Command::SlaveSite(a)), _) => crate::site::slave::run(&a),
        (Some(Command::MasterSite(a)), _) => crate::site::master::run(&a),
        (Some(Command::Local(a)), _) | (None, Some(a)) => crate::local::run(&a),
        (None, None) => Err(
            "give the one-PC flags (mmt-host --master PORT --slave PORT \
                             [...]) or a mode; see mmt-host --help"
                .to_owned(),
        ),
    }
}

/// `--help` of `--mcap`, for every mode.
pub const MCAP_HELP: &str = "Also record every logged row as MCAP (Foxglove, PlotJuggler) \
    to this file, on this host's clock: topics /master, /slave, /task, /model, /link and \
    /jumps for the tick log, /master_log/... for the master board's packets. Written on its \
    own thread: the control tick never waits on it; rows that find its queue full are \
    dropped and counted at exit.";

/// `--help` of `--foxglove`, for every mode.
pub const FOXGLOVE_HELP: &str = "Serve a live view over the Foxglove WebSocket protocol on \
    ADDR:PORT (e.g. 127.0.0.1:8765; open it in Foxglove or PlotJuggler): the channels of \
    --mcap at the full rate and a 3-D scene on /scene at 50 Hz (the model's surface, the \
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
