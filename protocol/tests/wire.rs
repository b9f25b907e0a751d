//! The wire format pinned byte for byte: a change to the types (units,
//! defaults, field order) that moves a byte must bump `PROTOCOL_VERSION`.
//! The expected frames were computed outside this crate from the format
//! (postcard varints, CRC-16/IBM-3740, COBS) and match protocol version 6.
use protocol::frame::{Decoder, Frame};
use protocol::*;

fn framed(architecture: Architecture, params: MasterParams) -> Frame {
    Frame::encode(&Packet::Hello(Hello {
        version: PROTOCOL_VERSION,
        architecture,
        params,
    }))
}

#[test]
fn hello_with_the_paper_defaults_is_pinned() {
    let want = [
        0x01, 0x02, 0x06, 0x16, 0x80, 0x92, 0xF4, 0x01, 0xF4, 0x03, 0xAC, 0x02, 0x32, 0x64, 0xE0,
        0xC6, 0x5B, 0xA0, 0x9C, 0x01, 0xC0, 0xB8, 0x02, 0x05, 0x21, 0x00,
    ];
    let f = framed(Architecture::ModelMediated, defaults::MASTER_PARAMS);
    assert_eq!(f.as_bytes(), &want[..]);
    let mut d = Decoder::new();
    assert_eq!(
        d.push_all(f.as_bytes()),
        Some(Ok(Packet::Hello(Hello {
            version: PROTOCOL_VERSION,
            architecture: Architecture::ModelMediated,
            params: defaults::MASTER_PARAMS,
        })))
    );
}

#[test]
fn hello_with_large_and_negative_values_is_pinned() {
    let params = MasterParams {
        kp_m: Stiffness::from_raw(4_000_000_000),
        t_move: Millis::from_raw(60_000),
        t_fade: Millis::ZERO,
        watchdog: Millis::from_raw(1),
        alpha: Scale::from_raw(10_000),
        kp_pp: Stiffness::ZERO,
        kv_pp: Damping::from_raw(123_456),
        f_max: Force::from_raw(-5_000),
    };
    let want = [
        0x01, 0x0B, 0x06, 0x02, 0x80, 0xD0, 0xAC, 0xF3, 0x0E, 0xE0, 0xD4, 0x03, 0x04, 0x01, 0x90,
        0x4E, 0x08, 0xC0, 0xC4, 0x07, 0x8F, 0x4E, 0xC4, 0x78, 0x00,
    ];
    assert_eq!(
        framed(Architecture::PositionForce, params).as_bytes(),
        &want[..]
    );
}

/// A model of two surfaces: slot 0 the paper's wall (normal -x, offset
/// -50 mm), slot 1 a 600 N/m spring facing (0, 1, 1)/sqrt(2) in Q14, slot 2
/// empty; each normal is 6 fixed little-endian bytes.
#[test]
fn a_model_of_surfaces_is_pinned() {
    let diagonal = UnitNormal::from_q14([0, 11585, 11585]).unwrap();
    let model = Model {
        slots: [
            SurfaceSlot {
                epoch: 7,
                surface: Some(Surface::along_x(Pos::from_raw(50_000), Structure::Wall)),
            },
            SurfaceSlot {
                epoch: 2,
                surface: Some(Surface {
                    normal: diagonal,
                    offset: Pos::from_raw(12_000),
                    structure: Structure::Spring {
                        k: SpringStiffness::from_raw(600),
                    },
                }),
            },
            SurfaceSlot::default(),
        ],
    };
    let p = Packet::HostToMaster(HostToMaster {
        seq: 258,
        t_echo_us: 1000,
        feedback: Feedback::Model(model),
    });
    let want = [
        0x06, 0x03, 0x82, 0x02, 0xE8, 0x07, 0x03, 0x07, 0x01, 0x02, 0xC0, 0x01, 0x01, 0x01, 0x04,
        0x9F, 0x8D, 0x06, 0x03, 0x02, 0x01, 0x01, 0x0B, 0x41, 0x2D, 0x41, 0x2D, 0xC0, 0xBB, 0x01,
        0x01, 0xD8, 0x04, 0x01, 0x03, 0x32, 0x1B, 0x00,
    ];
    let f = Frame::encode(&p);
    assert_eq!(f.as_bytes(), &want[..]);
    assert_eq!(Decoder::new().push_all(f.as_bytes()), Some(Ok(p)));
}

/// A baseline's feedback: the slave's position, velocity and force as
/// three zig-zag varint vectors.
#[test]
fn a_baselines_slave_feedback_is_pinned() {
    let p = Packet::HostToMaster(HostToMaster {
        seq: 9,
        t_echo_us: 77,
        feedback: Feedback::Slave {
            x_s: Vec3::new(Pos::from_raw(1000), Pos::from_raw(-2), Pos::from_raw(3)),
            v_s: Vec3::new(Vel::ZERO, Vel::ZERO, Vel::from_raw(-7)),
            f_e: Vec3::new(Force::from_raw(5000), Force::ZERO, Force::from_raw(1)),
        },
    });
    let want = [
        0x09, 0x03, 0x09, 0x4D, 0x01, 0xD0, 0x0F, 0x03, 0x06, 0x01, 0x04, 0x0D, 0x90, 0x4E, 0x04,
        0x02, 0xAA, 0x8D, 0x00,
    ];
    assert_eq!(Frame::encode(&p).as_bytes(), &want[..]);
}

#[test]
fn architecture_names_parse_back_and_unknown_names_list_the_choices() {
    for (a, name) in Architecture::ALL.into_iter().zip(Architecture::NAMES) {
        assert_eq!(a.name(), name);
        assert_eq!(name.parse::<Architecture>(), Ok(a));
        assert_eq!(format!("{a}"), name);
    }
    let e = "force-force"
        .parse::<Architecture>()
        .unwrap_err()
        .to_string();
    for name in Architecture::NAMES {
        assert!(e.contains(name), "{e}");
    }
}

/// Byte-by-byte decoding, as the host does.
trait PushAll {
    fn push_all(&mut self, bytes: &[u8]) -> Option<Result<Packet, frame::FrameError>>;
}

impl PushAll for Decoder {
    fn push_all(&mut self, bytes: &[u8]) -> Option<Result<Packet, frame::FrameError>> {
        bytes.iter().filter_map(|&b| self.push(b)).last()
    }
}

#[test]
fn a_failed_read_is_passed_on_and_keeps_the_frame_in_progress() {
    let f = framed(Architecture::ModelMediated, defaults::MASTER_PARAMS);
    let (head, tail) = f.as_bytes().split_at(9);
    let mut d = Decoder::new();
    let mut got = Vec::new();
    d.feed(head, |r| got.push(r));
    let failed = d.read_with(|_| Err("port closed"), |r| got.push(r));
    assert_eq!(failed, Err("port closed"));
    d.feed(tail, |r| got.push(r));
    assert_eq!(got.len(), 1);
    assert!(matches!(got[0], Ok(Packet::Hello(_))), "{got:?}");
    assert_eq!(d.stats().bad(), 0);
}
