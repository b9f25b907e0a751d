//! The emergency stop in front of the real board adapter: zero torque and
//! the safe-state report in the very tick that sees the input, no session
//! while it is held, and no force step when it is released.

use firmware::board::{Board, PwmDirMotors};
use firmware::emulated::{EmulatedEncoders, EmulatedPin, EmulatedPwm};
use firmware::estop::{EmergencyStop, SAFE_DETAIL_EMERGENCY_STOP};
use firmware::master::MasterCore;
use firmware::motor_signs::SignedMotors;
use firmware::serial_queue::{Overflow, QueuedSerial, RxSink};
use firmware::{BoardConfig, Phantom};
use heapless::spsc::Queue;
use protocol::defaults::MASTER_PARAMS;
use protocol::frame::{Decoder, Frame};
use protocol::{
    Architecture, Hello, HostToMaster, Model, Packet, Pos, StatusCode, PROTOCOL_VERSION,
};
use protocol::{Feedback, Structure, Surface};

type Motors = SignedMotors<PwmDirMotors<EmulatedPwm, EmulatedPin>>;
type Rig<'a> = Board<Phantom, EmulatedEncoders, Motors, QueuedSerial<'a, 512, 256>>;

const MAX_DUTY: u16 = 9000;

fn hello() -> Packet {
    Packet::Hello(Hello {
        version: PROTOCOL_VERSION,
        architecture: Architecture::ModelMediated,
        params: MASTER_PARAMS,
    })
}

fn wall(seq: u16) -> Packet {
    Packet::HostToMaster(HostToMaster {
        seq,
        t_echo_us: 0,
        feedback: Feedback::Model(Model::single(
            Some(Surface::along_x(Pos::from_raw(1000), Structure::Wall)),
            1,
        )),
    })
}

fn send(sink: &mut RxSink<'_, 512>, p: &Packet) {
    let f = Frame::encode(p);
    assert_eq!(sink.push(f.as_bytes()), f.len());
}

/// Packets the board wrote this tick (the transmit buffer is then emptied,
/// as the board binary does after handing it to the UART).
fn sent(board: &mut Rig<'_>, dec: &mut Decoder) -> Vec<Packet> {
    let mut out = vec![];
    dec.feed(board.serial_mut().tx(), |r| out.push(r.unwrap()));
    board.serial_mut().clear_tx();
    out
}

/// Joint torques (uNm) the motors produce, from duty and direction pins,
/// in the joints' convention (motor 2 is mounted the other way round).
fn motor_torques(board: &mut Rig<'_>, invert: [bool; 3]) -> [i32; 3] {
    let mut t = board.motors_mut().inner().torques_unm();
    for (tj, &inv) in t.iter_mut().zip(invert.iter()) {
        if inv {
            *tj = -*tj;
        }
    }
    t
}

/// A session in contact: joint 1 turned 3 mm along y past a wall at 1 mm.
fn contact_counts() -> [i32; 3] {
    let q1 = (0.003f64 / 0.14).asin();
    let c1 = (q1 / std::f64::consts::TAU * (1u32 << 21) as f64).round() as i32;
    [c1, 20_000, -15_000]
}

#[test]
fn stop_zeroes_torque_in_its_tick_reports_and_releases_without_a_step() {
    let cfg = BoardConfig::default();
    let invert = [false, true, false];
    let mut q: Queue<u8, 512> = Queue::new();
    let overflow = Overflow::new();
    let (p, c) = q.split();
    let mut sink = RxSink::new(p, &overflow);
    let core = MasterCore::new(&cfg, Phantom::new(&cfg));
    let mut stop = EmergencyStop::new(&core);
    let motors = PwmDirMotors::from_config(
        [EmulatedPwm::new(MAX_DUTY); 3],
        [EmulatedPin::default(); 3],
        &cfg,
    );
    let mut board: Rig<'_> = Board::new(
        core,
        EmulatedEncoders::default(),
        SignedMotors::new(motors, invert),
        QueuedSerial::new(c),
    );
    let mut dec = Decoder::new();

    board.encoders_mut().counts = contact_counts();
    send(&mut sink, &hello());
    let mut seq = 0u16;
    let mut now = 0u32;
    let mut tick = |board: &mut Rig<'_>, sink: &mut RxSink<'_, 512>, stop_in: bool| {
        seq = seq.wrapping_add(1);
        now += 1000;
        send(sink, &wall(seq));
        stop.tick(board, now, stop_in).unwrap();
        stop.engaged()
    };
    for _ in 0..600 {
        tick(&mut board, &mut sink, false);
        board.serial_mut().clear_tx();
    }
    let before = motor_torques(&mut board, invert);
    // The signed drive reproduces the core's torques within half a duty
    // step (3 Nm / 9000 / 2), motor 2's sign included.
    let cmd = board.core().telemetry().torques_unm;
    for j in 0..3 {
        assert!((before[j] - cmd[j]).abs() <= 167, "{before:?} vs {cmd:?}");
    }
    assert!(before[0] < -900_000, "pressing the wall: {before:?}");

    // The tick that sees the input: zero duty, and the report.
    assert!(tick(&mut board, &mut sink, true));
    assert_eq!(motor_torques(&mut board, invert), [0; 3]);
    let out = sent(&mut board, &mut dec);
    assert!(
        matches!(out[..], [Packet::Status(s)]
            if s.code == StatusCode::SafeState && s.detail == SAFE_DETAIL_EMERGENCY_STOP),
        "{out:?}"
    );

    // Held for 2.5 s, with the host going on and re-sending Hello: no
    // session, no periodic packet, torque stays zero, one report a second.
    let mut reports = 0;
    for k in 0..2500 {
        if k % 500 == 0 {
            send(&mut sink, &hello());
        }
        tick(&mut board, &mut sink, true);
        assert_eq!(motor_torques(&mut board, invert), [0; 3]);
        for p in sent(&mut board, &mut dec) {
            assert!(matches!(p, Packet::Status(s) if s.code == StatusCode::SafeState));
            reports += 1;
        }
    }
    assert_eq!(reports, 2);
    assert!(!board.core().telemetry().session);

    // Released: silent and torque-free until a Hello...
    for _ in 0..100 {
        assert!(!tick(&mut board, &mut sink, false));
        assert_eq!(motor_torques(&mut board, invert), [0; 3]);
        assert!(sent(&mut board, &mut dec).is_empty());
    }
    // ...then the force fades in: no tick changes joint 1's torque by
    // more than a thirtieth of the contact torque (t_fade = 300 ms).
    send(&mut sink, &hello());
    let mut last = 0i32;
    let mut biggest_step = 0i32;
    for _ in 0..600 {
        tick(&mut board, &mut sink, false);
        board.serial_mut().clear_tx();
        let t = motor_torques(&mut board, invert)[0];
        biggest_step = biggest_step.max((t - last).abs());
        last = t;
    }
    assert!((last - before[0]).abs() < 2000, "{last} vs {}", before[0]);
    assert!(
        biggest_step < before[0].abs() / 30,
        "step {biggest_step} of {}",
        before[0]
    );
    assert_eq!(stop.engagements(), 1);
    assert_eq!(overflow.bytes(), 0);
}
