//! Jump rendering (paper section 4.2) of one surface along its normal:
//! where and how stiff the master renders it while the received model
//! jumps, in the coordinate `s = -n . x` (the paper's `x` for a normal
//! `-x`; the object is `s > x_obj`). A jump is recognised by a change of
//! the surface's epoch (or, defensively, of its structure: no object,
//! wall, spring), or is announced by the caller (a normal that turned);
//! several jumps between two ticks render as one. Every transition starts at the object rendered at that moment,
//! surface and stiffness, so the rendered force never steps. Within one
//! epoch a spring's stiffness changes by the passive rules of
//! [`super::stiffness`]; surface adjustments pass through, as for a wall.

use super::params::{stiffness_q16, SessionParams};
use super::stiffness::StiffnessUpdate;
use crate::fixed::{lerp, ratio_q30, scale_q30, ONE_Q30};

/// An object as the master renders it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Object {
    /// Surface, nm.
    pub x_nm: i32,
    /// Stiffness over `Kp_m`, Q30 (`ONE_Q30`: a wall, paper eq. 4).
    pub r_q30: i32,
}

/// Jump rendering in progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Transition {
    /// Rendered object follows the received model.
    None,
    /// Detection: from `start` toward the current received object, its
    /// stiffness toward the one received at the jump.
    Move { start: Object, t0_us: u32 },
    /// Removal: from `start` toward the current `x_m`, then no object.
    Fade { start: Object, t0_us: u32 },
}

/// How the master renders a model jump (paper 4.2), with the object it
/// starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JumpStart<T> {
    /// Out of contact: the object is placed or removed at once.
    AtOnce,
    /// Detection: moves from the contact point to the new object over
    /// `t_move`.
    Move { new: T },
    /// Removal while in contact: fades the old object toward the hand over
    /// the removal fade.
    Fade { old: T },
}

/// The rendering of a model jump with model mediation, the hand at
/// `x_m_nm`, the object rendered until then `rendered` and the new one
/// `new` (`None`: no object; `x_nm` gives an object's surface, nm): a
/// detection when the hand is beyond the new object or pressing the old
/// one, a fade when the object goes while the hand presses it.
#[inline]
pub fn jump_start<T: Copy>(
    x_m_nm: i32,
    rendered: Option<T>,
    new: Option<T>,
    x_nm: impl Fn(&T) -> i32,
) -> JumpStart<T> {
    let in_contact = matches!(&rendered, Some(c) if x_nm(c) < x_m_nm);
    match (new, rendered) {
        (Some(t), _) if x_m_nm > x_nm(&t) || in_contact => JumpStart::Move { new: t },
        (None, Some(c)) if in_contact => JumpStart::Fade { old: c },
        _ => JumpStart::AtOnce,
    }
}

/// A received surface along its normal: where it is, nm, and its
/// structure (`k_n_per_m`: a spring of that stiffness, N/m; `None`: a
/// wall).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Target {
    pub x_nm: i32,
    pub k_n_per_m: Option<u16>,
}

/// One received surface: its epoch, where it is (`None`: no object), and
/// a jump the caller announces (see [`JumpRenderer::receive`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Received {
    pub epoch: u8,
    pub target: Option<Target>,
    pub jump: Option<Option<Object>>,
}

/// The received model and the object the master renders from it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct JumpRenderer {
    epoch: Option<u8>,
    /// Received surface, nm (`None` = no object), and stiffness over
    /// `Kp_m`, Q30 (kept apart so a wall's tick moves what it always did).
    target_nm: Option<i32>,
    target_r_q30: i32,
    /// The rendered model is a spring (during a removal: the removed one).
    spring: bool,
    /// Last spring stiffness received, N/m, and its ratio to `Kp_m`, Q30.
    k_cache: (u16, i32),
    trans: Transition,
    stiff: StiffnessUpdate,
    /// Object rendered at the last tick: surface, nm, and stiffness, Q30.
    rendered_nm: Option<i32>,
    rendered_r_q30: i32,
}

impl JumpRenderer {
    /// No model received yet.
    pub const fn new() -> Self {
        Self {
            epoch: None,
            target_nm: None,
            target_r_q30: ONE_Q30,
            spring: false,
            k_cache: (0, 0),
            trans: Transition::None,
            stiff: StiffnessUpdate::at(ONE_Q30),
            rendered_nm: None,
            rendered_r_q30: ONE_Q30,
        }
    }

    fn target(&self) -> Option<Object> {
        self.target_nm.map(|x_nm| Object {
            x_nm,
            r_q30: self.target_r_q30,
        })
    }

    fn set_target(&mut self, t: Option<Object>) {
        self.target_nm = t.map(|t| t.x_nm);
        self.target_r_q30 = t.map_or(ONE_Q30, |t| t.r_q30);
    }

    fn set_rendered(&mut self, o: Option<Object>) {
        self.rendered_nm = o.map(|o| o.x_nm);
        self.rendered_r_q30 = o.map_or(ONE_Q30, |o| o.r_q30);
    }

    /// The object of a received surface, and whether it is a spring.
    fn object(&mut self, target: Option<Target>, params: &SessionParams) -> (Option<Object>, bool) {
        let Some(t) = target else {
            return (None, false);
        };
        let Some(k) = t.k_n_per_m else {
            let wall = Object {
                x_nm: t.x_nm,
                r_q30: ONE_Q30,
            };
            return (Some(wall), false);
        };
        if k != self.k_cache.0 {
            let k_q16 = stiffness_q16(k as u32 * 1000);
            self.k_cache = (k, ratio_q30(k_q16, params.kp_m_q16));
        }
        let spring = Object {
            x_nm: t.x_nm,
            r_q30: self.k_cache.1,
        };
        (Some(spring), true)
    }

    /// `rx` is a jump: a new epoch, another structure, or the caller's.
    pub fn jumps(&self, rx: &Received) -> bool {
        let structure = match rx.target {
            None => self.target_nm.is_some(),
            Some(t) => self.target_nm.is_none() || t.k_n_per_m.is_some() != self.spring,
        };
        self.epoch != Some(rx.epoch) || structure || rx.jump.is_some()
    }

    /// A newly received model of `epoch` (paper eq. 3). With model
    /// mediation a jump starts a transition (paper 4.2): detection (hand
    /// beyond the new object, or pressing the old one) moves from the
    /// contact point to the new object over `t_move`; removal while in
    /// contact fades toward the hand over the removal fade; out of contact the
    /// object is placed or removed at once. `jump`: the caller's own jump
    /// (a turned normal), with the object rendered until now re-expressed
    /// along the new normal (`None`: the tick's own).
    ///
    /// With other surfaces rendered, `x_m_nm` is the hand or, if farther
    /// along this normal, the proxy of the other surfaces (see
    /// `super::surfaces`).
    pub fn receive(&mut self, now_us: u32, x_m_nm: i32, rx: Received, params: &SessionParams) {
        let jumps = self.jumps(&rx);
        let (target, spring) = self.object(rx.target, params);
        if !jumps {
            self.set_target(target);
            return;
        }
        // Only a jump needs the object rendered until now.
        let cur = match rx.jump {
            Some(c) => c,
            None => self.rendered_at(now_us, x_m_nm, params),
        };
        self.epoch = Some(rx.epoch);
        self.set_target(target);
        if !params.model_mediated() {
            self.spring = spring;
            return;
        }
        self.trans = match jump_start(x_m_nm, cur, target, |o| o.x_nm) {
            JumpStart::Move { new } => Transition::Move {
                start: Object {
                    x_nm: cur.map_or(x_m_nm, |c| c.x_nm.min(x_m_nm)),
                    r_q30: cur.map_or(new.r_q30, |c| c.r_q30),
                },
                t0_us: now_us,
            },
            JumpStart::Fade { old } => Transition::Fade {
                start: old,
                t0_us: now_us,
            },
            JumpStart::AtOnce => Transition::None,
        };
        match self.trans {
            Transition::Fade { .. } => {}
            // Placed at once: a wall's tick does not set the stiffness.
            Transition::None => {
                self.spring = spring;
                self.rendered_r_q30 = self.target_r_q30;
            }
            Transition::Move { .. } => self.spring = spring,
        }
        self.stiff = StiffnessUpdate::at(target.map_or(ONE_Q30, |t| t.r_q30));
    }

    /// After a watchdog outage the hand may be deep in the object (its
    /// force was faded out to `gain_q30`). Rather than fading the gain back
    /// in on that depth, render it like a detection while beyond the object
    /// (paper 4.2): the object is re-introduced where it gives, at full
    /// gain, the force shown now, and moves to the received location over
    /// `t_move`. True if it did (the caller restores full gain).
    #[cold]
    #[inline(never)]
    pub fn reintroduce_at_hand(
        &mut self,
        now_us: u32,
        x_m_nm: i32,
        gain_q30: i32,
        params: &SessionParams,
    ) -> bool {
        if !params.model_mediated() || self.target_nm.is_none() {
            return false;
        }
        let Some(c) = self
            .rendered_at(now_us, x_m_nm, params)
            .filter(|c| c.x_nm < x_m_nm)
        else {
            return false;
        };
        let depth_nm = scale_q30(x_m_nm.saturating_sub(c.x_nm), gain_q30);
        self.trans = Transition::Move {
            start: Object {
                x_nm: x_m_nm.saturating_sub(depth_nm),
                r_q30: c.r_q30,
            },
            t0_us: now_us,
        };
        self.stiff = StiffnessUpdate::at(self.stiff.r_q30);
        true
    }

    /// Rendered object at `now_us` for the current transition.
    pub fn rendered_at(&self, now_us: u32, x_m_nm: i32, params: &SessionParams) -> Option<Object> {
        match self.trans {
            Transition::None => self.target_nm.map(|x_nm| Object {
                x_nm: x_nm.saturating_add(self.stiff.off_nm),
                r_q30: self.stiff.r_at(now_us, params.spring_decrease_ramp()),
            }),
            Transition::Move { start, t0_us } => {
                let s = params.t_move.progress(now_us.wrapping_sub(t0_us));
                Some(Object {
                    x_nm: match self.target_nm {
                        Some(t) => lerp(start.x_nm, t, s),
                        None => start.x_nm,
                    },
                    r_q30: lerp(start.r_q30, self.stiff.r_q30, s),
                })
            }
            Transition::Fade { start, t0_us } => {
                let s = params.removal_fade().progress(now_us.wrapping_sub(t0_us));
                Some(Object {
                    x_nm: lerp(start.x_nm, x_m_nm, s),
                    r_q30: start.r_q30,
                })
            }
        }
    }

    /// The surface rendered this tick (ending a finished transition), nm;
    /// `None` without model mediation. Its stiffness is
    /// [`JumpRenderer::rendered_r_q30`].
    pub fn render(&mut self, now_us: u32, x_m_nm: i32, params: &SessionParams) -> Option<i32> {
        if !params.model_mediated() {
            self.rendered_nm = None;
            return None;
        }
        match self.trans {
            // The common case, kept short: a wall is the received object
            // (its stiffness was set to `ONE_Q30` when it was received).
            Transition::None if !self.spring => self.rendered_nm = self.target_nm,
            Transition::None => {
                if let Some(x_t_nm) = self.target_nm {
                    let s = &mut self.stiff;
                    let ramp = params.spring_decrease_ramp();
                    s.update(now_us, x_m_nm, x_t_nm, self.target_r_q30, ramp);
                    self.rendered_nm = Some(x_t_nm.saturating_add(s.off_nm));
                    self.rendered_r_q30 = s.r_at(now_us, ramp);
                } else {
                    self.rendered_nm = None;
                }
            }
            Transition::Move { t0_us, .. } => {
                self.set_rendered(self.rendered_at(now_us, x_m_nm, params));
                if params.t_move.progress(now_us.wrapping_sub(t0_us)) == ONE_Q30 {
                    self.trans = Transition::None;
                }
            }
            Transition::Fade { t0_us, .. } => {
                self.set_rendered(self.rendered_at(now_us, x_m_nm, params));
                if params.removal_fade().progress(now_us.wrapping_sub(t0_us)) == ONE_Q30 {
                    self.trans = Transition::None;
                    self.set_rendered(self.target());
                }
            }
        }
        self.rendered_nm
    }

    /// Surface rendered at the last tick, nm.
    pub fn rendered_nm(&self) -> Option<i32> {
        self.rendered_nm
    }

    /// Stiffness rendered at the last tick over `Kp_m`, Q30 (`ONE_Q30`: a
    /// wall).
    pub fn rendered_r_q30(&self) -> i32 {
        self.rendered_r_q30
    }

    /// Stiffness rendered at the last tick when it is a spring, Q16 uN/nm.
    pub fn rendered_spring_k_q16(&self, kp_m_q16: i32) -> Option<i32> {
        self.rendered_nm
            .filter(|_| self.spring)
            .map(|_| scale_q30(kp_m_q16, self.rendered_r_q30))
    }

    /// A removal fade is in progress.
    pub fn fading(&self) -> bool {
        matches!(self.trans, Transition::Fade { .. })
    }

    pub fn in_transition(&self) -> bool {
        self.trans != Transition::None
    }
}
