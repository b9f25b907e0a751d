//! The three-axis wire types: a normal keeps its direction through the
//! wire, and a normal that is not of unit length never decodes.
use protocol::frame::{Decoder, Frame, FrameError};
use protocol::*;

fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let dot: f64 = (0..3).map(|i| a[i] * b[i]).sum();
    let na = (0..3).map(|i| a[i] * a[i]).sum::<f64>().sqrt();
    let nb = (0..3).map(|i| b[i] * b[i]).sum::<f64>().sqrt();
    (dot / (na * nb)).clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn a_normal_keeps_its_direction_within_q14_rounding() {
    let mut worst = 0.0f64;
    for i in 0..2000 {
        let t = i as f64 * 0.7;
        let v = [t.cos() * (0.3 * t).sin(), t.sin(), (1.3 * t).cos() - 0.2];
        let n = UnitNormal::from_si(v).unwrap();
        worst = worst.max(angle_deg(v, n.to_si()));
        let len: f64 = n.to_si().iter().map(|c| c * c).sum::<f64>().sqrt();
        assert!((len - 1.0).abs() < 1e-12, "renormalised length {len}");
    }
    println!("worst Q14 direction error {worst:.5} deg");
    // sqrt(3)/2 LSB of Q14 in radians.
    assert!(worst < (3f64.sqrt() / 2.0 / 16384.0).to_degrees());
}

#[test]
fn no_direction_for_a_zero_or_non_finite_vector() {
    assert_eq!(UnitNormal::from_si([0.0; 3]), None);
    assert_eq!(UnitNormal::from_si([f64::NAN, 1.0, 0.0]), None);
    assert_eq!(UnitNormal::from_si([f64::INFINITY, 0.0, 0.0]), None);
    assert!(UnitNormal::from_q14([0, 0, 0]).is_err());
    assert!(UnitNormal::from_q14([16384, 16384, 0]).is_err());
}

/// A frame whose normal bytes are altered (and its CRC recomputed, as a
/// buggy peer would send it) is refused as undecodable, not rendered.
#[test]
fn a_frame_with_a_non_unit_normal_is_refused() {
    let model = Model {
        slots: [
            SurfaceSlot {
                epoch: 1,
                surface: Some(Surface::along_x(Pos::from_si(0.05), Structure::Wall)),
            },
            SurfaceSlot::default(),
            SurfaceSlot::default(),
        ],
    };
    let good = Packet::HostToMaster(HostToMaster {
        seq: 7,
        t_echo_us: 1000,
        feedback: Feedback::Model(model),
    });
    let mut payload = postcard::to_allocvec(&good).unwrap();
    let q14 = (-16384i16).to_le_bytes();
    let at = payload
        .windows(2)
        .position(|w| w == q14)
        .expect("the normal's x component is in the payload");
    payload[at] = 0;
    payload[at + 1] = 0;
    let crc = protocol::frame::CRC.checksum(&payload).to_le_bytes();
    payload.extend_from_slice(&crc);
    let mut framed = cobs::encode_vec(&payload);
    framed.push(0);
    let mut got = Vec::new();
    Decoder::new().feed(&framed, |r| got.push(r));
    assert_eq!(got, vec![Err(FrameError::Undecodable)]);
    // The unaltered packet decodes.
    let mut ok = Vec::new();
    Decoder::new().feed(Frame::encode(&good).as_bytes(), |r| ok.push(r));
    assert_eq!(ok, vec![Ok(good)]);
}

#[test]
fn one_jump_adds_one_to_the_jump_count() {
    let mut m = Model::EMPTY;
    assert_eq!(m.jump_count(), 0);
    m.slots[0].epoch = 255;
    m.slots[2].epoch = 3;
    assert_eq!(m.jump_count(), 2);
    m.slots[1].epoch = m.slots[1].epoch.wrapping_add(1);
    assert_eq!(m.jump_count(), 3);
}
