//! What the engine tells the operator: session and link events, and why a
//! board's handshake was refused, with the messages `mmt-host` prints.

use std::fmt;

use protocol::{DeviceKind, Status, PROTOCOL_VERSION};

use super::{MASTER_TIMEOUT_US, SESSION_TIMEOUT_US, SLAVE_TIMEOUT_US};

/// Name of a board's link in messages: `master` or `slave`.
pub fn link_name(peer: DeviceKind) -> &'static str {
    match peer {
        DeviceKind::Master => "master",
        DeviceKind::Slave => "slave",
    }
}

/// Why a board's handshake was not taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// The board speaks another protocol version.
    Version { got: u16 },
    /// The board answered `accepted: false`.
    NotAccepted,
    /// A board of the other kind answered (ports swapped?).
    WrongDevice { got: DeviceKind },
}

/// Something worth telling the operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// A board accepted the Hello; periodic traffic starts.
    SessionOpened {
        peer: DeviceKind,
        device_id: u32,
        firmware: u16,
    },
    /// A board's handshake was refused (reported once per reason).
    Refused { peer: DeviceKind, reason: Refusal },
    /// No valid packet for [`SESSION_TIMEOUT_US`]: the Hello is retried.
    SessionLost { peer: DeviceKind },
    /// Delayed master packets flow: the slave follows the master's task.
    MasterLinkUp,
    /// No delayed master packet for [`MASTER_TIMEOUT_US`]: the slave holds.
    MasterLinkDown,
    /// No slave state for [`SLAVE_TIMEOUT_US`]: zero force is commanded.
    SlaveSilent,
    /// Slave states flow again: the controller runs.
    SlaveBack,
    /// A board sent a status report.
    Status { peer: DeviceKind, status: Status },
}

impl fmt::Display for Event {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Event::SessionOpened {
                peer,
                device_id,
                firmware,
            } => write!(
                f,
                "{} board accepted the session (device id {device_id}, firmware {}.{})",
                link_name(peer),
                firmware >> 8,
                firmware & 0xff
            ),
            Event::Refused { peer, reason } => match reason {
                Refusal::Version { got } => write!(
                    f,
                    "{} board speaks protocol version {got}, this host speaks \
                     {PROTOCOL_VERSION}: session refused, update the board or the host",
                    link_name(peer)
                ),
                Refusal::NotAccepted => write!(f, "{} board refused the session", link_name(peer)),
                Refusal::WrongDevice { got } => write!(
                    f,
                    "a {got:?} board answered on the {} port: session refused \
                     (are --master and --slave swapped?)",
                    link_name(peer)
                ),
            },
            Event::SessionLost { peer } => write!(
                f,
                "{} board silent for {} ms: session closed, sending Hello again",
                link_name(peer),
                SESSION_TIMEOUT_US / 1000
            ),
            Event::MasterLinkUp => write!(f, "master link up: the slave follows the master"),
            Event::MasterLinkDown => write!(
                f,
                "master link down (no master packet for {} ms): the slave holds position",
                MASTER_TIMEOUT_US / 1000
            ),
            Event::SlaveSilent => write!(
                f,
                "slave board silent (no state for {} ms): commanding zero force",
                SLAVE_TIMEOUT_US / 1000
            ),
            Event::SlaveBack => write!(f, "slave board state back: control resumed"),
            Event::Status { peer, status } => write!(
                f,
                "{} board status {:?} (detail {})",
                link_name(peer),
                status.code,
                status.detail
            ),
        }
    }
}
