//! The board adapter against mock hardware: bytes in, frames out, and the
//! documented duty -> torque mapping inverts the core's torque commands.

use core::convert::Infallible;
use firmware::board::{duty_to_torque, Board, Encoders, PwmDirMotors};
use firmware::emulated::MemSerial;
use firmware::master::MasterCore;
use firmware::{BoardConfig, Phantom};
use protocol::defaults::MASTER_PARAMS;
use protocol::frame::{Decoder, Frame};
use protocol::{Architecture, Hello, HostToMaster, Model, Packet, Pos, PROTOCOL_VERSION};
use protocol::{Feedback, Structure, Surface};
use std::cell::Cell;
use std::rc::Rc;

struct Enc(Rc<Cell<[i32; 3]>>);
impl Encoders for Enc {
    type Error = Infallible;
    fn read(&mut self) -> Result<[i32; 3], Infallible> {
        Ok(self.0.get())
    }
}

struct Pwm {
    max: u16,
    duty: u16,
}
impl embedded_hal::pwm::ErrorType for Pwm {
    type Error = Infallible;
}
impl embedded_hal::pwm::SetDutyCycle for Pwm {
    fn max_duty_cycle(&self) -> u16 {
        self.max
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Infallible> {
        self.duty = duty;
        Ok(())
    }
}

struct Pin(bool);
impl embedded_hal::digital::ErrorType for Pin {
    type Error = Infallible;
}
impl embedded_hal::digital::OutputPin for Pin {
    fn set_low(&mut self) -> Result<(), Infallible> {
        self.0 = false;
        Ok(())
    }
    fn set_high(&mut self) -> Result<(), Infallible> {
        self.0 = true;
        Ok(())
    }
}

/// Room for a few frames each way; the test drains `tx` every tick.
type Serial = MemSerial<256>;

fn send(serial: &mut Serial, p: &Packet) {
    let f = Frame::encode(p);
    assert_eq!(serial.rx.push(f.as_bytes()), f.len(), "rx overflow");
}

#[test]
fn board_answers_renders_and_drives_the_motors_as_documented() {
    let cfg = BoardConfig::default();
    let limits_unm = cfg.torque_limits_unm();
    let counts = Rc::new(Cell::new([0; 3]));
    let pwm = [0, 1, 2].map(|_| Pwm { max: 4000, duty: 0 });
    let dir = [0, 1, 2].map(|_| Pin(false));
    let mut board = Board::new(
        MasterCore::new(&cfg, Phantom::new(&cfg)),
        Enc(counts.clone()),
        PwmDirMotors::from_config(pwm, dir, &cfg),
        Serial::default(),
    );
    send(
        board.serial_mut(),
        &Packet::Hello(Hello {
            version: PROTOCOL_VERSION,
            architecture: Architecture::ModelMediated,
            params: MASTER_PARAMS,
        }),
    );
    board.tick(0).unwrap();
    let mut dec = Decoder::new();
    let mut got = vec![];
    let mut sent = board.serial_mut().tx.as_slice().to_vec();
    board.serial_mut().tx.clear();
    dec.feed(&sent, |r| got.push(r.unwrap()));
    assert!(matches!(got[..], [Packet::HelloAck(a)] if a.accepted));

    // Joint 1 turned 3 mm along y beyond a wall at 1 mm, plus off-axis.
    let q1 = (0.003f64 / 0.14).asin();
    let c1 = (q1 / std::f64::consts::TAU * (1u32 << 21) as f64).round() as i32;
    counts.set([c1, 20_000, -15_000]);
    for k in 1..=700u32 {
        send(
            board.serial_mut(),
            &Packet::HostToMaster(HostToMaster {
                seq: k as u16,
                t_echo_us: 0,
                feedback: Feedback::Model(Model::single(
                    Some(Surface::along_x(Pos::from_raw(1000), Structure::Wall)),
                    1,
                )),
            }),
        );
        board.tick(k * 1000).unwrap();
        sent.extend_from_slice(board.serial_mut().tx.as_slice());
        board.serial_mut().tx.clear();
    }
    let t = board.core().telemetry();
    let q = [c1, 20_000, -15_000].map(|c| c as f64 * std::f64::consts::TAU / (1u32 << 21) as f64);
    let y = q[0].sin() * (0.14 * q[1].cos() + 0.14 * q[2].sin());
    let expect = -4000.0 * (y - 0.001) * 1e6;
    assert!(
        (t.f_m_un as f64 - expect).abs() < 1000.0,
        "{} vs {expect} uN",
        t.f_m_un
    );
    let tq = t.torques_unm;
    let (pwm, dir) = board.motors_mut().channels();
    for j in 0..3 {
        let back = duty_to_torque(pwm[j].duty, pwm[j].max, dir[j].0, limits_unm[j]);
        // Half a duty step: 3 Nm / 4000 / 2.
        assert!(
            (back - tq[j]).abs() <= 376,
            "joint {j}: {back} vs {}",
            tq[j]
        );
    }
    // About r * F_y = 0.133 m * -7.4 N.
    assert!(
        tq[0] < -900_000,
        "joint 1 pushes the hand back along -y: {}",
        tq[0]
    );
    assert!(!dir[0].0);
    assert_eq!(board.decoder().stats().frames_ok, 701);
    let mut periodic = 0;
    dec.feed(&sent, |r| {
        periodic += matches!(r, Ok(Packet::MasterToHost(_))) as u32
    });
    assert!(periodic >= 690, "one MasterToHost per tick: {periodic}");
}
