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
                x_task: Vec3::from_si([0.0512, -0.012, 0.004]),
                f_task: Vec3::from_si([4.2, 0.0, -0.3]),
                x_m: Vec3::from_si([0.0523, -0.012, 0.0041]),
                v_m: Vec3::from_si([-0.031, 0.002, 0.0]),
                architecture: Architecture::ModelMediated,
            }),
        ),
        (
            "host_to_master",
            Packet::HostToMaster(HostToMaster {
                seq: 40_000,
                t_echo_us: 7_925_000,
                feedback: Feedback::Model(Model {
                    slots: [
                        SurfaceSlot {
                            epoch: 3,
                            surface: Some(Surface::along_x(Pos::from_si(0.0512), Structure::Wall)),
                        },
                        SurfaceSlot::default(),
                        SurfaceSlot::default(),
                    ],
                }),
            }),
        ),
        (
            "slave_command",
            Packet::SlaveCommand(SlaveCommand {
                seq: 40_000,
                t_host_us: 8_000_000,
                force: Vec3::from_si([-12.5, 0.4, 3.0]),
            }),
        ),
        (
            "slave_state",
            Packet::SlaveState(SlaveState {
                seq: 40_000,
                t_slave_us: 8_000_000,
                x_s: Vec3::from_si([0.0515, -0.012, 0.004]),
                v_s: Vec3::from_si([0.002, 0.0, 0.0]),
                f_sensor: Vec3::from_si([4.0, 0.1, -0.2]),
            }),
        ),
    ]
}
