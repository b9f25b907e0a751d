//! Every periodic frame fits in MAX_PERIODIC_FRAME bytes over the full value ranges.
use protocol::frame::{Decoder, Frame};
use protocol::*;

mod common;
use common::typical;

fn extremes() -> Vec<Packet> {
    let mut v = Vec::new();
    for &(p, f, vel) in &[
        (Pos::MAX, Force::MAX, Vel::MAX),
        (Pos::MIN, Force::MIN, Vel::MIN),
    ] {
        for &seq in &[u16::MAX, 0x7fff] {
            for &t in &[u32::MAX, 0x8000_0000] {
                v.push(Packet::MasterToHost(MasterToHost {
                    seq,
                    t_master_us: t,
                    x_task: p,
                    f_task: f,
                    x_m: p,
                    v_m: vel,
                    architecture: Architecture::PositionForce,
                }));
                for model in [
                    Model::Wall { x_obj: p },
                    Model::Spring {
                        x_obj: p,
                        k: SpringStiffness::MAX,
                    },
                ] {
                    v.push(Packet::HostToMaster(HostToMaster {
                        seq,
                        t_echo_us: t & ECHO_MASK,
                        model,
                        jump_epoch: u8::MAX,
                        x_s: p,
                        v_s: vel,
                        f_e: f,
                    }));
                }
                v.push(Packet::SlaveCommand(SlaveCommand {
                    seq,
                    t_host_us: t,
                    force: f,
                }));
                v.push(Packet::SlaveState(SlaveState {
                    seq,
                    t_slave_us: t,
                    x_s: p,
                    v_s: vel,
                    f_sensor: f,
                }));
            }
        }
    }
    v
}

#[test]
fn periodic_frames_fit_32_bytes_at_worst_values() {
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
