//! Cost of sealing and opening one two-site datagram (under 1 us for both
//! together is the aim): a MasterToHost from the master site and a
//! HostToMaster from the slave site, postcard and replay window included;
//! and of one whole Noise `IK` handshake (both messages, both ends).
//! Prints each datagram's size (header + payload + 16-byte tag).

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use host::net::key::site_pair;
use host::net::{Config, Endpoint, Role, Rx};
use protocol::datagram::{HEADER_LEN, MAX_DATAGRAM, TAG_LEN};
use protocol::{Architecture, Force, HostToMaster, MasterToHost, Model, Packet, Pos, Vel};
use protocol::{Feedback, Structure, Surface, Vec3};
use std::time::Duration;

/// Run the handshake between the two in memory.
fn established() -> (Endpoint, Endpoint) {
    let (mk, sk) = site_pair().unwrap();
    let mut m = Endpoint::new(Role::MasterSite, mk, Config::for_role(Role::MasterSite));
    let mut s = Endpoint::new(Role::SlaveSite, sk, Config::for_role(Role::SlaveSite));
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
        x_task: Vec3::along_x(Pos::from_si(0.0523)),
        f_task: Vec3::along_x(Force::from_si(12.5)),
        x_m: Vec3::along_x(Pos::from_si(0.0531)),
        v_m: Vec3::along_x(Vel::from_si(-0.031)),
        architecture: Architecture::ModelMediated,
    });
    let down = Packet::HostToMaster(HostToMaster {
        seq: 40_000,
        t_echo_us: 3_000_000_000,
        feedback: Feedback::Model(Model::single(
            Some(Surface::along_x(Pos::from_si(0.05), Structure::Wall)),
            17,
        )),
    });
    [("MasterToHost", up), ("HostToMaster", down)]
}

/// Thread CPU time, ns: unlike criterion's wall time it leaves out the time
/// other processes hold the core on a shared machine.
fn cpu_ns() -> u64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid pointer to a timespec we own.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// Mean thread CPU time of sealing then opening `n` datagrams, ns each.
fn cpu_per_op(tx: &mut Endpoint, rx: &mut Endpoint, packet: &Packet, n: u32) -> (f64, f64) {
    let mut d = vec![[0u8; MAX_DATAGRAM]; n as usize];
    let mut lens = vec![0usize; n as usize];
    let t0 = cpu_ns();
    for (buf, len) in d.iter_mut().zip(lens.iter_mut()) {
        *len = tx.seal_packet(1, black_box(packet), buf).unwrap();
    }
    let t1 = cpu_ns();
    let mut reply = [0u8; MAX_DATAGRAM];
    for (buf, len) in d.iter().zip(&lens) {
        assert!(matches!(
            rx.receive(2, black_box(&buf[..*len]), &mut reply),
            Rx::Packet(_)
        ));
    }
    let t2 = cpu_ns();
    ((t1 - t0) as f64 / n as f64, (t2 - t1) as f64 / n as f64)
}

/// Mean thread CPU time of `f`, ns per call over `n` calls.
fn cpu_mean(n: u32, mut f: impl FnMut()) -> f64 {
    let t0 = cpu_ns();
    for _ in 0..n {
        f();
    }
    (cpu_ns() - t0) as f64 / n as f64
}

/// Where a datagram's time goes, in thread CPU time: the AEAD alone (the
/// data path's, and the portable `chacha20poly1305` crate's for
/// comparison), postcard each way, the replay window.
fn breakdown(packet: &Packet) {
    use chacha20poly1305::aead::{AeadInPlace, KeyInit};
    use chacha20poly1305::{ChaCha20Poly1305, Key, Nonce};
    let mut body = [0u8; protocol::frame::MAX_PAYLOAD];
    let n = postcard::to_slice(packet, &mut body).unwrap().len();
    let cipher = ChaCha20Poly1305::new(Key::from_slice(&[7u8; 32]));
    let header = [1u8; HEADER_LEN];
    let mut text = [0u8; protocol::frame::MAX_PAYLOAD];
    let mut ctr = 0u64;
    let aead = cpu_mean(200_000, || {
        ctr += 1;
        let mut nonce = [0u8; 12];
        nonce[4..].copy_from_slice(&ctr.to_le_bytes());
        black_box(
            cipher
                .encrypt_in_place_detached(Nonce::from_slice(&nonce), &header, &mut text[..n])
                .unwrap(),
        );
    });
    let enc = cpu_mean(200_000, || {
        black_box(
            postcard::to_slice(black_box(packet), &mut body)
                .unwrap()
                .len(),
        );
    });
    let dec = cpu_mean(200_000, || {
        black_box(postcard::from_bytes::<Packet>(black_box(&body[..n])).unwrap());
    });
    let mut w = host::net::replay::ReplayWindow::new();
    let mut c = 0u64;
    let win = cpu_mean(200_000, || {
        c += 1;
        black_box(w.check(c)).unwrap();
        w.mark(c);
    });
    let ours = host::net::seal::Cipher::new(&[7u8; 32]);
    let mut out = [0u8; MAX_DATAGRAM];
    let mut h = protocol::datagram::Header {
        kind: protocol::datagram::Kind::Data,
        direction: protocol::datagram::Direction::MasterToSlave,
        session: 1,
        counter: 0,
    };
    let data_path = cpu_mean(200_000, || {
        h.counter += 1;
        black_box(host::net::seal::seal(&ours, &h, &body[..n], &mut out).unwrap());
    });
    println!(
        "breakdown ({n} B body): AEAD seal {data_path:.0} ns (portable crate {aead:.0} ns), postcard encode {enc:.0} ns, \
         decode {dec:.0} ns, replay check+mark {win:.0} ns"
    );
}

fn bench(c: &mut Criterion) {
    c.bench_function("two site key pairs", |b| {
        b.iter(|| black_box(site_pair().unwrap()))
    });
    // Less the key pairs above: one IK handshake, both messages, both ends.
    c.bench_function("two site key pairs + IK handshake", |b| {
        b.iter(|| black_box(established()))
    });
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
        breakdown(&packet);
        let (seal_ns, open_ns) = cpu_per_op(&mut tx, &mut rx, &packet, 100_000);
        println!("{name}: thread CPU time seal {seal_ns:.0} ns, open {open_ns:.0} ns");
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
