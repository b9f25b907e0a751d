//! The wire format pinned byte for byte: a change to the types (units,
//! defaults, field order) that moves a byte must bump `PROTOCOL_VERSION`.
//! The expected frames were computed outside this crate from the format
//! (postcard varints, CRC-16/IBM-3740, COBS) and match protocol version 5.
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
        0x01, 0x02, 0x05, 0x16, 0x80, 0x92, 0xF4, 0x01, 0xF4, 0x03, 0xAC, 0x02, 0x32, 0x64, 0xE0,
        0xC6, 0x5B, 0xA0, 0x9C, 0x01, 0xC0, 0xB8, 0x02, 0x3E, 0x4F, 0x00,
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
        0x01, 0x0B, 0x05, 0x02, 0x80, 0xD0, 0xAC, 0xF3, 0x0E, 0xE0, 0xD4, 0x03, 0x04, 0x01, 0x90,
        0x4E, 0x08, 0xC0, 0xC4, 0x07, 0x8F, 0x4E, 0x11, 0x26, 0x00,
    ];
    assert_eq!(
        framed(Architecture::PositionForce, params).as_bytes(),
        &want[..]
    );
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
