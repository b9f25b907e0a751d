//! Physical claims of model estimation on the slave (paper 2.2, 4.1, and
//! the isolation of jumps, paper section 4), each measured on the
//! simulated plants of the `plant` crate (the ones hil-sim runs): a 7 kg
//! arm with 3 N Coulomb friction and stiction, a 0.3 kg tool on a flexible
//! wrist (5000 N/m: 2 mm at 10 N), a wrist force sensor with seeded
//! Gaussian noise, and a hard wall, a sliding object or an object that
//! vanishes. The task stream comes from the shipped master firmware
//! ([`MasterCore`]) on a 1-DOF device the hand holds, linked to the slave
//! core with no delay unless a test adds one (rig in `physics`).

use plant::{Gaussian, SlaveArmParams};
use protocol::HostToMaster;
use slave_core::config::Config;
use slave_core::model::ObjectModel;
use slave_core::slave::{Jump, MasterSample, Mode, SlaveCore, SlaveInput};

mod physics;
use physics::*;

#[test]
fn detection_happens_exactly_once_on_first_contact() {
    let cfg = Config::default();
    for seed in 1..=3 {
        let recs = press_wall(&cfg, seed, 3.0, None);
        let det = jump_times(&recs, Jump::Detection);
        assert_eq!(det.len(), 1, "seed {seed}: detections at {det:?}");
        assert!(jump_times(&recs, Jump::Removal).is_empty());
        let touch = recs.iter().find(|r| r.f_env > 0.0).unwrap().t;
        let lag = det[0] - touch;
        let at = recs.iter().find(|r| r.t == det[0]).unwrap();
        let end = recs.last().unwrap();
        println!(
            "seed {seed}: touch {touch:.3} s, detected {:.1} ms later at x_s - wall = {:.2} mm; \
             final model - x_s = {:.3} mm, epoch {}",
            lag * 1e3,
            (at.out.model.x_obj().unwrap() - WALL) * 1e3,
            (end.out.model.x_obj().unwrap() - end.x_a) * 1e3,
            end.out.jump_epoch
        );
        // Within the 1 N threshold plus the 50 Hz filter's lag of first contact.
        assert!((0.0..0.02).contains(&lag), "detection {lag} s after touch");
        // The arm is at most dx0 (its flexibility) past the surface.
        let x_det = at.out.model.x_obj().unwrap();
        assert!(x_det >= WALL && x_det < WALL + cfg.dx0, "{x_det}");
        assert_eq!(end.out.jump_epoch, 1);
        // The model has converged onto the arm position at rest.
        assert!((end.out.model.x_obj().unwrap() - end.x_a).abs() < 1e-5);
    }
}

#[test]
fn model_follows_a_sliding_object_with_lag_v_over_lambda() {
    let cfg = Config::default();
    let (recs, _) = push_sliding(&cfg, 4, 3.6);
    let w: Vec<&Rec> = recs.iter().filter(|r| r.t > 3.2).collect();
    let n = w.len() as f64;
    let lag = w
        .iter()
        .map(|r| r.x_a - r.out.model.x_obj().unwrap())
        .sum::<f64>()
        / n;
    let v = w.iter().map(|r| r.v_a).sum::<f64>() / n;
    let expected = v / cfg.lambda();
    println!(
        "sliding at {:.1} mm/s: model lag {:.3} mm, v/lambda {:.3} mm",
        v * 1e3,
        lag * 1e3,
        expected * 1e3
    );
    assert!(v > 0.05, "the object slides ({v} m/s)");
    assert!((lag / expected - 1.0).abs() < 0.05, "{lag} vs {expected}");
    let last = recs.last().unwrap().out;
    assert_eq!((last.detections, last.removals), (1, 0));
}

#[test]
fn model_adjustment_is_a_10_hz_low_pass() {
    // Arm in contact (5 N) moving 1 mm peak about 5 cm: x_obj is x_s through
    // a first-order low-pass of 10 Hz (paper eq. 2).
    let cfg = Config::default();
    for (f, gain, phase) in [
        (10.0, std::f64::consts::FRAC_1_SQRT_2, -45.0),
        (1.0, 0.995, -5.71),
    ] {
        let mut core = SlaveCore::new(&cfg);
        let (mut s, mut c, mut n) = (0.0, 0.0, 0.0);
        let w = 2.0 * std::f64::consts::PI * f;
        for i in 0..3000 {
            let t = i as f64 * DT;
            let out = core.step(&SlaveInput {
                t,
                dt: DT,
                master: None,
                x_s: WALL + 1e-3 * (w * t).sin(),
                v_s: 0.0,
                f_sensor: 5.0,
            });
            if t >= 1.0 {
                let y = out.model.x_obj().unwrap() - WALL;
                s += y * (w * t).sin();
                c += y * (w * t).cos();
                n += 1.0;
            }
        }
        let (s, c) = (2.0 * s / n / 1e-3, 2.0 * c / n / 1e-3);
        let g = s.hypot(c);
        let ph = c.atan2(s).to_degrees();
        println!("{f} Hz: gain {g:.4} (ideal {gain}), phase {ph:.2} deg (ideal {phase})");
        assert!((g - gain).abs() < 0.01, "{g}");
        // The 1 kHz sampling adds half a period of delay: 1.8 deg at 10 Hz.
        assert!((ph - phase).abs() < 2.5, "{ph}");
    }
}

#[test]
fn removal_fires_once_when_the_object_goes() {
    let cfg = Config::default();
    let t_rm = 2.5;
    let recs = press_wall(&cfg, 5, 4.5, Some(t_rm));
    let rem = jump_times(&recs, Jump::Removal);
    assert_eq!(rem.len(), 1, "removals at {rem:?}");
    assert_eq!(jump_times(&recs, Jump::Detection).len(), 1);
    let i = recs.iter().position(|r| r.t == rem[0]).unwrap();
    let (before, at) = (&recs[i - 1], &recs[i]);
    let x_obj = before.out.model.x_obj().unwrap();
    let x_s = before.x_a;
    println!(
        "object gone at {t_rm} s, removal {:.1} ms later, arm {:.2} mm past the model",
        (rem[0] - t_rm) * 1e3,
        (x_s - x_obj) * 1e3
    );
    assert!(rem[0] > t_rm);
    // Paper 4.3: the position command starts where the arm is, then fades
    // back to the task over t_fade.
    assert_eq!(at.out.mode, Mode::Position);
    let task = at.task.unwrap();
    assert!(
        (at.out.x_cmd - recs[i - 1].x_a).abs() < 2e-4,
        "{}",
        at.out.x_cmd
    );
    let faded = recs
        .iter()
        .find(|r| r.t >= rem[0] + cfg.t_fade + 0.01)
        .unwrap();
    assert!((faded.out.x_cmd - faded.task.unwrap().x_task).abs() < 1e-12);
    let step = max_step_in(&recs, rem[0] - 0.01, rem[0] + 0.5);
    println!(
        "removal: x_cmd - x_task {:.2} mm at the jump, largest f_cmd change {step:.3} N/tick",
        (at.out.x_cmd - task.x_task) * 1e3
    );
    assert!(step < 1.0, "{step} N in one tick");
    // The arm comes to rest at the hand (the master has faded the model out).
    let end = recs.last().unwrap();
    assert_eq!(end.out.model, ObjectModel::NoObject);
    assert!(
        (end.x_a - end.task.unwrap().x_m).abs() < 2e-3,
        "{}",
        end.x_a
    );
}

#[test]
fn sensor_noise_does_not_escalate_jumps() {
    // 0.2 N rms noise on the wrist sensor, five seeds, contact, press and
    // removal: one detection and one removal each.
    let cfg = Config::default();
    for seed in 10..15 {
        let recs = press_wall(&cfg, seed, 4.0, Some(2.5));
        let last = recs.last().unwrap().out;
        assert_eq!(
            (last.detections, last.removals),
            (1, 1),
            "seed {seed}: epoch {}",
            last.jump_epoch
        );
    }
}

/// The paper's plain threshold detector (eq. 1): no hysteresis, no noise
/// margin, no compensation of the tool's inertia, and jumps without a
/// confirmation time.
fn plain_detector(c: &mut Config) {
    c.contact_release = 1.0;
    c.contact_noise_sigmas = 0.0;
    c.tool_mass = 0.0;
    c.removal_confirm_ms = 0.0;
    c.redetect_confirm_ms = 0.0;
}

fn contact_toggles(cfg: &Config, f_mean: f64, seed: u64) -> usize {
    let mut noise = Gaussian::new(seed);
    let noise_rms = arm_params().sensor_noise;
    let mut core = SlaveCore::new(cfg);
    let mut last = None;
    let mut toggles = 0;
    for i in 0..2000 {
        let out = core.step(&SlaveInput {
            t: i as f64 * DT,
            dt: DT,
            master: None,
            x_s: WALL,
            v_s: 0.0,
            f_sensor: f_mean + noise_rms * noise.sample(),
        });
        if last.is_some_and(|l| l != out.in_contact) {
            toggles += 1;
        }
        last = Some(out.in_contact);
    }
    toggles
}

#[test]
fn the_force_filter_is_what_stops_the_detector_chattering() {
    // Tool resting on the object at 1.3 N, 0.2 N rms noise, for 2 s, with
    // the paper's plain threshold detector (eq. 1: no hysteresis, no noise
    // margin); then the raw signal with the default detector, whose
    // hysteresis alone also holds the contact.
    let plain = plain_detector;
    let filtered = contact_toggles(&with_cfg(plain), 1.3, 7);
    let raw = contact_toggles(
        &with_cfg(|c| {
            plain(c);
            c.force_lpf = false;
        }),
        1.3,
        7,
    );
    let raw_hysteresis = contact_toggles(&with_cfg(|c| c.force_lpf = false), 1.3, 7);
    println!(
        "contact state changes in 2 s at 1.3 N: plain raw {raw}, plain 50 Hz filtered \
         {filtered}, raw with hysteresis {raw_hysteresis}"
    );
    assert!(raw > 100, "{raw}");
    assert!(filtered <= 2, "{filtered}");
    assert!(raw_hysteresis <= 2, "{raw_hysteresis}");
}

#[test]
fn a_ringing_tool_needs_the_filter_below_its_ringing() {
    // With a lightly damped tool (damping ratio 0.13 at 20 Hz) the sudden
    // release at a removal rings the wrist by +-2.5 N; what passes the
    // filter reads as contact and re-detects. Escalated runs out of 10
    // seeds with the paper's plain detector, for the raw signal, the
    // default 50 Hz and a 20 Hz filter; then the raw signal with the
    // default detector (hysteresis, noise margin, tool inertia taken off,
    // confirmation times), which holds without the filter.
    let escalated = |cfg: Config| {
        (0..10)
            .filter(|&seed| {
                let arm = SlaveArmParams {
                    tool_damping: 10.0,
                    ..arm_params()
                };
                let mut slave = Slave::new(arm, &[wall(WALL, Some(2.5))], seed);
                let mut master = Master::new(&cfg);
                let recs = run(&cfg, &mut slave, 3.0, |t, last| {
                    master.follow(move_to(t, 0.0, 1.5, 0.0, WALL + 0.0045), last)
                });
                let l = recs.last().unwrap().out;
                (l.detections, l.removals) != (1, 1)
            })
            .count()
    };
    let raw = escalated(with_cfg(|c| {
        plain_detector(c);
        c.force_lpf = false;
    }));
    let at_50 = escalated(with_cfg(plain_detector));
    let at_20 = escalated(with_cfg(|c| {
        plain_detector(c);
        c.force_lpf_hz = 20.0;
    }));
    let robust_raw = escalated(with_cfg(|c| c.force_lpf = false));
    println!(
        "ringing tool, runs with extra jumps of 10, plain detector: raw {raw}, 50 Hz {at_50}, \
         20 Hz {at_20}; default detector on the raw signal {robust_raw}"
    );
    assert!(raw > at_50, "{raw} vs {at_50}");
    assert_eq!(at_20, 0);
    assert_eq!(robust_raw, 0);
}

#[test]
fn jumps_stay_isolated_with_a_150_ms_round_trip() {
    // The paper's delayed experiment (75 ms each way): the slave sees the
    // task 75 ms late and the master the model 75 ms late. Touch, press,
    // removal: still exactly one detection and one removal.
    use std::collections::VecDeque;
    const DELAY: usize = 75;
    for seed in 20..23 {
        let cfg = Config::default();
        let mut slave = Slave::wall(WALL, Some(4.5), seed);
        let mut master = Master::new(&cfg);
        let mut up: VecDeque<Option<MasterSample>> = VecDeque::new();
        let mut down: VecDeque<HostToMaster> = VecDeque::new();
        let recs = run(&cfg, &mut slave, 5.5, |t, last| {
            down.extend(last.map(|r| master.host_packet(r)));
            let rx = (down.len() > DELAY).then(|| down.pop_front().unwrap());
            let x_hand = move_to(t, 0.0, 2.0, 0.0, WALL + 0.0045);
            up.push_back(master.tick(x_hand, rx));
            if up.len() > DELAY {
                up.pop_front().flatten()
            } else {
                None
            }
        });
        let det = jump_times(&recs, Jump::Detection);
        let rem = jump_times(&recs, Jump::Removal);
        let at = recs.iter().find(|r| r.t == det[0]).unwrap();
        let lead = move_to(at.t, 0.0, 2.0, 0.0, WALL + 0.0045) - at.x_a;
        println!(
            "seed {seed}, 150 ms round trip: detection at {:.3} s (master {:.1} mm ahead), \
             removal at {:.3} s",
            det[0],
            lead * 1e3,
            rem.first().copied().unwrap_or(f64::NAN)
        );
        assert_eq!((det.len(), rem.len()), (1, 1), "{det:?} {rem:?}");
    }
}
