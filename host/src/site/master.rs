//! `mmt-host master-site`: next to the haptic device. A relay with no
//! controller: frames from the master board become datagrams to the slave
//! site, datagrams from it become frames to the board (the board's
//! handshake included, so its parameters are the slave site's). Its
//! safety is the board's own watchdog: when the link is silent the board
//! fades the force out.

use super::{key_values, link_status, resolve, site_summary, Common, RekeyWatch, SummaryArg};
use crate::link::SerialLink;
use crate::live::taps::Taps;
use crate::master_log::{MasterLog, MasterRows};
use crate::mcap::rows::Row;
use crate::net::{Role, SendError, UdpLink};
use crate::outputs::LiveArgs;
use crate::pacing::Pacer;
use crate::run_control::{stop_flag, write_or_stop};
use clap::Args;
use protocol::frame::{Decoder, Frame};
use protocol::{DeviceKind, Packet};
use slave_core::log::{PeerSummary, SiteSummary, Summary};
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// Poll period of the relay, us: a quarter tick, so relaying adds at most
/// 0.25 ms each way.
const POLL_US: u64 = 250;

#[derive(Debug, Args)]
pub struct MasterSiteArgs {
    /// Serial port of the master board (the haptic device), e.g. /dev/ttyACM0.
    #[arg(long, value_name = "PORT")]
    pub master: String,

    /// The slave site's UDP address (its `--listen`), HOST:PORT.
    #[arg(long, value_name = "HOST:PORT")]
    pub peer: String,

    /// Write one CSV row per task packet from the board (the master's
    /// state on this site's clock, and the newest model relayed to it), for
    /// `hil-sim analyze` beside the slave site's `--log`.
    #[arg(long, value_name = "FILE.csv")]
    pub log: Option<PathBuf>,

    #[command(flatten)]
    pub summary: SummaryArg,

    #[command(flatten)]
    pub live: LiveArgs,

    #[command(flatten)]
    pub common: Common,
}

/// What the relay counted.
#[derive(Debug, Default, Clone, Copy)]
struct Relay {
    up: u64,
    down: u64,
    /// Board packets dropped while no session was up.
    up_dropped: u64,
}

pub fn run(a: &MasterSiteArgs) -> Result<(), String> {
    let duration = a.common.duration()?;
    let link_cfg = a.common.link_config(Role::MasterSite)?;
    let keys = a.common.keys()?;
    let peer = resolve("--peer", &a.peer)?;
    let mut board = SerialLink::open(DeviceKind::Master, &a.master, a.common.baud)
        .map_err(|e| e.to_string())?;
    let link = UdpLink::master_site(peer, keys, link_cfg)
        .map_err(|e| format!("UDP socket for --peer {peer}: {e}"))?;
    let mut log = MasterLog::create(a.log.as_deref())?;
    let mut taps = Taps::start(a.live.mcap.as_deref(), a.live.foxglove.as_deref())?;
    let mut rows = MasterRows::default();
    let stop = stop_flag("mmt-host");
    eprintln!(
        "mmt-host master-site: board {} | slave site {peer} | from {}",
        a.master,
        link.local_addr().map_or("?".into(), |a| a.to_string())
    );
    let start = Instant::now();
    // Probe times count from this start, as on the slave site.
    let mut link = link.with_epoch(start);
    crate::pacing::request_loop_slice("mmt-host master-site");
    let mut pacer = Pacer::new(Duration::from_micros(POLL_US), start);
    let mut decoder = Decoder::new();
    let (mut rx, mut up, mut down) = (Vec::new(), Vec::new(), Vec::new());
    let mut relay = Relay::default();
    let mut last_status = start;
    let mut rekeys = RekeyWatch::new(link_cfg.rekey_us, start);
    while !stop.load(Ordering::SeqCst) {
        let now = pacer.wait();
        if duration.is_some_and(|d| now.duration_since(start) >= d) {
            break;
        }
        if board.poll_reopen(now) {
            decoder.reset();
        }
        rx.clear();
        board.read(&mut rx, now);
        decoder.feed(&rx, |r| {
            if let Ok(p) = r {
                up.push(p);
            }
        });
        // Stamped after the read (the deadline may be well before it).
        let t = start.elapsed().as_secs_f64();
        for p in up.drain(..) {
            if let Packet::MasterToHost(m) = &p {
                let row = rows.task_packet(t, m);
                write_or_stop(&mut log, "mmt-host master-site", "log", |l| l.write(&row));
                taps.push(Row::Master(row));
            }
            match link.send(&p) {
                Ok(()) => relay.up += 1,
                Err(SendError::NoSession | SendError::Exhausted) => relay.up_dropped += 1,
                Err(SendError::TooLong) => {}
            }
        }
        link.poll(&mut down)
            .map_err(|e| format!("UDP receive failed: {e}"))?;
        let mut tx = Vec::new();
        for p in down.drain(..) {
            if let Packet::HostToMaster(h) = &p {
                rows.model_sent(h);
            }
            relay.down += 1;
            tx.extend_from_slice(Frame::encode(&p).as_bytes());
        }
        board.write(&tx, now);
        report(&mut board, &mut link);
        if now.duration_since(last_status) >= Duration::from_secs(1) {
            last_status = now;
            if let Some(n) = rekeys.check(link.endpoint().session(), now) {
                eprintln!("mmt-host master-site: {n}");
            }
            eprintln!(
                "mmt-host master-site: {:.0} s | board in {} bad {} | up {} down {} dropped {} | {}",
                now.duration_since(start).as_secs_f64(),
                decoder.stats().frames_ok,
                decoder.stats().bad(),
                relay.up,
                relay.down,
                relay.up_dropped,
                link_status(&link)
            );
        }
    }
    let recorded = taps.finish("mmt-host master-site");
    if let Some(mut w) = log {
        w.flush().map_err(|e| format!("log flush failed: {e}"))?;
    }
    recorded?;
    exit_figures(a, start, &pacer, &decoder, &relay, &board, &link)
}

/// The exit summary: printed, and written as JSON with `--summary`.
fn exit_figures(
    a: &MasterSiteArgs,
    start: Instant,
    pacer: &Pacer,
    decoder: &Decoder,
    relay: &Relay,
    board: &SerialLink,
    link: &UdpLink,
) -> Result<(), String> {
    let c = link.counters();
    eprintln!(
        "mmt-host master-site: summary elapsed_s={:.3} up={} down={} up_dropped={} \
         {} sessions={} send_errors={}",
        start.elapsed().as_secs_f64(),
        relay.up,
        relay.down,
        relay.up_dropped,
        key_values(&c),
        c.sessions,
        link.send_errors()
    );
    if let Some(path) = &a.summary.summary {
        let elapsed = start.elapsed().as_secs_f64();
        let port = board.stats();
        let sum = Summary {
            elapsed_s: elapsed,
            ticks: pacer.ticks,
            rate_hz: pacer.ticks as f64 / elapsed.max(1e-9),
            late: pacer.late,
            skipped: pacer.skipped,
            master: PeerSummary {
                frames_in: decoder.stats().frames_ok as u64,
                frames_out: relay.down,
                bad: decoder.stats().bad(),
                port_errors: port.errors,
                reopens: port.reopens,
                tx_dropped: port.tx_dropped,
                ..PeerSummary::default()
            },
            site: Some(SiteSummary {
                relayed_up: relay.up,
                relayed_down: relay.down,
                relay_dropped: relay.up_dropped,
                ..site_summary(link)
            }),
            ..Summary::default()
        };
        sum.write_json(path)?;
    }
    Ok(())
}

fn report(board: &mut SerialLink, link: &mut UdpLink) {
    for e in board.take_events() {
        eprintln!("mmt-host master-site: {e}");
    }
    for n in link.take_notices() {
        eprintln!("mmt-host master-site: {n}");
    }
}
