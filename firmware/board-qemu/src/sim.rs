//! The world around the board: the simulated device and hand, and the
//! scripted host, exchanging bytes with the board's in-memory UART once per
//! period.

use crate::hio::failure;
use crate::hw::MasterBoard;
use crate::peer::Peer;
use crate::physics::{mn, Physics, Steady};
use crate::plant::Plant;
use crate::script::{
    HAND_PAST_WALL, HAND_SPEED, HAND_START, PERIOD_US, PLANT, SPRING_K, SPRING_TICK, SUBSTEPS,
    WALL_UM,
};
use firmware::config::BoardConfig;
use protocol::defaults::MASTER_PARAMS;
use protocol::frame::MAX_FRAME;
use protocol::{Pos, SpringStiffness};

/// Joint torques (Nm) the motors produce, from the PWM duty and direction
/// pins (the inverse of `firmware::board`'s documented mapping).
fn motor_torques(board: &mut MasterBoard) -> [f32; 3] {
    board.motors_mut().torques_unm().map(|t| t as f32 * 1e-6)
}

/// Where the operator's hand pulls the device at `t` s: from home,
/// after `HAND_START`, at `HAND_SPEED`, to `HAND_PAST_WALL` beyond the wall.
fn hand_position(t: f32, wall: f32) -> f32 {
    let end = wall + HAND_PAST_WALL;
    ((t - HAND_START).max(0.0) * HAND_SPEED).min(end)
}

/// The world around the board: the device and hand, and the host.
pub struct Sim {
    plant: Plant,
    pub peer: Peer,
    wall: f32,
    session_tick: Option<u32>,
    /// `F_task` the master sent at the end of the wall phase, mN.
    wall_f_task_mn: i32,
    /// The newest frame the host sent (for the `sections` profile).
    #[cfg(feature = "sections")]
    pub last_frame: [u8; MAX_FRAME],
    #[cfg(feature = "sections")]
    pub last_frame_len: usize,
}

impl Sim {
    pub fn new(cfg: &BoardConfig) -> Self {
        let Ok(plant) = Plant::new(cfg, PLANT) else {
            failure("the home pose is out of the arm's reach").fail();
        };
        Self {
            plant,
            peer: Peer::new(
                MASTER_PARAMS,
                Pos::from_raw(WALL_UM),
                (SPRING_TICK * PERIOD_US, SpringStiffness::from_raw(SPRING_K)),
            ),
            wall: WALL_UM as f32 * 1e-6,
            session_tick: None,
            wall_f_task_mn: 0,
            #[cfg(feature = "sections")]
            last_frame: [0; MAX_FRAME],
            #[cfg(feature = "sections")]
            last_frame_len: 0,
        }
    }

    /// The motors act on the plant for the next period; the encoders read
    /// where it ends.
    pub fn step_plant(&mut self, board: &mut MasterBoard, k: u32, physics: &mut Physics) {
        let tau = motor_torques(board);
        let f_axis = self.plant.axis_force(tau);
        let y_hand = hand_position(k as f32 * 1e-3, self.wall);
        let pen = self.plant.y - self.wall;
        physics.record(k, f_axis, pen, self.plant.hand_force(y_hand));
        if self.plant.step(tau, y_hand, 1e-3, SUBSTEPS).is_err() {
            failure("the device left its workspace at tick ")
                .u32(k)
                .fail();
        }
        board.encoders_mut().counts = self.plant.counts();
    }

    /// The host reads what the master sent and answers for the next tick.
    pub fn exchange(&mut self, board: &mut MasterBoard, k: u32) {
        let tx = &mut board.serial_mut().tx;
        self.peer.receive(tx.as_slice());
        tx.clear();
        if self.session_tick.is_none() && self.peer.ack().is_some_and(|a| a.accepted) {
            self.session_tick = Some(k);
        }
        if k == SPRING_TICK - 1 {
            self.wall_f_task_mn = self.peer.last_master.map_or(0, |m| m.f_task.x.raw());
        }
        let mut frame = [0u8; MAX_FRAME];
        if let Some(f) = self.peer.send((k + 1) * PERIOD_US, &mut frame) {
            if board.serial_mut().rx.push(f) != f.len() {
                failure("serial receive buffer overflowed at tick ")
                    .u32(k)
                    .fail();
            }
            #[cfg(feature = "sections")]
            {
                self.last_frame_len = f.len();
                self.last_frame[..f.len()].copy_from_slice(f);
            }
        }
    }

    /// The session opened within the first few ticks; every master packet
    /// after the handshake arrived in order, nothing was refused on either
    /// side, and the round trip is one period.
    pub fn check_link(&self, board: &MasterBoard) {
        match self.session_tick {
            Some(k) if k < 5 => {}
            _ => failure("no accepted HelloAck in the first 5 ticks").fail(),
        }
        let peer = &self.peer;
        let refused = board.decoder().stats().bad();
        if peer.seq_gaps != 0 || peer.unexpected != 0 || refused != 0 {
            failure("link errors: master seq gaps ")
                .u32(peer.seq_gaps)
                .str(", unexpected packets ")
                .u32(peer.unexpected)
                .str(", frames refused by the board ")
                .u32(refused)
                .fail();
        }
        let rtt = board.core().telemetry().rtt_us;
        if rtt != Some(PERIOD_US) {
            failure("round trip is not one period: ")
                .i32(rtt.map_or(-1, |r| r as i32))
                .fail();
        }
    }

    /// The task sent to the host is the hand's push into the model (paper
    /// section 2.4): `F_task = Kp_m (x_m - x_proxy) = -F_m`, on the wall and
    /// on the spring. Returns both, mN.
    pub fn check_task(&self, wall: &Steady, spring: &Steady) -> (i32, i32) {
        let f_task = self.peer.last_master.map_or(0, |m| m.f_task.x.raw());
        for (f_task, s) in [(self.wall_f_task_mn, wall), (f_task, spring)] {
            if ((f_task as f32 * 1e-3) + s.f).abs() > s.tol {
                failure("F_task ")
                    .i32(f_task)
                    .str(" mN differs from the contact force ")
                    .i32(mn(-s.f))
                    .str(" mN")
                    .fail();
            }
        }
        (self.wall_f_task_mn, f_task)
    }
}
