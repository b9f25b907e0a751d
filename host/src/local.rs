//! The one-PC mode of `mmt-host` (`mmt-host --master PORT --slave PORT`,
//! or `mmt-host local ...`): both boards on serial ports of this PC, the
//! engine between them at 1 kHz on the wall clock, with the artificial
//! delay each way.

use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::Args;
use protocol::{Architecture, DeviceKind, MasterToHost};
use slave_core::config::{Config, MAX_DELAY_MS};
use slave_core::engine::{link_name, Engine, LinkStats, TickOut, TICK_US};
use slave_core::log::{create_log, LogWriter, Summary};

use crate::link::SerialLink;
use crate::live::taps::Taps;
use crate::master_log::{MasterLog, MasterRows};
use crate::mcap::rows::Row;
use crate::outputs::{FOXGLOVE_HELP, MCAP_HELP};
use crate::pacing::Pacer;
use crate::run_control::{run_duration, stop_flag, write_or_stop};
use crate::summary::{peer_summary, run_summary};

/// The flags of the one-PC mode.
#[derive(Debug, Args)]
pub struct LocalArgs {
    /// Serial port of the master board (the haptic device), e.g. /dev/ttyACM0.
    #[arg(long, value_name = "PORT")]
    pub master: String,

    /// Serial port of the slave board (robot arm and force sensor), e.g.
    /// /dev/ttyUSB0.
    #[arg(long, value_name = "PORT")]
    pub slave: String,

    /// Baud rate of both ports (8N1). 1 kHz of the largest (64-byte)
    /// frames needs at least 640000; 921600 leaves a quarter to spare.
    #[arg(long, default_value_t = 921_600)]
    pub baud: u32,

    /// Controller configuration (TOML; every key optional, defaults are the
    /// paper's values; see host/examples/mmt-host.toml).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,

    /// Bilateral architecture; overrides `architecture` of the config file.
    #[arg(long, value_parser = PossibleValuesParser::new(Architecture::NAMES)
        .try_map(|s| s.parse::<Architecture>()))]
    pub architecture: Option<Architecture>,

    /// Artificial one-way delay in ms, applied in both directions (the paper
    /// uses 75); overrides `delay_ms_up` and `delay_ms_down` of the config.
    /// Up, it counts from when the master made each packet (its clock
    /// stamp), so packets the serial port hands over late and together
    /// still reach the controller one per tick.
    #[arg(long, value_name = "MS")]
    pub delay_ms: Option<f64>,

    /// Write one CSV row per tick (time, slave and master state, model,
    /// task, mode, link counters) to this file.
    #[arg(long, value_name = "FILE.csv")]
    pub log: Option<PathBuf>,

    /// Write one CSV row per task packet from the master board (its state
    /// when it arrived, and the model most recently sent to it) to this
    /// file, for `hil-sim analyze` beside `--log`: the host acts only on the
    /// newest packet of each read, this log keeps them all.
    #[arg(long, value_name = "FILE.csv")]
    pub master_log: Option<PathBuf>,

    /// At exit, also write the summary (the numbers of the `summary` line)
    /// to this file as JSON, for programs.
    #[arg(long, value_name = "FILE.json")]
    pub summary: Option<PathBuf>,

    /// Stop after this many seconds (default: run until Ctrl-C).
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,

    /// Run the 1 kHz loop under the SCHED_FIFO real-time policy with this
    /// priority (1-99; needs root or CAP_SYS_NICE). Keeps tick lateness in
    /// the tens of microseconds on a busy machine. If refused, a warning is
    /// printed and the host runs at normal priority.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=99))]
    pub rt_priority: Option<u8>,

    #[arg(long, value_name = "FILE.mcap", help = MCAP_HELP)]
    pub mcap: Option<PathBuf>,

    #[arg(long, value_name = "ADDR:PORT", help = FOXGLOVE_HELP)]
    pub foxglove: Option<String>,
}

/// The configuration with the command line's overrides, validated.
fn config(cli: &LocalArgs) -> Result<Config, String> {
    let mut cfg = match &cli.config {
        Some(path) => Config::load(path).map_err(|e| e.to_string())?,
        None => Config::default(),
    };
    if let Some(a) = cli.architecture {
        cfg.architecture = a;
    }
    if let Some(d) = cli.delay_ms {
        if !(d.is_finite() && (0.0..=MAX_DELAY_MS).contains(&d)) {
            return Err(format!(
                "--delay-ms: {d} is outside 0..={MAX_DELAY_MS} ms (one way)"
            ));
        }
        cfg.delay_ms_up = d;
        cfg.delay_ms_down = d;
    }
    cfg.validate().map_err(|e| e.to_string())?;
    Ok(cfg)
}

/// The ports, the logs and the clock of a run.
struct Run {
    master: SerialLink,
    slave: SerialLink,
    logs: Logs,
    start: Instant,
    pacer: Pacer,
}

impl Run {
    fn us(&self, t: Instant) -> u64 {
        t.duration_since(self.start).as_micros() as u64
    }
}

/// Run the one-PC mode until Ctrl-C or `--duration`.
pub fn run(cli: &LocalArgs) -> Result<(), String> {
    let cfg = config(cli)?;
    let duration = run_duration(cli.duration)?;
    let master =
        SerialLink::open(DeviceKind::Master, &cli.master, cli.baud).map_err(|e| e.to_string())?;
    let slave =
        SerialLink::open(DeviceKind::Slave, &cli.slave, cli.baud).map_err(|e| e.to_string())?;
    let master_log = MasterLog::create(cli.master_log.as_deref())?;
    let taps = Taps::start(cli.mcap.as_deref(), cli.foxglove.as_deref())?;
    let logs = Logs {
        tick: create_log(cli.log.as_deref())?,
        rows: (master_log.is_some() || taps.is_on()).then(MasterRows::default),
        master: master_log,
        taps,
    };
    let realtime = cli
        .rt_priority
        .is_some_and(|p| match crate::pacing::set_realtime_priority(p) {
            Ok(()) => {
                eprintln!("mmt-host: running under SCHED_FIFO priority {p}");
                true
            }
            Err(e) => {
                eprintln!("mmt-host: warning: {e}; running at normal priority");
                false
            }
        });
    if !realtime {
        crate::pacing::request_loop_slice("mmt-host");
    }
    let stop = stop_flag("mmt-host");
    eprintln!(
        "mmt-host: {} | master {} | slave {} | {} baud | delay {} ms up, {} ms down",
        cfg.architecture, cli.master, cli.slave, cli.baud, cfg.delay_ms_up, cfg.delay_ms_down
    );
    let mut engine = Engine::new(cfg);
    let start = Instant::now();
    let mut run = Run {
        master,
        slave,
        logs,
        start,
        pacer: Pacer::new(Duration::from_micros(TICK_US), start),
    };
    control_loop(&mut run, &mut engine, (&stop, duration));

    let now = Instant::now();
    let bytes = engine.shutdown(run.us(now));
    run.slave.write(&bytes, now);
    let Run {
        master,
        slave,
        logs,
        pacer,
        ..
    } = run;
    let mut result = logs.flush();
    let sum = summary(
        now.duration_since(start),
        &pacer,
        engine.stats(),
        [&master, &slave],
    );
    eprintln!("{sum}");
    if let Some(path) = &cli.summary {
        if let Err(e) = sum.write_json(path) {
            result = result.and(Err(e));
        }
    }
    result
}

/// The 1 kHz loop, until `stop` (Ctrl-C) or `duration`.
fn control_loop(
    run: &mut Run,
    engine: &mut Engine,
    (stop, duration): (&AtomicBool, Option<Duration>),
) {
    let mut status = Status::new(run.start);
    let mut rx = Vec::with_capacity(4096);
    while !stop.load(Ordering::SeqCst) {
        let now = run.pacer.wait();
        if duration.is_some_and(|d| now.duration_since(run.start) >= d) {
            break;
        }
        for peer in [DeviceKind::Master, DeviceKind::Slave] {
            let link = match peer {
                DeviceKind::Master => &mut run.master,
                DeviceKind::Slave => &mut run.slave,
            };
            if link.poll_reopen(now) {
                engine.reset_link(peer);
            }
            rx.clear();
            if link.read(&mut rx, now) > 0 {
                // Stamped after the read, never before the bytes arrived, so
                // the delay line cannot shorten the delay (the process may be
                // preempted between the deadline and the read).
                let at = run.us(Instant::now());
                match peer {
                    DeviceKind::Master => {
                        let tasks = engine.on_master_bytes(at, &rx);
                        run.logs.task_packets(at, tasks);
                    }
                    DeviceKind::Slave => engine.on_slave_bytes(at, &rx),
                }
            }
        }
        let out = engine.tick(run.us(Instant::now()));
        run.master.write(&out.to_master, now);
        run.slave.write(&out.to_slave, now);

        run.logs.tick(&out);
        for e in engine.take_events() {
            eprintln!("mmt-host: {e}");
        }
        for link in [&mut run.master, &mut run.slave] {
            for e in link.take_events() {
                eprintln!("mmt-host: {e}");
            }
        }
        if now.duration_since(status.since) >= Duration::from_secs(1) {
            eprintln!("{}", status.line(now, &run.pacer, engine.stats()));
        }
    }
}

/// The `--log` and `--master-log` files, the `--mcap` recording and the
/// `--foxglove` view; a failed write stops that log (said once), never the
/// control loop.
struct Logs {
    tick: Option<LogWriter<BufWriter<File>>>,
    /// The master log's rows, kept for `--master-log` or the taps.
    rows: Option<MasterRows>,
    master: Option<MasterLog>,
    taps: Taps,
}

impl Logs {
    /// The task packets the engine decoded from bytes read at `at_us`.
    fn task_packets(&mut self, at_us: u64, packets: &[MasterToHost]) {
        let Some(rows) = &mut self.rows else {
            return;
        };
        for m in packets {
            let row = rows.task_packet(at_us as f64 * 1e-6, m);
            write_or_stop(&mut self.master, "mmt-host", "master log", |l| {
                l.write(&row)
            });
            self.taps.push(Row::Master(row));
        }
    }

    /// One tick's row, and the model it sends the master board.
    fn tick(&mut self, out: &TickOut) {
        if let (Some(l), Some(h)) = (&mut self.rows, &out.to_master_newest) {
            l.model_sent(h);
        }
        write_or_stop(&mut self.tick, "mmt-host", "log", |w| w.write(&out.log));
        self.taps.push(Row::Host(out.log));
    }

    fn flush(self) -> Result<(), String> {
        let recorded = self.taps.finish("mmt-host");
        if let Some(mut w) = self.tick {
            w.flush().map_err(|e| format!("log flush failed: {e}"))?;
        }
        if let Some(mut l) = self.master {
            l.flush()
                .map_err(|e| format!("master log flush failed: {e}"))?;
        }
        recorded
    }
}

/// The once-a-second status line.
struct Status {
    since: Instant,
    ticks: u64,
    late: u64,
    frames: [(u64, u64); 2],
}

impl Status {
    fn new(start: Instant) -> Self {
        Self {
            since: start,
            ticks: 0,
            late: 0,
            frames: [(0, 0); 2],
        }
    }

    fn line(&mut self, now: Instant, pacer: &Pacer, st: &LinkStats) -> String {
        let dt = now.duration_since(self.since).as_secs_f64();
        let rate = (pacer.ticks - self.ticks) as f64 / dt;
        let mut s = format!(
            "mmt-host: {:.0} s | {rate:.1} Hz, late {} (total {}) | ",
            now.duration_since(pacer.start()).as_secs_f64(),
            pacer.late - self.late,
            pacer.late
        );
        for (i, (peer, p)) in [
            (DeviceKind::Master, &st.master),
            (DeviceKind::Slave, &st.slave),
        ]
        .into_iter()
        .enumerate()
        {
            let (fin, fout) = self.frames[i];
            s += &format!(
                "{} {}: in {:.0}/s out {:.0}/s bad {} lost {} | ",
                link_name(peer),
                if p.session { "up" } else { "no session" },
                (p.frames_in - fin) as f64 / dt,
                (p.frames_out - fout) as f64 / dt,
                p.bad(),
                p.seq.lost
            );
            self.frames[i] = (p.frames_in, p.frames_out);
        }
        s += &match st.rtt_us {
            Some(r) => format!("round trip {:.1} ms", r as f64 / 1e3),
            None => "round trip -".to_owned(),
        };
        self.since = now;
        self.ticks = pacer.ticks;
        self.late = pacer.late;
        s
    }
}

/// The exit figures (printed as the `summary` line, see [`Summary`]).
fn summary(elapsed: Duration, pacer: &Pacer, st: &LinkStats, links: [&SerialLink; 2]) -> Summary {
    let peers = (
        peer_summary(&st.master, Some(links[0].stats())),
        peer_summary(&st.slave, Some(links[1].stats())),
    );
    run_summary(elapsed, pacer, st, peers)
}
