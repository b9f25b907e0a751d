//! The command line of `mmt-host`, one parser for every mode: the one-PC
//! flags bare (`mmt-host --master PORT --slave PORT ...`) or after `local`,
//! and the roles `slave-site`, `master-site` and `keygen`.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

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
