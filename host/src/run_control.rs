//! What every loop of `mmt-host` shares: the Ctrl-C stop flag, the
//! `--duration` limit, and logs whose failed write stops the log, never
//! the control loop.

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// A flag set by Ctrl-C (SIGINT): the loop stops, flushes its logs and
/// reports. `tool` names the program in the warning if the handler cannot
/// be installed.
pub fn stop_flag(tool: &str) -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    if let Err(e) = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst)) {
        eprintln!("{tool}: warning: Ctrl-C handler not installed ({e}); use --duration");
    }
    stop
}

/// `--duration SECONDS` as a `Duration`, refused unless positive and
/// representable.
pub fn run_duration(seconds: Option<f64>) -> Result<Option<Duration>, String> {
    seconds
        .map(|d| match Duration::try_from_secs_f64(d) {
            Ok(t) if !t.is_zero() => Ok(t),
            _ => Err(format!(
                "--duration: {d} is not a positive number of seconds"
            )),
        })
        .transpose()
}

/// Run one write of an optional log; a failure stops that log, said once
/// on stderr as `who: what write failed (...)`, never the loop around it.
pub fn write_or_stop<L>(
    log: &mut Option<L>,
    who: &str,
    what: &str,
    write: impl FnOnce(&mut L) -> io::Result<()>,
) {
    if let Some(Err(e)) = log.as_mut().map(write) {
        eprintln!("{who}: {what} write failed ({e}); it stops, control goes on");
        *log = None;
    }
}
