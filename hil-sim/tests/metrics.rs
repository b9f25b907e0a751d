//! Metrics, CSV, plots and claims on synthetic traces whose answers are
//! known analytically.

use std::f64::consts::{PI, SQRT_2};
use std::path::PathBuf;

use hil_sim::claims::claims;
use hil_sim::metrics::{compute, Metrics};
use hil_sim::report::{compare_table, Report};
use hil_sim::trace::{JumpEvent, RunInfo, Sample, Trace};
use hil_sim::{csv, plot};

const DT: f64 = 1e-3;

/// A trace of `secs` seconds at 1 kHz, each sample built from its time.
fn trace(secs: f64, f: impl Fn(f64) -> Sample) -> Trace {
    let n = (secs / DT).round() as usize;
    Trace {
        info: RunInfo {
            id: "synthetic".into(),
            architecture: "model-mediated".into(),
            master_force_limit: 20.0,
            slave_force_limit: 100.0,
            ..RunInfo::default()
        },
        samples: (0..n).map(|k| f(k as f64 * DT)).collect(),
    }
}

fn close(a: Option<f64>, b: f64, tol: f64) -> bool {
    a.is_some_and(|a| (a - b).abs() <= tol)
}

/// Master and tool together compressing a spring of stiffness `k` whose
/// rest surface is at 20 mm; always in contact.
fn spring(k: f64) -> Trace {
    trace(6.0, |t| {
        let x = 0.03 + 0.005 * (2.0 * PI * 0.5 * t).sin();
        let f = k * (x - 0.02);
        Sample {
            t,
            x_m: x,
            x_s: x,
            f_m: -f,
            f_e: f,
            f_hand: f,
            x_env: Some(0.02),
            ..Sample::default()
        }
    })
}

#[test]
fn pure_spring_of_600_n_per_m_is_felt_as_600_n_per_m() {
    let m = compute(&spring(600.0));
    assert!(
        close(m.felt_stiffness, 600.0, 1e-6),
        "{:?}",
        m.felt_stiffness
    );
    // Displayed force equals the environment force: scale 1, no error.
    assert!(close(m.force_scale, 1.0, 1e-9), "{:?}", m.force_scale);
    assert!(close(m.contact_force_error_rms, 0.0, 1e-9));
    assert!(m.stable);
}

#[test]
fn displayed_force_a_tenth_of_the_contact_force_gives_scale_0_1() {
    let t = trace(5.0, |t| {
        let fe = 5.0 + 3.0 * (2.0 * PI * 0.7 * t).sin();
        Sample {
            t,
            f_e: fe,
            f_m: -0.1 * fe,
            f_hand: 0.5 * fe,
            ..Sample::default()
        }
    });
    let m = compute(&t);
    assert!(close(m.force_scale, 0.1, 1e-9), "{:?}", m.force_scale);
    assert!(
        close(m.force_scale_hand, 0.5, 1e-9),
        "{:?}",
        m.force_scale_hand
    );
    // 4.5 s of settled contact in 50 ms windows.
    assert_eq!(m.contact_windows, 90);
}

#[test]
fn five_hz_sinusoid_of_amplitude_a_in_contact_oscillates_at_a_over_sqrt_2() {
    let a = 0.4;
    let t = trace(10.0, |t| Sample {
        t,
        f_e: 5.0,
        f_m: -(5.0 + a * (2.0 * PI * 5.0 * t).sin()),
        ..Sample::default()
    });
    let m = compute(&t);
    // The 2 Hz high-pass still takes 1% off at 5 Hz.
    let want = a / SQRT_2;
    assert!(
        close(m.contact_force_oscillation, want, 0.02 * want),
        "{:?} vs {want}",
        m.contact_force_oscillation
    );
    // A 0.28 N rms tremor is no instability.
    assert!(m.stable, "{m:?}");
}

#[test]
fn slow_force_changes_in_contact_are_not_oscillation() {
    // A 0.3 Hz press, well below the 2 Hz high-pass.
    let t = trace(10.0, |t| Sample {
        t,
        f_e: 5.0,
        f_m: -(5.0 + 3.0 * (2.0 * PI * 0.3 * t).sin()),
        ..Sample::default()
    });
    let osc = compute(&t).contact_force_oscillation.unwrap();
    assert!(osc < 0.05, "{osc}");
}

#[test]
fn growing_oscillation_is_unstable() {
    let t = trace(10.0, |t| {
        let f = 5.0 + 0.05 * (0.6 * t).exp() * (2.0 * PI * 8.0 * t).sin();
        Sample {
            t,
            f_e: f.max(0.0),
            f_m: -f,
            ..Sample::default()
        }
    });
    let m = compute(&t);
    assert!(!m.stable);
    assert!(!m.diverged);
    assert!(m.oscillation_rms_max.unwrap() > 5.0, "{m:?}");
}

#[test]
fn sustained_limit_cycle_is_unstable_but_one_impact_is_not() {
    let cycle = trace(6.0, |t| Sample {
        t,
        // 3.5 N rms at 4 Hz, for 6 s.
        f_m: -5.0 * (2.0 * PI * 4.0 * t).sin(),
        ..Sample::default()
    });
    assert!(!compute(&cycle).stable);

    let impact = trace(6.0, |t| Sample {
        t,
        f_m: if (2.0..2.02).contains(&t) { -10.0 } else { 0.0 },
        ..Sample::default()
    });
    let m = compute(&impact);
    assert!(m.stable, "{m:?}");
    assert!((m.max_master_force - 10.0).abs() < 1e-12);
}

#[test]
fn saturation_longer_than_50_ms_is_unstable() {
    let sat = |len: f64| {
        trace(3.0, move |t| Sample {
            t,
            f_m: if (1.0..1.0 + len).contains(&t) {
                -20.0
            } else {
                0.0
            },
            ..Sample::default()
        })
    };
    let long = compute(&sat(0.1));
    assert!(!long.stable);
    assert!(
        (long.saturation_max - 0.1).abs() < 2e-3,
        "{}",
        long.saturation_max
    );
    let short = compute(&sat(0.03));
    assert!(short.stable, "{short:?}");
}

#[test]
fn runaway_is_unstable() {
    let t = trace(2.0, |t| Sample {
        t,
        x_s: t * t,
        ..Sample::default()
    });
    let m = compute(&t);
    assert!(m.diverged && !m.stable);
}

/// Free motion at 0.1 m/s with 0.4 N master force and 2 mm lag, one contact
/// from 3 s to 5 s; large forces near the contact and while slow must not
/// count as free-space force.
fn free_then_contact() -> Trace {
    trace(8.0, |t| {
        let contact = (3.0..5.0).contains(&t);
        let near = (2.6..3.0).contains(&t) || (5.0..5.4).contains(&t);
        let slow = (6.5..7.0).contains(&t);
        Sample {
            t,
            x_m: 0.1 * t,
            x_s: 0.1 * t - 0.002,
            v_m: if slow { 0.01 } else { 0.1 },
            f_m: if contact {
                -8.0
            } else if near || slow {
                -10.0
            } else {
                0.4
            },
            f_e: if contact { 8.0 } else { 0.0 },
            x_env: if t < 5.0 { Some(0.3) } else { None },
            ..Sample::default()
        }
    })
}

#[test]
fn free_space_force_counts_only_free_motion_away_from_contact() {
    let m = compute(&free_then_contact());
    assert!(
        close(m.free_space_force_rms, 0.4, 1e-12),
        "{:?}",
        m.free_space_force_rms
    );
    assert!(
        close(m.position_error_rms, 0.002, 1e-12),
        "{:?}",
        m.position_error_rms
    );
    // 0 - 2.5 s, 5.5 - 6.5 s, 7.0 - 8.0 s.
    assert!(
        (m.free_space_samples as i64 - 4500).abs() <= 2,
        "{}",
        m.free_space_samples
    );
    assert_eq!(m.contacts, 1);
    assert_eq!(m.objects_removed, 1);
}

#[test]
fn impact_bounces_are_one_contact_and_a_second_touch_is_another() {
    let t = trace(6.0, |t| {
        let touching =
            (1.0..1.05).contains(&t) || (1.15..3.0).contains(&t) || (4.0..5.0).contains(&t);
        Sample {
            t,
            f_e: if touching { 5.0 } else { 0.0 },
            ..Sample::default()
        }
    });
    assert_eq!(compute(&t).contacts, 2);
}

#[test]
fn force_rate_is_the_largest_step_over_one_tick() {
    let t = trace(2.0, |t| Sample {
        t,
        f_m: if t >= 1.0 { -1.0 - t } else { -t },
        ..Sample::default()
    });
    let m = compute(&t);
    // 1 N over 1 ms on top of the 1 N/s ramp.
    assert!(
        (m.max_force_rate - 1001.0).abs() < 1.0,
        "{}",
        m.max_force_rate
    );
}

#[test]
fn run_facts_pass_through() {
    let mut t = free_then_contact();
    t.info.round_trip_delay = 0.15;
    t.info.frame_bytes_max_up = 27;
    t.info.frame_bytes_max_down = 31;
    t.info.frames_lost = 3;
    t.info.sim_time = 8.0;
    t.info.wall_time = 0.02;
    t.info.detection_events = vec![JumpEvent {
        t: 3.0,
        x_m: 0.305,
        x_s: 0.29,
    }];
    if let Some(last) = t.samples.last_mut() {
        last.detections = 1;
        last.removals = 1;
    }
    let m = compute(&t);
    assert_eq!((m.detections, m.removals), (1, 1));
    assert_eq!(
        (m.frame_bytes_max_up, m.frame_bytes_max_down, m.frames_lost),
        (27, 31, 3)
    );
    assert!((m.detection_lag[0] - 0.015).abs() < 1e-12);
    assert!(close(m.sim_speed, 400.0, 1e-9));
    assert_eq!(m.round_trip_delay, 0.15);
}

#[test]
fn metrics_without_samples_are_null_in_json() {
    // Free motion only: nothing in contact.
    let t = trace(3.0, |t| Sample {
        t,
        x_m: 0.1 * t,
        v_m: 0.1,
        ..Sample::default()
    });
    let m = compute(&t);
    let v = serde_json::to_value(&m).unwrap();
    for key in [
        "force_scale",
        "force_scale_hand",
        "contact_force_error_rms",
        "contact_force_oscillation",
        "felt_stiffness",
    ] {
        assert!(v[key].is_null(), "{key} = {}", v[key]);
    }
    for key in [
        "id",
        "architecture",
        "round_trip_delay",
        "stable",
        "free_space_force_rms",
        "position_error_rms",
        "detections",
        "removals",
        "max_master_force",
        "max_force_rate",
        "detection_lag",
        "frame_bytes_max_up",
        "frame_bytes_max_down",
        "frames_lost",
        "sim_speed",
        "model_energy_jumps",
        "model_energy_updates",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let back: Metrics = serde_json::from_value(v).unwrap();
    assert_eq!(back, m);
}

#[test]
fn csv_has_every_sample_field_and_reads_back_bit_exact() {
    // Users' scripts read these names.
    assert!(csv::header().starts_with("t_s,x_hand_ref_m,f_hand_N,x_m_m,"));
    // 25 columns of the 1-D trace, then the y and z of its 12 vectors, the
    // first true surface's offset and the slave's three surfaces (normal
    // and offset each).
    assert_eq!(csv::header().split(',').count(), 25 + 24 + 1 + 12);
    assert!(csv::header().contains(",f_cmd_y_N,f_cmd_z_N,true_offset_m,s0_nx,"));
    assert!(csv::header().ends_with(",s2_nz,s2_offset_m"));

    let mut s = free_then_contact().samples;
    s[10].x_hand_ref = f64::NAN;
    s[11].x_obj_master = Some(0.1 / 3.0);
    s[12].f_sensor = -1e-300;
    s[13].force_mode = true;
    s[13].watchdog = true;
    s[14].detections = u32::MAX;
    s[15].k_master = Some(603.0);
    s[15].jump_rendering = true;
    s[16].k_estimate = Some(1e-7 / 3.0);
    s[16].structure_changes = 7;
    let mut buf = Vec::new();
    csv::write(&mut buf, &s).unwrap();
    let back = csv::read(buf.as_slice()).unwrap();
    assert_eq!(back.len(), s.len());
    let a = serde_json::to_string(&s).unwrap();
    let b = serde_json::to_string(&back).unwrap();
    assert_eq!(a, b);
    assert!(back[10].x_hand_ref.is_nan());
    assert_eq!(
        back[11].x_obj_master.unwrap().to_bits(),
        (0.1f64 / 3.0).to_bits()
    );
}

#[test]
fn csv_reader_names_the_bad_column() {
    let mut buf = Vec::new();
    csv::write(&mut buf, &spring(600.0).samples[..2]).unwrap();
    let text = String::from_utf8(buf).unwrap().replacen(",0,", ",x,", 1);
    let e = csv::read(text.as_bytes()).unwrap_err().to_string();
    assert!(e.contains("line 2"), "{e}");
}

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("metrics-tests");
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// A model-mediated-looking run: approach, detection with the master
/// leading, pressing, removal, free motion.
fn mmt_like() -> Trace {
    let mut t = trace(6.0, |t| {
        let wall = 0.03;
        let x_m = 0.035 * (1.0 - (-t / 0.8).exp()) + 0.004 * (2.0 * PI * 0.3 * t).sin();
        let x_s = 0.035 * (1.0 - (-(t - 0.05).max(0.0) / 0.8).exp());
        let present = t < 4.0;
        let f_e = if present && x_s > wall {
            4000.0 * (x_s - wall)
        } else {
            0.0
        };
        let obj = (present && t > 1.4).then_some(wall);
        Sample {
            t,
            x_m,
            x_s: if present { x_s.min(wall + 0.001) } else { x_s },
            v_m: 0.03,
            f_m: -f_e,
            f_e,
            x_obj_slave: obj,
            x_obj_master: obj,
            x_env: present.then_some(wall),
            ..Sample::default()
        }
    });
    t.info.id = "mmt-like".into();
    t
}

#[test]
fn plot_is_a_png_of_the_stated_size() {
    let path = tmp("mmt-like.png");
    plot::plot_run(&path, &mmt_like()).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((w, h), (plot::WIDTH, plot::HEIGHT));
}

/// Metrics of the paper's scenarios as the claims need them: every claim
/// holds with these numbers.
fn paper_like() -> Vec<(String, Metrics)> {
    let base = compute(&Trace::default());
    let mk = |id: &str, f: &dyn Fn(&mut Metrics)| {
        let mut m = base.clone();
        m.id = id.into();
        m.stable = true;
        m.contacts = 1;
        m.detections = 1;
        f(&mut m);
        (id.to_string(), m)
    };
    vec![
        mk("fig2a", &|m| m.free_space_force_rms = Some(2.0)),
        mk("fig2b", &|m| m.force_scale = Some(0.1)),
        mk("fig2b-unstable", &|m| m.stable = false),
        mk("fig2c", &|m| {
            m.force_scale = Some(0.97);
            m.free_space_force_rms = Some(0.1);
            m.detection_lag = vec![0.005];
            m.removals = 1;
            m.objects_removed = 1;
        }),
        mk("fig2d", &|m| {
            m.force_scale = Some(0.9);
            m.free_space_force_rms = Some(0.2);
            m.detection_lag = vec![0.015];
            m.removals = 1;
            m.objects_removed = 1;
        }),
        mk("fig3a", &|m| {
            m.contact_force_error_rms = Some(0.5);
            m.contact_force_oscillation = Some(0.1);
        }),
        mk("fig3b", &|m| {
            m.contact_force_oscillation = Some(0.1);
            m.felt_stiffness = Some(580.0);
            m.true_stiffness = Some(600.0);
        }),
        mk("fig3c", &|m| {
            m.contact_force_error_rms = Some(0.9);
            m.contact_force_oscillation = Some(0.1);
        }),
        mk("fig3d", &|m| {
            m.contact_force_oscillation = Some(0.37);
            m.felt_stiffness = Some(450.0);
            m.true_stiffness = Some(600.0);
        }),
    ]
}

#[test]
fn claims_hold_on_numbers_that_satisfy_them() {
    let c = claims(&paper_like());
    assert_eq!(c.len(), 14);
    for claim in &c {
        assert!(claim.held, "{claim:?}");
    }
}

#[test]
fn claims_fail_on_numbers_that_break_them() {
    let mut r = paper_like();
    for (id, m) in r.iter_mut() {
        match id.as_str() {
            "fig2d" => m.force_scale = Some(0.8),
            "fig2c" => m.detections = 3,
            "fig3d" => m.contact_force_oscillation = Some(0.12),
            _ => {}
        }
    }
    let c = claims(&r);
    let not_held: Vec<&str> = c.iter().filter(|c| !c.held).map(|c| c.key).collect();
    assert_eq!(
        not_held,
        [
            "mmt-force-scale-150ms",
            "one-detection-per-contact",
            "soft-oscillation"
        ]
    );
}

#[test]
fn missing_scenarios_and_empty_metrics_are_not_held_and_say_why() {
    let mut r = paper_like();
    r.retain(|(id, _)| id != "fig3b");
    r[1].1.force_scale = None;
    let c = claims(&r);
    let pf = c.iter().find(|c| c.key == "pf-stable-alpha0.1").unwrap();
    assert!(!pf.held && pf.measured.contains("no samples"), "{pf:?}");
    let soft = c.iter().find(|c| c.key == "soft-oscillation").unwrap();
    assert!(!soft.held && soft.measured.contains("fig3b"), "{soft:?}");
}

#[test]
fn report_embeds_claims_metrics_definitions_and_plots() {
    let r = paper_like();
    let rep = Report {
        title: "t".into(),
        results: r.clone(),
        claims: claims(&r),
        plots: vec![("fig2c".into(), vec!["fig2c.png".into()])],
        ..Report::default()
    };
    let md = rep.to_markdown();
    assert!(md.contains("14 of 14 claims held"));
    assert!(md.contains("![fig2c](fig2c.png)"));
    assert!(md.contains("How `stable` is decided"));
    assert!(md.contains("`felt_stiffness`"));
    assert_eq!(md.matches("| fig3d |").count(), 2);
}

#[test]
fn comparison_table_lists_both_runs_and_the_difference() {
    let a = compute(&spring(600.0));
    let b = compute(&spring(500.0));
    let t = compare_table("lockstep", &a, "realtime", &b);
    assert!(t.starts_with("| metric | lockstep | realtime |"));
    let row = t
        .lines()
        .find(|l| l.starts_with("| `felt_stiffness` |"))
        .unwrap();
    assert!(
        row.contains("600.0000") && row.contains("500.0000") && row.contains("-100.0000"),
        "{row}"
    );
    assert!(t.contains("| `stable` | true | true | same |"), "{t}");
}

/// The hand held 10 mm inside a rendered model whose stiffness steps from
/// 300 to 600 N/m at 1 s (an update) and whose surface then moves 2 mm
/// toward the hand during a jump rendering at 2-2.5 s.
fn model_changes() -> Trace {
    let mut t = trace(3.0, |t| {
        let k = if t < 1.0 { 300.0 } else { 600.0 };
        let jump = (2.0..=2.5).contains(&t);
        let x_obj = 0.03 - 0.002 * ((t - 2.0) / 0.5).clamp(0.0, 1.0);
        Sample {
            t,
            x_m: 0.04,
            x_obj_master: Some(x_obj),
            k_master: Some(k),
            jump_rendering: jump,
            ..Sample::default()
        }
    });
    t.info.kp_m = 4000.0;
    t
}

#[test]
fn model_energy_is_the_work_of_the_model_changes_split_by_jump_rendering() {
    let m = compute(&model_changes());
    // Update: V = k d^2 / 2 at d = 10 mm goes from 0.015 J to 0.030 J.
    assert!((m.model_energy_updates - 0.015).abs() < 1e-9, "{m:?}");
    // Jump: the surface 2 mm nearer the hand, V from 0.030 J at 10 mm to
    // 600 * 0.012^2 / 2 = 0.0432 J.
    assert!((m.model_energy_jumps - 0.0132).abs() < 1e-9, "{m:?}");
}

/// Into the tilted surface (30 deg from `x` in x-z) and along it.
const INTO: [f64; 3] = [0.866_025_403_784_438_6, 0.0, -0.5];
const ALONG: [f64; 3] = [0.5, 0.0, 0.866_025_403_784_438_6];

/// `sample` with the hand at `depth_hand` and the proxy at `depth_proxy`
/// along [`INTO`] (m, from the origin), `slide` m along the surface.
fn in_3d(mut p: Sample, depth_hand: f64, depth_proxy: f64, slide: f64) -> Sample {
    let at = |d: f64| [0, 1, 2].map(|i| d * INTO[i] + slide * ALONG[i]);
    let (m, x) = (at(depth_hand), at(depth_proxy));
    (p.x_m, p.x_m_y, p.x_m_z) = (m[0], m[1], m[2]);
    (p.x_proxy, p.x_task_y, p.x_task_z) = (x[0], x[1], x[2]);
    p
}

#[test]
fn in_three_axes_the_model_does_the_same_work_on_a_tilted_surface() {
    // The stiffness step and the jump of `model_changes`, on a surface
    // tilted 30 deg, with the hand 5 cm along it: the spring's proxy puts
    // `F = -k depth` on the hand (`x_proxy = x_m - k depth / Kp_m`).
    let mut t = model_changes();
    for p in &mut t.samples {
        let (k, depth) = (p.k_master.unwrap(), p.x_m - p.x_obj_master.unwrap());
        *p = in_3d(*p, p.x_m, p.x_m - k * depth / 4000.0, 0.05);
    }
    let e = hil_sim::metrics::model_energy_3d(&t.samples, 4000.0);
    assert!((e.updates - 0.015).abs() < 1e-9, "{e:?}");
    assert!((e.jumps - 0.0132).abs() < 1e-9, "{e:?}");
}

#[test]
fn in_three_axes_a_fixed_wall_does_no_work_however_the_hand_moves() {
    // The hand pushes 0-8 mm into a wall 30 mm deep along INTO and slides
    // 10 cm along it, both at once and unevenly: the proxy stays on the
    // wall, the hand's work all goes into the proxy spring.
    let t = trace(2.0, |t| {
        let depth = 0.03 + 0.008 * (1.0 - (3.0 * t).cos()) / 2.0;
        let s = Sample {
            t,
            jump_rendering: t > 1.0,
            ..Sample::default()
        };
        in_3d(s, depth, 0.03, 0.1 * t * t / 4.0)
    });
    let e = hil_sim::metrics::model_energy_3d(&t.samples, 4000.0);
    assert!(e.jumps.abs() < 1e-12 && e.updates.abs() < 1e-12, "{e:?}");
}

#[test]
fn a_wall_is_the_proxy_spring_and_no_object_stores_nothing() {
    use hil_sim::metrics::rendered_energy;
    assert!((rendered_energy(0.04, Some(0.03), None, 4000.0) - 0.2).abs() < 1e-12);
    assert_eq!(rendered_energy(0.02, Some(0.03), Some(600.0), 4000.0), 0.0);
    assert_eq!(rendered_energy(0.04, None, Some(600.0), 4000.0), 0.0);
}

/// The stability bounds are the geometric means their doc derives from
/// the rig: each device's static friction and actuator limit.
#[test]
fn the_stability_bounds_follow_from_friction_and_actuator_limits() {
    use hil_sim::metrics::{STAB_MASTER_RMS, STAB_SLAVE_RMS};
    use hil_sim::plant::{MasterDeviceParams, SlaveArmParams};
    let bound = |f_s: f64, f_lim: f64| (f_s * f_lim / 2.0).sqrt();
    let master = MasterDeviceParams::<f64>::default();
    let f_max = protocol::defaults::MASTER_F_MAX.to_si();
    let arm = SlaveArmParams::default();
    assert!((STAB_MASTER_RMS - bound(master.friction_static, f_max)).abs() < 1e-6);
    assert!((STAB_SLAVE_RMS - bound(arm.friction_static, arm.force_limit)).abs() < 1e-6);
}

#[test]
fn impact_speed_is_the_arm_speed_on_reaching_the_detected_contact() {
    // The arm slows from 0.3 m/s at 0.1 m/s^2 and meets a contact at 1 s
    // (at 0.2 m/s); the slave detects it 20 ms later. The actuator sits at
    // its 100 N limit from 0.5 s for 30 ms, and at 97 N (below 98%) later.
    let m = compute(&trace(2.0, |t| Sample {
        t,
        v_s: if t < 1.0 { 0.3 - 0.1 * t } else { 0.0 },
        f_e: if t >= 1.0 { 5.0 } else { 0.0 },
        detections: u32::from(t >= 1.02),
        f_cmd: if (0.5..0.53).contains(&t) {
            -100.0
        } else if (1.5..1.6).contains(&t) {
            97.0
        } else {
            0.0
        },
        ..Sample::default()
    }));
    assert!(close(m.impact_speed, 0.2, 1e-3), "{:?}", m.impact_speed);
    assert!(
        (m.actuator_saturated_time - 0.03).abs() < 1.5e-3,
        "{}",
        m.actuator_saturated_time
    );
    let none = compute(&trace(1.0, |t| Sample {
        t,
        v_s: 0.1,
        ..Sample::default()
    }));
    assert_eq!(none.impact_speed, None, "no detection, no impact");
    assert_eq!(none.actuator_saturated_time, 0.0);
}
