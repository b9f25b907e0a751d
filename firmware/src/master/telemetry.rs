//! What the core is doing, for logs and tests: each quantity once, in the
//! tick's internal units; the wire-unit views round them.

use crate::fixed::div1000_round;
use protocol::{Architecture, Force, Pos, SpringStiffness, Vel};

/// The scalar quantities are along the rendered axis, the task frame's
/// `x`; the `space` ones are the same in all three axes of the task frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    /// Hand (device) position along the rendered axis from home, nm.
    pub x_m_nm: i32,
    /// Its velocity, um/s.
    pub v_m_um_s: i32,
    /// Commanded motor force along the rendered axis (`<= 0` pushes the
    /// hand back), after fades and the force limit, uN.
    pub f_m_un: i32,
    /// Haptic proxy (paper eq. 4), nm.
    pub x_proxy_nm: i32,
    /// Rendered master object `x_obj_m`, nm; `None` = no object.
    pub x_obj_nm: Option<i32>,
    /// Task force sent to the host (paper section 2.4), uN.
    pub f_task_un: i32,
    /// Joint torques of the last tick, uNm.
    pub torques_unm: [i32; 3],
    /// The link watchdog has tripped and not recovered yet.
    pub watchdog: bool,
    /// Safe state after a version mismatch.
    pub safe: bool,
    /// Round trip from the newest `t_echo_us`.
    pub rtt_us: Option<u32>,
    /// A session is open.
    pub session: bool,
    pub architecture: Architecture,
    /// A model jump (detection, removal, change of model structure) is
    /// being rendered (paper section 4.2).
    pub transition: bool,
    /// Stiffness rendered now when the rendered object is a spring, Q16
    /// uN/nm (at most `Kp_m`); `None` for a wall or no object.
    pub k_model_q16: Option<i32>,
    /// Hand, proxy, commanded force and task force in the task frame.
    pub space: Space,
    /// Counters: host packets applied, stale or duplicate dropped, seq gaps.
    pub rx_applied: u32,
    pub rx_dropped: u32,
    pub rx_lost: u32,
}

/// What the core renders in three axes (task frame: nm, uN).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Space {
    pub x_m_nm: [i32; 3],
    pub x_proxy_nm: [i32; 3],
    pub f_m_un: [i32; 3],
    pub f_task_un: [i32; 3],
}

fn pos(nm: i32) -> Pos {
    Pos::from_raw(div1000_round(nm))
}

/// Wire-unit views, rounded as the outgoing packet rounds them.
impl Telemetry {
    pub fn x_m(&self) -> Pos {
        pos(self.x_m_nm)
    }

    pub fn v_m(&self) -> Vel {
        Vel::from_raw(self.v_m_um_s)
    }

    pub fn f_m(&self) -> Force {
        Force::from_raw(div1000_round(self.f_m_un))
    }

    pub fn x_proxy(&self) -> Pos {
        pos(self.x_proxy_nm)
    }

    pub fn x_obj(&self) -> Option<Pos> {
        self.x_obj_nm.map(pos)
    }

    pub fn f_task(&self) -> Force {
        Force::from_raw(div1000_round(self.f_task_un))
    }

    /// Stiffness rendered now, N/m (rounded), when the rendered object is a
    /// spring; `None` for a wall or no object.
    pub fn model_stiffness(&self) -> Option<SpringStiffness> {
        self.k_model_q16.map(|k| {
            // Q16 uN/nm -> N/m: * 1000 / 65536.
            let n_per_m = (k.max(0) as i64 * 1000 + (1 << 15)) >> 16;
            SpringStiffness::from_raw(n_per_m.min(u16::MAX as i64) as u16)
        })
    }

    /// A detection, removal or change of model structure is being rendered
    /// (paper section 4.2).
    pub fn jump_in_progress(&self) -> bool {
        self.transition
    }
}
