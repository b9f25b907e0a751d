//! Jump rendering (paper section 4.2): where the master renders its object
//! `x_obj_m` while the received model jumps. A jump is recognised by a
//! change of `jump_epoch` (or, defensively, of the model kind); several
//! jumps between two ticks render as one. Every transition starts at the
//! location rendered at that moment, so the rendered object never steps.

use super::params::SessionParams;
use crate::fixed::{lerp, mul_shr, ONE_Q30};

/// Jump rendering in progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Transition {
    /// Rendered object follows the received model.
    None,
    /// Detection: from `start_nm` toward the current received object.
    Move { start_nm: i32, t0_us: u32 },
    /// Removal: from `start_nm` toward the current `x_m`, then no object.
    Fade { start_nm: i32, t0_us: u32 },
}

/// The received model and the object the master renders from it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct JumpRenderer {
    epoch: Option<u8>,
    /// Received object, nm (`None` = no object).
    target_nm: Option<i32>,
    trans: Transition,
    /// Object rendered at the last tick, nm.
    rendered_nm: Option<i32>,
}

impl JumpRenderer {
    /// No model received yet.
    pub const fn new() -> Self {
        Self {
            epoch: None,
            target_nm: None,
            trans: Transition::None,
            rendered_nm: None,
        }
    }

    /// A newly received model `target_nm` of `epoch` (paper eq. 3). With
    /// model mediation a jump starts a transition (paper 4.2): detection
    /// (hand beyond the new object, or pressing the old one) moves from the
    /// contact point to the new object over `t_move`; removal while in
    /// contact fades toward the hand over `t_fade`; out of contact the
    /// object is placed or removed at once.
    pub fn receive(
        &mut self,
        now_us: u32,
        x_m_nm: i32,
        epoch: u8,
        target_nm: Option<i32>,
        params: &SessionParams,
    ) {
        let jump = self.epoch != Some(epoch) || target_nm.is_some() != self.target_nm.is_some();
        let cur = self.rendered_at(now_us, x_m_nm, params);
        self.epoch = Some(epoch);
        self.target_nm = target_nm;
        if !jump || !params.model_mediated() {
            return;
        }
        let in_contact = matches!(cur, Some(c) if c < x_m_nm);
        self.trans = match (target_nm, cur) {
            (Some(t), _) if x_m_nm > t || in_contact => Transition::Move {
                start_nm: cur.map_or(x_m_nm, |c| c.min(x_m_nm)),
                t0_us: now_us,
            },
            (None, Some(c)) if in_contact => Transition::Fade {
                start_nm: c,
                t0_us: now_us,
            },
            _ => Transition::None,
        };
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
            .filter(|&c| c < x_m_nm)
        else {
            return false;
        };
        self.trans = Transition::Move {
            start_nm: x_m_nm.saturating_sub(mul_shr::<30>(x_m_nm.saturating_sub(c), gain_q30)),
            t0_us: now_us,
        };
        true
    }

    /// Rendered object location at `now_us` for the current transition.
    fn rendered_at(&self, now_us: u32, x_m_nm: i32, params: &SessionParams) -> Option<i32> {
        match self.trans {
            Transition::None => self.target_nm,
            Transition::Move { start_nm, t0_us } => {
                let s = params.t_move.progress(now_us.wrapping_sub(t0_us));
                Some(match self.target_nm {
                    Some(t) => lerp(start_nm, t, s),
                    None => start_nm,
                })
            }
            Transition::Fade { start_nm, t0_us } => {
                let s = params.t_fade.progress(now_us.wrapping_sub(t0_us));
                Some(lerp(start_nm, x_m_nm, s))
            }
        }
    }

    /// The object rendered this tick (ending a finished transition), nm;
    /// `None` without model mediation.
    pub fn render(&mut self, now_us: u32, x_m_nm: i32, params: &SessionParams) -> Option<i32> {
        if !params.model_mediated() {
            self.rendered_nm = None;
            return None;
        }
        self.rendered_nm = self.rendered_at(now_us, x_m_nm, params);
        match self.trans {
            Transition::Move { t0_us, .. }
                if params.t_move.progress(now_us.wrapping_sub(t0_us)) == ONE_Q30 =>
            {
                self.trans = Transition::None
            }
            Transition::Fade { t0_us, .. }
                if params.t_fade.progress(now_us.wrapping_sub(t0_us)) == ONE_Q30 =>
            {
                self.trans = Transition::None;
                self.rendered_nm = self.target_nm;
            }
            _ => {}
        }
        self.rendered_nm
    }

    /// Object rendered at the last tick, nm.
    pub fn rendered_nm(&self) -> Option<i32> {
        self.rendered_nm
    }

    pub fn in_transition(&self) -> bool {
        self.trans != Transition::None
    }
}
