//! Encode + frame and decode cost per periodic packet.
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use protocol::frame::{encode, Decoder, MAX_FRAME};
use protocol::*;

fn typical() -> [(&'static str, Packet); 2] {
    [
        (
            "master_to_host",
            Packet::MasterToHost(MasterToHost {
                seq: 12345,
                t_master_us: 8_000_000,
                x_task: Pos::from_si(0.0512),
                f_task: Force::from_si(4.2),
                x_m: Pos::from_si(0.0523),
                v_m: Vel::from_si(-0.031),
                architecture: Architecture::ModelMediated,
            }),
        ),
        (
            "host_to_master",
            Packet::HostToMaster(HostToMaster {
                seq: 12345,
                t_echo_us: 7_925_000,
                model: Model::Wall {
                    x_obj: Pos::from_si(0.0512),
                },
                jump_epoch: 3,
                x_s: Pos::from_si(0.0515),
                v_s: Vel::from_si(0.002),
                f_e: Force::from_si(4.0),
            }),
        ),
    ]
}

fn bench(c: &mut Criterion) {
    for (name, p) in typical() {
        let mut buf = [0u8; MAX_FRAME];
        c.bench_function(&format!("encode_frame/{name}"), |b| {
            b.iter(|| encode(black_box(&p), &mut buf).map(|f| f.len()))
        });
        let mut frame = [0u8; MAX_FRAME];
        let n = encode(&p, &mut frame).unwrap().len();
        let mut d = Decoder::new();
        c.bench_function(&format!("decode/{name}"), |b| {
            b.iter(|| {
                let mut got = None;
                d.feed(black_box(&frame[..n]), |r| got = Some(r));
                got
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
