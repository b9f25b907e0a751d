//! Cost of sealing and opening one two-site datagram (target: each under
//! 2 us, DESIGN.md section 12): a MasterToHost from the master site and a
//! HostToMaster from the slave site, postcard and replay window included.
//! Prints each datagram's size (header + payload + 16-byte tag).

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use host::net::{Config, Endpoint, OsEntropy, Psk, Role, Rx};
use protocol::datagram::{HEADER_LEN, MAX_DATAGRAM, TAG_LEN};
use protocol::{Architecture, Force, HostToMaster, MasterToHost, Model, Packet, Pos, Vel};
use std::time::Duration;

fn endpoint(role: Role) -> Endpoint {
    Endpoint::new(
        role,
        Psk([0x42; 32]),
        Config::for_role(role),
        Box::new(OsEntropy),
    )
}

/// Run the handshake between the two in memory.
fn established() -> (Endpoint, Endpoint) {
    let (mut m, mut s) = (endpoint(Role::MasterSite), endpoint(Role::SlaveSite));
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut reply = [0u8; MAX_DATAGRAM];
    for now in 0..10 {
        while let Some(n) = m.poll_transmit(now, &mut buf) {
            if let Rx::Reply(r) = s.receive(now, &buf[..n], &mut reply) {
                m.receive(now, &reply[..r], &mut buf);
            }
        }
    }
    assert!(m.session().is_some() && m.session() == s.session());
    (m, s)
}

fn packets() -> [(&'static str, Packet); 2] {
    let up = Packet::MasterToHost(MasterToHost {
        seq: 40_000,
        t_master_us: 3_000_000_000,
        x_task: Pos::from_si(0.0523),
        f_task: Force::from_si(12.5),
        x_m: Pos::from_si(0.0531),
        v_m: Vel::from_si(-0.031),
        architecture: Architecture::ModelMediated,
    });
    let down = Packet::HostToMaster(HostToMaster {
        seq: 40_000,
        t_echo_us: 3_000_000_000,
        model: Model::Wall {
            x_obj: Pos::from_si(0.05),
        },
        jump_epoch: 17,
        x_s: Pos::from_si(0.0519),
        v_s: Vel::from_si(-0.029),
        f_e: Force::from_si(11.8),
    });
    [("MasterToHost", up), ("HostToMaster", down)]
}

fn bench(c: &mut Criterion) {
    for (name, packet) in packets() {
        let (m, s) = established();
        let (mut tx, mut rx) = if name == "MasterToHost" {
            (m, s)
        } else {
            (s, m)
        };
        let mut out = [0u8; MAX_DATAGRAM];
        let n = tx.seal_packet(0, &packet, &mut out).unwrap();
        println!(
            "{name} datagram: {n} bytes = header {HEADER_LEN} + payload {} + tag {TAG_LEN}",
            n - HEADER_LEN - TAG_LEN
        );
        c.bench_function(&format!("seal {name}"), |b| {
            b.iter(|| black_box(tx.seal_packet(1, black_box(&packet), &mut out).unwrap()))
        });
        let mut reply = [0u8; MAX_DATAGRAM];
        c.bench_function(&format!("open {name}"), |b| {
            b.iter_batched(
                || {
                    let mut d = [0u8; MAX_DATAGRAM];
                    let n = tx.seal_packet(1, &packet, &mut d).unwrap();
                    (d, n)
                },
                |(d, n)| {
                    let got = rx.receive(2, black_box(&d[..n]), &mut reply);
                    assert!(matches!(got, Rx::Packet(_)));
                    got
                },
                BatchSize::SmallInput,
            )
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
