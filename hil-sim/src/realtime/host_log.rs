//! The slave-side fields of a real-time run's samples, from the `mmt-host`
//! logs. Every `SlaveCommand` carries the host tick time it was made in
//! (`t_host_us`), and the log row of that tick has the same time, so each
//! sample takes the host state that produced the command acting on the arm
//! at that moment, with no clock offset to estimate. After a kill the
//! counters of the next host process continue from the last logged ones (a
//! killed process loses the unflushed end of its log, at most its 64 KiB
//! buffer, about 0.4 s).

use std::collections::HashMap;

use slave_core::log::{read_log, LogRow};
use slave_core::slave::Mode;

use super::error::RealtimeError;
use super::host_process::HostRun;
use crate::trace::{EstimatedSurface, JumpEvent, JumpLog, Sample};

/// Slave-side state of one host tick.
#[derive(Debug, Clone, Copy, Default)]
struct HostRow {
    x_obj: Option<f64>,
    force_mode: bool,
    detections: u32,
    removals: u32,
    surfaces: [Option<EstimatedSurface>; 3],
}

impl From<&LogRow> for HostRow {
    fn from(r: &LogRow) -> Self {
        Self {
            x_obj: r.x_obj,
            force_mode: r.mode == Some(Mode::Force),
            detections: r.detections,
            removals: r.removals,
            surfaces: r
                .surfaces()
                .slots
                .map(|slot| slot.surface.map(|s| (s.normal.0, s.offset_m))),
        }
    }
}

/// One host's log: rows by host tick time (us), and its last row.
struct HostLog {
    by_t: HashMap<u64, HostRow>,
    last: HostRow,
}

fn load(h: &HostRun) -> Result<HostLog, RealtimeError> {
    let rows = read_log(&h.log).map_err(RealtimeError::Io)?;
    let by_t = rows
        .iter()
        .map(|r| ((r.t * 1e6).round() as u64, HostRow::from(r)))
        .collect();
    let last = rows.last().map(HostRow::from).unwrap_or_default();
    Ok(HostLog { by_t, last })
}

/// What the logs add to a run.
pub(super) struct SlaveSide {
    pub events: Vec<JumpEvent>,
    /// Per sample: index of the host process whose command drove the arm.
    pub host_of_sample: Vec<Option<usize>>,
}

/// Fill the slave-side fields of `samples`; `sample_cmd[i]` is the (host
/// index, `t_host_us`) of the last command the slave board had taken at
/// sample `i`.
pub(super) fn fill_slave_side(
    samples: &mut [Sample],
    sample_cmd: &[Option<(usize, u64)>],
    hosts: &[HostRun],
) -> Result<SlaveSide, RealtimeError> {
    let logs = hosts.iter().map(load).collect::<Result<Vec<_>, _>>()?;
    // Jump counters of the earlier processes, added to each one's own.
    let mut base = vec![(0u32, 0u32); logs.len()];
    for i in 1..logs.len() {
        let (d, r) = base[i - 1];
        base[i] = (
            d + logs[i - 1].last.detections,
            r + logs[i - 1].last.removals,
        );
    }
    let mut prev = HostRow::default();
    let mut prev_host = None;
    let mut jumps = JumpLog::default();
    let mut host_of_sample = Vec::with_capacity(samples.len());
    for (smp, cmd) in samples.iter_mut().zip(sample_cmd) {
        let row = cmd.and_then(|(h, t_us)| Some((h, *logs.get(h)?.by_t.get(&t_us)?)));
        if let Some((h, r)) = row {
            prev = HostRow {
                detections: r.detections + base[h].0,
                removals: r.removals + base[h].1,
                ..r
            };
            prev_host = Some(h);
        }
        host_of_sample.push(cmd.map(|c| c.0).or(prev_host));
        smp.x_obj_slave = prev.x_obj;
        smp.force_mode = prev.force_mode;
        smp.detections = prev.detections;
        smp.removals = prev.removals;
        smp.set_estimated_surfaces(prev.surfaces);
        jumps.record(smp);
    }
    Ok(SlaveSide {
        events: jumps.events,
        host_of_sample,
    })
}
