//! Wire contract of the model-mediated teleoperation stack.
//!
//! Every byte that crosses a serial link (master board <-> host <-> slave
//! board) is a [`Packet`], encoded with postcard, followed by a CRC-16 and
//! COBS-framed with a `0x00` delimiter (see [`frame`]). Values are integers
//! on the wire (see [`units`]); SI conversions live in that one module, and
//! the paper's master parameters in [`defaults`].
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

pub mod datagram;
pub mod defaults;
pub mod frame;
mod periodic;
pub mod seq;
pub mod space;
pub mod units;

use core::fmt;
use core::str::FromStr;
use serde::{Deserialize, Serialize};
pub use space::{Feedback, Model, Structure, Surface, SurfaceSlot, UnitNormal, Vec3, MAX_SURFACES};
pub use units::{
    Damping, Force, Millis, Pos, Scale, SpringStiffness, Stiffness, Vel, SPRING_K_MAX,
};

/// Protocol version carried in every handshake; bump on any wire change.
pub const PROTOCOL_VERSION: u16 = 6;

/// Bits of the master clock echoed in `HostToMaster::t_echo_us`.
pub const ECHO_MASK: u32 = (1 << 28) - 1;

/// Largest framed size (COBS, CRC and delimiter included) of any periodic
/// packet: three-axis state and three surfaces. 1 kHz * 64 B * 10 bit =
/// 640 kbit/s, 69% of 921600 baud: both directions of a full-duplex link
/// fit with a quarter to spare.
pub const MAX_PERIODIC_FRAME: usize = 64;

/// Which bilateral architecture the whole system runs: the paper's
/// model-mediated one, or one of the two classical baselines of its
/// experiments (section 5.2, figure 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Architecture {
    /// Model-mediated teleoperation (the paper's subject).
    #[default]
    ModelMediated,
    /// Each side tracks the other's delayed position with a PD coupling.
    PositionPosition,
    /// The slave tracks the master position; the master displays the
    /// environment force scaled by `alpha`.
    PositionForce,
}

impl Architecture {
    /// Every architecture, in the order of [`Architecture::NAMES`].
    pub const ALL: [Architecture; 3] = [
        Architecture::ModelMediated,
        Architecture::PositionPosition,
        Architecture::PositionForce,
    ];
    /// The names the configuration files and command lines use.
    pub const NAMES: [&'static str; 3] = [
        Architecture::ModelMediated.name(),
        Architecture::PositionPosition.name(),
        Architecture::PositionForce.name(),
    ];

    /// Configuration and command-line name, e.g. `model-mediated`.
    pub const fn name(self) -> &'static str {
        match self {
            Architecture::ModelMediated => "model-mediated",
            Architecture::PositionPosition => "position-position",
            Architecture::PositionForce => "position-force",
        }
    }
}

impl fmt::Display for Architecture {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is none of [`Architecture::NAMES`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownArchitecture;

impl fmt::Display for UnknownArchitecture {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown architecture, expected {}, {} or {}",
            Architecture::NAMES[0],
            Architecture::NAMES[1],
            Architecture::NAMES[2]
        )
    }
}

impl core::error::Error for UnknownArchitecture {}

impl FromStr for Architecture {
    type Err = UnknownArchitecture;
    fn from_str(s: &str) -> Result<Self, UnknownArchitecture> {
        Architecture::ALL
            .into_iter()
            .find(|a| a.name() == s)
            .ok_or(UnknownArchitecture)
    }
}

/// Kind of board on the far end of a link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DeviceKind {
    Master,
    Slave,
}

/// Gains and times the master needs, sent by the host in the handshake
/// (units and ranges in [`units`], the paper's values in [`defaults`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct MasterParams {
    /// Proxy stiffness `Kp_m` (paper eq. 4).
    pub kp_m: Stiffness,
    /// Detection rendering time `t_move` (paper section 4.2).
    pub t_move: Millis,
    /// Removal rendering time `t_fade` (paper section 4.2).
    pub t_fade: Millis,
    /// Link watchdog: host silence after which the force fades out.
    pub watchdog: Millis,
    /// Position-force feedback scale `alpha`.
    pub alpha: Scale,
    /// Position-position coupling stiffness.
    pub kp_pp: Stiffness,
    /// Position-position coupling damping.
    pub kv_pp: Damping,
    /// Motor force limit: the largest magnitude of the Cartesian force.
    pub f_max: Force,
}

impl Default for MasterParams {
    fn default() -> Self {
        defaults::MASTER_PARAMS
    }
}

/// Host -> board: opens (or re-opens) a session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Hello {
    pub version: u16,
    pub architecture: Architecture,
    pub params: MasterParams,
}

/// Board -> host: answer to [`Hello`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct HelloAck {
    pub version: u16,
    pub device: DeviceKind,
    /// Serial number or other identity of the board.
    pub device_id: u32,
    /// Firmware version of the board, major * 256 + minor.
    pub firmware: u16,
    /// False when the board refuses the session (it then stays safe).
    pub accepted: bool,
}

/// Master -> host, every master tick (1 kHz).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct MasterToHost {
    pub seq: u16,
    /// Master clock when the packet was made, us (wraps).
    pub t_master_us: u32,
    /// Task position `x_task = x_proxy` (paper section 2.4).
    pub x_task: Vec3<Pos>,
    /// Task force `F_task = Kp_m (x_m - x_proxy)`, into the surfaces in
    /// contact (paper section 2.4).
    pub f_task: Vec3<Force>,
    pub x_m: Vec3<Pos>,
    pub v_m: Vec3<Vel>,
    pub architecture: Architecture,
}

/// Host -> master, every host tick (1 kHz).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct HostToMaster {
    pub seq: u16,
    /// Low 28 bits ([`ECHO_MASK`]) of the `t_master_us` of the newest
    /// master packet the host has acted on; `(now - t_echo_us) & ECHO_MASK`
    /// on the master is the round trip. 28 bits (a 268 s wrap, far above
    /// any round trip) keep the varint at 4 bytes.
    pub t_echo_us: u32,
    /// The model (paper eq. 2 and section 4.1) or, for the baselines, the
    /// slave's state.
    pub feedback: Feedback,
}

/// Host -> slave board, every host tick: the arm's actuator force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SlaveCommand {
    pub seq: u16,
    pub t_host_us: u32,
    pub force: Vec3<Force>,
}

/// Slave board -> host, every slave tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SlaveState {
    pub seq: u16,
    pub t_slave_us: u32,
    pub x_s: Vec3<Pos>,
    pub v_s: Vec3<Vel>,
    /// Wrist force sensor reading: the tool's push on the object.
    pub f_sensor: Vec3<Force>,
}

/// Fault and status codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StatusCode {
    Ok,
    /// The handshake carried another protocol version; the board is safe.
    VersionMismatch,
    /// Host packets stopped; the force is being faded out.
    WatchdogTimeout,
    /// Host packets came back after a watchdog timeout.
    LinkRecovered,
    /// A force or torque command was clipped at its limit.
    ForceLimit,
    /// The board is in its safe state (motors off).
    SafeState,
}

/// Any side -> any side, on events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Status {
    pub device: DeviceKind,
    pub code: StatusCode,
    /// Code-specific detail (for example the peer's version).
    pub detail: u32,
}

/// Everything that travels on a link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Packet {
    Hello(Hello),
    HelloAck(HelloAck),
    MasterToHost(MasterToHost),
    HostToMaster(HostToMaster),
    SlaveCommand(SlaveCommand),
    SlaveState(SlaveState),
    Status(Status),
}

impl Packet {
    /// Protocol version carried by a handshake packet, if it is one.
    pub fn handshake_version(&self) -> Option<u16> {
        match self {
            Packet::Hello(h) => Some(h.version),
            Packet::HelloAck(a) => Some(a.version),
            _ => None,
        }
    }

    /// Sequence number of a periodic packet, if it is one.
    pub fn periodic_seq(&self) -> Option<u16> {
        match self {
            Packet::MasterToHost(p) => Some(p.seq),
            Packet::HostToMaster(p) => Some(p.seq),
            Packet::SlaveCommand(p) => Some(p.seq),
            Packet::SlaveState(p) => Some(p.seq),
            _ => None,
        }
    }
}
