//! Cost of one master tick on the build machine: decode one host frame,
//! kinematics, rendering in contact, task, `J^T`, encode the reply.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use firmware::master::{MasterCore, TickInput};
use firmware::{BoardConfig, Phantom};
use protocol::defaults::MASTER_PARAMS;
use protocol::frame::{Decoder, Frame};
use protocol::{Architecture, Hello, HostToMaster, Model, Packet, Pos, PROTOCOL_VERSION};
use protocol::{Feedback, Structure, Surface};

fn bench_tick(c: &mut Criterion) {
    let cfg = BoardConfig::default();
    let mut core = MasterCore::new(&cfg, Phantom::new(&cfg));
    let hello = Packet::Hello(Hello {
        version: PROTOCOL_VERSION,
        architecture: Architecture::ModelMediated,
        params: MASTER_PARAMS,
    });
    core.tick(&TickInput {
        now_us: 0,
        encoders: [0; 3],
        rx: Some(Ok(hello)),
    });
    // Joint 1 turned so the tip is 2 mm beyond a wall at 8 mm along y.
    let counts = [
        (0.010 / 0.14 / core::f64::consts::TAU * (1u32 << 21) as f64) as i32,
        300,
        -200,
    ];
    // Host frames made beforehand (the host's work, not the master's), one
    // per sequence number so the stream stays in order as it wraps.
    let frames: Vec<Frame> = (0..=u16::MAX)
        .map(|seq| {
            Frame::encode(&Packet::HostToMaster(HostToMaster {
                seq,
                t_echo_us: 0,
                feedback: Feedback::Model(Model::single(
                    Some(Surface::along_x(Pos::from_raw(8_000), Structure::Wall)),
                    1,
                )),
            }))
        })
        .collect();
    let mut dec = Decoder::new();
    let mut now = 0u32;
    let mut k = 0usize;
    let mut out_bytes = 0usize;
    c.bench_function("tick_with_decode_and_encode", |b| {
        b.iter(|| {
            now = now.wrapping_add(1000);
            let frame = &frames[k & 0xFFFF];
            k += 1;
            let mut rx = None;
            dec.feed(frame.as_bytes(), |r| rx = Some(r));
            let out = core.tick(black_box(&TickInput {
                now_us: now,
                encoders: counts,
                rx,
            }));
            if let Some(p) = out.tx {
                out_bytes += Frame::encode(&p).len();
            }
            black_box(out.torques)
        })
    });
    // The control work alone: no packet this tick, nothing encoded.
    c.bench_function("tick_control_only", |b| {
        b.iter(|| {
            now = now.wrapping_add(1000);
            let out = core.tick(black_box(&TickInput {
                now_us: now,
                encoders: counts,
                rx: None,
            }));
            black_box((out.torques, out.tx.is_some()))
        })
    });
    black_box(out_bytes);
}

criterion_group!(benches, bench_tick);
criterion_main!(benches);
