//! Cost of one slave-core tick (target: under 1 us on the development
//! machine). Two cases: force mode in contact (filter, model adjustment,
//! admittance with `tanh` friction compensation) and position mode in free
//! space, each fed a varying input so nothing is constant-folded.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use slave_core::config::Config;
use slave_core::slave::{MasterSample, SlaveCore, SlaveInput};

fn inputs(contact: bool) -> Vec<SlaveInput> {
    (0..1000)
        .map(|i| {
            let t = i as f64 * 1e-3;
            let wobble = (t * 37.0).sin();
            SlaveInput {
                t,
                dt: 1e-3,
                master: Some(MasterSample {
                    x_task: if contact { 0.05 } else { 0.02 + 0.01 * wobble },
                    f_task: if contact { 10.0 + wobble } else { 0.0 },
                    x_m: 0.052,
                    v_m: 0.0,
                }),
                x_s: if contact { 0.05 + 1e-4 * wobble } else { 0.02 },
                v_s: 1e-3 * wobble,
                f_sensor: if contact {
                    10.0 + 0.2 * wobble
                } else {
                    0.1 * wobble
                },
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let cfg = Config::default();
    for (name, contact) in [
        ("slave_step_force_mode", true),
        ("slave_step_free_space", false),
    ] {
        let seq = inputs(contact);
        let mut core = SlaveCore::new(&cfg);
        // Settle into the mode (detection, model) before measuring.
        for inp in &seq {
            core.step(inp);
        }
        let mut i = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % seq.len();
                black_box(core.step(black_box(&seq[i])))
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
