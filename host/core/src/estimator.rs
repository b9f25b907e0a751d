//! Model estimation on the slave (paper sections 2.2 and 4.1): the contact
//! detector (paper eq. 1, [`crate::contact`]) places the object, the model
//! follows a lasting contact continuously (paper eq. 2) and jumps at a
//! detection or a removal; per contact the structure may become a spring
//! estimated online ([`crate::selection`]). The output is the
//! [`ObjectModel`] itself, with the jump of the tick.
//!
//! The jumps are kept isolated (paper section 4):
//! - a detection places the object where the contact began (`x_onset`);
//! - only a new contact can be a detection: while one contact lasts the
//!   object is the same, and the model follows it continuously even when
//!   the arm, pressing through its compliant tool mount, is thrown back
//!   more than `dx0`;
//! - with a model in place, a new contact must last `redetect_confirm`
//!   before it moves the model: the tool ringing on its mount after an
//!   impact reads as a short contact;
//! - the model follows the contact (eq. 2) only while the force is above
//!   the entry threshold: inside the hysteresis band the contact is kept,
//!   but a tool ringing after a release must not drag the model along with
//!   an arm that moves on into free space;
//! - a removal needs free space beyond the object for `removal_confirm`
//!   without a break, so one dip of force during an impact rebound is not
//!   taken for a removed object.

use crate::config::{Config, NOMINAL_DT};
use crate::contact::{ContactDetector, ContactSample, ContactSettings};
use crate::model::ObjectModel;
use crate::selection::{Choice, ModelSelector};
use crate::surface3::eq2_gain;

/// A discrete model jump (paper 4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Jump {
    /// An unknown object was found: `x_obj := x_s`.
    Detection,
    /// The expected object is gone: no object.
    Removal,
    /// The object's model changed structure, wall to spring: a jump for the
    /// master, but the same object.
    Structure,
}

/// What one estimator tick concluded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The model after this tick.
    pub model: ObjectModel,
    /// The jump of this tick, if any.
    pub jump: Option<Jump>,
    /// The contact detector's conclusion (its filtered force drives the
    /// force law too).
    pub contact: ContactSample,
}

/// Model estimator state.
#[derive(Debug, Clone)]
pub struct ModelEstimator {
    lambda: f64,
    removal_confirm: f64,
    redetect_confirm: f64,
    dx0: f64,
    detector: ContactDetector,
    /// Time the removal condition has held without a break, s.
    free_for: f64,
    /// Time the present contact has lasted, s (0 out of contact).
    contact_for: f64,
    /// `(dt, 1 - exp(-lambda dt))` of the last tick (eq. 2 discretised).
    adjust_gain: (f64, f64),
    /// Surface of the object, m; `None` = no object.
    x_obj: Option<f64>,
    /// Structure of the model and the spring estimate.
    selector: ModelSelector,
    jump_epoch: u8,
    detections: u32,
    removals: u32,
    structure_changes: u32,
    last_jump_t: Option<f64>,
}

impl ModelEstimator {
    /// No object, epoch 0.
    pub fn new(cfg: &Config) -> Self {
        let lambda = cfg.lambda();
        ModelEstimator {
            lambda,
            removal_confirm: cfg.removal_confirm_ms * 1e-3,
            redetect_confirm: cfg.redetect_confirm_ms * 1e-3,
            dx0: cfg.dx0,
            detector: ContactDetector::new(ContactSettings {
                f_threshold: cfg.f_threshold,
                lpf_hz: cfg.force_lpf.then_some(cfg.force_lpf_hz),
                tool_mass: cfg.tool_mass,
                noise_sigmas: cfg.contact_noise_sigmas,
                release: cfg.contact_release,
                dt: NOMINAL_DT,
            }),
            free_for: 0.0,
            contact_for: 0.0,
            adjust_gain: (NOMINAL_DT, eq2_gain(lambda, NOMINAL_DT)),
            x_obj: None,
            selector: ModelSelector::new(cfg),
            jump_epoch: 0,
            detections: 0,
            removals: 0,
            structure_changes: 0,
            last_jump_t: None,
        }
    }

    /// The present model.
    pub fn model(&self) -> ObjectModel {
        match (self.x_obj, self.selector.spring()) {
            (Some(x_obj), Some(e)) => ObjectModel::Spring { x_obj, k_obj: e.k },
            (Some(x_obj), None) => ObjectModel::Wall { x_obj },
            (None, _) => ObjectModel::NoObject,
        }
    }

    /// Newest online stiffness estimate, N/m (`model` = `spring` or `auto`).
    pub fn k_estimate(&self) -> Option<f64> {
        self.selector.k_estimate()
    }

    /// Incremented (wrapping) on every jump.
    pub fn jump_epoch(&self) -> u8 {
        self.jump_epoch
    }

    /// Detections, removals and changes of structure so far.
    pub fn jumps(&self) -> (u32, u32, u32) {
        (self.detections, self.removals, self.structure_changes)
    }

    /// Time of the latest jump, s.
    pub fn last_jump_t(&self) -> Option<f64> {
        self.last_jump_t
    }

    /// One tick at `t` s, `dt` s after the previous: the arm's position and
    /// velocity (m, m/s) and the wrist sensor's force (N).
    pub fn step(&mut self, t: f64, dt: f64, (x_s, v_s): (f64, f64), f_sensor: f64) -> Estimate {
        let contact = self.detector.step(dt, x_s, v_s, f_sensor);
        let jump = self.follow(t, dt, x_s, &contact);
        let jump = jump.or_else(|| self.select(t, dt, (x_s, v_s), &contact));
        Estimate {
            model: self.model(),
            jump,
            contact,
        }
    }

    /// Continuous adjustment (paper eq. 2), detections and removals.
    fn follow(&mut self, t: f64, dt: f64, x_s: f64, contact: &ContactSample) -> Option<Jump> {
        let (in_contact, dx0) = (contact.in_contact, self.dx0);
        let confirm = if self.x_obj.is_some() {
            self.redetect_confirm
        } else {
            0.0
        };
        let before = self.contact_for;
        self.contact_for = if in_contact { before + dt } else { 0.0 };
        // True on the one tick at which the present contact has lasted `confirm`.
        let new_contact = in_contact && before <= confirm && self.contact_for > confirm;
        let beyond = matches!(self.x_obj, Some(x_obj) if !in_contact && x_s > x_obj + dx0);
        self.free_for = if beyond { self.free_for + dt } else { 0.0 };
        let jump = match (in_contact, self.x_obj) {
            (true, None) => Some(Jump::Detection),
            (true, Some(x_obj)) if new_contact && x_s < x_obj - dx0 => Some(Jump::Detection),
            // A spring's surface is its estimate (see `select`), not eq. 2.
            (true, Some(_)) if self.selector.spring().is_some() => None,
            (true, Some(x_obj)) if contact.firm => {
                if self.adjust_gain.0 != dt {
                    self.adjust_gain = (dt, eq2_gain(self.lambda, dt));
                }
                self.x_obj = Some(x_obj + self.adjust_gain.1 * (x_s - x_obj));
                None
            }
            (false, Some(_)) if beyond && self.free_for >= self.removal_confirm => {
                Some(Jump::Removal)
            }
            _ => None,
        };
        match jump {
            Some(Jump::Detection) => {
                self.x_obj = Some(contact.x_onset);
                self.selector.on_detection(contact.x_onset);
                self.detections = self.detections.wrapping_add(1);
            }
            Some(Jump::Removal) => {
                self.x_obj = None;
                self.selector.on_removal();
                self.removals = self.removals.wrapping_add(1);
            }
            Some(Jump::Structure) | None => return None,
        }
        self.mark_jump(t);
        jump
    }

    fn mark_jump(&mut self, t: f64) {
        self.jump_epoch = self.jump_epoch.wrapping_add(1);
        self.last_jump_t = Some(t);
    }

    /// Model structure and spring estimate: in firm contact the contact
    /// force and the arm position update the recursive least-squares
    /// estimate (Ljung and Soderstrom 1983, with forgetting), which chooses
    /// the structure once per object; while a spring, the model surface is
    /// the estimate's. Wall to spring is a jump.
    fn select(
        &mut self,
        t: f64,
        dt: f64,
        arm: (f64, f64),
        contact: &ContactSample,
    ) -> Option<Jump> {
        if !(contact.firm && self.x_obj.is_some()) {
            return None;
        }
        let choice = self.selector.update(arm, contact.f_contact, dt);
        if let Some(e) = self.selector.spring() {
            self.x_obj = Some(e.x_obj);
        }
        (choice == Choice::BecameSpring).then(|| {
            self.structure_changes = self.structure_changes.wrapping_add(1);
            self.mark_jump(t);
            Jump::Structure
        })
    }
}
