//! Emulated boards.
//!
//! - Master board: the real [`firmware::Board`] over emulated parts: joint
//!   encoders ([`firmware::Encoders`]), three PWM channels and direction
//!   pins (embedded-hal 1.0 `SetDutyCycle` and `OutputPin`, driven by the
//!   firmware's own [`PwmDirMotors`]) and a serial port (embedded-io
//!   `Read + ReadReady + Write`, [`firmware::emulated::MemSerial`]).
//! - Slave board: there is no slave firmware; [`SlaveBoard`] is the robot's
//!   side of the host link: it answers `Hello`, applies each
//!   `SlaveCommand.force` (a 3-D vector) to the arm and sends a
//!   `SlaveState` (the arm's 3-D position and velocity, the wrist force)
//!   every tick.

use firmware::emulated::{EmulatedEncoders, EmulatedPin, EmulatedPwm, MemSerial};
use firmware::{Board, BoardConfig, MasterCore, Phantom, PwmDirMotors};
use protocol::frame::{Decoder, Frame};
use protocol::{DeviceKind, Force, HelloAck, Packet, Pos, SlaveState, Vel, PROTOCOL_VERSION};

use crate::plant::Vec3;
use crate::slave_robot::SlaveRobot;

/// PWM resolution of the emulated motor drivers (an 84 MHz timer at 20 kHz).
pub const PWM_MAX_DUTY: u16 = 4200;

/// Bytes each way the emulated UART holds: far more than one period
/// brings (the firmware reads at most 256 a tick, hil-sim drains `tx` every
/// tick), so no run overruns it.
pub const SIM_SERIAL_BYTES: usize = 8192;

/// The master board's serial port, in memory.
pub type SimSerial = MemSerial<SIM_SERIAL_BYTES>;

pub type SimMotors = PwmDirMotors<EmulatedPwm, EmulatedPin>;

/// The real firmware board on emulated hardware.
pub type SimMasterBoard = Board<Phantom, EmulatedEncoders, SimMotors, SimSerial>;

/// The firmware's board with the PHANToM kinematics of `cfg`.
pub fn master_board(cfg: &BoardConfig) -> SimMasterBoard {
    let core = MasterCore::new(cfg, Phantom::new(cfg));
    let motors = PwmDirMotors::from_config(
        [EmulatedPwm::new(PWM_MAX_DUTY); 3],
        [EmulatedPin::default(); 3],
        cfg,
    );
    Board::new(
        core,
        EmulatedEncoders::default(),
        motors,
        SimSerial::default(),
    )
}

/// Joint torques (Nm) the emulated motors produce now: the firmware's own
/// inverse of its duty mapping (`firmware::board` module docs).
pub fn motor_torques(board: &mut SimMasterBoard) -> [f64; 3] {
    board.motors_mut().torques_unm().map(|t| t as f64 * 1e-6)
}

/// Identity the emulated slave board reports.
pub const SLAVE_DEVICE_ID: u32 = 0x5052_0002;

/// Time over which the slave board ramps its actuator to zero once
/// commands have stopped, us.
pub const STOP_RAMP_US: u64 = 100_000;
/// "Firmware" version of the emulated slave board.
pub const SLAVE_FIRMWARE: u16 = 0x0100;

/// The robot's end of the host link.
#[derive(Debug, Clone)]
pub struct SlaveBoard {
    decoder: Decoder,
    session: bool,
    seq: u16,
    /// Time and force of the newest command, us and N.
    last_cmd_us: Option<u64>,
    last_force: Vec3,
    timeout_us: u64,
    /// Commands applied and Hellos answered.
    pub commands: u64,
    pub hellos: u64,
}

impl SlaveBoard {
    /// `timeout` (s): without a command for that long the actuator force is
    /// set to zero.
    pub fn new(timeout: f64) -> Self {
        Self {
            decoder: Decoder::new(),
            session: false,
            seq: 0,
            last_cmd_us: None,
            last_force: Vec3::ZERO,
            timeout_us: (timeout * 1e6).round().max(1.0) as u64,
            commands: 0,
            hellos: 0,
        }
    }

    pub fn decoder(&self) -> &Decoder {
        &self.decoder
    }

    pub fn session(&self) -> bool {
        self.session
    }

    /// Bytes from the host; replies (HelloAck) are appended to `out`.
    pub fn receive(
        &mut self,
        now_us: u64,
        bytes: &[u8],
        arm: &mut dyn SlaveRobot,
        out: &mut Vec<u8>,
    ) {
        // One delimiter at most per piece, so one packet at most.
        for piece in bytes.split_inclusive(|&b| b == 0) {
            let mut got = None;
            self.decoder.feed(piece, |r| got = r.ok());
            if let Some(p) = got {
                self.on_packet(now_us, p, arm, out);
            }
        }
    }

    fn on_packet(&mut self, now_us: u64, p: Packet, arm: &mut dyn SlaveRobot, out: &mut Vec<u8>) {
        match p {
            Packet::Hello(_) => {
                // A new session starts with every Hello (host restart).
                self.hellos += 1;
                self.session = true;
                self.seq = 0;
                let ack = Packet::HelloAck(HelloAck {
                    version: PROTOCOL_VERSION,
                    device: DeviceKind::Slave,
                    device_id: SLAVE_DEVICE_ID,
                    firmware: SLAVE_FIRMWARE,
                    accepted: true,
                });
                let f = Frame::encode(&ack);
                out.extend_from_slice(f.as_bytes());
            }
            Packet::SlaveCommand(c) if self.session => {
                self.commands += 1;
                self.last_force = c.force.to_si().into();
                arm.command(self.last_force);
                self.last_cmd_us = Some(now_us);
            }
            _ => {}
        }
    }

    /// One board tick: the command watchdog, then the state report (with a
    /// fresh sensor sample) appended to `out` while a session is open.
    pub fn tick(&mut self, now_us: u64, arm: &mut dyn SlaveRobot, out: &mut Vec<u8>) -> Vec3 {
        // Commands stopped: like a real drive, ramp the force down over
        // STOP_RAMP_US instead of cutting it (a cut is a step on the arm).
        match self.last_cmd_us {
            Some(t) if now_us.saturating_sub(t) > self.timeout_us => {
                let since = now_us.saturating_sub(t + self.timeout_us);
                let s = (since as f64 / STOP_RAMP_US as f64).min(1.0);
                arm.command(self.last_force * (1.0 - s));
            }
            Some(_) => {}
            None => arm.command(Vec3::ZERO),
        }
        let f_sensor = arm.sensor();
        if self.session {
            let st = Packet::SlaveState(SlaveState {
                seq: self.seq,
                t_slave_us: now_us as u32,
                x_s: protocol::Vec3::<Pos>::from_si(arm.position_m().to_array()),
                v_s: protocol::Vec3::<Vel>::from_si(arm.velocity_m_s().to_array()),
                f_sensor: protocol::Vec3::<Force>::from_si(f_sensor.to_array()),
            });
            self.seq = self.seq.wrapping_add(1);
            let f = Frame::encode(&st);
            out.extend_from_slice(f.as_bytes());
        }
        f_sensor
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{SlaveArm3, SlaveArmParams};
    use protocol::{Architecture, Hello, SlaveCommand};

    fn frame(p: &Packet) -> Vec<u8> {
        let f = Frame::encode(p);
        f.as_bytes().to_vec()
    }

    fn decode(bytes: &[u8]) -> Vec<Packet> {
        let mut d = Decoder::new();
        let mut v = Vec::new();
        d.feed(bytes, |r| v.push(r.expect("valid frame")));
        v
    }

    #[test]
    fn slave_board_answers_hello_applies_commands_and_reports_state() {
        let mut arm = SlaveArm3::new(SlaveArmParams::default(), 1);
        let mut board = SlaveBoard::new(0.05);
        let mut out = Vec::new();
        // No session: silent, and commands are ignored.
        board.tick(0, &mut arm, &mut out);
        assert!(out.is_empty());
        let cmd = |seq, f| {
            frame(&Packet::SlaveCommand(SlaveCommand {
                seq,
                t_host_us: 0,
                force: protocol::Vec3::along_x(Force::from_si(f)),
            }))
        };
        board.receive(0, &cmd(0, 5.0), &mut arm, &mut out);
        assert_eq!(arm.f_cmd_n.x, 0.0);

        let hello = Packet::Hello(Hello {
            version: PROTOCOL_VERSION,
            architecture: Architecture::ModelMediated,
            params: protocol::defaults::MASTER_PARAMS,
        });
        board.receive(1000, &frame(&hello), &mut arm, &mut out);
        match decode(&out).as_slice() {
            [Packet::HelloAck(a)] => {
                assert!(a.accepted);
                assert_eq!(a.device, DeviceKind::Slave);
            }
            other => panic!("{other:?}"),
        }
        out.clear();
        board.receive(2000, &cmd(0, 5.0), &mut arm, &mut out);
        assert!((arm.f_cmd_n.x - 5.0).abs() < 1e-9);
        board.tick(2000, &mut arm, &mut out);
        assert!(matches!(decode(&out).as_slice(), [Packet::SlaveState(s)] if s.seq == 0));
        // Commands stop: after the 50 ms timeout the actuator ramps down
        // over 100 ms, without a step, and is then off.
        board.tick(40_000, &mut arm, &mut out);
        assert!((arm.f_cmd_n.x - 5.0).abs() < 1e-9);
        let mut prev = arm.f_cmd_n.x;
        for t in (53_000..=160_000).step_by(1000) {
            board.tick(t, &mut arm, &mut out);
            assert!(
                arm.f_cmd_n.x <= prev && prev - arm.f_cmd_n.x <= 5.0 * 1000.0 / 100_000.0 + 1e-9
            );
            prev = arm.f_cmd_n.x;
        }
        assert_eq!(arm.f_cmd_n.x, 0.0);
    }

    #[test]
    fn slave_board_takes_a_3d_force_and_reports_the_3d_state() {
        let mut arm = SlaveArm3::new(SlaveArmParams::default(), 1);
        let mut env = crate::plant::Environment3::new(&[]);
        let mut board = SlaveBoard::new(0.05);
        let mut out = Vec::new();
        let hello = Packet::Hello(Hello {
            version: PROTOCOL_VERSION,
            architecture: Architecture::ModelMediated,
            params: protocol::defaults::MASTER_PARAMS,
        });
        board.receive(0, &frame(&hello), &mut arm, &mut out);
        let force = protocol::Vec3::<Force>::from_si([2.0, -12.0, 9.0]);
        let cmd = Packet::SlaveCommand(SlaveCommand {
            seq: 0,
            t_host_us: 0,
            force,
        });
        board.receive(1000, &frame(&cmd), &mut arm, &mut out);
        assert_eq!(arm.f_cmd_n, Vec3::from(force.to_si()));
        for _ in 0..1000 {
            arm.step(1e-4, &mut env);
        }
        out.clear();
        let f_sensor = board.tick(2000, &mut arm, &mut out);
        let [Packet::SlaveState(s)] = decode(&out)[..] else {
            panic!("one state report")
        };
        let (x, v) = (s.x_s.to_si(), s.v_s.to_si());
        // Pushed in -y and +z past its friction: the report follows.
        assert!(
            x[1] < -1e-3 && x[2] > 1e-3 && v[1] < 0.0 && v[2] > 0.0,
            "{x:?} {v:?}"
        );
        let mut wire_vs_arm = x.into_iter().zip(arm.x_m.to_array());
        assert!(
            wire_vs_arm.all(|(w, a)| (w - a).abs() <= 1e-6),
            "1 um on the wire"
        );
        let mut wire_vs_sensor = s.f_sensor.to_si().into_iter().zip(f_sensor.to_array());
        assert!(
            wire_vs_sensor.all(|(w, a)| (w - a).abs() <= 1e-3),
            "1 mN on the wire"
        );
    }

    #[test]
    fn emulated_motors_invert_the_firmware_duty_mapping() {
        let cfg = BoardConfig::default();
        let mut board = master_board(&cfg);
        let want = [1_234_567, -2_000_000, 10];
        firmware::MotorDrive::set_torques(board.motors_mut(), want).expect("infallible");
        let got = motor_torques(&mut board);
        // One duty step of 3 Nm / 4200 is 714 uNm.
        for j in 0..3 {
            assert!(
                (got[j] * 1e6 - want[j] as f64).abs() <= 715.0,
                "joint {j}: {got:?}"
            );
        }
    }
}
