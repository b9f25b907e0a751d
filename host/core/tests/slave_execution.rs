//! Physical claims of task execution on the slave (paper 2.5, 4.3, and the
//! baselines of 5.2), measured on the same simulated plants and shipped
//! master firmware as the model-estimation claims (rig in `physics`).

use firmware::BoardConfig;
use plant::friction_step;
use protocol::Architecture;
use slave_core::config::Config;
use slave_core::slave::{Jump, MasterSample, Mode, SlaveCore, SlaveInput};

mod physics;
use physics::*;

#[test]
fn grey_zone_switch_matches_the_inequality() {
    // Paper 2.5: force mode iff F_task > K_task (x_obj - x_task - dx0).
    let cfg = Config::default();
    let mut core = SlaveCore::new(&cfg);
    let contact = |core: &mut SlaveCore, m: Option<MasterSample>| {
        core.step(&SlaveInput {
            t: 0.0,
            dt: DT,
            master: m,
            x_s: WALL,
            v_s: 0.0,
            f_sensor: 5.0,
        })
    };
    // No object: never force mode, whatever the task.
    let m = MasterSample {
        x_task: WALL,
        f_task: 100.0,
        ..Default::default()
    };
    let out = core.step(&SlaveInput {
        t: 0.0,
        dt: DT,
        master: Some(m),
        x_s: 0.0,
        v_s: 0.0,
        f_sensor: 0.0,
    });
    assert!(!out.force_mode && out.model.x_obj().is_none());
    // In contact at x_s = WALL until the filtered force has settled.
    for _ in 0..100 {
        contact(&mut core, Some(m));
    }
    assert_eq!(contact(&mut core, Some(m)).model.x_obj(), Some(WALL));
    let mut checked = 0;
    for i in -40..=40 {
        let x_task = WALL + i as f64 * 0.25e-3;
        let boundary = cfg.k_task * (WALL - x_task - cfg.dx0);
        for df in [-1.0, -1e-9, 1e-9, 1.0, 5.0] {
            let f_task = (boundary + df).max(0.0);
            let out = contact(
                &mut core,
                Some(MasterSample {
                    x_task,
                    f_task,
                    ..Default::default()
                }),
            );
            assert_eq!(out.model.x_obj(), Some(WALL));
            assert_eq!(
                out.force_mode,
                f_task > boundary,
                "x_task {x_task} F_task {f_task} boundary {boundary}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 405);
}

#[test]
fn force_mode_holds_f_task_on_a_stiff_wall() {
    // Light contact (3 N), then the task force steps to 10 N at 2 s.
    let cfg = Config::default();
    let mut slave = Slave::wall(WALL, None, 6);
    let k_flex = slave.arm.params.tool_stiffness;
    let mut master = Master::new(&cfg);
    let recs = run(&cfg, &mut slave, 4.0, |t, last| {
        let x = move_to(t, 0.0, 1.5, 0.0, WALL + 0.0015);
        let x = if t < 2.0 {
            x
        } else {
            pushing(&cfg, 10.0, last, x)
        };
        master.follow(x, last)
    });
    assert!(recs.iter().filter(|r| r.t >= 2.0).all(|r| r.out.force_mode));
    let f0 = recs.iter().find(|r| r.t >= 2.0).unwrap().f_env;
    let rise = recs
        .iter()
        .find(|r| r.t >= 2.0 && r.f_env >= f0 + 0.632 * (10.0 - f0))
        .unwrap()
        .t
        - 2.0;
    let peak = recs.iter().map(|r| r.f_env).fold(0.0, f64::max);
    let w: Vec<f64> = recs.iter().filter(|r| r.t > 3.0).map(|r| r.f_env).collect();
    let mean = w.iter().sum::<f64>() / w.len() as f64;
    let sd = (w.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / w.len() as f64).sqrt();
    // On a stiff wall the admittance mass m_d rides on the wrist's
    // flexibility: a quarter period of that mode, not m_d/G_v, sets the rise.
    let quarter = std::f64::consts::FRAC_PI_2 * (cfg.m_d / k_flex).sqrt();
    println!(
        "force step {f0:.2} -> 10 N: 63% rise {:.1} ms (m_d/G_v = {:.0} ms, quarter period of \
         m_d on the wrist {:.1} ms), peak {peak:.2} N, held {mean:.3} N +- {sd:.3} N",
        rise * 1e3,
        cfg.m_d / cfg.g_v * 1e3,
        quarter * 1e3
    );
    // Friction compensation leaves a dead band where e + 3 tanh(e/0.5) < 3 N
    // (|e| < 0.56 N): the held force is within it, steady.
    assert!((mean - 10.0).abs() < 0.56, "{mean}");
    assert!(sd < 0.05, "{sd}");
    assert!(rise > 0.5 * quarter && rise < 1.2 * quarter, "{rise}");
}

#[test]
fn force_mode_moves_with_the_admittance_time_constant() {
    // Pushing the sliding object: m dv/dt + G_v v = F_task - F_obj with m
    // the moving mass (arm + tool + object) and friction compensated, so v
    // rises to (8 - 6)/G_v with time constant m/G_v.
    let cfg = Config::default();
    let (recs, mass) = push_sliding(&cfg, 3, 4.0);
    let v_end = recs
        .iter()
        .filter(|r| r.t > 3.5)
        .map(|r| r.v_a)
        .sum::<f64>()
        / 500.0;
    let t63 = recs
        .iter()
        .find(|r| r.t >= 2.0 && r.v_a >= 0.632 * v_end)
        .unwrap()
        .t
        - 2.0;
    let tau = mass / cfg.g_v;
    println!(
        "force mode on a 6 N sliding object, F_task 8 N: v -> {:.1} mm/s (ideal {:.1}), \
         63% at {:.0} ms (m/G_v = {:.0} ms)",
        v_end * 1e3,
        2.0 / cfg.g_v * 1e3,
        t63 * 1e3,
        tau * 1e3
    );
    assert!((v_end / (2.0 / cfg.g_v) - 1.0).abs() < 0.15, "{v_end}");
    assert!((t63 / tau - 1.0).abs() < 0.2, "{t63}");
}

fn mode_switches(recs: &[Rec]) -> Vec<f64> {
    recs.windows(2)
        .filter(|w| w[0].out.mode != w[1].out.mode)
        .map(|w| w[1].t)
        .collect()
}

#[test]
fn mode_switches_never_step_the_force_command() {
    let bumpless = press_wall(&Config::default(), 8, 4.0, Some(2.5));
    let abrupt = press_wall(&with_cfg(|c| c.t_switch = 0.001), 8, 4.0, Some(2.5));
    let worst = |recs: &[Rec]| {
        mode_switches(recs)
            .iter()
            .map(|&t| max_step_in(recs, t - 0.002, t + 0.03))
            .fold(0.0, f64::max)
    };
    let (smooth, hard) = (worst(&bumpless), worst(&abrupt));
    let overall = max_step_in(&bumpless, 0.0, 4.0);
    println!(
        "{} mode switches: largest f_cmd change per tick near a switch {smooth:.3} N \
         (without the bumpless hand-over {hard:.3} N), over the whole run {overall:.3} N",
        mode_switches(&bumpless).len()
    );
    assert!(mode_switches(&bumpless).len() >= 2);
    assert!(smooth < 1.0, "{smooth}");
    assert!(hard > 3.0 * smooth, "{hard}");
}

#[test]
fn link_loss_holds_the_arm_without_a_step() {
    let cfg = Config::default();
    let mut slave = Slave::wall(1.0, None, 9);
    let mut master = Master::new(&cfg);
    let recs = run(&cfg, &mut slave, 3.0, |t, last| {
        // The link is down both ways from 1.0 s to 1.5 s.
        let up = !(1.0..1.5).contains(&t);
        let rx = last.filter(|_| up).map(|r| master.host_packet(r));
        let task = master.tick(move_to(t, 0.0, 2.0, 0.0, 0.1), rx);
        task.filter(|_| up)
    });
    let down = recs.iter().find(|r| r.t >= 1.0).unwrap();
    let held: Vec<&Rec> = recs.iter().filter(|r| r.t > 1.3 && r.t < 1.5).collect();
    let drift = held
        .iter()
        .map(|r| (r.x_a - down.out.x_cmd).abs())
        .fold(0.0, f64::max);
    let step = max_step_in(&recs, 0.99, 2.0);
    println!(
        "link down at 1.0 s moving at {:.0} mm/s: held within {:.2} mm of {:.1} mm, \
         largest f_cmd change {step:.3} N/tick",
        recs[999].v_a * 1e3,
        drift * 1e3,
        down.out.x_cmd * 1e3
    );
    assert_eq!(down.out.mode, Mode::Hold);
    assert!(held.iter().all(|r| r.out.mode == Mode::Hold));
    assert!(drift < 2e-3, "{drift}");
    assert!(step < 1.0, "{step}");
    assert_eq!(
        recs.last().unwrap().out.jump_epoch,
        0,
        "no jump in free space"
    );
    // Back on the task after the glide.
    let end = recs.last().unwrap();
    assert!((end.out.x_cmd - end.task.unwrap().x_task).abs() < 1e-12);
    assert!((end.x_a - 0.1).abs() < 2e-3, "{}", end.x_a);
}

#[test]
fn position_force_slave_tracks_the_master_position() {
    let cfg = with_cfg(|c| c.architecture = Architecture::PositionForce);
    let mut slave = Slave::wall(1.0, None, 11);
    let mut master = Master::new(&cfg);
    let recs = run(&cfg, &mut slave, 3.0, |t, last| {
        master.follow(move_to(t, 0.0, 1.5, 0.0, 0.08), last)
    });
    let end = recs.last().unwrap();
    // Stiction band of a PD: 3 N / Kp_s = 1.5 mm.
    println!(
        "position-force: error at rest {:.3} mm",
        (end.x_a - 0.08) * 1e3
    );
    assert!((end.x_a - 0.08).abs() <= 3.0 / cfg.kp_s + 1e-4);
    assert!(recs.iter().all(|r| !r.out.force_mode));
}

#[test]
fn position_position_defaults_are_stable_with_a_light_master() {
    // The firmware couples a 0.4 kg device with 1 N friction to the slave
    // under kp_pp, kv_pp (its joint force limit raised to the board's 20 N
    // force limit: this linear joint has no lever); the hand holds the
    // device through a 200 N/m, 5 Ns/m grip and steps 5 cm. The coupled
    // pair must settle together.
    let cfg = with_cfg(|c| c.architecture = Architecture::PositionPosition);
    let board = BoardConfig {
        torque_limit: [20.0; 3],
        ..BoardConfig::default()
    };
    let mut master = Master::on(&cfg, &board);
    let mut slave = Slave::wall(1.0, None, 12);
    let (mut x_m, mut v_m) = (0.0f64, 0.0f64);
    let mut device = Vec::new();
    let recs = run(&cfg, &mut slave, 4.0, |_, last| {
        let task = master.follow(x_m, last);
        // The grip and the core's force move the device over this tick.
        let f_hand = 200.0 * (0.05 - x_m) - 5.0 * v_m;
        v_m = friction_step(v_m, f_hand + master.f_m, 0.4, DT, 1.0, 1.0);
        x_m += DT * v_m;
        device.push((x_m, v_m));
        task
    });
    let peak_late = recs
        .iter()
        .zip(&device)
        .filter(|(r, _)| r.t > 3.0)
        .map(|(r, &(x, v))| (x - r.x_a).abs().max(v.abs() * 0.1))
        .fold(0.0, f64::max);
    let x_end = recs.last().unwrap().x_a;
    println!(
        "position-position: after 3 s |x_m - x_s| and |v_m|/10 stay below {:.3} mm; slave at {:.1} mm",
        peak_late * 1e3,
        x_end * 1e3
    );
    assert!(peak_late < 2e-3, "{peak_late}");
    assert!(x_end > 0.02, "the slave followed ({x_end})");
}

#[test]
fn detection_force_offset_keeps_the_arm_pressing() {
    // Paper 4.3: at a detection F_e is about F_threshold while F_task is
    // still zero, so the force law starts by pulling the arm back; the
    // optional offset (F_e - F_task, faded over t_fade) prevents that.
    let least_push = |on: bool| {
        let cfg = with_cfg(|c| c.detection_force_offset = on);
        let recs = press_wall(&cfg, 1, 2.0, None);
        let td = jump_times(&recs, Jump::Detection)[0];
        let least = recs
            .iter()
            .filter(|r| r.t >= td && r.t < td + 0.1)
            .map(|r| r.out.f_cmd)
            .fold(f64::MAX, f64::min);
        assert_eq!(recs.last().unwrap().out.detections, 1);
        (least, max_step_in(&recs, td - 0.01, td + 0.3))
    };
    let (off, off_step) = least_push(false);
    let (on, on_step) = least_push(true);
    println!(
        "least f_cmd in the 100 ms after detection: {off:.2} N without the offset, {on:.2} N \
         with it (largest change per tick {off_step:.3} / {on_step:.3} N)"
    );
    assert!(off < 0.0, "{off}");
    assert!(on > 0.0, "{on}");
    assert!(on_step < 1.0, "{on_step}");
}
