//! `hil-sim analyze` on damaged logs: a plausible run (1 kHz rows, board
//! stamps 1 ms apart) with random damage (fields missing, NaN or infinite,
//! time stepping back, stamps jumping or wrapping, architectures mixed).
//! The merge ends in a trace (samples in time order whose metrics compute)
//! or an error that says why, never a panic. Most of these cases merge.

use hil_sim::analyze::logs::RunLogs;
use hil_sim::analyze::merge::merge;
use hil_sim::metrics;
use proptest::prelude::*;
use protocol::Architecture;
use slave_core::config::Config;
use slave_core::log::{LogRow, MasterLogRow};
use slave_core::slave::Mode;

/// A value, sometimes damaged.
fn value() -> impl Strategy<Value = Option<f64>> {
    prop_oneof![
        8 => (-0.05..0.05f64).prop_map(Some),
        1 => Just(None),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), any::<f64>()].prop_map(Some),
    ]
}

/// Damage to one row: its values, a time step back, a stamp jump, another
/// architecture.
#[derive(Debug, Clone)]
struct Damage {
    values: [Option<f64>; 5],
    t_back: bool,
    stamp_jump: Option<u32>,
    arch: usize,
    contact: bool,
}

fn damage() -> impl Strategy<Value = Damage> {
    (
        [value(), value(), value(), value(), value()],
        prop::bool::weighted(0.02),
        prop::option::weighted(0.02, any::<u32>()),
        prop_oneof![20 => Just(0usize), 1 => 0usize..3],
        any::<bool>(),
    )
        .prop_map(|(values, t_back, stamp_jump, arch, contact)| Damage {
            values,
            t_back,
            stamp_jump,
            arch,
            contact,
        })
}

fn host_row(k: usize, d: &Damage, two_site: bool, stamp: u32) -> LogRow {
    let t = k as f64 * 1e-3 - if d.t_back { 0.5 } else { 0.0 };
    let [x, v, f, x_obj, link] = d.values;
    LogRow {
        t,
        x_s: x,
        v_s: v,
        f_sensor: f,
        f_e_filtered: f,
        x_task: x,
        f_task: f,
        x_m: x,
        v_m: v,
        architecture: Some(Architecture::ALL[d.arch]),
        master_age_us: Some(75_000),
        t_master_us: Some(stamp),
        x_obj,
        jump_epoch: (k / 500) as u8,
        mode: Some(if d.contact {
            Mode::Force
        } else {
            Mode::Position
        }),
        in_contact: d.contact,
        detections: (k / 500) as u32,
        master_session: true,
        rtt_us: Some(150_000),
        link_offset_us: link.filter(|_| two_site).map(|l| l * 1e6),
        link_delay_back_us: link.filter(|_| two_site).map(|l| l.abs() * 1e6),
        ..LogRow::default()
    }
}

fn master_row(k: usize, d: &Damage, stamp: u32) -> MasterLogRow {
    let [x, v, f, x_obj, _] = d.values;
    MasterLogRow {
        t: k as f64 * 1e-3 - if d.t_back { 0.5 } else { 0.0 },
        t_master_us: stamp,
        architecture: Some(Architecture::ALL[d.arch]),
        x_task: x.unwrap_or(f64::NAN),
        f_task: f.unwrap_or(0.0),
        x_m: x.unwrap_or(0.0),
        v_m: v.unwrap_or(0.0),
        x_obj,
        jump_epoch: Some((k / 500) as u8),
        ..MasterLogRow::default()
    }
}

/// Board stamps 1 ms apart from near the wrap, with the damage's jumps.
fn stamps(damage: &[Damage]) -> Vec<u32> {
    let mut s = u32::MAX - 500_000;
    damage
        .iter()
        .map(|d| {
            s = s.wrapping_add(d.stamp_jump.unwrap_or(1000));
            s
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn damaged_logs_give_a_trace_or_an_error(
        damage in prop::collection::vec(damage(), 0..1500),
        with_master_log in any::<bool>(),
        two_site in any::<bool>(),
    ) {
        let st = stamps(&damage);
        let host = damage
            .iter()
            .enumerate()
            .map(|(k, d)| host_row(k, d, two_site, st[k]))
            .collect();
        let master = damage
            .iter()
            .enumerate()
            .map(|(k, d)| master_row(k, d, st[k]))
            .collect();
        let logs = RunLogs {
            host,
            host_path: "host.csv".into(),
            master: with_master_log.then(|| (master, "master.csv".into())),
        };
        match merge(&logs, &Config::default(), "props") {
            Ok(m) => {
                // A trace: at least two samples, in time order, whose
                // metrics compute and serialize.
                let s = &m.trace.samples;
                prop_assert!(s.len() >= 2);
                prop_assert!(s.windows(2).all(|w| w[0].t.total_cmp(&w[1].t).is_le()));
                let json = serde_json::to_string(&metrics::compute(&m.trace));
                prop_assert!(json.is_ok());
            }
            // An error says what is wrong with the logs.
            Err(e) => prop_assert!(!e.is_empty()),
        }
    }
}
