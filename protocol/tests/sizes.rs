//! Every periodic frame fits in MAX_PERIODIC_FRAME bytes over the full value ranges.
use protocol::frame::{Decoder, Frame};
use protocol::*;

mod common;
use common::typical;

/// Three spring surfaces (the largest structure) at the offset `p`, with
/// the largest epochs and diagonal normals (every component near +-0.58).
fn three_springs(p: Pos) -> Feedback {
    let slot = |n: [f64; 3]| SurfaceSlot {
        epoch: u8::MAX,
        surface: Some(Surface {
            normal: UnitNormal::from_si(n).unwrap(),
            offset: p,
            structure: Structure::Spring {
                k: SpringStiffness::MAX,
            },
        }),
    };
    Feedback::Model(Model {
        slots: [
            slot([-1.0, -1.0, -1.0]),
            slot([1.0, -1.0, 1.0]),
            slot([-1.0, 1.0, -1.0]),
        ],
    })
}

fn extremes() -> Vec<Packet> {
    let mut v = Vec::new();
    for &(p, f, vel) in &[
        (Pos::MAX, Force::MAX, Vel::MAX),
        (Pos::MIN, Force::MIN, Vel::MIN),
    ] {
        for &seq in &[u16::MAX, 0x7fff] {
            for &t in &[u32::MAX, 0x8000_0000] {
                let (pv, fv, vv) = (
                    Vec3::new(p, p, p),
                    Vec3::new(f, f, f),
                    Vec3::new(vel, vel, vel),
                );
                v.push(Packet::MasterToHost(MasterToHost {
                    seq,
                    t_master_us: t,
                    x_task: pv,
                    f_task: fv,
                    x_m: pv,
                    v_m: vv,
                    architecture: Architecture::PositionForce,
                }));
                for feedback in [
                    three_springs(p),
                    Feedback::Slave {
                        x_s: pv,
                        v_s: vv,
                        f_e: fv,
                    },
                ] {
                    v.push(Packet::HostToMaster(HostToMaster {
                        seq,
                        t_echo_us: t & ECHO_MASK,
                        feedback,
                    }));
                }
                v.push(Packet::SlaveCommand(SlaveCommand {
                    seq,
                    t_host_us: t,
                    force: fv,
                }));
                v.push(Packet::SlaveState(SlaveState {
                    seq,
                    t_slave_us: t,
                    x_s: pv,
                    v_s: vv,
                    f_sensor: fv,
                }));
            }
        }
    }
    v
}

#[test]
fn periodic_frames_fit_64_bytes_at_worst_values() {
    for p in extremes() {
        let buf = Frame::encode(&p);
        let n = buf.len();
        assert!(n > 0);
        println!("{:?}: {} bytes", core::mem::discriminant(&p), n);
        assert!(n <= MAX_PERIODIC_FRAME, "{p:?} framed to {n} bytes");
        let mut d = Decoder::new();
        let mut got = Vec::new();
        d.feed(buf.as_bytes(), |r| got.push(r));
        assert_eq!(got, vec![Ok(p)]);
    }
}

#[test]
fn typical_frames_are_smaller_than_worst() {
    for (name, p) in typical::periodic() {
        let n = Frame::encode(&p).len();
        println!("typical {name}: {n} bytes");
        assert!(n > 0 && n <= MAX_PERIODIC_FRAME);
    }
}
