//! Model estimation on the slave (paper sections 2.2 and 4.1): the contact
//! detector (paper eq. 1, [`crate::contact`]) places the object, the model
//! follows a lasting contact continuously (paper eq. 2) and jumps at a
//! detection or a removal; per contact the structure may become a spring
//! estimated online ([`crate::selection`]). The output is the model
//! ([`crate::model::Model3`]) itself, with the jump of each slot this tick.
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
//!
//! In 3-D the model is up to three surfaces ([`crate::surfaces`]), each with
//! the rules above along its own normal: every contact has its
//! own hysteresis and onset and belongs to one surface while it lasts. A new
//! contact whose push lies in a known surface's matching cone (angle or
//! friction cone, [`crate::surface3`]) is on that surface: it adjusts it, or,
//! more than `dx0` in front of it once confirmed, moves it there (the old
//! boundary is hidden behind the new one: a detection in that slot). Any
//! other contact is a detection in a free slot, or in place of the oldest
//! surface not in contact. The paper's 1-D rig is the special case of
//! normals fixed at `-x` (config `surface_normals = "x"`): one contact at a
//! time, one surface, bit for bit the 1-D estimator.

use crate::config::{Config, NormalSource, NOMINAL_DT};
use crate::contact::{ContactDetector, ContactForce, ContactSettings, Touch};
use crate::force3::ToolMount;
use crate::model::{Model3, MAX_SURFACES};
use crate::selection::Choice;
use crate::surface3::{match_surface, Surface3, SurfaceSettings};
use crate::surfaces::SurfaceSet;
use crate::vec3::Vec3;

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
    pub model: Model3,
    /// The jump of each slot this tick, if any.
    pub jumps: [Option<Jump>; MAX_SURFACES],
    /// The contact force (its filtered sensor force drives the force law
    /// too).
    pub force: ContactForce,
    /// Some contact is in progress (paper eq. 1, with hysteresis).
    pub in_contact: bool,
}

impl Estimate {
    /// The first jump of this tick (1-D: the jump).
    pub fn jump(&self) -> Option<Jump> {
        self.jumps.iter().find_map(|j| *j)
    }
}

/// Which surface a contact is on.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Owner {
    /// A known surface, in this slot.
    Known(usize),
    /// A new surface, to be detected in this slot once the contact is
    /// confirmed, facing `normal`.
    New(usize, Vec3),
}

/// One contact: its hysteresis and onset, how long it has lasted, and its
/// surface while it lasts.
#[derive(Debug, Clone, Copy, Default)]
struct Channel {
    touch: Touch,
    /// Time this contact has lasted, s (0 out of contact), and the same
    /// one tick before.
    contact_for: f64,
    before: f64,
    /// Of this tick: the push at or above the entry threshold, and where
    /// the contact began, m.
    firm: bool,
    x_onset: Vec3,
    /// The hysteresis has seen this tick's push.
    stepped: bool,
    owner: Option<Owner>,
}

impl Channel {
    fn step(&mut self, push: f64, threshold: f64, release: f64, x_s: Vec3) {
        let s = self.touch.step(push, threshold, release, x_s);
        (self.firm, self.x_onset, self.stepped) = (s.firm, s.x_onset, true);
    }

    /// True on the one tick at which the contact has lasted `confirm` s.
    fn confirmed_now(&self, confirm: f64) -> bool {
        self.touch.in_contact() && self.before <= confirm && self.contact_for > confirm
    }
}
/// Model estimator state.
#[derive(Debug, Clone)]
pub struct ModelEstimator {
    removal_confirm: f64,
    redetect_confirm: f64,
    release: f64,
    /// The normal every surface has, if given (the 1-D rig: `-x`).
    fixed_normal: Option<Vec3>,
    settings: SurfaceSettings,
    detector: ContactDetector,
    /// Contacts in progress, and at most one waiting for the next.
    channels: Vec<Channel>,
    /// Contacts at once (1 with a fixed normal).
    max_contacts: usize,
    surfaces: SurfaceSet,
}

impl ModelEstimator {
    /// No object, epoch 0.
    pub fn new(cfg: &Config) -> Self {
        let fixed_normal = match cfg.surface_normals {
            NormalSource::X => Some(Vec3::MINUS_X),
            NormalSource::Estimated => None,
        };
        ModelEstimator {
            removal_confirm: cfg.removal_confirm_ms * 1e-3,
            redetect_confirm: cfg.redetect_confirm_ms * 1e-3,
            release: cfg.contact_release,
            fixed_normal,
            settings: SurfaceSettings {
                lambda_rad_s: cfg.lambda(),
                dx0_m: cfg.dx0,
                ..SurfaceSettings::default()
            },
            detector: ContactDetector::new(ContactSettings {
                f_threshold: cfg.f_threshold,
                lpf_hz: cfg.force_lpf.then_some(cfg.force_lpf_hz),
                tool_mass: cfg.tool_mass,
                noise_sigmas: cfg.contact_noise_sigmas,
                release: cfg.contact_release,
                dt: NOMINAL_DT,
                mount: (fixed_normal.is_none() && cfg.tool_mount_stiffness > 0.0).then_some(
                    ToolMount {
                        stiffness_n_per_m: cfg.tool_mount_stiffness,
                        damping_ns_per_m: cfg.tool_mount_damping,
                    },
                ),
            }),
            channels: vec![Channel::default()],
            max_contacts: if fixed_normal.is_some() {
                1
            } else {
                MAX_SURFACES
            },
            surfaces: SurfaceSet::new(cfg),
        }
    }

    /// The present model.
    pub fn model(&self) -> Model3 {
        self.surfaces.model()
    }

    /// Newest online stiffness estimate, N/m (`model` = `spring` or
    /// `auto`), of the lowest slot that has one.
    pub fn k_estimate(&self) -> Option<f64> {
        self.surfaces.k_estimate()
    }

    /// Incremented (wrapping) on every jump: the sum of the slots' epochs.
    pub fn jump_epoch(&self) -> u8 {
        self.surfaces.jump_epoch()
    }

    /// Detections, removals and changes of structure so far.
    pub fn jumps(&self) -> (u32, u32, u32) {
        self.surfaces.jumps()
    }

    /// Time of the latest jump, s.
    pub fn last_jump_t(&self) -> Option<f64> {
        self.surfaces.last_jump_t()
    }

    /// One tick at `t` s, `dt` s after the previous: the arm's position and
    /// velocity (m, m/s) and the wrist sensor's force (N).
    pub fn step(&mut self, t: f64, dt: f64, (x_s, v_s): (Vec3, Vec3), f_sensor: Vec3) -> Estimate {
        let force = self.detector.step(dt, v_s, f_sensor);
        let mut jumps = [None; MAX_SURFACES];
        self.touch(dt, x_s, &force);
        for k in 0..self.channels.len() {
            let (owner, jump) = self.follow(t, dt, (x_s, v_s), &force, self.channels[k]);
            self.channels[k].owner = owner;
            if let Some((slot, j)) = jump {
                jumps[slot] = Some(j);
            }
        }
        let (dx0, confirm) = (self.settings.dx0_m, self.removal_confirm);
        // A surface with a contact on it (every one that jumped this tick)
        // is not removed.
        for (slot, jump) in jumps.iter_mut().enumerate() {
            let owned = self.owned(slot);
            if self
                .surfaces
                .removal(t, slot, (dt, x_s), dx0, confirm, owned)
            {
                *jump = Some(Jump::Removal);
            }
        }
        Estimate {
            model: self.model(),
            jumps,
            force,
            in_contact: self.channels.iter().any(|c| c.touch.in_contact()),
        }
    }

    /// Whether a contact in progress is on the surface in `slot`.
    fn owned(&self, slot: usize) -> bool {
        self.channels
            .iter()
            .any(|c| c.owner == Some(Owner::Known(slot)))
    }

    /// Every contact's hysteresis on its own push; a contact that ended
    /// waits for the next unless another already does; the waiting one,
    /// on what the contacts in progress leave of the push, is given its
    /// surface when it begins.
    fn touch(&mut self, dt: f64, x_s: Vec3, force: &ContactForce) {
        let (thr, release) = (force.threshold, self.release);
        for ch in &mut self.channels {
            ch.stepped = false;
            let Some(owner) = ch.owner else { continue };
            let n = match owner {
                Owner::Known(slot) => self.surfaces.normal(slot),
                Owner::New(_, n) => Some(n),
            };
            ch.step(
                n.map_or(0.0, |n| -n.dot(force.f_contact)),
                thr,
                release,
                x_s,
            );
            if !ch.touch.in_contact() {
                ch.owner = None;
            }
        }
        // At most one contact waits (the one that waited before, if any),
        // and one does while fewer than `max_contacts` are in progress.
        self.channels
            .sort_by_key(|c| (c.owner.is_some(), c.stepped));
        let mut waiting = false;
        self.channels
            .retain(|c| c.owner.is_some() || !std::mem::replace(&mut waiting, true));
        if !waiting && self.channels.len() < self.max_contacts {
            self.channels.push(Channel::default());
        }
        if let Some(w) = self
            .channels
            .iter()
            .position(|c| c.owner.is_none() && !c.stepped)
        {
            let r = self.free_push(force.f_contact);
            let q = match self.fixed_normal {
                Some(n) => -n.dot(r),
                None => r.norm() - self.friction_allowance(force.f_contact),
            };
            self.channels[w].step(q, thr, release, x_s);
            if self.channels[w].touch.in_contact() {
                let owner = self.attribute(r);
                if let Some(Owner::Known(slot)) = owner {
                    self.surfaces.rejoin(slot, self.channels[w].x_onset);
                }
                self.channels[w].owner = owner;
            }
        }
        for ch in &mut self.channels {
            ch.before = ch.contact_for;
            ch.contact_for = if ch.touch.in_contact() {
                ch.before + dt
            } else {
                0.0
            };
        }
    }

    /// The push that the contacts in progress leave: `f` without its
    /// components into their surfaces.
    fn free_push(&self, f: Vec3) -> Vec3 {
        self.pushes(f, None).fold(f, |r, (n, p)| r + n * p)
    }

    /// The share of `f` of the contact on `slot`: without the pushes into
    /// the other surfaces in contact (a table's push must not tilt a
    /// wall's normal in a corner).
    fn share(&self, f: Vec3, slot: usize) -> Vec3 {
        self.pushes(f, Some(slot)).fold(f, |r, (n, p)| r + n * p)
    }

    /// Tangential force the contacts in progress may take as friction, N.
    fn friction_allowance(&self, f: Vec3) -> f64 {
        self.settings.friction_ratio * self.pushes(f, None).map(|(_, p)| p).sum::<f64>()
    }

    /// The normal of each contact in progress (but the one on `except`)
    /// and its push into it, N.
    fn pushes(&self, f: Vec3, except: Option<usize>) -> impl Iterator<Item = (Vec3, f64)> + '_ {
        self.channels.iter().filter_map(move |c| {
            let n = match c.owner? {
                Owner::Known(slot) if Some(slot) == except => return None,
                Owner::Known(slot) => self.surfaces.normal(slot)?,
                Owner::New(_, n) => n,
            };
            Some((n, (-n.dot(f)).max(0.0)))
        })
    }

    /// The surface a new contact pushing `r` is on: the known one not in
    /// contact whose matching cone holds the push, closest in angle; else a
    /// new one in a free slot or in place of the oldest not in contact.
    fn attribute(&self, r: Vec3) -> Option<Owner> {
        let busy = |slot: usize| {
            self.channels
                .iter()
                .any(|c| matches!(c.owner, Some(Owner::Known(k) | Owner::New(k, _)) if k == slot))
        };
        let open = (0..MAX_SURFACES).filter(|&k| !busy(k));
        let known = open.filter_map(|k| self.surfaces.surface(k).map(|s| (k, s)));
        if let Some(k) = match_surface(known, r) {
            return Some(Owner::Known(k));
        }
        let normal = self.fixed_normal.or_else(|| (-r).unit())?;
        let slot = self.surfaces.slot_for_new(busy)?;
        Some(Owner::New(slot, normal))
    }

    /// One tick of a contact on its surface (paper 4.1 per surface): the
    /// detection once confirmed, else the continuous adjustment (eq. 2) and
    /// the structure. The surface it is on after the tick, and its jump.
    fn follow(
        &mut self,
        t: f64,
        dt: f64,
        arm: (Vec3, Vec3),
        force: &ContactForce,
        ch: Channel,
    ) -> (Option<Owner>, Option<(usize, Jump)>) {
        let x_s = arm.0;
        let f = match ch.owner {
            Some(Owner::Known(slot)) => self.share(force.f_contact, slot),
            _ => force.f_contact,
        };
        let set = &mut self.surfaces;
        let slot = match ch.owner {
            Some(Owner::New(slot, n)) => {
                let confirm = if set.any() {
                    self.redetect_confirm
                } else {
                    0.0
                };
                if !ch.confirmed_now(confirm) {
                    return (ch.owner, None);
                }
                let surface = match self.fixed_normal {
                    Some(n) => Surface3::detect_along(self.settings, ch.x_onset, n),
                    None => Surface3::detect(self.settings, ch.x_onset, -n)
                        .unwrap_or_else(|| Surface3::detect_along(self.settings, ch.x_onset, n)),
                };
                set.detect(t, slot, surface);
                return (Some(Owner::Known(slot)), Some((slot, Jump::Detection)));
            }
            Some(Owner::Known(slot)) => slot,
            None => return (None, None),
        };
        let Some(surface) = set.surface(slot) else {
            return (None, None);
        };
        if ch.confirmed_now(self.redetect_confirm) && surface.in_front(x_s) {
            let surface = match self.fixed_normal {
                Some(n) => Surface3::detect_along(self.settings, ch.x_onset, n),
                None => Surface3::detect(self.settings, ch.x_onset, -surface.normal())
                    .unwrap_or_else(|| surface.clone()),
            };
            set.detect(t, slot, surface);
            return (ch.owner, Some((slot, Jump::Detection)));
        }
        // A spring's surface is its estimate (see `select`): neither eq. 2
        // nor the normal's estimate moves it.
        if !set.is_spring(slot) {
            set.follow(slot, dt, arm, f, ch.firm);
        }
        let jump = (ch.firm && set.select(t, slot, arm, f, dt) == Choice::BecameSpring)
            .then_some((slot, Jump::Structure));
        (ch.owner, jump)
    }
}
