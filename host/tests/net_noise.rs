//! The handshake pattern against the published test vector of the
//! cacophony suite (the vectors `snow` is tested with) for
//! `Noise_IK_25519_ChaChaPoly_BLAKE2s`, and this crate's public key
//! derivation against the same vector; the data path's AEAD against a
//! second ChaCha20-Poly1305; the cookie reply bound to one source
//! address; then re-keying in the simulated
//! network: every packet of the 1 kHz stream arrives across re-keys, and
//! with 20% loss re-keying still completes.

mod simnet;

use host::net::key;
use host::net::noise::PATTERN;
use host::net::{Config, Role};
use simnet::*;

fn hex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

const PROLOGUE: &str = "4a6f686e2047616c74";
const INIT_STATIC: &str = "e61ef9919cde45dd5f82166404bd08e38bceb5dfdfded0a34c8df7ed542214d1";
const INIT_EPHEMERAL: &str = "893e28b9dc6ca8d611ab664754b8ceb7bac5117349a4439a6b0569da977c464a";
const RESP_STATIC: &str = "4a3acbfdb163dec651dfa3194dece676d437029c62a408b4c5ea9114246e4893";
const RESP_STATIC_PUBLIC: &str = "31e0303fd6418d2f8c0e78b91f22e8caed0fbe48656dcf4767e4834f701b8f62";
const RESP_EPHEMERAL: &str = "bbdb4cdbd309f1a1f2e1456967fe288cadd6f712d65dc7b7793d5e63da6b375b";
const HANDSHAKE_HASH: &str = "48f3cb8bc9319da4ba1e9933991b1c4ed4034f1f126a76d3a1fbcfd7f94248d4";
/// (payload, ciphertext) of the first two messages.
const MESSAGES: [(&str, &str); 2] = [
    (
        "4c756477696720766f6e204d69736573",
        "ca35def5ae56cec33dc2036731ab14896bc4c75dbb07a61f879f8e3afa4c79440b03ddc7aac5123d06a1b23b71670e32e76c28239a7ca4ac8f784de7e44c1adbfc6e83fef7352a58d9d56157400c0a737b1d171ce368229c7b752ac25b8faf4eca690f6d896f543be02c996ab2b86b76",
    ),
    (
        "4d757272617920526f746862617264",
        "95ebc60d2b1fa672c1f46a8aa265ef51bfe38e7ccb39ec5be34069f144808843d9b5a8927f0ac9655ef76833bc7e5561f42e691ac8404efd6fbd6308b6a27c",
    ),
];

#[test]
fn the_ik_pattern_reproduces_the_cacophony_vector() {
    let params: snow::params::NoiseParams = PATTERN.parse().unwrap();
    let (is, ie, rs, re, pro) = (
        hex(INIT_STATIC),
        hex(INIT_EPHEMERAL),
        hex(RESP_STATIC),
        hex(RESP_EPHEMERAL),
        hex(PROLOGUE),
    );
    let rs_pub: [u8; 32] = hex(RESP_STATIC_PUBLIC).try_into().unwrap();
    let ours = key::public_key(&rs.clone().try_into().unwrap()).unwrap();
    assert_eq!(ours, rs_pub, "public key of the responder's static key");
    let mut i = snow::Builder::new(params.clone())
        .local_private_key(&is)
        .fixed_ephemeral_key_for_testing_only(&ie)
        .remote_public_key(&rs_pub)
        .prologue(&pro)
        .build_initiator()
        .unwrap();
    let mut r = snow::Builder::new(params)
        .local_private_key(&rs)
        .fixed_ephemeral_key_for_testing_only(&re)
        .prologue(&pro)
        .build_responder()
        .unwrap();
    let mut buf = [0u8; 256];
    let mut plain = [0u8; 256];
    for (k, (payload, cipher)) in MESSAGES.iter().enumerate() {
        let (w, rd) = if k == 0 {
            (&mut i, &mut r)
        } else {
            (&mut r, &mut i)
        };
        let n = w.write_message(&hex(payload), &mut buf).unwrap();
        assert_eq!(buf[..n], hex(cipher)[..], "message {k}");
        let m = rd.read_message(&buf[..n], &mut plain).unwrap();
        assert_eq!(plain[..m], hex(payload)[..]);
    }
    assert_eq!(i.get_handshake_hash(), &hex(HANDSHAKE_HASH)[..]);
    assert_eq!(r.get_handshake_hash(), &hex(HANDSHAKE_HASH)[..]);
    let our_public = key::public_key(&is.try_into().unwrap()).unwrap();
    assert_eq!(r.get_remote_static(), Some(&our_public[..]));
}

/// The data path's AEAD (ring) agrees byte for byte with a second
/// ChaCha20-Poly1305 (RFC 8439), header as associated data, and refuses
/// any altered byte.
#[test]
fn sealed_datagrams_open_under_a_second_chacha20_poly1305() {
    use chacha20poly1305::aead::{AeadInPlace, KeyInit};
    use chacha20poly1305::{ChaCha20Poly1305, Key, Nonce, Tag};
    use host::net::seal;
    use protocol::datagram::{self, Direction, Header, Kind, HEADER_LEN, MAX_DATAGRAM};
    let key: [u8; 32] = std::array::from_fn(|i| i as u8 * 7 + 3);
    let cipher = seal::Cipher::new(&key);
    let other = ChaCha20Poly1305::new(Key::from_slice(&key));
    let header = Header {
        kind: Kind::Data,
        direction: Direction::SlaveToMaster,
        session: 0x1234_5678,
        counter: 40_001,
    };
    let body: Vec<u8> = (0..23u8).collect();
    let mut out = [0u8; MAX_DATAGRAM];
    let n = seal::seal(&cipher, &header, &body, &mut out).unwrap();
    let (head, rest) = out[..n].split_at(HEADER_LEN);
    let (text, tag) = rest.split_at(body.len());
    let mut plain = text.to_vec();
    let nonce = seal::nonce(header.direction, header.session, header.counter);
    other
        .decrypt_in_place_detached(
            Nonce::from_slice(&nonce),
            head,
            &mut plain,
            Tag::from_slice(tag),
        )
        .unwrap();
    assert_eq!(plain, body);
    let mut again = body.clone();
    let tag2 = other
        .encrypt_in_place_detached(Nonce::from_slice(&nonce), head, &mut again)
        .unwrap();
    assert_eq!((&again[..], &tag2[..]), (text, tag));
    let mut buf = [0u8; MAX_DATAGRAM];
    for i in 0..n {
        let mut bad = out[..n].to_vec();
        bad[i] ^= 0x20;
        let p = datagram::parse(&bad).map(|p| {
            seal::open(&cipher, &p.header, p.header_bytes, p.body, p.tag, &mut buf).is_some()
        });
        assert_ne!(p, Ok(true), "byte {i} altered and still opened");
    }
    let p = datagram::parse(&out[..n]).unwrap();
    let opened = seal::open(&cipher, &p.header, p.header_bytes, p.body, p.tag, &mut buf);
    assert_eq!(opened, Some(&body[..]));
}

fn rekeying_pair(rekey_us: u64) -> Net {
    let mut cfg_m = Config::for_role(Role::MasterSite);
    cfg_m.rekey_us = rekey_us;
    Net::new(
        endpoint(Role::MasterSite, keys(MASTER, SLAVE), cfg_m),
        endpoint(
            Role::SlaveSite,
            keys(SLAVE, MASTER),
            Config::for_role(Role::SlaveSite),
        ),
    )
}

#[test]
fn re_keying_leaves_no_gap_in_the_stream() {
    let mut net = rekeying_pair(300_000);
    net.delay_to_slave_us = 20_000;
    net.delay_to_master_us = 20_000;
    net.run(200, true);
    let (n_s, n_m, seq0) = (net.at_slave.len(), net.at_master.len(), net.seq);
    net.run(3_000, true);
    let sessions = net.m.counters().sessions;
    assert!(sessions >= 9, "{sessions} sessions in 3.2 s at 0.3 s each");
    assert_eq!(net.s.counters().sessions, sessions);
    // Every packet sent after the first session delivered, in order, both
    // ways: the seq numbers are consecutive.
    let up_seqs: Vec<u16> = net.at_slave[n_s..].iter().map(seq).collect();
    let down_seqs: Vec<u16> = net.at_master[n_m..].iter().map(seq).collect();
    for seqs in [&up_seqs, &down_seqs] {
        assert!(
            seqs.windows(2).all(|w| w[1] == w[0].wrapping_add(1)),
            "a gap"
        );
        assert!(
            seqs.len() >= 2_960,
            "{} of 3000 (20 ms in flight)",
            seqs.len()
        );
        assert!(seqs[0] <= seq0.wrapping_add(21));
    }
    let c = net.m.counters();
    assert_eq!(
        c.tampered + c.replayed + c.unauthenticated + c.malformed + c.wrong_key,
        0
    );
    assert_eq!(net.s.counters().stale, 0);
}

#[test]
fn re_keying_completes_under_20_percent_loss_and_loses_no_more_than_without() {
    let delivered = |rekey_us: u64| {
        let mut net = rekeying_pair(rekey_us);
        net.impair = Some((0.2, 0.0, 0));
        net.run(5_000, true);
        let c = net.s.counters();
        assert_eq!(
            c.tampered + c.unauthenticated + c.malformed + c.wrong_key,
            0,
            "{c:?}"
        );
        (net.at_slave.len() as f64, net.m.counters().sessions)
    };
    let (plain, one) = delivered(u64::MAX);
    let (rekeyed, sessions) = delivered(500_000);
    assert_eq!(one, 1);
    assert!(sessions >= 5, "{sessions} sessions in 5 s at 0.5 s each");
    assert!(
        rekeyed >= 0.95 * plain,
        "{rekeyed} delivered with re-keys, {plain} without"
    );
}

fn seq(p: &protocol::Packet) -> u16 {
    match p {
        protocol::Packet::MasterToHost(m) => m.seq,
        protocol::Packet::HostToMaster(h) => h.seq,
        _ => unreachable!("the simulated stream carries only these"),
    }
}

/// Over budget (here a budget of 0), a `Hello` gets a `Cookie`; the
/// initiator takes it once, and its next `Hello` is answered from the
/// address the cookie was made for, and from no other.
#[test]
fn a_cookie_proves_one_source_address_and_is_taken_once() {
    use host::net::handshake::{Answer, Initiator, Responder};
    use protocol::datagram::{self, Kind, MAX_DATAGRAM};
    let (m, s) = (keys(MASTER, SLAVE), keys(SLAVE, MASTER));
    let (a, b) = ("192.0.2.1:4000".parse().ok(), "192.0.2.2:4000".parse().ok());
    let mut responder = Responder::new(0);
    let mut initiator = Initiator::new();
    let (mut hello, mut out) = ([0u8; MAX_DATAGRAM], [0u8; MAX_DATAGRAM]);
    let n = initiator.start(&m, 0, 1, &mut hello).unwrap();
    let parts = datagram::parse(&hello[..n]).unwrap();
    let Ok(Answer::Cookie(c)) = responder.answer(&s, 10, &parts, a, &mut out) else {
        panic!("over budget without mac2: a cookie");
    };
    assert!(c < n, "smaller than the hello");
    let cookie = out[..c].to_vec();
    let cp = datagram::parse(&cookie).unwrap();
    assert_eq!(cp.header.kind, Kind::Cookie);
    initiator.take_cookie(&m, 20, &cp).unwrap();
    assert!(initiator.take_cookie(&m, 21, &cp).is_err(), "taken once");
    let n = initiator.start(&m, 30, 2, &mut hello).unwrap();
    let parts = datagram::parse(&hello[..n]).unwrap();
    assert!(matches!(
        responder.answer(&s, 40, &parts, b, &mut out),
        Ok(Answer::Cookie(_))
    ));
    assert!(matches!(
        responder.answer(&s, 40, &parts, a, &mut out),
        Ok(Answer::Session(..))
    ));
}
