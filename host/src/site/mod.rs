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
use std::time::{Duration, Instant};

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

    /// Seconds between re-keys, 1 to 3600. The master site starts a fresh
    /// handshake (new keys; the old session carries the stream until the
    /// new one is confirmed, so no packet waits) when its session is this
    /// old. The slave site answers whenever asked and says so once when a
    /// session outlives twice this (the master site's interval is longer,
    /// or its re-keys fail). Give both sites the same value.
    #[arg(long, value_name = "SECONDS", default_value_t = 120.0)]
    pub rekey_interval: f64,
}

impl Common {
    /// `--duration` as a `Duration`, refused unless positive.
    pub fn duration(&self) -> Result<Option<Duration>, String> {
        run_duration(self.duration)
    }

    /// `--rekey-interval` in us, refused outside 1 to 3600 s: a shorter one
    /// spends the handshake budget, a longer one keeps each session's keys
    /// (and what they would reveal) for longer.
    pub fn rekey_us(&self) -> Result<u64, String> {
        rekey_interval_us(self.rekey_interval)
    }

    /// The link timings of `role` with this `--rekey-interval`.
    pub fn link_config(&self, role: net::Role) -> Result<net::Config, String> {
        Ok(net::Config {
            rekey_us: self.rekey_us()?,
            ..net::Config::for_role(role)
        })
    }

    /// This site's key pair and its peer's public key.
    pub fn keys(&self) -> Result<net::SiteKeys, String> {
        net::load(&self.key, &self.peer_key).map_err(|e| e.to_string())
    }
}

/// The range of `--rekey-interval`, s.
pub const REKEY_INTERVAL_S: std::ops::RangeInclusive<f64> = 1.0..=3600.0;

/// `--rekey-interval SECONDS` in us, or the error naming the flag.
pub fn rekey_interval_us(seconds: f64) -> Result<u64, String> {
    if !(seconds.is_finite() && REKEY_INTERVAL_S.contains(&seconds)) {
        return Err(format!(
            "--rekey-interval: {seconds} is not between {} and {} seconds",
            REKEY_INTERVAL_S.start(),
            REKEY_INTERVAL_S.end()
        ));
    }
    Ok((seconds * 1e6).round() as u64)
}

/// The age of the link's session, watched from a site's loop: a session
/// older than twice the re-key interval is said once, as a master site
/// that re-keys less often, or fails to, keeps one set of keys too long.
pub struct RekeyWatch {
    interval: Duration,
    session: Option<u32>,
    since: Instant,
    said: bool,
}

impl RekeyWatch {
    pub fn new(interval_us: u64, now: Instant) -> Self {
        RekeyWatch {
            interval: Duration::from_micros(interval_us),
            session: None,
            since: now,
            said: false,
        }
    }

    /// Look at the session in use at `now`; the notice, once per session.
    pub fn check(&mut self, session: Option<u32>, now: Instant) -> Option<String> {
        if session != self.session {
            (self.session, self.since, self.said) = (session, now, false);
        }
        let age = now.duration_since(self.since);
        let id = self.session?;
        if self.said || age <= 2 * self.interval {
            return None;
        }
        self.said = true;
        Some(format!(
            "link: session {id:08x} is {:.0} s old, past twice --rekey-interval ({:.0} s): the \
             master site re-keys less often or its re-keys fail",
            age.as_secs_f64(),
            self.interval.as_secs_f64()
        ))
    }
}

/// The received datagrams refused or dropped, by why, after `accepted`:
/// the endpoint's kinds and the handshakes the rate limit dropped unread
/// (a handshake flood shows there).
pub fn received_by_kind(c: &net::Counters) -> Vec<(&'static str, u64)> {
    let mut kinds = c.by_kind().to_vec();
    if !kinds.iter().any(|(k, _)| *k == "rate_limited") {
        kinds.push(("rate_limited", c.rate_limited));
    }
    kinds
}

/// `kind=count` of [`received_by_kind`], space-separated (summary lines).
pub fn key_values(c: &net::Counters) -> String {
    let kv: Vec<String> = received_by_kind(c)
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    kv.join(" ")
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
    /// The header: the clock columns, then each kind of received datagram.
    pub fn header() -> String {
        let kinds: Vec<&str> = received_by_kind(&net::Counters::default())
            .iter()
            .map(|(k, _)| *k)
            .collect();
        format!(
            "t,session,round_trip_min_us,round_trip_us,delay_out_us,delay_back_us,offset_us,\
             jitter_us,{}",
            kinds.join(",")
        )
    }

    pub fn create(path: &std::path::Path) -> Result<Self, String> {
        use std::io::Write;
        let f = std::fs::File::create(path)
            .map_err(|e| format!("cannot create the link log {}: {e}", path.display()))?;
        let mut w = std::io::BufWriter::new(f);
        writeln!(w, "{}", Self::header())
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
        let counts: Vec<String> = received_by_kind(&c)
            .iter()
            .map(|(_, v)| v.to_string())
            .collect();
        writeln!(self.w, "{t_s},{session},{clock},{}", counts.join(","))
            .and_then(|_| self.w.flush())
            .map_err(|e| format!("link log {}: {e}", self.path.display()))
    }
}

/// The link part of a status line: session, counters, clock.
pub fn link_status(link: &net::UdpLink) -> String {
    let mut s = link.endpoint().status_line();
    let c = link.counters();
    if !c.by_kind().iter().any(|(k, _)| *k == "rate_limited") {
        s += &format!(" rate-limited {}", c.rate_limited);
    }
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
        rate_limited: c.rate_limited,
        sessions: c.sessions,
        sent: link.sent(),
        send_errors: link.send_errors(),
        offset_us: clock.map(|e| e.offset_us),
        round_trip_us: clock.map(|e| e.round_trip_us),
        jitter_us: clock.map(|e| e.jitter_us),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rekey_interval_is_checked_with_the_flag_named() {
        assert_eq!(rekey_interval_us(120.0), Ok(120_000_000));
        assert_eq!(rekey_interval_us(1.5), Ok(1_500_000));
        for bad in [0.0, 0.5, -3.0, 3601.0, f64::NAN, f64::INFINITY] {
            let e = rekey_interval_us(bad).unwrap_err();
            assert!(e.starts_with("--rekey-interval: "), "{e}");
        }
    }

    #[test]
    fn a_session_past_twice_the_interval_is_said_once() {
        let t0 = Instant::now();
        let mut w = RekeyWatch::new(1_000_000, t0);
        let at = |s: u64| t0 + Duration::from_secs(s);
        assert_eq!(w.check(Some(1), at(0)), None);
        assert_eq!(w.check(Some(1), at(2)), None);
        let said = w.check(Some(1), at(3)).expect("overdue");
        assert!(said.contains("00000001"), "{said}");
        assert_eq!(w.check(Some(1), at(4)), None, "once per session");
        assert_eq!(w.check(Some(2), at(4)), None, "a re-key starts again");
        assert_eq!(w.check(None, at(9)), None, "no session, no notice");
    }

    #[test]
    fn the_rate_limited_handshakes_are_reported_once() {
        let c = net::Counters {
            rate_limited: 7,
            wrong_key: 2,
            ..Default::default()
        };
        let kv = key_values(&c);
        assert_eq!(kv.matches("rate_limited=7").count(), 1, "{kv}");
        assert!(kv.contains("wrong_key=2"), "{kv}");
        assert!(LinkLog::header().ends_with(",wrong_key,rate_limited"));
    }
}
