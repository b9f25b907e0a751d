//! The two-site roles of `mmt-host`: the master board at one site, the
//! slave board and the controller at the other, joined by the authenticated,
//! encrypted UDP link of [`crate::net`] (whose delay takes the place of the
//! artificial one of the one-PC mode, [`crate::local`]).
//!
//! - [`master`]: `master-site`, next to the haptic device: relays the
//!   master board's packets over the link and the slave site's back;
//! - [`slave`]: `slave-site`, next to the robot: the whole host engine,
//!   its master port being the link.
//!
//! This module holds what both roles share: their common flags, the link's
//! status line, link log and summary.

pub mod master;
pub mod slave;

use crate::net;
use crate::run_control::run_duration;
use clap::Args;
use slave_core::log::SiteSummary;
use std::net::{SocketAddr, ToSocketAddrs};
use std::path::PathBuf;
use std::time::Duration;

/// Flags both roles share.
#[derive(Debug, Args)]
pub struct Common {
    /// This site's private key file (from `mmt-host keygen`); it never
    /// leaves this site. Refused if it is a symbolic link, another user's
    /// file, or group or others may read it.
    #[arg(long, value_name = "FILE")]
    pub key: PathBuf,

    /// The other site's public key: its FILE.pub from `mmt-host keygen`,
    /// or the base64 text keygen printed there. Handshakes from any other
    /// key are refused.
    #[arg(long, value_name = "FILE.pub|BASE64")]
    pub peer_key: String,

    /// Baud rate of the board's serial port (8N1).
    #[arg(long, default_value_t = 460_800)]
    pub baud: u32,

    /// Stop after this many seconds (default: run until Ctrl-C).
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
}

impl Common {
    /// `--duration` as a `Duration`, refused unless positive.
    pub fn duration(&self) -> Result<Option<Duration>, String> {
        run_duration(self.duration)
    }

    /// This site's key pair and its peer's public key.
    pub fn keys(&self) -> Result<net::SiteKeys, String> {
        net::load(&self.key, &self.peer_key).map_err(|e| e.to_string())
    }
}

/// Resolve `HOST:PORT` to its first address.
pub fn resolve(flag: &str, addr: &str) -> Result<SocketAddr, String> {
    addr.to_socket_addrs()
        .map_err(|e| format!("{flag} {addr}: {e} (give HOST:PORT)"))?
        .next()
        .ok_or_else(|| format!("{flag} {addr}: no address found"))
}

/// `mmt-host keygen FILE`.
pub fn keygen(file: &std::path::Path) -> Result<(), String> {
    let public = net::keygen(file).map_err(|e| e.to_string())?;
    eprintln!(
        "mmt-host: wrote this site's private key to {} (mode 0600; keep it here) and its \
         public key to {}; give the other site the public key below as --peer-key",
        file.display(),
        net::key::public_path(file).display()
    );
    println!("{public}");
    Ok(())
}

/// Once a second, the link's measured state (`slave-site --link-log`):
/// the clock estimate and the per-kind counters, `t` on the host log's
/// clock.
pub struct LinkLog {
    w: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
}

impl LinkLog {
    pub const HEADER: &'static str = "t,session,round_trip_min_us,round_trip_us,\
        delay_out_us,delay_back_us,offset_us,jitter_us,accepted,tampered,replayed,stale,\
        unauthenticated,malformed,wrong_key";

    pub fn create(path: &std::path::Path) -> Result<Self, String> {
        use std::io::Write;
        let f = std::fs::File::create(path)
            .map_err(|e| format!("cannot create the link log {}: {e}", path.display()))?;
        let mut w = std::io::BufWriter::new(f);
        writeln!(w, "{}", Self::HEADER)
            .map_err(|e| format!("cannot write the link log {}: {e}", path.display()))?;
        Ok(LinkLog {
            w,
            path: path.to_path_buf(),
        })
    }

    /// One row; empty clock fields until a probe came back.
    pub fn write(&mut self, t_s: f64, link: &net::UdpLink) -> Result<(), String> {
        use std::io::Write;
        let ep = link.endpoint();
        let c = ep.counters();
        let clock = ep.clock().map_or(",,,,,".to_string(), |e| {
            format!(
                "{},{},{},{},{},{}",
                e.round_trip_us,
                e.last_round_trip_us,
                e.delay_out_us,
                e.delay_back_us,
                e.offset_us,
                e.jitter_us
            )
        });
        let session = ep.session().map_or(String::new(), |s| format!("{s:08x}"));
        let counts: Vec<String> = c.by_kind().iter().map(|(_, v)| v.to_string()).collect();
        writeln!(self.w, "{t_s},{session},{clock},{}", counts.join(","))
            .and_then(|_| self.w.flush())
            .map_err(|e| format!("link log {}: {e}", self.path.display()))
    }
}

/// The link part of a status line: session, counters, clock.
pub fn link_status(link: &net::UdpLink) -> String {
    let mut s = link.endpoint().status_line();
    if let Some(e) = link.endpoint().clock() {
        s += &format!(
            " | round trip {:.2} ms (min {:.2}), one way {:.2} ms out {:.2} ms back, \
             offset {:.3} ms, jitter {:.3} ms",
            e.last_round_trip_us / 1e3,
            e.round_trip_us / 1e3,
            e.delay_out_us / 1e3,
            e.delay_back_us / 1e3,
            e.offset_us / 1e3,
            e.jitter_us / 1e3
        );
    }
    s
}

/// `--summary FILE.json` of both roles.
#[derive(Debug, Args)]
pub struct SummaryArg {
    /// At exit, also write the summary (the one-PC mode's JSON, its `site`
    /// part filled) to this JSON file.
    #[arg(long, value_name = "FILE.json")]
    pub summary: Option<PathBuf>,
}

/// Unix time (us) at which `epoch` was: the origin of this site's clock.
pub fn unix_us_at(epoch: std::time::Instant) -> i64 {
    net::udp::unix_us_at(epoch) as i64
}

/// The link part of a summary; the relay counts are the caller's.
pub fn site_summary(link: &net::UdpLink) -> SiteSummary {
    let c = link.counters();
    let clock = link.endpoint().clock();
    SiteSummary {
        clock_origin_unix_us: unix_us_at(link.epoch()),
        accepted: c.accepted,
        tampered: c.tampered,
        replayed: c.replayed,
        stale: c.stale,
        unauthenticated: c.unauthenticated,
        malformed: c.malformed,
        wrong_key: c.wrong_key,
        sessions: c.sessions,
        sent: link.sent(),
        send_errors: link.send_errors(),
        offset_us: clock.map(|e| e.offset_us),
        round_trip_us: clock.map(|e| e.round_trip_us),
        jitter_us: clock.map(|e| e.jitter_us),
        ..Default::default()
    }
}
