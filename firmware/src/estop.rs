//! Emergency stop of a real board: an input that, in the tick that
//! sees it, commands zero torque and puts the board in a safe state.
//!
//! While the input is active the core is not ticked: the motors get zero
//! torque every tick, received bytes are read and discarded (a `Hello`
//! cannot reopen a session), and `Status{SafeState, detail:
//! SAFE_DETAIL_EMERGENCY_STOP}` is sent at once and then once a second.
//! On engaging, the core is replaced by its state before any session, so
//! releasing the input never steps the force back: the board stays
//! silent and torque-free until the host's next `Hello` (the host sends it
//! after a second of silence), and the new session fades the force in
//! from zero like any first session.

use crate::board::{Board, BoardError, Encoders, MotorDrive, MAX_RX_BYTES_PER_TICK};
use crate::kinematics::Kinematics;
use crate::master::MasterCore;
use embedded_io::{Read, ReadReady, Write};
use protocol::frame::{encode, MAX_FRAME};
use protocol::{DeviceKind, Packet, Status, StatusCode};

/// `Status::detail` of `SafeState` when the emergency stop caused it (the
/// core's own safe state after a version mismatch reports 0).
pub const SAFE_DETAIL_EMERGENCY_STOP: u32 = 1;

/// Period of the `SafeState` report while the stop is held, us.
const REPORT_PERIOD_US: u32 = 1_000_000;

/// The emergency-stop state machine around a [`Board`].
pub struct EmergencyStop<K: Kinematics> {
    /// The core as it was before any session.
    pristine: MasterCore<K>,
    engaged: bool,
    report_t: u32,
    engagements: u32,
}

impl<K: Kinematics + Clone> EmergencyStop<K> {
    /// `core` must not have had a session yet (take it from
    /// `MasterCore::new`): it is what the board restarts from.
    pub fn new(core: &MasterCore<K>) -> Self {
        Self {
            pristine: core.clone(),
            engaged: false,
            report_t: 0,
            engagements: 0,
        }
    }

    /// One control period: [`Board::tick`] when `stop` is false, the safe
    /// tick described in the module docs when it is true.
    #[allow(clippy::type_complexity)]
    pub fn tick<E, M, S>(
        &mut self,
        board: &mut Board<K, E, M, S>,
        now_us: u32,
        stop: bool,
    ) -> Result<(), BoardError<E::Error, M::Error, S::Error>>
    where
        E: Encoders,
        M: MotorDrive,
        S: Read + ReadReady + Write,
    {
        if !stop {
            self.engaged = false;
            return board.tick(now_us);
        }
        board
            .motors_mut()
            .set_torques([0; 3])
            .map_err(BoardError::Motor)?;
        let report = if self.engaged {
            now_us.wrapping_sub(self.report_t) >= REPORT_PERIOD_US
        } else {
            self.engaged = true;
            self.engagements = self.engagements.saturating_add(1);
            *board.core_mut() = self.pristine.clone();
            true
        };
        discard_input(board.serial_mut()).map_err(BoardError::Serial)?;
        if report {
            self.report_t = now_us;
            let p = Packet::Status(Status {
                device: DeviceKind::Master,
                code: StatusCode::SafeState,
                detail: SAFE_DETAIL_EMERGENCY_STOP,
            });
            let mut frame = [0u8; MAX_FRAME];
            if let Ok(f) = encode(&p, &mut frame) {
                board
                    .serial_mut()
                    .write_all(f)
                    .map_err(BoardError::Serial)?;
            }
        }
        Ok(())
    }

    /// The stop is engaged (its input was active at the last tick).
    pub fn engaged(&self) -> bool {
        self.engaged
    }

    /// How many times the stop engaged since start-up.
    pub fn engagements(&self) -> u32 {
        self.engagements
    }
}

/// Reads and drops what has arrived (as much as one normal tick takes).
fn discard_input<S: Read + ReadReady>(serial: &mut S) -> Result<(), S::Error> {
    let mut buf = [0u8; 32];
    let mut taken = 0;
    while taken < MAX_RX_BYTES_PER_TICK && serial.read_ready()? {
        let n = serial.read(&mut buf)?;
        if n == 0 {
            break;
        }
        taken += n;
    }
    Ok(())
}
