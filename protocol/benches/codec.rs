//! Encode + frame and decode cost per periodic packet.
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use protocol::frame::{encode, Decoder, MAX_FRAME};

#[path = "../tests/common/typical.rs"]
mod typical;

fn bench(c: &mut Criterion) {
    for (name, p) in typical::periodic() {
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
