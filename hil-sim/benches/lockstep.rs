//! Cost of the lockstep simulation of the paper's fig. 2(d) run (9.5 s of
//! model-mediated teleoperation at 1 kHz, the object removed at 7 s): the
//! whole run (firmware board, host engine, plants, framing), and the
//! metrics of its trace on their own; and the three-axis corner's run, with
//! its lockstep speed (simulated seconds per wall second) printed against
//! fig2d's, measured interleaved in the same process. All are deterministic
//! (fixed seed).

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

/// The corner (two surfaces, estimated normals, the 3-D proxy) against
/// fig2d, five interleaved runs each, the median speed of each.
fn spatial(c: &mut Criterion) {
    let load = |id| {
        Scenario::builtin_by_id(id)
            .expect("shipped")
            .expect("parses")
    };
    let (corner, fig2d) = (load("corner"), load("fig2d"));
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        a.push(speed(&corner));
        b.push(speed(&fig2d));
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (sa, sb) = (median(&mut a), median(&mut b));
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

criterion_group!(benches, bench, spatial);
criterion_main!(benches);
