//! The CPU time of a running `mmt-host`, from Linux's per-thread
//! scheduler statistics (`/proc/PID/task/TID/schedstat`, nanoseconds on
//! the CPU): its main thread (the 1 kHz loop) and all its threads (with
//! the recording and live-view threads).

use serde::Serialize;

/// CPU time of one process, s.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct HostCpu {
    /// The main thread: the control loop.
    pub main_thread_s: f64,
    /// Every thread of the process.
    pub process_s: f64,
}

/// Seconds on the CPU in a `schedstat` file.
fn schedstat_s(path: &std::path::Path) -> Option<f64> {
    let text = std::fs::read_to_string(path).ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}

/// The CPU time of process `pid` so far; `None` where the kernel does not
/// say (no such process, or no scheduler statistics).
pub fn host_cpu(pid: u32) -> Option<HostCpu> {
    let tasks = std::path::PathBuf::from(format!("/proc/{pid}/task"));
    let main_thread_s = schedstat_s(&tasks.join(pid.to_string()).join("schedstat"))?;
    let process_s = std::fs::read_dir(&tasks)
        .ok()?
        .filter_map(Result::ok)
        .filter_map(|t| schedstat_s(&t.path().join("schedstat")))
        .sum();
    Some(HostCpu {
        main_thread_s,
        process_s,
    })
}
