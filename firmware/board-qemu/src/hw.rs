//! Simulated board peripherals behind the traits the firmware's `Board`
//! adapter is generic over: what a real board's HAL would provide (the
//! in-memory parts themselves are `firmware::emulated`'s).

use firmware::board::{Board, PwmDirMotors};
use firmware::emulated::{EmulatedEncoders, EmulatedPin, EmulatedPwm, MemSerial};
use firmware::kinematics::Phantom;

/// PWM resolution of the simulated motor drive (a 20 kHz PWM from a
/// 200 MHz timer has 10 000 steps).
pub const MAX_DUTY: u16 = 10_000;

/// The UART between the master board and the host, in memory: 128 bytes
/// each way hold the frames of a few periods.
pub type Serial = MemSerial<128>;

/// The motors: PWM magnitude plus direction pin per joint.
pub type Motors = PwmDirMotors<EmulatedPwm, EmulatedPin>;

/// The real board adapter over the simulated peripherals; the UART is a
/// static of its own (zero-initialised in .bss, no start-up code).
pub type MasterBoard = Board<Phantom, EmulatedEncoders, Motors, &'static mut Serial>;
