//! Cost of the lockstep simulation of the paper's fig. 2(d) run (9.5 s of
//! model-mediated teleoperation at 1 kHz, the object removed at 7 s): the
//! whole run (firmware board, host engine, plants, framing), and the
//! metrics of its trace on their own; and the three-axis corner's run, with
//! its lockstep speed (simulated seconds per wall second) printed against
//! fig2d's, measured interleaved in the same process; with the `mujoco`
//! feature, the MuJoCo corner against the built-in one and one tick of the
//! MuJoCo arm. All are deterministic (fixed seed).

use std::time::Instant;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hil_sim::metrics;
use hil_sim::runner::run_lockstep;
use hil_sim::scenario::Scenario;

fn bench(c: &mut Criterion) {
    let s = Scenario::builtin_by_id("fig2d")
        .expect("fig2d is shipped")
        .expect("fig2d parses");
    let mut g = c.benchmark_group("fig2d");
    // One run takes tens of milliseconds: fewer, longer samples.
    g.sample_size(20);
    g.bench_function("run_lockstep", |b| {
        b.iter(|| run_lockstep(black_box(&s)).expect("fig2d runs"))
    });
    let trace = run_lockstep(&s).expect("fig2d runs");
    g.bench_function("metrics", |b| {
        b.iter(|| metrics::compute(black_box(&trace)))
    });
    g.finish();
}

/// Lockstep speed of a scenario over one run, simulated s per wall s.
fn speed(s: &Scenario) -> f64 {
    let t0 = Instant::now();
    let trace = run_lockstep(black_box(s)).expect("shipped scenario runs");
    trace.info.sim_time / t0.elapsed().as_secs_f64()
}

/// The median lockstep speeds of `a` and `b` over five interleaved runs
/// each (interleaved, so a machine's load falls on both alike).
fn median_speeds(a: &Scenario, b: &Scenario) -> (f64, f64) {
    let (mut va, mut vb) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        va.push(speed(a));
        vb.push(speed(b));
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    (median(&mut va), median(&mut vb))
}

/// The corner (two surfaces, estimated normals, the 3-D proxy) against
/// fig2d, five interleaved runs each, the median speed of each.
fn spatial(c: &mut Criterion) {
    let load = |id| {
        Scenario::builtin_by_id(id)
            .expect("shipped")
            .expect("parses")
    };
    let (corner, fig2d) = (load("corner"), load("fig2d"));
    let (sa, sb) = median_speeds(&corner, &fig2d);
    println!(
        "lockstep speed: corner {sa:.0}x real time, fig2d {sb:.0}x, ratio {:.2}",
        sa / sb
    );
    let mut g = c.benchmark_group("corner");
    g.sample_size(20);
    g.bench_function("run_lockstep", |bch| {
        bch.iter(|| run_lockstep(black_box(&corner)).expect("corner runs"))
    });
    g.finish();
}

/// With the `mujoco` feature: the MuJoCo corner's lockstep speed against
/// the built-in corner's (interleaved, median of five), and the cost of
/// one 1 ms tick of the MuJoCo arm alone.
#[cfg(feature = "mujoco")]
fn mujoco(c: &mut Criterion) {
    use hil_sim::mujoco::MujocoSlave;
    use hil_sim::mujoco_report::scenario_files;
    use hil_sim::plant::Vec3;
    use hil_sim::slave_robot::SlaveRobot;

    let (_, path) = scenario_files()
        .into_iter()
        .find(|(id, _)| *id == "mujoco-corner")
        .expect("shipped");
    let mj = Scenario::load(&path).expect("mujoco-corner parses");
    let builtin = Scenario::builtin_by_id("corner")
        .expect("shipped")
        .expect("parses");
    let (sa, sb) = median_speeds(&mj, &builtin);
    println!(
        "lockstep speed on one core: mujoco-corner {sa:.0}x real time, built-in corner {sb:.0}x, \
         ratio {:.2}",
        sa / sb
    );
    let spec = mj.mujoco.as_ref().expect("a MuJoCo scenario");
    let mut arm = MujocoSlave::load(spec, &mj.slave, 1).expect("the model loads");
    let mut g = c.benchmark_group("mujoco");
    g.bench_function("arm_tick_1ms_free", |bch| {
        bch.iter(|| {
            arm.command(black_box(Vec3::ZERO));
            arm.step(1e-3);
            arm.sensor()
        })
    });
    // Onto the table and pressed: the contact in the solver.
    let press = Vec3::new(0.0, 0.0, -10.0);
    for _ in 0..1000 {
        arm.command(press);
        arm.step(1e-3);
    }
    g.bench_function("arm_tick_1ms_pressing", |bch| {
        bch.iter(|| {
            arm.command(black_box(press));
            arm.step(1e-3);
            arm.sensor()
        })
    });
    g.sample_size(20);
    g.bench_function("corner_run_lockstep", |bch| {
        bch.iter(|| run_lockstep(black_box(&mj)).expect("mujoco-corner runs"))
    });
    g.finish();
}

#[cfg(feature = "mujoco")]
criterion_group!(benches, bench, spatial, mujoco);
#[cfg(not(feature = "mujoco"))]
criterion_group!(benches, bench, spatial);
criterion_main!(benches);
