//! Physical claims of the spring model on the master (`Model::Spring`,
//! beyond the paper's walls), each measured on the fixed-point core: the stiffness the hand
//! feels, a force that never steps on a stiffness or structure change, and
//! updates that never add energy to the rendered spring.

use firmware::master::{MasterCore, TickInput};
use firmware::{Axis, BoardConfig, Linear1Dof};
use protocol::defaults::MASTER_PARAMS;
use protocol::{
    Architecture, Hello, HostToMaster, Model, Packet, Pos, SpringStiffness, PROTOCOL_VERSION,
};
use protocol::{Feedback, Structure, Surface};

/// Kp_m of the default parameters, N/m.
const KP: f64 = 4000.0;
/// Surface of every object here, m.
const X_OBJ: f64 = 0.010;

/// A 1-DOF core (1 count = 1 nm) and a clock.
struct Bench {
    core: MasterCore<Linear1Dof>,
    now: u32,
    seq: u16,
    x_nm: i32,
}

fn spring(k: f64) -> Structure {
    Structure::Spring {
        k: SpringStiffness::from_si(k),
    }
}

fn wall() -> Structure {
    Structure::Wall
}

impl Bench {
    fn new() -> Self {
        let cfg = BoardConfig::default();
        let mut b = Self {
            core: MasterCore::new(&cfg, Linear1Dof::new(Axis::Y, 1)),
            now: 0,
            seq: 0,
            x_nm: 0,
        };
        b.rx(Some(Packet::Hello(Hello {
            version: PROTOCOL_VERSION,
            architecture: Architecture::ModelMediated,
            params: MASTER_PARAMS,
        })));
        b
    }

    fn rx(&mut self, p: Option<Packet>) {
        self.now = self.now.wrapping_add(1000);
        self.core.tick(&TickInput {
            now_us: self.now,
            encoders: [self.x_nm, 0, 0],
            rx: p.map(Ok),
        });
    }

    /// One tick with the hand at `x_m` (m) and a host packet of `model`.
    fn tick(&mut self, x_m: f64, model: Structure, epoch: u8) {
        self.x_nm = (x_m * 1e9).round() as i32;
        self.seq = self.seq.wrapping_add(1);
        self.rx(Some(Packet::HostToMaster(HostToMaster {
            seq: self.seq,
            t_echo_us: self.now,
            feedback: Feedback::Model(Model::single(
                Some(Surface::along_x(Pos::from_si(X_OBJ), model)),
                epoch,
            )),
        })));
    }

    /// Past the session's fade-in and the detection move.
    fn settle(&mut self, x_m: f64, model: Structure, epoch: u8) {
        for _ in 0..800 {
            self.tick(x_m, model, epoch);
        }
    }

    /// Force pushing the hand back, N (`>= 0`).
    fn push(&self) -> f64 {
        -self.core.telemetry().f_m_un as f64 * 1e-6
    }

    /// Energy stored in the rendered object with the hand at `x_m` (m), J.
    fn stored(&self, x_m: f64) -> f64 {
        let t = self.core.telemetry();
        let k = t.k_model_q16.map_or(KP, |k| k as f64 / 65536.0 * 1e3);
        let d = t.x_obj_nm.map_or(0.0, |o| (x_m - o as f64 * 1e-9).max(0.0));
        0.5 * k * d * d
    }
}

/// Least-squares slope of `y` against `x`.
fn slope(xy: &[(f64, f64)]) -> f64 {
    let n = xy.len() as f64;
    let (mx, my) = xy
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let sxy: f64 = xy.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = xy.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

#[test]
fn a_600_n_per_m_spring_feels_600_n_per_m_and_its_task_is_the_springs() {
    let mut b = Bench::new();
    b.settle(0.009, spring(600.0), 1);
    let mut samples = vec![];
    let mut worst_task = 0.0f64;
    for k in 0..2000 {
        let x = X_OBJ + 0.006 * (0.5 - 0.5 * (k as f64 * 0.004).cos());
        b.tick(x, spring(600.0), 1);
        let t = b.core.telemetry();
        samples.push((x, b.push()));
        // Paper 2.4: F_task = k (x_m - x_obj), x_task = x_m - F_task / Kp.
        let f_spring = 600.0 * (x - X_OBJ);
        worst_task = worst_task
            .max((t.f_task_un as f64 * 1e-6 - f_spring).abs())
            .max(KP * (x - f_spring / KP - t.x_proxy_nm as f64 * 1e-9).abs());
        assert_eq!(t.model_stiffness(), Some(SpringStiffness::from_raw(600)));
        assert!(!t.jump_in_progress());
    }
    let k = slope(&samples);
    println!("felt stiffness {k:.2} N/m, worst task error {worst_task:.5} N");
    assert!((k - 600.0).abs() < 0.02 * 600.0, "felt {k} N/m");
    assert!(worst_task < 1e-3, "task off the spring by {worst_task} N");
}

#[test]
fn a_stiffness_increase_keeps_the_force_and_then_feels_the_new_stiffness() {
    let mut b = Bench::new();
    let x0 = X_OBJ + 0.004;
    b.settle(x0, spring(600.0), 1);
    let before = b.push();
    b.tick(x0, spring(900.0), 1);
    let step = (b.push() - before).abs();
    assert_eq!(
        b.core.telemetry().model_stiffness().map(|k| k.raw()),
        Some(900)
    );
    let mut samples = vec![];
    for k in 0..500 {
        let x = x0 + 0.002 * (k as f64 * 0.01).sin();
        b.tick(x, spring(900.0), 1);
        samples.push((x, b.push()));
    }
    let k = slope(&samples);
    println!("force {before:.4} N, step {step:.6} N at the increase; then felt {k:.1} N/m");
    assert!(
        before > 2.3 && step < 1e-3,
        "stepped {step} N from {before} N"
    );
    assert!((k - 900.0).abs() < 0.02 * 900.0, "felt {k} N/m");
}

#[test]
fn a_stiffness_decrease_is_ramped_over_t_fade() {
    let mut b = Bench::new();
    let x0 = X_OBJ + 0.004;
    b.settle(x0, spring(900.0), 1);
    let (from, to) = (b.push(), 300.0 * 0.004);
    let t_fade = MASTER_PARAMS.t_fade.to_si();
    let ticks = (t_fade * 1e3).round() as usize;
    let mut max_step = 0.0f64;
    let mut prev = from;
    let mut at_half = 0.0;
    for i in 1..=ticks + 50 {
        b.tick(x0, spring(300.0), 1);
        max_step = max_step.max((b.push() - prev).abs());
        prev = b.push();
        if i == ticks / 2 {
            at_half = prev;
        }
    }
    let even = (from - to) / ticks as f64;
    println!(
        "decrease {from:.3} -> {prev:.3} N over {ticks} ticks: largest step {max_step:.5} N \
         (even ramp {even:.5}), {at_half:.3} N at half time"
    );
    assert!(max_step < 1.05 * even, "stepped {max_step} N");
    assert!(
        (prev - to).abs() < 1e-3,
        "ended at {prev} N, spring gives {to}"
    );
    assert!(
        (at_half - 0.5 * (from + to)).abs() < 0.01,
        "{at_half} N at half time"
    );
}

/// The work done on the hand by model changes (`-F_m v_m = dV/dt - P`):
/// between ticks the rendered spring is fixed and the hand's work is
/// exactly the change of `V`; whatever else changes `V` at a tick is the
/// work of the update. Under stiffness updates (up, down, in steps and
/// continuously) with the hand moving in contact, no update raises `V`.
#[test]
fn stiffness_updates_never_raise_the_stored_energy() {
    let mut b = Bench::new();
    let hand = |i: usize| X_OBJ + 0.003 + 0.0015 * (i as f64 * 0.007).sin();
    let k_of = |i: usize| match i / 400 {
        0 => 600.0,
        1 => 1000.0,
        2 => 400.0,
        3 => 400.0 + (i % 400) as f64,
        4 => 700.0 - (i % 400) as f64,
        _ => 200.0,
    };
    b.settle(hand(0), spring(k_of(0)), 1);
    let (mut w_model, mut worst, mut naive) = (0.0f64, f64::MIN, 0.0f64);
    for i in 1..2400 {
        let x = hand(i);
        // Stored energy at the new hand position under the old model.
        let v_held = b.stored(x);
        let k_old = k_of(i - 1);
        b.tick(x, spring(k_of(i)), 1);
        let w = b.stored(x) - v_held;
        w_model += w;
        worst = worst.max(w);
        // What a stiffness step on the fixed surface would have done.
        naive += 0.5 * (k_of(i) - k_old).max(0.0) * (x - X_OBJ).powi(2);
    }
    println!(
        "work of the updates {:.3} mJ (largest per tick {:.2e} J); a stiffness step on a \
         fixed surface would have added {:.3} mJ",
        w_model * 1e3,
        worst,
        naive * 1e3
    );
    assert!(naive > 3e-3, "the run raised the stiffness");
    assert!(worst < 1e-8 && w_model < 0.0, "an update added {worst} J");
}

/// A change of structure (spring <-> wall, new epoch) while pressing is a
/// jump (paper 4.2): surface and stiffness move together over `t_move`,
/// and the force never steps.
#[test]
fn a_structure_change_is_a_jump_without_a_force_step() {
    let mut b = Bench::new();
    let x0 = X_OBJ + 0.003;
    b.settle(x0, spring(600.0), 1);
    let t_move = (MASTER_PARAMS.t_move.to_si() * 1e3).round() as usize;
    for (model, epoch, k_to) in [(wall(), 2, KP), (spring(500.0), 3, 500.0)] {
        let from = b.push();
        let (mut max_step, mut prev, mut jumping) = (0.0f64, from, 0);
        for _ in 0..t_move + 100 {
            b.tick(x0, model, epoch);
            max_step = max_step.max((b.push() - prev).abs());
            prev = b.push();
            jumping += b.core.telemetry().jump_in_progress() as usize;
        }
        let to = k_to * 0.003;
        let even = (to - from).abs() / t_move as f64;
        println!(
            "to {model:?}: {from:.3} -> {prev:.3} N, largest step {max_step:.5} N (even {even:.5}), \
             {jumping} ticks of jump"
        );
        assert!((prev - to).abs() < 1e-3 && jumping + 1 >= t_move);
        assert!(max_step < 2.0 * even, "stepped {max_step} N");
    }
    assert_eq!(
        b.core.telemetry().model_stiffness().map(|k| k.raw()),
        Some(500)
    );
}
