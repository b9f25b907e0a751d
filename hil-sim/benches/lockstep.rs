//! Cost of the lockstep simulation of the paper's fig. 2(d) run (9.5 s of
//! model-mediated teleoperation at 1 kHz, the object removed at 7 s): the
//! whole run (firmware board, host engine, plants, framing), and the
//! metrics of its trace on their own. Both are deterministic (fixed seed).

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

criterion_group!(benches, bench);
criterion_main!(benches);
