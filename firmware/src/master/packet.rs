//! The outgoing packet: event packets (handshake answers and status) first,
//! else the periodic `MasterToHost` with the task (paper section 2.4).

use crate::fixed::div1000_round;
use protocol::{
    Architecture, DeviceKind, Force, MasterToHost, Packet, Pos, Status, StatusCode, Vec3, Vel,
};

/// What the periodic packet reports, in internal units, task frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TaskReport {
    pub x_task_nm: [i32; 3],
    pub f_task_un: [i32; 3],
    pub x_m_nm: [i32; 3],
    pub v_m_um_s: [i32; 3],
    pub arch: Architecture,
}

/// nm or uN -> the wire's um or mN, rounded.
fn to_wire<T: Copy>(v: [i32; 3], unit: fn(i32) -> T) -> Vec3<T> {
    Vec3::from_array(v.map(|c| unit(div1000_round(c))))
}

/// Event packets waiting to be sent, and the periodic packets' sequence.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Outgoing {
    events: [Option<Packet>; 4],
    seq: u16,
}

impl Outgoing {
    pub const fn new() -> Self {
        Self {
            events: [None; 4],
            seq: 0,
        }
    }

    /// Queues an event packet; when full the newest replaces the last.
    pub fn push(&mut self, p: Packet) {
        if let Some(slot) = self.events.iter_mut().find(|s| s.is_none()) {
            *slot = Some(p);
        } else {
            self.events[3] = Some(p);
        }
    }

    pub fn status(&mut self, code: StatusCode, detail: u32) {
        self.push(Packet::Status(Status {
            device: DeviceKind::Master,
            code,
            detail,
        }));
    }

    /// Drops the queued events (the safe state answers afresh).
    pub fn clear_events(&mut self) {
        self.events = [None; 4];
    }

    /// A new session numbers its periodic packets from 0.
    pub fn restart_seq(&mut self) {
        self.seq = 0;
    }

    /// The oldest queued event.
    #[inline]
    pub fn pop_event(&mut self) -> Option<Packet> {
        // Usually empty: skip moving the 4 slots.
        self.events[0].as_ref()?;
        let p = self.events[0];
        // Slot by slot: `rotate_left` would link a 1.5 KB `memmove`.
        self.events[0] = self.events[1];
        self.events[1] = self.events[2];
        self.events[2] = self.events[3];
        self.events[3] = None;
        p
    }

    /// The packet of a tick in a session: an event, else the periodic one.
    #[inline]
    pub fn next(&mut self, now_us: u32, r: &TaskReport) -> Packet {
        match self.pop_event() {
            Some(p) => p,
            None => self.periodic(now_us, r),
        }
    }

    fn periodic(&mut self, now_us: u32, r: &TaskReport) -> Packet {
        let seq = self.seq;
        self.seq = seq.wrapping_add(1);
        Packet::MasterToHost(MasterToHost {
            seq,
            t_master_us: now_us,
            x_task: to_wire(r.x_task_nm, Pos::from_raw),
            f_task: to_wire(r.f_task_un, Force::from_raw),
            x_m: to_wire(r.x_m_nm, Pos::from_raw),
            v_m: Vec3::from_array(r.v_m_um_s.map(Vel::from_raw)),
            architecture: r.arch,
        })
    }
}
