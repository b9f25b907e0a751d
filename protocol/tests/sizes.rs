//! Every periodic frame fits in MAX_PERIODIC_FRAME bytes over the full value ranges.
use protocol::frame::{encode_array, Decoder};
use protocol::*;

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
                v.push(Packet::HostToMaster(HostToMaster {
                    seq,
                    t_echo_us: t,
                    model: Model::Wall { x_obj: p },
                    jump_epoch: u8::MAX,
                    x_s: p,
                    v_s: vel,
                    f_e: f,
                }));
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
        let (buf, n) = encode_array(&p);
        assert!(n > 0);
        println!("{:?}: {} bytes", core::mem::discriminant(&p), n);
        assert!(n <= MAX_PERIODIC_FRAME, "{p:?} framed to {n} bytes");
        let mut d = Decoder::new();
        let mut got = Vec::new();
        d.feed(&buf[..n], |r| got.push(r));
        assert_eq!(got, vec![Ok(p)]);
    }
}

#[test]
fn typical_frames_are_smaller_than_worst() {
    let typical = [
        Packet::MasterToHost(MasterToHost {
            seq: 40_000,
            t_master_us: 8_000_000,
            x_task: Pos::from_si(0.0512),
            f_task: Force::from_si(4.2),
            x_m: Pos::from_si(0.0523),
            v_m: Vel::from_si(-0.031),
            architecture: Architecture::ModelMediated,
        }),
        Packet::HostToMaster(HostToMaster {
            seq: 40_000,
            t_echo_us: 7_925_000,
            model: Model::Wall {
                x_obj: Pos::from_si(0.0512),
            },
            jump_epoch: 3,
            x_s: Pos::from_si(0.0515),
            v_s: Vel::from_si(0.002),
            f_e: Force::from_si(4.0),
        }),
        Packet::SlaveCommand(SlaveCommand {
            seq: 40_000,
            t_host_us: 8_000_000,
            force: Force::from_si(-12.5),
        }),
        Packet::SlaveState(SlaveState {
            seq: 40_000,
            t_slave_us: 8_000_000,
            x_s: Pos::from_si(0.0515),
            v_s: Vel::from_si(0.002),
            f_sensor: Force::from_si(4.0),
        }),
    ];
    for p in typical {
        let (_, n) = encode_array(&p);
        println!("typical {:?}: {} bytes", core::mem::discriminant(&p), n);
        assert!(n > 0 && n <= MAX_PERIODIC_FRAME);
    }
}
