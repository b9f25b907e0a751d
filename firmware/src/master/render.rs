//! Proxy and task rendering: the spring rule of the haptic proxy of paper
//! eq. (4) along one normal, the force and task estimate (paper section
//! 2.4) of the 3-D proxy, and the two baseline couplings the paper
//! compares against (position-position, position-force) along the
//! rendered axis.

use super::force::limit_vec;
use super::params::SessionParams;
use crate::fixed::{mul_shr, scale_q30, ONE_Q30};
use protocol::{Architecture, Force, Pos, Vec3, Vel};

/// What the baselines feed back from the slave: its position, velocity and
/// environment force in the newest applied `HostToMaster`, in internal
/// units (not `protocol::SlaveState`, the slave board's own report).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SlaveFeedback {
    pub x_s_nm: i32,
    pub v_s_um_s: i32,
    pub f_e_un: i32,
}

impl SlaveFeedback {
    /// At rest at the hand (no slave heard yet in this session).
    pub const fn at(x_m_nm: i32) -> Self {
        Self {
            x_s_nm: x_m_nm,
            v_s_um_s: 0,
            f_e_un: 0,
        }
    }

    /// The slave's reported state along the task frame's `x`, the axis
    /// the baselines couple.
    pub fn from_wire(x_s: &Vec3<Pos>, v_s: &Vec3<Vel>, f_e: &Vec3<Force>) -> Self {
        Self {
            x_s_nm: x_s.x.raw().saturating_mul(1000),
            v_s_um_s: v_s.x.raw(),
            f_e_un: f_e.x.raw().saturating_mul(1000),
        }
    }
}

/// Haptic proxy along one normal, paper eq. (4): the hand's position clipped to the rendered
/// wall (`None` = free space, the proxy is the hand). A spring of stiffness
/// `k = r Kp_m` (`r_q30 < ONE_Q30`) puts the proxy on its deformed surface,
/// `x_m - r (x_m - x_obj)`: the proxy coupling `Kp_m (x_m - x_proxy)` then
/// gives `k (x_m - x_obj)`, and the task (paper 2.4) is the spring's.
#[inline]
pub(crate) fn haptic_proxy_nm(x_obj_nm: Option<i32>, r_q30: i32, x_m_nm: i32) -> i32 {
    match x_obj_nm {
        None => x_m_nm,
        Some(o) if r_q30 == ONE_Q30 || x_m_nm <= o => o.min(x_m_nm),
        Some(o) => x_m_nm.saturating_sub(scale_q30(x_m_nm.saturating_sub(o), r_q30)),
    }
}

/// The architecture's force on the hand, uN, before fades and limits:
/// with model mediation `f_model_un`, the 3-D proxy's `Kp_m (x_proxy -
/// x_m)` (zero for the baselines, which render no model); for the
/// baselines their coupling along the task frame's `x` (hand at `x_m_nm`,
/// `v_m_um_s` along it; `<= 0` pushes the hand back).
#[inline]
pub(crate) fn architecture_force_un(
    p: &SessionParams,
    f_model_un: [i32; 3],
    x_m_nm: i32,
    v_m_um_s: i32,
    slave: &SlaveFeedback,
) -> [i32; 3] {
    match p.arch {
        Architecture::ModelMediated => f_model_un,
        Architecture::PositionPosition => {
            let fp = mul_shr::<16>(slave.x_s_nm.saturating_sub(x_m_nm), p.kp_pp_q16);
            let fv = mul_shr::<16>(slave.v_s_um_s.saturating_sub(v_m_um_s), p.kv_pp_q16);
            [fp.saturating_add(fv), 0, 0]
        }
        // Environment force pushes the hand back, scaled by alpha.
        Architecture::PositionForce => [
            mul_shr::<16>(slave.f_e_un, p.alpha_q16).saturating_neg(),
            0,
            0,
        ],
    }
}

/// Task estimate (paper section 2.4): `F_task = Kp_m (x_m - x_proxy)`,
/// faded by the watchdog gain and limited like the force actually
/// displayed, so a hand that sank in while the watchdog had the force off
/// does not ask the slave for a push the operator never felt.
#[inline]
pub(crate) fn task_force_un(p: &SessionParams, f_model_un: [i32; 3], gain_q30: i32) -> [i32; 3] {
    let f = f_model_un.map(|c| scale_q30(c.saturating_neg(), gain_q30));
    limit_vec(f, p.f_max_un)
}
