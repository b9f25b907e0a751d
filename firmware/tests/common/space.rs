//! An f64 reference of the master's 3-D rendering with model mediation,
//! written from the rules in SI units and independent of the fixed-point
//! core: each surface's jump rendering (paper section 4.2) in the
//! coordinate `s = -n . x` along its normal, the hand as each surface's
//! jump rendering sees it (the hand, or the proxy of the other surfaces
//! where that is farther along the normal), a turn of a normal beyond 2
//! deg as a jump, springs by the ratio rule, the proxy as the nearest
//! point of free space (`spatial_reference`, all subsets), the watchdog's
//! fade-in of a new session and the force limit on the vector. A session
//! opened at t = 0 with a steady link: no outage, no session change.

#[path = "../spatial_reference/mod.rs"]
mod spatial_reference;

use protocol::{Feedback, HostToMaster, MasterParams, Model, Structure};
use spatial_reference::{dot, proxy, Plane};

const TURN_JUMP_DEG: f64 = 2.0;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Trans {
    None,
    /// Surface (m) and stiffness (N/m) at the start.
    Move {
        s: f64,
        k: f64,
        t0: f64,
    },
    Fade {
        s: f64,
        k: f64,
        t0: f64,
    },
}

/// One slot: its normal, the received surface (`s`, m; stiffness N/m,
/// `None` for a wall), the rendering.
#[derive(Debug, Clone, Copy)]
struct Slot {
    q14: [i16; 3],
    n: Option<[f64; 3]>,
    epoch: Option<u8>,
    target: Option<(f64, Option<f64>)>,
    trans: Trans,
    /// Proxy plane of the last tick along `n`, m.
    plane: Option<f64>,
}

/// The reference master's rendering state.
#[derive(Debug, Clone)]
pub struct Ref3 {
    kp: f64,
    t_move: f64,
    t_fade: f64,
    f_max: f64,
    first_rx: Option<f64>,
    slots: [Slot; 3],
    pub proxy: [f64; 3],
    pub f_m: [f64; 3],
    pub f_task: [f64; 3],
    /// Some surface is in a jump transition.
    pub transition: bool,
}

fn ramp(elapsed: f64, dur: f64) -> f64 {
    if dur <= 0.0 {
        1.0
    } else {
        (elapsed / dur).clamp(0.0, 1.0)
    }
}

fn lerp(a: f64, b: f64, s: f64) -> f64 {
    a + (b - a) * s
}

/// `-n . x`.
fn along(n: [f64; 3], x: [f64; 3]) -> f64 {
    -dot(n, x)
}

impl Ref3 {
    pub fn new(p: &MasterParams, board_force_limit: f64) -> Self {
        let slot = Slot {
            q14: [0; 3],
            n: None,
            epoch: None,
            target: None,
            trans: Trans::None,
            plane: None,
        };
        Self {
            kp: p.kp_m.to_si(),
            t_move: p.t_move.to_si(),
            t_fade: p.t_fade.to_si(),
            f_max: p.f_max.to_si().min(board_force_limit),
            first_rx: None,
            slots: [slot; 3],
            proxy: [0.0; 3],
            f_m: [0.0; 3],
            f_task: [0.0; 3],
            transition: false,
        }
    }

    /// The planes of the last tick (nm, as `spatial_reference` takes
    /// them), except slot `skip`, with their slot index.
    fn planes(&self, skip: Option<usize>) -> Vec<Plane> {
        let mut v = Vec::new();
        for (i, sl) in self.slots.iter().enumerate() {
            if let (Some(n), Some(s), false) = (sl.n, sl.plane, skip == Some(i)) {
                v.push(Plane {
                    n,
                    p: n.map(|c| -s * c * 1e9),
                });
            }
        }
        v
    }

    /// The hand as slot `i` sees it along `n`, m.
    fn hand(&self, i: usize, n: [f64; 3], x_m: [f64; 3]) -> f64 {
        let s_m = along(n, x_m);
        let others = self.planes(Some(i));
        if others.is_empty() {
            return s_m;
        }
        match proxy(&others, x_m.map(|c| c * 1e9)) {
            Some(q) => s_m.max(along(n, q.map(|c| c * 1e-9))),
            None => s_m,
        }
    }

    /// Surface and stiffness slot `i` renders at `t` with the hand at `h`.
    fn rendered(&self, i: usize, t: f64, h: f64) -> Option<(f64, f64)> {
        let sl = &self.slots[i];
        let k_of = |k: Option<f64>| k.map_or(self.kp, |k: f64| k.min(self.kp));
        match sl.trans {
            Trans::None => sl.target.map(|(s, k)| (s, k_of(k))),
            Trans::Move { s, k, t0 } => {
                let a = ramp(t - t0, self.t_move);
                let (ts, tk) = sl.target.map_or((s, k), |(ts, tk)| (ts, k_of(tk)));
                Some((lerp(s, ts, a), lerp(k, tk, a)))
            }
            Trans::Fade { s, k, t0 } => Some((lerp(s, h, ramp(t - t0, self.t_fade)), k)),
        }
    }

    /// Whether the last proxy lies on slot `i`'s proxy plane.
    fn holds(&self, i: usize) -> bool {
        let sl = &self.slots[i];
        match (sl.n, sl.plane) {
            (Some(n), Some(s)) => (along(n, self.proxy) - s).abs() < 1e-8,
            _ => false,
        }
    }

    pub fn receive(&mut self, t: f64, x_m: [f64; 3], h: &HostToMaster) {
        let Feedback::Model(m) = h.feedback else {
            return;
        };
        self.first_rx.get_or_insert(t);
        for i in 0..3 {
            self.receive_slot(t, x_m, i, &m);
        }
    }

    fn receive_slot(&mut self, t: f64, x_m: [f64; 3], i: usize, m: &Model) {
        let slot = m.slots[i];
        let mut turned = None;
        if let Some(f) = slot.surface.filter(|f| f.normal.q14() != self.slots[i].q14) {
            let v = f.normal.to_si();
            let len = dot(v, v).sqrt();
            let n_new = v.map(|c| c / len);
            if let Some(n_old) = self.slots[i].n {
                if dot(n_old, n_new).min(1.0).acos().to_degrees() > TURN_JUMP_DEG {
                    let h = along(n_old, x_m);
                    turned = Some(self.rendered(i, t, h).map(|(s, k)| {
                        let q = match self.holds(i) {
                            true => self.proxy,
                            false => n_old.map(|c| -s * c),
                        };
                        (along(n_new, q), k)
                    }));
                }
            }
            self.slots[i].q14 = f.normal.q14();
            self.slots[i].n = Some(n_new);
        }
        let Some(n) = self.slots[i].n else {
            return;
        };
        let target = slot.surface.map(|f| {
            let k = match f.structure {
                Structure::Wall => None,
                Structure::Spring { k } => Some(k.to_si()),
            };
            (-f.offset.to_si(), k)
        });
        let old = self.slots[i].target;
        let structure = target.is_some() != old.is_some()
            || matches!((target, old), (Some(a), Some(b)) if a.1.is_some() != b.1.is_some());
        let jump = self.slots[i].epoch != Some(slot.epoch) || structure || turned.is_some();
        if !jump {
            self.slots[i].target = target;
            return;
        }
        let h = self.hand(i, n, x_m);
        let cur = turned.unwrap_or_else(|| self.rendered(i, t, h));
        let sl = &mut self.slots[i];
        sl.epoch = Some(slot.epoch);
        sl.target = target;
        let in_contact = cur.is_some_and(|(s, _)| s < h);
        let k_new = target.map(|(_, k)| k.map_or(self.kp, |k| k.min(self.kp)));
        sl.trans = match (target, cur) {
            (Some((s_t, _)), _) if h > s_t || in_contact => Trans::Move {
                s: cur.map_or(h, |(s, _)| s.min(h)),
                k: cur.map_or(k_new.unwrap_or(self.kp), |(_, k)| k),
                t0: t,
            },
            (None, Some((s, k))) if in_contact => Trans::Fade { s, k, t0: t },
            _ => Trans::None,
        };
    }

    /// One tick at `t` with the hand at `x_m` (m): the rendering, the proxy
    /// and the forces.
    pub fn tick(&mut self, t: f64, x_m: [f64; 3]) {
        let mut planes = [None; 3];
        for (i, plane) in planes.iter_mut().enumerate() {
            let Some(n) = self.slots[i].n else {
                continue;
            };
            let s_m = along(n, x_m);
            let h = match self.slots[i].trans {
                Trans::Fade { .. } => self.hand(i, n, x_m),
                _ => s_m,
            };
            let mut r = self.rendered(i, t, h);
            match self.slots[i].trans {
                Trans::Move { t0, .. } if t - t0 >= self.t_move => {
                    self.slots[i].trans = Trans::None
                }
                Trans::Fade { t0, .. } if t - t0 >= self.t_fade => {
                    self.slots[i].trans = Trans::None;
                    r = self.rendered(i, t, h);
                }
                _ => {}
            }
            *plane = r.map(|(s, k)| match s_m > s {
                true => s_m - k / self.kp * (s_m - s),
                false => s,
            });
        }
        for (sl, p) in self.slots.iter_mut().zip(planes) {
            sl.plane = p;
        }
        self.transition = self.slots.iter().any(|s| s.trans != Trans::None);
        let x_nm = x_m.map(|c| c * 1e9);
        self.proxy = proxy(&self.planes(None), x_nm)
            .unwrap_or(x_nm)
            .map(|c| c * 1e-9);
        let gain = self.first_rx.map_or(0.0, |t0| ramp(t - t0, self.t_fade));
        let f = [0, 1, 2].map(|i| gain * self.kp * (self.proxy[i] - x_m[i]));
        let big = f.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        let scale = if big > self.f_max {
            self.f_max / big
        } else {
            1.0
        };
        self.f_m = f.map(|c| c * scale);
        self.f_task = self.f_m.map(|c| -c);
    }
}
