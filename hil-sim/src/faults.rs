//! Link fault injection, for both runners (the lockstep pipes and the
//! real-time lines) and, on datagrams, the two-site relay.
//!
//! A [`FaultStage`] sits on one direction of one serial link, between an
//! emulated board and its pseudo-terminal. It is pure and deterministic:
//! bytes go in with a timestamp, come out when their (possibly delayed)
//! release time has come, and every random decision is drawn from a seeded
//! ChaCha stream, so the same input sequence and seed give the same output.
//!
//! The stage cuts the byte stream into frames at the `0x00` delimiter (the
//! framing of `protocol::frame`) and acts per frame, in this order:
//! 1. link cut: a frame whose delimiter arrives inside a `cut` interval is
//!    lost (the boards write whole frames, so a cut never halves one);
//! 2. loss: Gilbert-Elliott two-state channel: in the good state a frame is
//!    lost with probability `loss`, in the bad (burst) state with
//!    `burst_loss`; after each frame the state flips good -> bad with
//!    probability `burst_enter` and bad -> good with `burst_exit` (mean burst
//!    length `1 / burst_exit` frames);
//! 3. corruption: each byte, delimiter included, is XOR-ed with a random
//!    non-zero mask with probability `corrupt` (a corrupted delimiter glues
//!    the frame to the next one; a byte turned into `0x00` splits it);
//! 4. garbage: with probability `garbage` a burst of random bytes follows
//!    the frame, ended by a `0x00`, so line noise costs no real frame;
//! 5. delay: the frame leaves `delay_ms` plus a uniform `[0, jitter_ms]`
//!    later, never before the previous frame (a serial line keeps order);
//! 6. duplication: with probability `duplicate` a second copy follows,
//!    with its own delay.
//!
//! The same stage carries UDP datagrams ([`FaultStage::push_datagram`],
//! [`FaultStage::pop_datagram`]): one datagram is one frame, garbage is a
//! datagram of its own, and order is not kept, so jitter reorders.
//!
//! In a real-time scenario file the faults sit in a `[faults]` table (see
//! [`FaultConfig`]; every key is optional, the defaults inject nothing):
//! ```toml
//! [faults]
//! kill_host_at = 2.5          # s: SIGKILL mmt-host
//! restart_host_after = 0.5    # s after the kill: start a new one
//! [faults.up]                 # master board -> host
//! loss = 0.1                  # random frame loss
//! corrupt = 0.001             # per byte
//! [faults.down]               # host -> master board
//! jitter_ms = 3.0
//! burst_enter = 0.005         # Gilbert-Elliott bursts
//! burst_exit = 0.1
//! cut = [[2.5, 2.7]]          # s: link cut
//! [faults.slave_up]           # slave board -> host
//! garbage = 0.05
//! garbage_len = [1, 40]
//! [faults.slave_down]         # host -> slave board
//! ```
//!
//! [`FaultStats`] counts what was injected, so tests can compare it with
//! what the decoders at the far end counted: a receiver that decodes every
//! frame it can must report exactly [`FaultStats::frames_intact`] good
//! frames and reject everything else.

use crate::link::Dir;
use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Faults of one direction of one link. `Default` injects nothing.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkFaults {
    /// Constant extra one-way latency, ms.
    pub delay_ms: f64,
    /// Extra latency drawn uniformly from `[0, jitter_ms]` per frame, ms.
    pub jitter_ms: f64,
    /// Probability that a frame is lost (good state of the channel).
    pub loss: f64,
    /// Probability per frame of entering a loss burst.
    pub burst_enter: f64,
    /// Probability per frame of leaving a loss burst.
    pub burst_exit: f64,
    /// Probability that a frame is lost during a burst.
    pub burst_loss: f64,
    /// Probability that a byte is corrupted.
    pub corrupt: f64,
    /// Probability that a burst of garbage bytes follows a frame.
    pub garbage: f64,
    /// Length range of a garbage burst, bytes (inclusive).
    pub garbage_len: [usize; 2],
    /// Intervals `[t0, t1]` (s, run time) during which the link is cut.
    pub cut: Vec<[f64; 2]>,
    /// Probability that a frame is sent twice.
    pub duplicate: f64,
}

impl Default for LinkFaults {
    fn default() -> Self {
        Self {
            delay_ms: 0.0,
            jitter_ms: 0.0,
            loss: 0.0,
            burst_enter: 0.0,
            burst_exit: 0.5,
            burst_loss: 1.0,
            corrupt: 0.0,
            garbage: 0.0,
            garbage_len: [1, 16],
            cut: Vec::new(),
            duplicate: 0.0,
        }
    }
}

/// A fault value that is out of range: dotted key and reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FaultError {
    pub key: String,
    pub reason: String,
}

impl std::fmt::Display for FaultError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "fault key `{}`: {}", self.key, self.reason)
    }
}

impl std::error::Error for FaultError {}

fn err(key: String, reason: impl Into<String>) -> FaultError {
    FaultError {
        key,
        reason: reason.into(),
    }
}

fn check_range(key: String, v: f64, lo: f64, hi: f64) -> Result<(), FaultError> {
    if !v.is_finite() || v < lo || v > hi {
        return Err(err(key, format!("must be between {lo} and {hi} (got {v})")));
    }
    Ok(())
}

impl LinkFaults {
    /// True when the stage passes bytes through untouched.
    pub fn is_clean(&self) -> bool {
        self.delay_ms == 0.0
            && self.jitter_ms == 0.0
            && self.loss == 0.0
            && (self.burst_enter == 0.0 || self.burst_loss == 0.0)
            && self.corrupt == 0.0
            && self.garbage == 0.0
            && self.cut.is_empty()
            && self.duplicate == 0.0
    }

    /// Refuse values the stage cannot honour; `prefix` is the table name.
    pub fn validate(&self, prefix: &str) -> Result<(), FaultError> {
        let k = |f: &str| format!("{prefix}.{f}");
        check_range(k("delay_ms"), self.delay_ms, 0.0, 10_000.0)?;
        check_range(k("jitter_ms"), self.jitter_ms, 0.0, 10_000.0)?;
        for (name, p) in [
            ("loss", self.loss),
            ("burst_enter", self.burst_enter),
            ("burst_exit", self.burst_exit),
            ("burst_loss", self.burst_loss),
            ("corrupt", self.corrupt),
            ("garbage", self.garbage),
            ("duplicate", self.duplicate),
        ] {
            check_range(k(name), p, 0.0, 1.0)?;
        }
        if self.burst_enter > 0.0 && self.burst_exit == 0.0 {
            return Err(err(
                k("burst_exit"),
                "must be above 0 when burst_enter is set (a burst would never end)",
            ));
        }
        let [lo, hi] = self.garbage_len;
        if lo == 0 || lo > hi || hi > 4096 {
            return Err(err(
                k("garbage_len"),
                format!("must be [min, max] with 1 <= min <= max <= 4096 (got [{lo}, {hi}])"),
            ));
        }
        for (i, c) in self.cut.iter().enumerate() {
            let key = format!("{prefix}.cut[{i}]");
            if !(c[0].is_finite() && c[1].is_finite() && c[0] >= 0.0 && c[1] >= c[0]) {
                return Err(err(
                    key,
                    format!(
                        "must be [t0, t1] with 0 <= t0 <= t1 (got [{}, {}])",
                        c[0], c[1]
                    ),
                ));
            }
        }
        Ok(())
    }

    fn in_cut(&self, t: f64) -> bool {
        self.cut.iter().any(|c| t >= c[0] && t <= c[1])
    }
}

/// The `[faults]` table of a real-time scenario: one [`LinkFaults`] per
/// direction of each link, plus killing and restarting `mmt-host`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultConfig {
    /// Master board -> host.
    pub up: LinkFaults,
    /// Host -> master board.
    pub down: LinkFaults,
    /// Slave board -> host.
    pub slave_up: LinkFaults,
    /// Host -> slave board.
    pub slave_down: LinkFaults,
    /// Run time at which the `mmt-host` process is killed (SIGKILL), s.
    pub kill_host_at: Option<f64>,
    /// Time after the kill at which a new `mmt-host` is started, s; `None`
    /// leaves it dead.
    pub restart_host_after: Option<f64>,
}

impl FaultConfig {
    /// The faults of direction `d`.
    pub fn link(&self, d: Dir) -> &LinkFaults {
        match d {
            Dir::Up => &self.up,
            Dir::Down => &self.down,
            Dir::SlaveUp => &self.slave_up,
            Dir::SlaveDown => &self.slave_down,
        }
    }

    pub fn validate(&self) -> Result<(), FaultError> {
        self.up.validate("faults.up")?;
        self.down.validate("faults.down")?;
        self.slave_up.validate("faults.slave_up")?;
        self.slave_down.validate("faults.slave_down")?;
        if let Some(t) = self.kill_host_at {
            check_range("faults.kill_host_at".into(), t, 0.0, 3600.0)?;
        }
        if let Some(t) = self.restart_host_after {
            if self.kill_host_at.is_none() {
                return Err(err(
                    "faults.restart_host_after".into(),
                    "needs faults.kill_host_at (nothing is killed)",
                ));
            }
            check_range("faults.restart_host_after".into(), t, 0.0, 3600.0)?;
        }
        Ok(())
    }
}

/// What a stage did, for comparison with the receiver's decoder counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct FaultStats {
    pub bytes_in: u64,
    pub bytes_out: u64,
    /// Frames (delimiters) that entered the stage.
    pub frames_in: u64,
    /// Frames put on the line (lost ones excluded).
    pub frames_out: u64,
    pub dropped_random: u64,
    pub dropped_burst: u64,
    pub dropped_cut: u64,
    /// Frames put on the line with at least one corrupted byte.
    pub frames_corrupted: u64,
    pub bytes_corrupted: u64,
    /// Frames put on the line unchanged and after a clean delimiter: the
    /// frames a correct receiver decodes.
    pub frames_intact: u64,
    pub garbage_bursts: u64,
    pub garbage_bytes: u64,
    /// Frames delivered by [`FaultStage::pop_ready`].
    pub frames_released: u64,
    /// Extra copies put on the line.
    pub duplicated: u64,
}

impl FaultStats {
    pub fn dropped(&self) -> u64 {
        self.dropped_random + self.dropped_burst + self.dropped_cut
    }
}

/// One direction of one link with its faults. Times are the caller's clock
/// in us; `t0_us` is the clock value at run time 0 (for `cut`).
#[derive(Debug, Clone)]
pub struct FaultStage {
    cfg: LinkFaults,
    rng: ChaCha8Rng,
    t0_us: u64,
    partial: Vec<u8>,
    queue: VecDeque<(u64, Vec<u8>)>,
    last_release_us: u64,
    burst: bool,
    /// The last byte put on the line was an unmodified delimiter.
    line_clean: bool,
    /// Datagrams: no delimiters, no order kept.
    datagrams: bool,
    stats: FaultStats,
}

impl FaultStage {
    pub fn new(cfg: LinkFaults, seed: u64, t0_us: u64) -> Self {
        Self {
            cfg,
            rng: ChaCha8Rng::seed_from_u64(seed),
            t0_us,
            partial: Vec::new(),
            queue: VecDeque::new(),
            last_release_us: 0,
            burst: false,
            line_clean: true,
            datagrams: false,
            stats: FaultStats::default(),
        }
    }

    pub fn config(&self) -> &LinkFaults {
        &self.cfg
    }

    pub fn stats(&self) -> &FaultStats {
        &self.stats
    }

    /// Move the run-time origin (for example once the sessions are up).
    pub fn set_t0(&mut self, t0_us: u64) {
        self.t0_us = t0_us;
    }

    /// Bytes written by the sender at `now_us`.
    pub fn push(&mut self, now_us: u64, bytes: &[u8]) {
        self.stats.bytes_in += bytes.len() as u64;
        for &b in bytes {
            self.partial.push(b);
            if b == 0 {
                let frame = std::mem::take(&mut self.partial);
                self.frame(now_us, frame);
            }
        }
    }

    /// Append to `out` every byte whose release time is `<= now_us`.
    pub fn pop_ready(&mut self, now_us: u64, out: &mut Vec<u8>) {
        while let Some((t, _)) = self.queue.front() {
            if *t > now_us {
                break;
            }
            if let Some((_, bytes)) = self.queue.pop_front() {
                self.stats.bytes_out += bytes.len() as u64;
                self.stats.frames_released += 1;
                out.extend_from_slice(&bytes);
            }
        }
    }

    /// One datagram sent at `now_us` (a stage takes either datagrams or
    /// bytes, not both).
    pub fn push_datagram(&mut self, now_us: u64, datagram: Vec<u8>) {
        self.datagrams = true;
        self.stats.bytes_in += datagram.len() as u64;
        self.frame(now_us, datagram);
    }

    /// The next datagram whose release time is `<= now_us`.
    pub fn pop_datagram(&mut self, now_us: u64) -> Option<Vec<u8>> {
        if self.queue.front()?.0 > now_us {
            return None;
        }
        let (_, d) = self.queue.pop_front()?;
        self.stats.bytes_out += d.len() as u64;
        self.stats.frames_released += 1;
        Some(d)
    }

    /// Frames still held by the delay.
    pub fn in_flight(&self) -> usize {
        self.queue.len()
    }

    fn frame(&mut self, now_us: u64, mut frame: Vec<u8>) {
        self.stats.frames_in += 1;
        let t = now_us.saturating_sub(self.t0_us) as f64 * 1e-6;
        if self.cfg.in_cut(t) {
            self.stats.dropped_cut += 1;
            return;
        }
        // Gilbert-Elliott: the loss probability depends on the channel state,
        // which then evolves once per frame.
        let p_loss = if self.burst {
            self.cfg.burst_loss
        } else {
            self.cfg.loss
        };
        let lost = p_loss > 0.0 && self.rng.gen::<f64>() < p_loss;
        let was_burst = self.burst;
        if self.burst {
            if self.rng.gen::<f64>() < self.cfg.burst_exit {
                self.burst = false;
            }
        } else if self.cfg.burst_enter > 0.0 && self.rng.gen::<f64>() < self.cfg.burst_enter {
            self.burst = true;
        }
        if lost {
            if was_burst {
                self.stats.dropped_burst += 1;
            } else {
                self.stats.dropped_random += 1;
            }
            return;
        }

        let mut corrupted = 0u64;
        if self.cfg.corrupt > 0.0 {
            for b in frame.iter_mut() {
                if self.rng.gen::<f64>() < self.cfg.corrupt {
                    *b ^= self.rng.gen_range(1..=255u8);
                    corrupted += 1;
                }
            }
        }
        self.stats.frames_out += 1;
        if corrupted > 0 {
            self.stats.frames_corrupted += 1;
            self.stats.bytes_corrupted += corrupted;
        } else if self.line_clean || self.datagrams {
            self.stats.frames_intact += 1;
        }
        // A frame ends clean only if its delimiter survived.
        self.line_clean = self.datagrams || frame.last() == Some(&0);

        if self.cfg.garbage > 0.0 && self.rng.gen::<f64>() < self.cfg.garbage {
            let [lo, hi] = self.cfg.garbage_len;
            let n = self.rng.gen_range(lo..=hi);
            let noise: Vec<u8> = (0..n).map(|_| self.rng.gen::<u8>()).collect();
            self.stats.garbage_bursts += 1;
            if self.datagrams {
                self.stats.garbage_bytes += n as u64;
                self.enqueue(now_us, noise);
            } else {
                frame.extend(noise);
                frame.push(0);
                self.stats.garbage_bytes += n as u64 + 1;
                self.line_clean = true;
            }
        }
        if self.cfg.duplicate > 0.0 && self.rng.gen::<f64>() < self.cfg.duplicate {
            self.stats.duplicated += 1;
            self.enqueue(now_us, frame.clone());
        }
        self.enqueue(now_us, frame);
    }

    /// Queue `frame` for its release time: after the previous one on a
    /// serial line, in release order for datagrams.
    fn enqueue(&mut self, now_us: u64, frame: Vec<u8>) {
        let mut delay_us = self.cfg.delay_ms * 1e3;
        if self.cfg.jitter_ms > 0.0 {
            delay_us += self.rng.gen::<f64>() * self.cfg.jitter_ms * 1e3;
        }
        let mut release = now_us + delay_us.round() as u64;
        if !self.datagrams {
            release = release.max(self.last_release_us);
        }
        self.last_release_us = self.last_release_us.max(release);
        let at = self.queue.partition_point(|(t, _)| *t <= release);
        self.queue.insert(at, (release, frame));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::frame::{Decoder, Frame};
    use protocol::{Force, Packet, Pos, SlaveState, Vec3, Vel};

    fn frame(seq: u16) -> Vec<u8> {
        let p = Packet::SlaveState(SlaveState {
            seq,
            t_slave_us: seq as u32 * 1000,
            x_s: Vec3::along_x(Pos::from_si(0.01 * seq as f64 * 1e-3)),
            v_s: Vec3::along_x(Vel::from_si(-0.05)),
            f_sensor: Vec3::along_x(Force::from_si(1.5)),
        });
        let b = Frame::encode(&p);
        b.as_bytes().to_vec()
    }

    /// Send `n` frames at 1 kHz through a stage into a decoder.
    fn run(cfg: LinkFaults, seed: u64, n: u16) -> (FaultStats, Decoder, Vec<u16>) {
        let mut st = FaultStage::new(cfg, seed, 0);
        let mut dec = Decoder::new();
        let mut seqs = Vec::new();
        let mut out = Vec::new();
        for i in 0..n {
            let now = i as u64 * 1000;
            st.push(now, &frame(i));
            out.clear();
            st.pop_ready(now, &mut out);
            dec.feed(&out, |r| {
                if let Ok(Packet::SlaveState(s)) = r {
                    seqs.push(s.seq);
                }
            });
        }
        out.clear();
        st.pop_ready(u64::MAX, &mut out);
        dec.feed(&out, |r| {
            if let Ok(Packet::SlaveState(s)) = r {
                seqs.push(s.seq);
            }
        });
        (*st.stats(), dec, seqs)
    }

    #[test]
    fn default_passes_every_byte_unchanged_and_at_once() {
        let mut st = FaultStage::new(LinkFaults::default(), 1, 0);
        assert!(st.config().is_clean());
        let f = frame(7);
        st.push(5, &f);
        let mut out = Vec::new();
        st.pop_ready(5, &mut out);
        assert_eq!(out, f);
        assert_eq!(st.stats().frames_intact, 1);
    }

    #[test]
    fn random_loss_drops_the_configured_fraction() {
        let cfg = LinkFaults {
            loss: 0.1,
            ..Default::default()
        };
        let (s, dec, seqs) = run(cfg, 3, 20_000);
        let frac = s.dropped_random as f64 / 20_000.0;
        // Binomial sd at p = 0.1, n = 20000 is 0.0021; allow 4 sd.
        assert!((frac - 0.1).abs() < 0.0085, "lost fraction {frac}");
        assert_eq!(dec.stats().frames_ok as u64, 20_000 - s.dropped_random);
        assert_eq!(dec.stats().bad(), 0);
        assert_eq!(seqs.len() as u64, s.frames_intact);
    }

    #[test]
    fn bursts_have_the_gilbert_elliott_mean_length() {
        let cfg = LinkFaults {
            burst_enter: 0.01,
            burst_exit: 0.2,
            ..Default::default()
        };
        let (s, _, seqs) = run(cfg, 4, 30_000);
        // Lengths of runs of consecutive missing sequence numbers.
        let mut runs = Vec::new();
        for w in seqs.windows(2) {
            let gap = w[1] - w[0] - 1;
            if gap > 0 {
                runs.push(gap as f64);
            }
        }
        let mean = runs.iter().sum::<f64>() / runs.len() as f64;
        // Mean burst 1 / burst_exit = 5 frames; stationary loss
        // enter / (enter + exit) = 4.8 %.
        assert!(
            (mean - 5.0).abs() < 0.8,
            "mean burst {mean} over {} bursts",
            runs.len()
        );
        let frac = s.dropped_burst as f64 / 30_000.0;
        assert!((frac - 0.0476).abs() < 0.015, "burst loss fraction {frac}");
        assert_eq!(s.dropped_random, 0);
    }

    #[test]
    fn every_corrupted_frame_is_rejected_and_intact_ones_decode() {
        let cfg = LinkFaults {
            corrupt: 0.01,
            ..Default::default()
        };
        let (s, dec, seqs) = run(cfg, 5, 20_000);
        assert!(s.frames_corrupted > 1000, "{s:?}");
        // CRC-16 lets through about 1 in 65536 corrupted frames; this seed
        // lets none through, and every frame a decoder accepts is intact.
        assert_eq!(dec.stats().frames_ok as u64, s.frames_intact);
        assert_eq!(seqs.len() as u64, s.frames_intact);
        assert!(dec.stats().bad() as u64 >= s.frames_corrupted / 2);
        let expected_bytes = s.bytes_in as f64 * 0.01;
        assert!((s.bytes_corrupted as f64 - expected_bytes).abs() < 5.0 * expected_bytes.sqrt());
    }

    #[test]
    fn garbage_between_frames_costs_no_frame() {
        let cfg = LinkFaults {
            garbage: 0.2,
            garbage_len: [1, 40],
            ..Default::default()
        };
        let (s, dec, seqs) = run(cfg, 6, 5_000);
        assert!(s.garbage_bursts > 800);
        assert_eq!(s.frames_intact, 5_000);
        // CRC-16 may accept one random garbage frame in 65536; none here.
        assert_eq!(seqs.len(), 5_000);
        assert!(dec.stats().bad() > 0);
    }

    #[test]
    fn cut_drops_exactly_the_frames_inside_the_interval() {
        let cfg = LinkFaults {
            cut: vec![[1.0, 1.2]],
            ..Default::default()
        };
        let (s, _, seqs) = run(cfg, 7, 3_000);
        // Frames at t = 1.000 s ... 1.200 s inclusive.
        assert_eq!(s.dropped_cut, 201);
        assert!(seqs.iter().all(|&q| !(1000..=1200).contains(&q)));
        assert_eq!(seqs.len(), 3_000 - 201);
    }

    #[test]
    fn jitter_delays_within_bounds_and_keeps_order() {
        let cfg = LinkFaults {
            delay_ms: 2.0,
            jitter_ms: 3.0,
            ..Default::default()
        };
        let mut st = FaultStage::new(cfg, 8, 0);
        let mut dec = Decoder::new();
        let mut last_seq = None;
        let mut out = Vec::new();
        let mut max_lag = 0u64;
        for now in 0..20_000u64 {
            if now % 1000 == 0 {
                st.push(now, &frame((now / 1000) as u16));
            }
            out.clear();
            st.pop_ready(now, &mut out);
            dec.feed(&out, |r| {
                if let Ok(Packet::SlaveState(p)) = r {
                    let lag = now - p.t_slave_us as u64;
                    assert!(lag >= 2000, "released after {lag} us");
                    max_lag = max_lag.max(lag);
                    if let Some(l) = last_seq {
                        assert_eq!(p.seq, l + 1);
                    }
                    last_seq = Some(p.seq);
                }
            });
        }
        // Order is kept, so a frame can wait for a later-drawn predecessor:
        // at most delay + jitter.
        assert!(max_lag <= 5000 && max_lag > 3500, "max lag {max_lag}");
    }

    /// Datagrams: each leaves within `[delay, delay + jitter]` of its own
    /// send (no wait for a predecessor, so jitter reorders), and
    /// `duplicate` sends the configured fraction twice.
    #[test]
    fn datagrams_are_reordered_by_jitter_and_duplicated() {
        let cfg = LinkFaults {
            delay_ms: 2.0,
            jitter_ms: 3.0,
            duplicate: 0.1,
            ..Default::default()
        };
        let mut st = FaultStage::new(cfg, 9, 0);
        let (mut got, mut reordered, mut last) = (Vec::new(), 0, None);
        let n = 5000u64;
        for now in 0..(n * 1000 + 6000) {
            if now % 1000 == 0 && now / 1000 < n {
                st.push_datagram(now, (now / 1000).to_le_bytes().to_vec());
            }
            while let Some(d) = st.pop_datagram(now) {
                let k = u64::from_le_bytes(d.try_into().unwrap());
                let lag = now - k * 1000;
                assert!((2000..=5000).contains(&lag), "datagram {k} after {lag} us");
                if last.is_some_and(|l| k < l) {
                    reordered += 1;
                }
                last = Some(k);
                got.push(k);
            }
        }
        let dup = st.stats().duplicated;
        assert_eq!(got.len() as u64, n + dup);
        let frac = dup as f64 / n as f64;
        assert!((frac - 0.1).abs() < 0.02, "duplicated {frac}");
        // Jitter of 3 ms at a 1 ms period: most neighbours can swap.
        assert!(reordered > n / 10, "{reordered} reordered");
    }

    #[test]
    fn same_seed_same_faults() {
        let cfg = LinkFaults {
            loss: 0.05,
            corrupt: 0.002,
            garbage: 0.05,
            burst_enter: 0.002,
            ..Default::default()
        };
        let a = run(cfg.clone(), 9, 4000);
        let b = run(cfg.clone(), 9, 4000);
        let c = run(cfg, 10, 4000);
        assert_eq!(a.0, b.0);
        assert_eq!(a.2, b.2);
        assert_ne!(a.0, c.0);
    }

    #[test]
    fn bad_values_are_refused_with_their_key() {
        let mut f = FaultConfig::default();
        assert!(f.validate().is_ok());
        f.down.loss = 1.5;
        let e = f.validate().unwrap_err();
        assert_eq!(e.key, "faults.down.loss");
        let mut f = FaultConfig::default();
        f.up.cut = vec![[2.0, 1.0]];
        assert_eq!(f.validate().unwrap_err().key, "faults.up.cut[0]");
        let f = FaultConfig {
            restart_host_after: Some(1.0),
            ..Default::default()
        };
        assert_eq!(f.validate().unwrap_err().key, "faults.restart_host_after");
        let e = toml::from_str::<FaultConfig>("[up]\nlos = 0.1\n").unwrap_err();
        assert!(e.to_string().contains("los"), "{e}");
    }
}
