//! `mmt-host`: the slave-side controller and link manager on real ports.

use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::Parser;
use host::config::{Config, MAX_DELAY_MS};
use host::engine::{Engine, LinkStats, Peer, TickOut, TICK_US};
use host::link::SerialLink;
use host::log::{write_or_stop, LogWriter, PeerSummary, Summary};
use host::master_log::MasterLog;
use host::pacing::Pacer;
use protocol::Architecture;

/// Model-mediated teleoperation host: runs the slave-side controller (model
/// estimation and task execution, or a classical baseline) at 1 kHz between
/// a master board and a slave board on serial ports, with an optional
/// artificial delay each way. Prints a status line every second to stderr
/// and a `summary` line at exit; Ctrl-C stops cleanly.
#[derive(Debug, Parser)]
#[command(name = "mmt-host", version, after_help = host::site::ROLES_HELP)]
struct Cli {
    /// Serial port of the master board (the haptic device), e.g. /dev/ttyACM0.
    #[arg(long, value_name = "PORT")]
    master: String,

    /// Serial port of the slave board (robot arm and force sensor), e.g.
    /// /dev/ttyUSB0.
    #[arg(long, value_name = "PORT")]
    slave: String,

    /// Baud rate of both ports (8N1). 1 kHz of 32-byte frames needs at
    /// least 320000.
    #[arg(long, default_value_t = 460_800)]
    baud: u32,

    /// Controller configuration (TOML; every key optional, defaults are the
    /// paper's values; see host/examples/mmt-host.toml).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,

    /// Bilateral architecture; overrides `architecture` of the config file.
    #[arg(long, value_parser = PossibleValuesParser::new(Architecture::NAMES)
        .try_map(|s| s.parse::<Architecture>()))]
    architecture: Option<Architecture>,

    /// Artificial one-way delay in ms, applied in both directions (the paper
    /// uses 75); overrides `delay_ms_up` and `delay_ms_down` of the config.
    #[arg(long, value_name = "MS")]
    delay_ms: Option<f64>,

    /// Write one CSV row per tick (time, slave and master state, model,
    /// task, mode, link counters) to this file.
    #[arg(long, value_name = "FILE.csv")]
    log: Option<PathBuf>,

    /// Write one CSV row per task packet from the master board (its state
    /// when it arrived, and the model most recently sent to it) to this
    /// file, for `hil-sim analyze` beside `--log`: the host acts only on the
    /// newest packet of each read, this log keeps them all.
    #[arg(long, value_name = "FILE.csv")]
    master_log: Option<PathBuf>,

    /// At exit, also write the summary (the numbers of the `summary` line)
    /// to this file as JSON, for programs.
    #[arg(long, value_name = "FILE.json")]
    summary: Option<PathBuf>,

    /// Stop after this many seconds (default: run until Ctrl-C).
    #[arg(long, value_name = "SECONDS")]
    duration: Option<f64>,

    /// Run the 1 kHz loop under the SCHED_FIFO real-time policy with this
    /// priority (1-99; needs root or CAP_SYS_NICE). Keeps tick lateness in
    /// the tens of microseconds on a busy machine. If refused, a warning is
    /// printed and the host runs at normal priority.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=99))]
    rt_priority: Option<u8>,
}

fn main() -> ExitCode {
    let args = match host::site::dispatch(std::env::args_os().collect()) {
        host::site::Dispatch::Local(args) => args,
        host::site::Dispatch::Done(Ok(())) => return ExitCode::SUCCESS,
        host::site::Dispatch::Done(Err(msg)) => {
            eprintln!("mmt-host: error: {msg}");
            return ExitCode::FAILURE;
        }
    };
    let cli = Cli::parse_from(args);
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("mmt-host: error: {msg}");
            ExitCode::FAILURE
        }
    }
}

/// The configuration with the command line's overrides, validated.
fn config(cli: &Cli) -> Result<Config, String> {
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

/// `--duration` as a `Duration`, refused unless positive and representable.
fn duration(cli: &Cli) -> Result<Option<Duration>, String> {
    cli.duration
        .map(|d| match Duration::try_from_secs_f64(d) {
            Ok(t) if !t.is_zero() => Ok(t),
            _ => Err(format!(
                "--duration: {d} is not a positive number of seconds"
            )),
        })
        .transpose()
}

/// Set by Ctrl-C (SIGINT): the loop stops, flushes the log and reports.
fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        if let Err(e) = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst)) {
            eprintln!("mmt-host: warning: Ctrl-C handler not installed ({e}); use --duration");
        }
    }
    stop
}

fn run(cli: &Cli) -> Result<(), String> {
    let cfg = config(cli)?;
    let duration = duration(cli)?;
    let mut master =
        SerialLink::open(Peer::Master, &cli.master, cli.baud).map_err(|e| e.to_string())?;
    let mut slave =
        SerialLink::open(Peer::Slave, &cli.slave, cli.baud).map_err(|e| e.to_string())?;
    let mut logs = Logs {
        tick: host::log::create_log(cli.log.as_deref())?,
        master: MasterLog::create(cli.master_log.as_deref())?,
    };

    if let Some(p) = cli.rt_priority {
        match host::pacing::set_realtime_priority(p) {
            Ok(()) => eprintln!("mmt-host: running under SCHED_FIFO priority {p}"),
            Err(e) => eprintln!("mmt-host: warning: {e}; running at normal priority"),
        }
    }

    let stop = stop_flag();

    eprintln!(
        "mmt-host: {} | master {} | slave {} | {} baud | delay {} ms up, {} ms down",
        cfg.architecture, cli.master, cli.slave, cli.baud, cfg.delay_ms_up, cfg.delay_ms_down
    );
    let mut engine = Engine::new(cfg);
    let start = Instant::now();
    let mut pacer = Pacer::new(Duration::from_micros(TICK_US), start);
    let mut status = Status::new(start);
    let mut rx = Vec::with_capacity(4096);

    let us = |t: Instant| t.duration_since(start).as_micros() as u64;
    while !stop.load(Ordering::SeqCst) {
        let now = pacer.wait();
        if duration.is_some_and(|d| now.duration_since(start) >= d) {
            break;
        }
        for (link, peer) in [(&mut master, Peer::Master), (&mut slave, Peer::Slave)] {
            if link.poll_reopen(now) {
                engine.reset_link(peer);
            }
            rx.clear();
            if link.read(&mut rx, now) > 0 {
                // Stamped after the read, never before the bytes arrived, so
                // the delay line cannot shorten the delay (the process may be
                // preempted between the deadline and the read).
                let at = us(Instant::now());
                match peer {
                    Peer::Master => {
                        engine.on_master_bytes(at, &rx);
                        logs.master_bytes(at, &rx);
                    }
                    Peer::Slave => engine.on_slave_bytes(at, &rx),
                }
            }
        }
        let now_us = us(Instant::now());
        let out = engine.tick(now_us);
        master.write(&out.to_master, now);
        slave.write(&out.to_slave, now);

        logs.tick(&out);
        for e in engine.take_events() {
            eprintln!("mmt-host: {e}");
        }
        for link in [&mut master, &mut slave] {
            for e in link.take_events() {
                eprintln!("mmt-host: {e}");
            }
        }
        if now.duration_since(status.since) >= Duration::from_secs(1) {
            eprintln!("{}", status.line(now, &pacer, engine.stats()));
        }
    }

    let now = Instant::now();
    let bytes = engine.shutdown(us(now));
    slave.write(&bytes, now);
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

/// The `--log` and `--master-log` files; a failed write stops that log
/// (said once), never the control loop.
struct Logs {
    tick: Option<LogWriter<BufWriter<File>>>,
    master: Option<MasterLog>,
}

impl Logs {
    /// Bytes read from the master board at `at_us`.
    fn master_bytes(&mut self, at_us: u64, bytes: &[u8]) {
        write_or_stop(&mut self.master, "mmt-host", "master log", |l| {
            l.board_bytes(at_us as f64 * 1e-6, bytes)
        });
    }

    /// One tick's row, and the frames it sends the master board.
    fn tick(&mut self, out: &TickOut) {
        if let Some(l) = &mut self.master {
            l.sent_bytes(&out.to_master);
        }
        write_or_stop(&mut self.tick, "mmt-host", "log", |w| w.write(&out.log));
    }

    fn flush(self) -> Result<(), String> {
        if let Some(mut w) = self.tick {
            w.flush().map_err(|e| format!("log flush failed: {e}"))?;
        }
        if let Some(mut l) = self.master {
            l.flush()
                .map_err(|e| format!("master log flush failed: {e}"))?;
        }
        Ok(())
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
        for (i, (peer, p)) in [(Peer::Master, &st.master), (Peer::Slave, &st.slave)]
            .into_iter()
            .enumerate()
        {
            let (fin, fout) = self.frames[i];
            s += &format!(
                "{peer} {}: in {:.0}/s out {:.0}/s bad {} lost {} | ",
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
        PeerSummary::of(&st.master, Some(links[0].stats())),
        PeerSummary::of(&st.slave, Some(links[1].stats())),
    );
    Summary::of_run(elapsed, pacer, st, peers)
}
