//! Wall-clock pacing of the 1 kHz loop: absolute deadlines (no drift),
//! sleep until shortly before the deadline, then spin the rest, and a
//! histogram of how late each tick started.

use std::thread;
use std::time::{Duration, Instant};

/// Lateness above which a tick counts as late, us (a fifth of a period).
pub const LATE_US: u64 = 200;
/// Behind by more than this (machine suspended, debugger), the missed ticks
/// are skipped instead of run back to back, us.
pub const MAX_BEHIND_US: u64 = 50_000;
/// Time before a deadline where sleeping stops and spinning starts; covers
/// Linux's 50 us default timer slack plus wake-up latency.
pub const SPIN_US: u64 = 150;

/// Counts of microsecond values, 1 us bins up to a bound, then one
/// overflow bin (the maximum is still exact).
#[derive(Debug, Clone)]
pub struct Histogram {
    bins: Vec<u64>,
    overflow: u64,
    count: u64,
    max: u64,
}

impl Histogram {
    /// Exact percentiles up to `bound_us`.
    pub fn new(bound_us: usize) -> Self {
        Self {
            bins: vec![0; bound_us],
            overflow: 0,
            count: 0,
            max: 0,
        }
    }

    pub fn record(&mut self, us: u64) {
        match self.bins.get_mut(us as usize) {
            Some(b) => *b += 1,
            None => self.overflow += 1,
        }
        self.count += 1;
        self.max = self.max.max(us);
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn max(&self) -> u64 {
        self.max
    }

    /// Smallest value with at least `p` (0..=1) of the samples at or below
    /// it; values beyond the bound report the maximum. `None` when empty.
    pub fn percentile(&self, p: f64) -> Option<u64> {
        if self.count == 0 {
            return None;
        }
        let rank = ((p.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (us, &n) in self.bins.iter().enumerate() {
            seen += n;
            if seen >= rank {
                return Some(us as u64);
            }
        }
        Some(self.max)
    }
}

/// Paces a loop at a fixed period on the wall clock.
#[derive(Debug, Clone)]
pub struct Pacer {
    period: Duration,
    start: Instant,
    next: Instant,
    /// Ticks started.
    pub ticks: u64,
    /// Ticks that started more than [`LATE_US`] after their deadline.
    pub late: u64,
    /// Deadlines given up after falling [`MAX_BEHIND_US`] behind.
    pub skipped: u64,
    /// Lateness of every tick, us.
    pub lateness: Histogram,
}

impl Pacer {
    /// First deadline one period after `start`.
    pub fn new(period: Duration, start: Instant) -> Self {
        Self {
            period,
            start,
            next: start + period,
            ticks: 0,
            late: 0,
            skipped: 0,
            lateness: Histogram::new(100_000),
        }
    }

    pub fn start(&self) -> Instant {
        self.start
    }

    /// Wait for the next deadline; returns the time the tick starts.
    pub fn wait(&mut self) -> Instant {
        let spin = Duration::from_micros(SPIN_US);
        let now = Instant::now();
        if let Some(d) = self.next.checked_duration_since(now) {
            if d > spin {
                thread::sleep(d - spin);
            }
            while Instant::now() < self.next {
                std::hint::spin_loop();
            }
        }
        let now = Instant::now();
        let late = now.saturating_duration_since(self.next);
        let late_us = late.as_micros() as u64;
        self.ticks += 1;
        self.lateness.record(late_us);
        if late_us > LATE_US {
            self.late += 1;
        }
        self.next += self.period;
        if late_us > MAX_BEHIND_US {
            let behind = now.saturating_duration_since(self.next);
            let missed = (behind.as_nanos() / self.period.as_nanos().max(1)) as u64;
            self.skipped += missed;
            self.next += self.period * missed.min(u32::MAX as u64) as u32;
        }
        now
    }
}

/// Highest SCHED_FIFO priority accepted by [`set_realtime_priority`].
pub const MAX_RT_PRIORITY: u8 = 99;

/// Run the calling thread (and the threads it starts later) under the
/// SCHED_FIFO real-time policy at `priority` (1..=99), so a busy machine
/// cannot delay the 1 kHz loop by whole scheduler slices. Needs root or
/// CAP_SYS_NICE; the error says why it was refused.
pub fn set_realtime_priority(priority: u8) -> Result<(), String> {
    if !(1..=MAX_RT_PRIORITY).contains(&priority) {
        return Err(format!(
            "real-time priority {priority} is outside 1..={MAX_RT_PRIORITY}"
        ));
    }
    fifo(priority)
}

/// Slice the 1 kHz loop asks of the fair scheduler at normal priority, us.
pub const LOOP_SLICE_US: u32 = 100;

/// Ask the fair scheduler (Linux 6.12 and later: EEVDF with per-task
/// slices) for a slice of `slice_us` for the calling thread: a thread with
/// a shorter slice than the one running preempts it when it wakes, instead
/// of waiting until that thread has run its own slice (0.75 ms by default,
/// which is how a busy thread beside a normal-priority 1 kHz loop shows up
/// as tick lateness). Older kernels take the call and ignore the slice;
/// the error says why it was refused. Elsewhere a no-op.
pub fn request_short_slice(slice_us: u32) -> Result<(), String> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: all-zero is a valid sched_attr (plain integers).
        let mut attr: libc::sched_attr = unsafe { std::mem::zeroed() };
        attr.size = std::mem::size_of::<libc::sched_attr>() as u32;
        attr.sched_policy = libc::SCHED_OTHER as u32;
        attr.sched_runtime = u64::from(slice_us) * 1_000;
        // SAFETY: pid 0 is the calling thread; `attr` is a valid,
        // initialised sched_attr of the size it states, alive for the call.
        let rc = unsafe { libc::syscall(libc::SYS_sched_setattr, 0, &attr as *const _, 0) };
        if rc != 0 {
            return Err(format!(
                "a {slice_us} us scheduler slice was refused: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    let _ = slice_us;
    Ok(())
}

/// [`request_short_slice`] of [`LOOP_SLICE_US`] for the calling loop
/// thread, a refusal printed as a warning after `who:` (the loop runs on).
pub fn request_loop_slice(who: &str) {
    if let Err(e) = request_short_slice(LOOP_SLICE_US) {
        eprintln!("{who}: warning: {e}");
    }
}

/// How a helper thread of the loop (recording, live view) is scheduled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ThreadPolicy {
    /// As the thread that starts it.
    Inherited,
    /// Background work: under SCHED_IDLE on Linux the thread gets the CPU
    /// the machine leaves over, and a control loop that wakes preempts it
    /// at once instead of waiting out its share of a slice (at normal
    /// priority that wait is how a busy thread beside the loop shows up:
    /// as tick lateness). On a machine with no CPU to spare such a thread
    /// falls behind and its bounded queue drops what it cannot hold
    /// (counted), rather than delay a tick. Elsewhere as `Inherited`.
    Background,
}

impl ThreadPolicy {
    /// Put the calling thread (and the threads it starts later) under
    /// this policy.
    pub fn apply(self) {
        #[cfg(target_os = "linux")]
        if self == ThreadPolicy::Background {
            // Lowering one's own priority needs no privilege, and a
            // failure leaves the policy as it was.
            let _ = set_own_policy(libc::SCHED_IDLE, 0);
        }
    }
}

/// Back to normal (SCHED_OTHER) scheduling for the calling thread; a
/// no-op where it was never raised.
pub fn clear_realtime_priority() {
    // Lowering one's own priority cannot fail for lack of privilege, and
    // a failure leaves the policy as it was.
    #[cfg(unix)]
    let _ = set_own_policy(libc::SCHED_OTHER, 0);
}

/// `sched_setscheduler` for the calling thread.
#[cfg(unix)]
fn set_own_policy(policy: libc::c_int, priority: libc::c_int) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: pid 0 is the calling thread, and `param` is a valid
    // sched_param that outlives the call.
    if unsafe { libc::sched_setscheduler(0, policy, &param) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(unix)]
fn fifo(priority: u8) -> Result<(), String> {
    set_own_policy(libc::SCHED_FIFO, libc::c_int::from(priority)).map_err(|e| {
        format!("SCHED_FIFO priority {priority} refused: {e} (needs root or CAP_SYS_NICE)")
    })
}

#[cfg(not(unix))]
fn fifo(_priority: u8) -> Result<(), String> {
    Err("real-time scheduling is only supported on Unix".into())
}

#[cfg(test)]
mod tests {
    use super::Histogram;

    #[test]
    fn percentiles_are_exact_within_the_bound_and_the_maximum_beyond() {
        let mut h = Histogram::new(1_000);
        assert_eq!(h.percentile(0.5), None);
        for us in 1..=100 {
            h.record(us);
        }
        assert_eq!(h.percentile(0.5), Some(50));
        assert_eq!(h.percentile(0.99), Some(99));
        assert_eq!(h.percentile(1.0), Some(100));
        h.record(5_000);
        assert_eq!(h.max(), 5_000);
        assert_eq!(h.percentile(1.0), Some(5_000));
        assert_eq!(h.count(), 101);
    }

    /// The kernel's release as (major, minor), from procfs.
    #[cfg(target_os = "linux")]
    fn kernel() -> (u32, u32) {
        let r = std::fs::read_to_string("/proc/sys/kernel/osrelease").unwrap_or_default();
        let mut n = r
            .split(|c: char| !c.is_ascii_digit())
            .map(|p| p.parse().unwrap_or(0));
        (n.next().unwrap_or(0), n.next().unwrap_or(0))
    }

    /// The slice asked for is the one the kernel reports for the thread
    /// (where it has per-task slices, 6.12 on), and background work's
    /// policy is SCHED_IDLE.
    #[cfg(target_os = "linux")]
    #[test]
    fn the_loop_slice_and_the_background_policy_are_what_the_kernel_reports() {
        std::thread::spawn(|| {
            super::request_short_slice(super::LOOP_SLICE_US).expect("slice");
            // SAFETY: as in `request_short_slice`, the kernel fills `attr`.
            let mut attr: libc::sched_attr = unsafe { std::mem::zeroed() };
            let size = std::mem::size_of::<libc::sched_attr>() as u32;
            let rc =
                unsafe { libc::syscall(libc::SYS_sched_getattr, 0, &mut attr as *mut _, size, 0) };
            assert_eq!(rc, 0, "{}", std::io::Error::last_os_error());
            assert_eq!(attr.sched_policy, libc::SCHED_OTHER as u32);
            if kernel() >= (6, 12) {
                assert_eq!(attr.sched_runtime, u64::from(super::LOOP_SLICE_US) * 1_000);
            }
            super::ThreadPolicy::Background.apply();
            // SAFETY: pid 0 is the calling thread.
            assert_eq!(unsafe { libc::sched_getscheduler(0) }, libc::SCHED_IDLE);
        })
        .join()
        .expect("thread");
    }

    #[test]
    fn realtime_priority_out_of_range_is_refused_with_the_range() {
        let e = super::set_realtime_priority(0).unwrap_err();
        assert!(e.contains("1..=99"), "{e}");
        assert!(super::set_realtime_priority(100).is_err());
    }
}
