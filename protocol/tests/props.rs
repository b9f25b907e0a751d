//! Property tests of the codec: round trips over full ranges, and hostile
//! byte streams that must never panic nor yield a packet without a good CRC.
use proptest::prelude::*;
use protocol::frame::{Decoder, Frame, FrameError, CRC};
use protocol::units::WIRE_MAX;
use protocol::*;

fn pos() -> impl Strategy<Value = Pos> + Clone {
    (-WIRE_MAX..=WIRE_MAX).prop_map(Pos::from_raw)
}
fn vel() -> impl Strategy<Value = Vel> + Clone {
    (-WIRE_MAX..=WIRE_MAX).prop_map(Vel::from_raw)
}
fn force() -> impl Strategy<Value = Force> + Clone {
    (-WIRE_MAX..=WIRE_MAX).prop_map(Force::from_raw)
}
fn arch() -> impl Strategy<Value = Architecture> {
    prop_oneof![
        Just(Architecture::ModelMediated),
        Just(Architecture::PositionPosition),
        Just(Architecture::PositionForce)
    ]
}
fn vec3<T: Copy + core::fmt::Debug>(
    c: impl Strategy<Value = T> + Clone,
) -> impl Strategy<Value = Vec3<T>> {
    (c.clone(), c.clone(), c).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}
/// Any direction, including the axes and the Q14 extremes.
fn normal() -> impl Strategy<Value = UnitNormal> {
    prop_oneof![
        Just(UnitNormal::MINUS_X),
        Just(UnitNormal::PLUS_Z),
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
            .prop_filter_map("too short", |(x, y, z)| UnitNormal::from_si([x, y, z])),
    ]
}
fn structure() -> impl Strategy<Value = Structure> {
    prop_oneof![
        Just(Structure::Wall),
        (0..=SPRING_K_MAX).prop_map(|k| Structure::Spring {
            k: SpringStiffness::from_raw(k)
        }),
    ]
}
fn slot() -> impl Strategy<Value = SurfaceSlot> {
    let surface = (normal(), pos(), structure()).prop_map(|(normal, offset, structure)| Surface {
        normal,
        offset,
        structure,
    });
    (any::<u8>(), proptest::option::of(surface))
        .prop_map(|(epoch, surface)| SurfaceSlot { epoch, surface })
}
fn feedback() -> impl Strategy<Value = Feedback> {
    prop_oneof![
        (slot(), slot(), slot()).prop_map(|(a, b, c)| Feedback::Model(Model { slots: [a, b, c] })),
        (vec3(pos()), vec3(vel()), vec3(force())).prop_map(|(x_s, v_s, f_e)| Feedback::Slave {
            x_s,
            v_s,
            f_e
        }),
    ]
}
fn device() -> impl Strategy<Value = DeviceKind> {
    prop_oneof![Just(DeviceKind::Master), Just(DeviceKind::Slave)]
}
fn status_code() -> impl Strategy<Value = StatusCode> {
    prop_oneof![
        Just(StatusCode::Ok),
        Just(StatusCode::VersionMismatch),
        Just(StatusCode::WatchdogTimeout),
        Just(StatusCode::LinkRecovered),
        Just(StatusCode::ForceLimit),
        Just(StatusCode::SafeState),
    ]
}

fn master_params() -> impl Strategy<Value = MasterParams> {
    let ms = || any::<u16>().prop_map(Millis::from_raw);
    (
        any::<u32>().prop_map(Stiffness::from_raw),
        ms(),
        ms(),
        ms(),
        any::<u16>().prop_map(Scale::from_raw),
        any::<u32>().prop_map(Stiffness::from_raw),
        any::<u32>().prop_map(Damping::from_raw),
        force(),
    )
        .prop_map(
            |(kp_m, t_move, t_fade, watchdog, alpha, kp_pp, kv_pp, f_max)| MasterParams {
                kp_m,
                t_move,
                t_fade,
                watchdog,
                alpha,
                kp_pp,
                kv_pp,
                f_max,
            },
        )
}

/// Every packet variant, each field over its whole range.
fn packet() -> impl Strategy<Value = Packet> {
    prop_oneof![
        (arch(), master_params()).prop_map(|(architecture, params)| Packet::Hello(Hello {
            version: PROTOCOL_VERSION,
            architecture,
            params
        })),
        (device(), any::<u32>(), any::<u16>(), any::<bool>()).prop_map(
            |(device, device_id, firmware, accepted)| Packet::HelloAck(HelloAck {
                version: PROTOCOL_VERSION,
                device,
                device_id,
                firmware,
                accepted
            })
        ),
        (
            any::<u16>(),
            any::<u32>(),
            vec3(pos()),
            vec3(force()),
            vec3(pos()),
            vec3(vel()),
            arch()
        )
            .prop_map(
                |(seq, t_master_us, x_task, f_task, x_m, v_m, architecture)| {
                    Packet::MasterToHost(MasterToHost {
                        seq,
                        t_master_us,
                        x_task,
                        f_task,
                        x_m,
                        v_m,
                        architecture,
                    })
                }
            ),
        (any::<u16>(), 0..=ECHO_MASK, feedback()).prop_map(|(seq, t_echo_us, feedback)| {
            Packet::HostToMaster(HostToMaster {
                seq,
                t_echo_us,
                feedback,
            })
        }),
        (any::<u16>(), any::<u32>(), vec3(force())).prop_map(|(seq, t_host_us, force)| {
            Packet::SlaveCommand(SlaveCommand {
                seq,
                t_host_us,
                force,
            })
        }),
        (
            any::<u16>(),
            any::<u32>(),
            vec3(pos()),
            vec3(vel()),
            vec3(force())
        )
            .prop_map(|(seq, t_slave_us, x_s, v_s, f_sensor)| Packet::SlaveState(
                SlaveState {
                    seq,
                    t_slave_us,
                    x_s,
                    v_s,
                    f_sensor
                }
            )),
        (device(), status_code(), any::<u32>()).prop_map(|(device, code, detail)| {
            Packet::Status(Status {
                device,
                code,
                detail,
            })
        }),
    ]
}

fn frames(packets: &[Packet]) -> Vec<u8> {
    let mut out = Vec::new();
    for p in packets {
        let buf = Frame::encode(p);
        assert!(!buf.is_empty(), "encoding failed for {p:?}");
        out.extend_from_slice(buf.as_bytes());
    }
    out
}

/// Decode along both paths the stack uses, `feed` of a chunk (firmware,
/// hil-sim) and `push` of one byte at a time (host), and check that they
/// give the same packets, errors and counters.
fn decode_all(bytes: &[u8]) -> Vec<Result<Packet, FrameError>> {
    let mut fed = Decoder::new();
    let mut out = Vec::new();
    fed.feed(bytes, |r| out.push(r));
    let mut pushed = Decoder::new();
    let by_byte: Vec<_> = bytes.iter().filter_map(|&b| pushed.push(b)).collect();
    assert_eq!(out, by_byte, "push and feed disagree");
    assert_eq!(fed.stats(), pushed.stats());
    out
}

/// Independent check: split at zeros, COBS-decode with the `cobs` crate and
/// verify the CRC; returns the frames whose CRC is good.
fn frames_with_good_crc(bytes: &[u8]) -> usize {
    bytes
        .split(|&b| b == 0)
        .filter(|piece| {
            let Ok(body) = cobs::decode_vec(piece) else {
                return false;
            };
            body.len() >= 3 && {
                let (p, c) = body.split_at(body.len() - 2);
                CRC.checksum(p) == u16::from_le_bytes([c[0], c[1]])
            }
        })
        .count()
}

/// `got` must be `want` with some elements missing, order kept.
fn is_subsequence(got: &[Packet], want: &[Packet]) -> bool {
    let mut it = want.iter();
    got.iter().all(|g| it.any(|w| w == g))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn round_trip_every_packet(p in packet()) {
        let buf = Frame::encode(&p);
        prop_assert_eq!(decode_all(buf.as_bytes()), vec![Ok(p)]);
        if p.periodic_seq().is_some() {
            prop_assert!(buf.len() <= MAX_PERIODIC_FRAME, "{:?} is {} bytes", p, buf.len());
        }
    }

    #[test]
    fn frames_match_the_reference_layout(p in packet()) {
        // COBS(postcard ++ crc16_le) ++ 0, built with the cobs crate.
        let mut body = postcard::to_allocvec(&p).unwrap();
        let crc = CRC.checksum(&body);
        body.extend_from_slice(&crc.to_le_bytes());
        let mut want = cobs::encode_vec(&body);
        want.push(0);
        let buf = Frame::encode(&p);
        prop_assert_eq!(buf.as_bytes(), &want[..]);
    }

    #[test]
    fn a_short_buffer_is_refused_and_an_exact_one_suffices(p in packet()) {
        let want = Frame::encode(&p);
        for len in 0..want.len() {
            let mut out = vec![0u8; len];
            prop_assert!(protocol::frame::encode(&p, &mut out).is_err(), "{} bytes", len);
        }
        let mut out = vec![0u8; want.len()];
        prop_assert_eq!(protocol::frame::encode(&p, &mut out).ok(), Some(want.as_bytes()));
    }

    #[test]
    fn arbitrary_bytes_never_yield_an_unchecked_packet(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let oks = decode_all(&bytes).into_iter().filter(|r| r.is_ok()).count();
        prop_assert!(oks <= frames_with_good_crc(&bytes));
    }

    #[test]
    fn a_bit_flip_never_forges_a_packet(ps in proptest::collection::vec(packet(), 1..12), bit in any::<proptest::sample::Index>()) {
        let mut bytes = frames(&ps);
        let i = bit.index(bytes.len() * 8);
        bytes[i / 8] ^= 1 << (i % 8);
        let got: Vec<Packet> = decode_all(&bytes).into_iter().filter_map(Result::ok).collect();
        prop_assert!(is_subsequence(&got, &ps));
        // One flipped bit damages at most the frame it hits and, if it
        // clears a delimiter or makes a new one, its neighbour.
        prop_assert!(got.len() + 2 >= ps.len());
    }

    #[test]
    fn a_truncated_frame_costs_at_most_two(ps in proptest::collection::vec(packet(), 2..12), which in any::<proptest::sample::Index>(), cut in any::<proptest::sample::Index>()) {
        let k = which.index(ps.len());
        let mut bytes = Vec::new();
        for (j, p) in ps.iter().enumerate() {
            let buf = Frame::encode(p);
            if j == k {
                bytes.extend_from_slice(&buf.as_bytes()[..cut.index(buf.len() - 1)]);
            } else {
                bytes.extend_from_slice(buf.as_bytes());
            }
        }
        let got: Vec<Packet> = decode_all(&bytes).into_iter().filter_map(Result::ok).collect();
        prop_assert!(is_subsequence(&got, &ps));
        prop_assert!(got.len() + 2 >= ps.len());
        // Everything after the damaged pair is back in step.
        let tail = ps.len().saturating_sub(k + 2);
        prop_assert_eq!(&got[got.len() - tail..], &ps[ps.len() - tail..]);
    }

    #[test]
    fn any_chunking_decodes_identically(ps in proptest::collection::vec(packet(), 0..16), garbage in proptest::collection::vec(any::<u8>(), 0..40), cuts in proptest::collection::vec(any::<proptest::sample::Index>(), 0..20)) {
        let mut bytes = garbage;
        bytes.extend(frames(&ps));
        let whole = decode_all(&bytes);
        let mut points: Vec<usize> = cuts.iter().map(|c| c.index(bytes.len() + 1)).collect();
        points.sort_unstable();
        let mut d = Decoder::new();
        let mut chunked = Vec::new();
        let mut last = 0;
        for p in points.into_iter().chain([bytes.len()]) {
            d.feed(&bytes[last..p], |r| chunked.push(r));
            last = p;
        }
        prop_assert_eq!(&whole, &chunked);
        // A board's read straight into the decoder, in reads of the cuts'
        // sizes (each also bounded by the decoder's free space).
        let mut sizes = cuts.iter().map(|c| c.index(70) + 1).cycle();
        let mut d = Decoder::new();
        let mut read_in = Vec::new();
        let mut at = 0;
        while at < bytes.len() {
            let want = sizes.next().unwrap_or(bytes.len());
            let n = d
                .read_with(
                    |room| -> Result<usize, ()> {
                        let n = want.min(room.len()).min(bytes.len() - at);
                        room[..n].copy_from_slice(&bytes[at..at + n]);
                        Ok(n)
                    },
                    |r| read_in.push(r),
                )
                .unwrap();
            at += n;
        }
        prop_assert_eq!(&whole, &read_in);
        // Garbage in front costs at most the first frame.
        let got: Vec<Packet> = whole.into_iter().filter_map(Result::ok).collect();
        prop_assert!(got.len() + 1 >= ps.len());
        prop_assert!(is_subsequence(&got, &ps));
    }
}

#[test]
fn every_error_kind_is_reported_and_counted() {
    let mut d = Decoder::new();
    let mut errs = Vec::new();
    let mut push = |d: &mut Decoder, bytes: &[u8]| d.feed(bytes, |r| errs.push(r));
    // Oversized: a long run without a delimiter.
    push(&mut d, &[7u8; 200]);
    push(&mut d, &[0]);
    // Bad COBS: a code byte pointing past the end.
    push(&mut d, &[9, 1, 0]);
    // Too short: one data byte.
    push(&mut d, &[2, 5, 0]);
    // CRC mismatch: a good frame with its payload altered.
    let p = Packet::SlaveCommand(SlaveCommand {
        seq: 1,
        t_host_us: 2,
        force: Vec3::along_x(Force::from_raw(3)),
    });
    let mut buf = Frame::encode(&p).as_bytes().to_vec();
    buf[2] ^= 0x40;
    push(&mut d, &buf);
    // Undecodable: good CRC over an unknown variant tag.
    let payload = [200u8, 1, 2];
    let mut body = payload.to_vec();
    body.extend_from_slice(&CRC.checksum(&payload).to_le_bytes());
    let mut framed = cobs::encode_vec(&body);
    framed.push(0);
    push(&mut d, &framed);
    // Version mismatch: a well-formed Hello of another version.
    let hello = Packet::HelloAck(HelloAck {
        version: PROTOCOL_VERSION + 1,
        device: DeviceKind::Master,
        device_id: 0,
        firmware: 0,
        accepted: true,
    });
    let mut raw = postcard::to_allocvec(&hello).unwrap();
    let crc = CRC.checksum(&raw);
    raw.extend_from_slice(&crc.to_le_bytes());
    let mut framed = cobs::encode_vec(&raw);
    framed.push(0);
    push(&mut d, &framed);
    assert_eq!(
        errs,
        vec![
            Err(FrameError::Oversized),
            Err(FrameError::Cobs),
            Err(FrameError::TooShort),
            Err(FrameError::Crc),
            Err(FrameError::Undecodable),
            Err(FrameError::VersionMismatch {
                got: PROTOCOL_VERSION + 1
            }),
        ]
    );
    let s = d.stats();
    assert_eq!(
        (
            s.oversized,
            s.cobs,
            s.too_short,
            s.crc,
            s.undecodable,
            s.version_mismatch
        ),
        (1, 1, 1, 1, 1, 1)
    );
    assert_eq!(s.bad(), 6);
    // And the decoder is back in step for the next good frame.
    let buf = Frame::encode(&p);
    let mut ok = Vec::new();
    d.feed(buf.as_bytes(), |r| ok.push(r));
    assert_eq!(ok, vec![Ok(p)]);
}
