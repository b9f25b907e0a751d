//! Periodic packets with values of a typical contact, shared by the size
//! test and the codec benchmark.
use protocol::*;

pub fn periodic() -> [(&'static str, Packet); 4] {
    [
        (
            "master_to_host",
            Packet::MasterToHost(MasterToHost {
                seq: 40_000,
                t_master_us: 8_000_000,
                x_task: Pos::from_si(0.0512),
                f_task: Force::from_si(4.2),
                x_m: Pos::from_si(0.0523),
                v_m: Vel::from_si(-0.031),
                architecture: Architecture::ModelMediated,
            }),
        ),
        (
            "host_to_master",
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
        ),
        (
            "slave_command",
            Packet::SlaveCommand(SlaveCommand {
                seq: 40_000,
                t_host_us: 8_000_000,
                force: Force::from_si(-12.5),
            }),
        ),
        (
            "slave_state",
            Packet::SlaveState(SlaveState {
                seq: 40_000,
                t_slave_us: 8_000_000,
                x_s: Pos::from_si(0.0515),
                v_s: Vel::from_si(0.002),
                f_sensor: Force::from_si(4.0),
            }),
        ),
    ]
}
