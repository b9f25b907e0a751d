//! `mmt-host slave-site`: next to the robot. The whole host engine (slave
//! controller, slave board handshake, master handshake, counters, CSV log)
//! as in the one-PC mode, with the master port replaced by the link: each
//! datagram's packet is framed into the engine, the engine's frames for
//! the master are unframed into datagrams. The engine's timeouts give the
//! fault behaviour of the serial links: the slave holds position while the
//! master side is silent, and sessions reopen on their own.
//!
//! The newest accepted handshake stamp lives in memory (as WireGuard's
//! does): after a restart one captured `Hello` is answered again, with a
//! pending session no one can complete without the master site's private
//! key and the message's ephemeral key, dropped when the master site's own
//! handshake is confirmed (README, two-site datagrams).

use super::{
    key_values, link_status, resolve, site_summary, Common, LinkLog, RekeyWatch, SummaryArg,
};
use crate::link::SerialLink;
use crate::live::taps::Taps;
use crate::mcap::rows::Row;
use crate::net::{Role, UdpLink};
use crate::outputs::LiveArgs;
use crate::pacing::Pacer;
use crate::run_control::{stop_flag, write_or_stop};
use crate::summary::{peer_summary, run_summary};
use clap::Args;
use protocol::frame::{Decoder, Frame};
use protocol::DeviceKind;
use slave_core::config::Config;
use slave_core::engine::{Engine, TICK_US};
use slave_core::log::{create_log, LogRow, LogWriter, Summary};
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

#[derive(Debug, Args)]
pub struct SlaveSiteArgs {
    /// Serial port of the slave board (robot arm and force sensor), e.g.
    /// /dev/ttyUSB0.
    #[arg(long, value_name = "PORT")]
    pub slave: String,

    /// UDP address to listen on for the master site, ADDR:PORT (e.g.
    /// 0.0.0.0:47000).
    #[arg(long, value_name = "ADDR:PORT")]
    pub listen: String,

    /// Controller configuration (TOML, as in the one-PC mode). Its delays
    /// are added to the network's; leave them 0 for the real link alone.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,

    /// Write one CSV row per tick (as in the one-PC mode) to this file.
    #[arg(long, value_name = "FILE.csv")]
    pub log: Option<PathBuf>,

    /// Write the link's measured state once a second (round trip, one-way
    /// delays, clock offset, jitter, datagrams by kind) to this CSV file.
    #[arg(long, value_name = "FILE.csv")]
    pub link_log: Option<PathBuf>,

    #[command(flatten)]
    pub summary: SummaryArg,

    #[command(flatten)]
    pub live: LiveArgs,

    #[command(flatten)]
    pub common: Common,
}

pub fn run(a: &SlaveSiteArgs) -> Result<(), String> {
    let duration = a.common.duration()?;
    let link_cfg = a.common.link_config(Role::SlaveSite)?;
    let keys = a.common.keys()?;
    let cfg = match &a.config {
        Some(p) => Config::load(p).map_err(|e| e.to_string())?,
        None => Config::default(),
    };
    cfg.validate().map_err(|e| e.to_string())?;
    let listen = resolve("--listen", &a.listen)?;
    let mut slave =
        SerialLink::open(DeviceKind::Slave, &a.slave, a.common.baud).map_err(|e| e.to_string())?;
    let link = UdpLink::slave_site(listen, keys, link_cfg)
        .map_err(|e| format!("--listen {listen}: {e}"))?;
    let mut log = create_log(a.log.as_deref())?;
    let mut taps = Taps::start(a.live.mcap.as_deref(), a.live.foxglove.as_deref())?;
    let mut link_log = a.link_log.as_deref().map(LinkLog::create).transpose()?;
    let stop = stop_flag("mmt-host");
    eprintln!(
        "mmt-host slave-site: {} | slave {} | listening on {listen} (UDP) | extra delay {} ms \
         up, {} ms down",
        cfg.architecture.name(),
        a.slave,
        cfg.delay_ms_up,
        cfg.delay_ms_down
    );
    let mut engine = Engine::new(cfg);
    let start = Instant::now();
    let mut link = link.with_epoch(start);
    crate::pacing::request_loop_slice("mmt-host slave-site");
    let mut pacer = Pacer::new(Duration::from_micros(TICK_US), start);
    let us = |t: Instant| t.duration_since(start).as_micros() as u64;
    let (mut rx, mut packets) = (Vec::new(), Vec::new());
    let mut decoder = Decoder::new();
    let mut last_status = start;
    let mut rekeys = RekeyWatch::new(link_cfg.rekey_us, start);
    while !stop.load(Ordering::SeqCst) {
        // Datagrams taken between ticks wait in `packets` for the tick.
        idle_poll(&mut link, &mut packets, &pacer, start)?;
        let now = pacer.wait();
        if duration.is_some_and(|d| now.duration_since(start) >= d) {
            break;
        }
        if slave.poll_reopen(now) {
            engine.reset_link(DeviceKind::Slave);
        }
        rx.clear();
        if slave.read(&mut rx, now) > 0 {
            engine.on_slave_bytes(us(Instant::now()), &rx);
        }
        link.poll(&mut packets)
            .map_err(|e| format!("UDP receive failed: {e}"))?;
        let at = us(Instant::now());
        for p in packets.drain(..) {
            engine.on_master_bytes(at, Frame::encode(&p).as_bytes());
        }
        let out = engine.tick(us(Instant::now()));
        slave.write(&out.to_slave, now);
        decoder.feed(&out.to_master, |r| {
            if let Ok(p) = r {
                // No session yet: dropped, as on a closed port.
                let _ = link.send(&p);
            }
        });
        write_log((&mut log, &mut taps), out.log, &link);
        print_events(&mut engine, &mut slave, &mut link);
        if now.duration_since(last_status) >= Duration::from_secs(1) {
            last_status = now;
            if let Some(n) = rekeys.check(link.endpoint().session(), now) {
                eprintln!("mmt-host slave-site: {n}");
            }
            eprintln!(
                "{}",
                status(now.duration_since(start), &pacer, &engine, &link)
            );
            if let Some(l) = &mut link_log {
                if let Err(e) = l.write(us(now) as f64 * 1e-6, &link) {
                    eprintln!("mmt-host slave-site: {e}; link log stopped");
                    link_log = None;
                }
            }
        }
    }
    let now = Instant::now();
    slave.write(&engine.shutdown(us(now)), now);
    let recorded = taps.finish("mmt-host slave-site");
    if let Some(mut w) = log {
        w.flush().map_err(|e| format!("log flush failed: {e}"))?;
    }
    recorded?;
    eprintln!("{}", summary(now.duration_since(start), &engine, &link));
    if let Some(path) = &a.summary.summary {
        exit_summary(now.duration_since(start), &pacer, &engine, &slave, &link).write_json(path)?;
    }
    Ok(())
}

/// What the engine, the slave port and the link have to say since the
/// last tick, one line each.
fn print_events(engine: &mut Engine, slave: &mut SerialLink, link: &mut UdpLink) {
    for e in engine.take_events() {
        eprintln!("mmt-host slave-site: {e}");
    }
    for e in slave.take_events() {
        eprintln!("mmt-host slave-site: {e}");
    }
    for n in link.take_notices() {
        eprintln!("mmt-host slave-site: {n}");
    }
}

/// One log row with the link's clock estimate, to the log and the taps;
/// a failed write stops logging (said once), never the control loop.
fn write_log(
    (log, taps): (&mut Option<LogWriter<BufWriter<File>>>, &mut Taps),
    mut row: LogRow,
    link: &UdpLink,
) {
    if log.is_none() && !taps.is_on() {
        return;
    }
    if let Some(e) = link.endpoint().clock() {
        row.link_offset_us = Some(e.offset_us);
        row.link_round_trip_us = Some(e.round_trip_us);
        row.link_delay_out_us = Some(e.delay_out_us);
        row.link_delay_back_us = Some(e.delay_back_us);
        row.link_jitter_us = Some(e.jitter_us);
    }
    write_or_stop(log, "mmt-host slave-site", "log", |w| w.write(&row));
    taps.push(Row::Host(row));
}

/// The `--summary` JSON: the one-PC figures (the master peer being the
/// link) and the link's.
fn exit_summary(
    elapsed: Duration,
    pacer: &Pacer,
    engine: &Engine,
    slave: &SerialLink,
    link: &UdpLink,
) -> Summary {
    let st = engine.stats();
    let peers = (
        peer_summary(&st.master, None),
        peer_summary(&st.slave, Some(slave.stats())),
    );
    Summary {
        site: Some(site_summary(link)),
        ..run_summary(elapsed, pacer, st, peers)
    }
}

/// While a clock probe is out, the link is read between ticks as datagrams
/// arrive, so its answer
/// is stamped (`t4`, RFC 5905 section 8) when it arrives, not at the next
/// tick: a tick-quantised `t4` would add up to 1 ms to every round trip.
/// The wait ends [`IDLE_MARGIN`] before the deadline, so a late wake-up
/// on a loaded machine does not make the tick late; the clock filter picks
/// the probes answered outside that margin.
const IDLE_MARGIN: Duration = Duration::from_micros(400);

fn idle_poll(
    link: &mut UdpLink,
    packets: &mut Vec<protocol::Packet>,
    pacer: &Pacer,
    start: Instant,
) -> Result<(), String> {
    // The pacer's next deadline: one period per tick or skipped deadline.
    let next = start + Duration::from_micros(TICK_US) * (pacer.ticks + pacer.skipped + 1) as u32;
    let until = next - IDLE_MARGIN;
    loop {
        let left = until.saturating_duration_since(Instant::now());
        if left.is_zero() || !link.endpoint().probe_answer_due(link.now_us()) {
            return Ok(());
        }
        link.wait_readable(left)
            .and_then(|()| link.poll(packets))
            .map_err(|e| format!("UDP receive failed: {e}"))?;
    }
}

/// The once-a-second status line.
fn status(elapsed: Duration, pacer: &Pacer, engine: &Engine, link: &UdpLink) -> String {
    let st = engine.stats();
    let up = |b: bool| if b { "up" } else { "no session" };
    format!(
        "mmt-host slave-site: {:.0} s | late {} | master {} slave {} | {}",
        elapsed.as_secs_f64(),
        pacer.late,
        up(st.master.session),
        up(st.slave.session),
        link_status(link)
    )
}

/// The exit line, `key=value` pairs (tests and scripts parse it).
fn summary(elapsed: Duration, engine: &Engine, link: &UdpLink) -> String {
    let c = link.counters();
    let clock = link.endpoint().clock();
    format!(
        "mmt-host slave-site: summary elapsed_s={:.3} ticks={} {} sessions={} \
         rtt_min_us={} offset_us={} jitter_us={}",
        elapsed.as_secs_f64(),
        engine.stats().ticks,
        key_values(&c),
        c.sessions,
        clock.map_or("-".into(), |e| format!("{:.0}", e.round_trip_us)),
        clock.map_or("-".into(), |e| format!("{:.0}", e.offset_us)),
        clock.map_or("-".into(), |e| format!("{:.1}", e.jitter_us)),
    )
}
