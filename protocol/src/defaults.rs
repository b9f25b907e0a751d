//! The paper's master parameters (its Table 1 and section 5.1): the one table the host's configuration defaults and the firmware's
//! pre-handshake session both start from.

use crate::units::{Damping, Force, Millis, Scale, Stiffness};
use crate::MasterParams;

/// Haptic proxy stiffness `Kp_m`, 4000 N/m (Table 1).
pub const KP_M: Stiffness = Stiffness::from_raw(4_000_000);
/// Detection rendering time `t_move`, 0.5 s (Table 1).
pub const T_MOVE: Millis = Millis::from_raw(500);
/// Removal rendering time `t_fade`, 0.3 s (Table 1).
pub const T_FADE: Millis = Millis::from_raw(300);
/// Master link watchdog, 50 ms.
pub const WATCHDOG: Millis = Millis::from_raw(50);
/// Position-force feedback scale `alpha`, 0.1.
pub const ALPHA: Scale = Scale::from_raw(100);
/// Position-position coupling stiffness, 1500 N/m. With the 7 kg arm and a
/// 0.4 kg master the master's coupling mode sqrt(kp/m_red) is 63 rad/s
/// (10 Hz) at damping ratio 0.42, well inside 1 kHz sampling; the arm
/// follows at 2.3 Hz.
pub const KP_PP: Stiffness = Stiffness::from_raw(1_500_000);
/// Position-position coupling damping, 20 Ns/m.
pub const KV_PP: Damping = Damping::from_raw(20_000);
/// Master motor force limit along the rendered axis, 20 N.
pub const MASTER_F_MAX: Force = Force::from_raw(20_000);

/// All of the above as the handshake carries them.
pub const MASTER_PARAMS: MasterParams = MasterParams {
    kp_m: KP_M,
    t_move: T_MOVE,
    t_fade: T_FADE,
    watchdog: WATCHDOG,
    alpha: ALPHA,
    kp_pp: KP_PP,
    kv_pp: KV_PP,
    f_max: MASTER_F_MAX,
};
