//! The slots of the slave's 3-D model (paper 4.1, per surface): up to
//! [`MAX_SURFACES`] estimated surfaces, each with its own structure choice
//! and spring estimate ([`crate::selection`]), its own jump epoch and its
//! own removal rule. Which contact is on which surface is the estimator's
//! ([`crate::estimator`]); this module keeps what each slot holds.
//!
//! A slot's coordinate along its normal is the depth `-n . x` (1-D, with
//! `n = -x`: `x` itself), so the 1-D object's `x_obj`, `x_s > x_obj + dx0`
//! and the spring's `k (x - x_obj)` carry over along each normal unchanged.

use crate::config::Config;
use crate::model::{Model3, SurfaceModel, SurfaceSlot, MAX_SURFACES};
use crate::selection::{Choice, ModelSelector};
use crate::surface3::Surface3;
use crate::vec3::Vec3;

#[derive(Debug, Clone)]
struct Slot {
    /// The surface; `None` = a free slot.
    surface: Option<Surface3>,
    /// Structure and spring estimate of the surface in this slot.
    selector: ModelSelector,
    /// Incremented (wrapping) on every jump of this slot.
    epoch: u8,
    /// Time the removal condition has held without a break, s.
    free_for: f64,
    /// Time of the surface's detection, s (the oldest is replaced first).
    detected_t: f64,
}

/// The surfaces, their jumps and the counts of them.
#[derive(Debug, Clone)]
pub struct SurfaceSet {
    slots: [Slot; MAX_SURFACES],
    detections: u32,
    removals: u32,
    structure_changes: u32,
    last_jump_t: Option<f64>,
}

impl SurfaceSet {
    /// No surface, every epoch 0.
    pub fn new(cfg: &Config) -> Self {
        let slot = Slot {
            surface: None,
            selector: ModelSelector::new(cfg),
            epoch: 0,
            free_for: 0.0,
            detected_t: 0.0,
        };
        SurfaceSet {
            slots: std::array::from_fn(|_| slot.clone()),
            detections: 0,
            removals: 0,
            structure_changes: 0,
            last_jump_t: None,
        }
    }

    /// The model as the master renders it.
    pub fn model(&self) -> Model3 {
        Model3 {
            slots: std::array::from_fn(|k| {
                let s = &self.slots[k];
                SurfaceSlot {
                    epoch: s.epoch,
                    surface: s.surface.as_ref().map(|f| SurfaceModel {
                        normal: f.normal(),
                        offset_m: f.offset_m(),
                        k_obj: s.selector.spring().map(|e| e.k),
                    }),
                }
            }),
        }
    }

    /// Whether any slot holds a surface.
    pub fn any(&self) -> bool {
        self.slots.iter().any(|s| s.surface.is_some())
    }

    /// The surface in `slot`.
    pub fn surface(&self, slot: usize) -> Option<&Surface3> {
        self.slots.get(slot)?.surface.as_ref()
    }

    /// The outward normal of the surface in `slot`.
    pub fn normal(&self, slot: usize) -> Option<Vec3> {
        self.surface(slot).map(Surface3::normal)
    }

    /// Whether the surface in `slot` is modelled as a spring.
    pub fn is_spring(&self, slot: usize) -> bool {
        self.slots[slot].selector.spring().is_some()
    }

    /// Newest stiffness estimate of the lowest slot that has one, N/m.
    pub fn k_estimate(&self) -> Option<f64> {
        self.slots.iter().find_map(|s| s.selector.k_estimate())
    }

    /// Wrapping sum of the epochs: incremented on every jump.
    pub fn jump_epoch(&self) -> u8 {
        self.slots.iter().fold(0u8, |e, s| e.wrapping_add(s.epoch))
    }

    /// Detections, removals and changes of structure so far.
    pub fn jumps(&self) -> (u32, u32, u32) {
        (self.detections, self.removals, self.structure_changes)
    }

    /// Time of the latest jump, s.
    pub fn last_jump_t(&self) -> Option<f64> {
        self.last_jump_t
    }

    /// The slot for a new surface: a free one, else the one detected
    /// longest ago that `busy` leaves (the surface there is replaced).
    pub fn slot_for_new(&self, busy: impl Fn(usize) -> bool) -> Option<usize> {
        let open = |k: &usize| !busy(*k);
        (0..MAX_SURFACES)
            .filter(open)
            .find(|&k| self.slots[k].surface.is_none())
            .or_else(|| {
                (0..MAX_SURFACES).filter(open).min_by(|&a, &b| {
                    self.slots[a]
                        .detected_t
                        .total_cmp(&self.slots[b].detected_t)
                })
            })
    }

    /// A detection at `t` s in `slot` (paper 4.1: `x_obj := x_s`, along
    /// the surface's normal).
    pub fn detect(&mut self, t: f64, slot: usize, surface: Surface3) {
        let s = &mut self.slots[slot];
        s.selector.on_detection(surface.boundary_depth_m());
        s.surface = Some(surface);
        (s.free_for, s.detected_t) = (0.0, t);
        self.detections = self.detections.wrapping_add(1);
        self.mark_jump(t, slot);
    }

    /// A new contact on the known surface in `slot` begins at `x_onset` (m).
    pub fn rejoin(&mut self, slot: usize, x_onset: Vec3) {
        if let Some(s) = self.slots[slot].surface.as_mut() {
            s.rejoin(x_onset);
        }
    }

    /// One tick of a contact on the surface in `slot`: its normal and the
    /// continuous adjustment (eq. 2, only while `firm`).
    pub fn follow(&mut self, slot: usize, dt: f64, arm: (Vec3, Vec3), f_contact: Vec3, firm: bool) {
        if let Some(s) = self.slots[slot].surface.as_mut() {
            s.follow(dt, arm, f_contact, firm);
        }
    }

    /// Model structure and spring estimate along the normal of `slot`, in
    /// firm contact: the depth and its rate, and the push (recursive least
    /// squares, Ljung and Soderstrom 1983, with forgetting); while a
    /// spring, the boundary is the estimate's. Wall to spring is a jump.
    pub fn select(
        &mut self,
        t: f64,
        slot: usize,
        (x_s, v_s): (Vec3, Vec3),
        f_contact: Vec3,
        dt: f64,
    ) -> Choice {
        let s = &mut self.slots[slot];
        let Some(surface) = s.surface.as_mut() else {
            return Choice::Unchanged;
        };
        let n = surface.normal();
        let along = (-n.dot(x_s), -n.dot(v_s));
        let choice = s.selector.update(along, -n.dot(f_contact), dt);
        if let Some(e) = s.selector.spring() {
            surface.set_boundary_depth(e.x_obj);
        }
        if choice == Choice::BecameSpring {
            self.structure_changes = self.structure_changes.wrapping_add(1);
            self.mark_jump(t, slot);
        }
        choice
    }

    /// The removal rule of `slot` (paper 4.1): no contact on it and the
    /// arm (`x` m) more than `dx0` m beyond its boundary for `confirm` s
    /// without a break; whether it was removed this tick of `dt` s.
    pub fn removal(
        &mut self,
        t: f64,
        slot: usize,
        (dt, x): (f64, Vec3),
        dx0: f64,
        confirm: f64,
        in_contact: bool,
    ) -> bool {
        let s = &mut self.slots[slot];
        let beyond = !in_contact
            && s.surface
                .as_ref()
                .is_some_and(|f| f.depth_m(x) > f.boundary_depth_m() + dx0);
        s.free_for = if beyond { s.free_for + dt } else { 0.0 };
        if !(beyond && s.free_for >= confirm) {
            return false;
        }
        s.surface = None;
        s.selector.on_removal();
        self.removals = self.removals.wrapping_add(1);
        self.mark_jump(t, slot);
        true
    }

    fn mark_jump(&mut self, t: f64, slot: usize) {
        let s = &mut self.slots[slot];
        s.epoch = s.epoch.wrapping_add(1);
        self.last_jump_t = Some(t);
    }
}
