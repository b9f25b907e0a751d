//! An f64 reference of the master-side logic (paper sections 2.3, 2.4,
//! 4.2, and the watchdog, session and spring rules of `firmware::master`), written from the specification in SI units,
//! independent of the fixed-point core, plus a rig that drives both.
#![allow(dead_code)]

pub mod space;

use firmware::master::{MasterCore, TickInput};
use firmware::Kinematics;
use protocol::{
    Architecture, Feedback, Hello, HostToMaster, MasterParams, Model, Packet, Structure,
    PROTOCOL_VERSION,
};

#[derive(Debug, Clone, Copy, PartialEq)]
enum Trans {
    None,
    /// Surface and stiffness (N/m) at the start.
    Move {
        start: f64,
        k0: f64,
        t0: f64,
    },
    Fade {
        start: f64,
        k: f64,
        t0: f64,
    },
}

/// A rendered wall: proxy (m) and stiffness (N/m).
type Wall = (f64, f64);

/// Reference master, SI units, time in seconds.
#[derive(Debug, Clone)]
pub struct RefMaster {
    board_f_max: f64,
    session: bool,
    arch: Architecture,
    kp: f64,
    kp_pp: f64,
    kv_pp: f64,
    alpha: f64,
    t_move: f64,
    t_fade: f64,
    watchdog: f64,
    f_max: f64,
    // link
    last_rx: f64,
    link_up: bool,
    tripped: bool,
    wd_g0: f64,
    wd_t0: f64,
    wd_up: bool,
    /// Closed session's force, start time, and its wall (proxy, Kp) if any.
    carry: Option<(f64, f64, Option<Wall>)>,
    pending: Option<HostToMaster>,
    last_seq: Option<u16>,
    // model
    epoch: Option<u8>,
    target: Option<f64>,
    /// Received stiffness (N/m, at most `kp`; `kp` for a wall), and whether
    /// the rendered model is a spring.
    target_k: f64,
    pub spring: bool,
    /// Spring updates within an epoch: stiffness applied or ramped toward,
    /// a decrease ramp (start stiffness, time), surface offset (m).
    k_goal: f64,
    k_ramp: Option<(f64, f64)>,
    off: f64,
    trans: Trans,
    pub rendered: Option<f64>,
    pub rendered_k: f64,
    x_s: f64,
    v_s: f64,
    f_e: f64,
    // outputs
    pub x_m: f64,
    pub v_m: f64,
    last_t: Option<f64>,
    pub proxy: f64,
    pub f_m: f64,
    pub f_task: f64,
}

fn ramp(elapsed: f64, dur: f64) -> f64 {
    if dur <= 0.0 {
        1.0
    } else {
        (elapsed / dur).clamp(0.0, 1.0)
    }
}

impl RefMaster {
    pub fn new(board_force_limit: f64) -> Self {
        Self {
            board_f_max: board_force_limit,
            session: false,
            arch: Architecture::ModelMediated,
            kp: 0.0,
            kp_pp: 0.0,
            kv_pp: 0.0,
            alpha: 0.0,
            t_move: 0.0,
            t_fade: 0.0,
            watchdog: 0.0,
            f_max: 0.0,
            last_rx: 0.0,
            link_up: false,
            tripped: false,
            wd_g0: 0.0,
            wd_t0: 0.0,
            wd_up: false,
            carry: None,
            pending: None,
            last_seq: None,
            epoch: None,
            target: None,
            target_k: 0.0,
            spring: false,
            k_goal: 0.0,
            k_ramp: None,
            off: 0.0,
            trans: Trans::None,
            rendered: None,
            rendered_k: 0.0,
            x_s: 0.0,
            v_s: 0.0,
            f_e: 0.0,
            x_m: 0.0,
            v_m: 0.0,
            last_t: None,
            proxy: 0.0,
            f_m: 0.0,
            f_task: 0.0,
        }
    }

    fn wd_gain(&self, t: f64) -> f64 {
        let s = ramp(t - self.wd_t0, self.t_fade);
        if self.wd_up {
            (self.wd_g0 + s).min(1.0)
        } else {
            (self.wd_g0 - s).max(0.0)
        }
    }

    pub fn receive(&mut self, t: f64, p: &Packet) {
        match p {
            Packet::Hello(h) if h.version == PROTOCOL_VERSION => {
                let q = &h.params;
                if self.session && self.f_m != 0.0 {
                    let wall =
                        (self.arch == Architecture::ModelMediated).then_some((self.proxy, self.kp));
                    self.carry = Some((self.f_m, t, wall));
                } else {
                    self.carry = None;
                }
                self.session = true;
                self.arch = h.architecture;
                self.kp = q.kp_m.to_si();
                self.kp_pp = q.kp_pp.to_si();
                self.kv_pp = q.kv_pp.to_si();
                self.alpha = q.alpha.to_si();
                self.t_move = q.t_move.to_si();
                self.t_fade = q.t_fade.to_si();
                self.watchdog = q.watchdog.to_si();
                self.f_max = (q.f_max.to_si().abs()).min(self.board_f_max);
                self.link_up = false;
                self.tripped = false;
                self.wd_g0 = 0.0;
                self.wd_t0 = t;
                self.wd_up = false;
                self.pending = None;
                self.last_seq = None;
                self.epoch = None;
                self.target = None;
                self.spring = false;
                self.k_goal = self.kp;
                self.k_ramp = None;
                self.off = 0.0;
                self.trans = Trans::None;
                self.rendered = None;
                self.x_s = self.x_m;
                self.v_s = 0.0;
                self.f_e = 0.0;
            }
            Packet::HostToMaster(h) if self.session => {
                // Newer than the last accepted (wrapping, half range).
                let fresh = match self.last_seq {
                    None => true,
                    Some(l) => {
                        let d = h.seq.wrapping_sub(l);
                        d != 0 && d < 0x8000
                    }
                };
                if fresh {
                    self.last_seq = Some(h.seq);
                    self.pending = Some(*h);
                    self.last_rx = t;
                }
            }
            _ => {}
        }
    }

    fn k_now(&self, t: f64) -> f64 {
        match self.k_ramp {
            None => self.k_goal,
            Some((k0, t0)) => k0 + (self.k_goal - k0) * ramp(t - t0, self.t_fade),
        }
    }

    /// Rendered surface (m) and stiffness (N/m).
    fn rendered_now(&self, t: f64) -> Option<(f64, f64)> {
        match self.trans {
            Trans::None => self.target.map(|x| (x + self.off, self.k_now(t))),
            Trans::Move { start, k0, t0 } => {
                let s = ramp(t - t0, self.t_move);
                let x = match self.target {
                    Some(x) => start + (x - start) * s,
                    None => start,
                };
                Some((x, k0 + (self.k_goal - k0) * s))
            }
            Trans::Fade { start, k, t0 } => {
                let s = ramp(t - t0, self.t_fade);
                Some((start + (self.x_m - start) * s, k))
            }
        }
    }

    /// A spring's stiffness change within an epoch: an increase keeps the
    /// force `F = k d` by moving the surface (`d' = F / k'`), a decrease
    /// ramps over `t_fade`, out of contact it is applied at once.
    fn spring_update(&mut self, t: f64, x_m: f64) {
        let (Some(x_t), Trans::None, true) = (self.target, self.trans, self.spring) else {
            return;
        };
        if x_m <= x_t {
            self.k_goal = self.target_k;
            self.k_ramp = None;
            self.off = 0.0;
            return;
        }
        if self.k_ramp.is_some_and(|(_, t0)| t - t0 >= self.t_fade) {
            self.k_ramp = None;
        }
        if self.target_k == self.k_goal {
            return;
        }
        let k = self.k_now(t);
        let d = x_m - x_t - self.off;
        if self.target_k > k {
            if d > 0.0 {
                self.off = x_m - x_t - k * d / self.target_k;
            }
            self.k_ramp = None;
        } else {
            self.k_ramp = (d > 0.0).then_some((k, t));
        }
        self.k_goal = self.target_k;
    }

    /// One tick at time `t` with the hand at `x_m` (m).
    pub fn tick(&mut self, t: f64, x_m: f64) {
        self.measure(t, x_m);
        if !self.session {
            self.f_m = 0.0;
            self.f_task = 0.0;
            self.proxy = x_m;
            return;
        }
        if let Some(h) = self.pending.take() {
            self.apply_host(t, x_m, &h);
        } else if self.link_up && t - self.last_rx > self.watchdog + 1e-9 {
            self.trip_watchdog(t);
        }
        self.render(t, x_m);
        self.output(t, x_m);
    }

    /// The hand's position and its finite-difference velocity.
    fn measure(&mut self, t: f64, x_m: f64) {
        if let Some(lt) = self.last_t {
            let dt = t - lt;
            if dt > 0.0 && dt <= 0.1 {
                self.v_m = (x_m - self.x_m) / dt;
            } else if dt != 0.0 {
                self.v_m = 0.0;
            }
        }
        self.last_t = Some(t);
        self.x_m = x_m;
    }

    /// A received model: its one surface on the rendered axis, and the
    /// jump it makes (paper 4.2).
    fn apply_model(&mut self, t: f64, x_m: f64, model: &Model) {
        let epoch = model.jump_count();
        let (target, k, spring) = match model.surfaces().next() {
            None => (None, self.kp, false),
            Some((_, s)) => {
                let x_obj = -s.offset.to_si();
                match s.structure {
                    Structure::Wall => (Some(x_obj), self.kp, false),
                    Structure::Spring { k } => (Some(x_obj), k.to_si().min(self.kp), true),
                }
            }
        };
        let jump = self.epoch != Some(epoch)
            || target.is_some() != self.target.is_some()
            || (target.is_some() && spring != self.spring);
        let cur = self.rendered_now(t);
        self.epoch = Some(epoch);
        self.target = target;
        self.target_k = k;
        if jump && self.arch == Architecture::ModelMediated {
            let pressing = cur.is_some_and(|c| c.0 < x_m);
            self.trans = match target {
                Some(x) if x_m > x || pressing => Trans::Move {
                    start: cur.map_or(x_m, |c| c.0.min(x_m)),
                    k0: cur.map_or(k, |c| c.1),
                    t0: t,
                },
                None if pressing => {
                    let (start, k) = cur.unwrap();
                    Trans::Fade { start, k, t0: t }
                }
                _ => Trans::None,
            };
            if !matches!(self.trans, Trans::Fade { .. }) {
                self.spring = spring;
            }
            self.k_goal = k;
            self.k_ramp = None;
            self.off = 0.0;
        } else if jump {
            self.spring = spring;
        }
    }

    /// The newest host packet: slave state, model, jumps (paper 4.2) and
    /// the return from a watchdog outage.
    fn apply_host(&mut self, t: f64, x_m: f64, h: &HostToMaster) {
        match h.feedback {
            Feedback::Slave { x_s, v_s, f_e } => {
                self.x_s = x_s.x.to_si();
                self.v_s = v_s.x.to_si();
                self.f_e = f_e.x.to_si();
            }
            Feedback::Model(m) => self.apply_model(t, x_m, &m),
        }
        if !self.link_up {
            // Back from a watchdog outage with the hand in the object:
            // re-introduce it as a detection, with the same displayed
            // force but at full gain.
            let mut g0 = self.wd_gain(t);
            if std::mem::take(&mut self.tripped)
                && self.arch == Architecture::ModelMediated
                && self.target.is_some()
            {
                if let Some((c, k)) = self.rendered_now(t).filter(|c| c.0 < x_m) {
                    self.trans = Trans::Move {
                        start: x_m - g0 * (x_m - c),
                        k0: k,
                        t0: t,
                    };
                    self.k_ramp = None;
                    self.off = 0.0;
                    g0 = 1.0;
                }
            }
            self.link_up = true;
            self.wd_g0 = g0;
            self.wd_t0 = t;
            self.wd_up = true;
        }
    }

    /// The host fell silent: the force fades out over the watchdog fade.
    fn trip_watchdog(&mut self, t: f64) {
        self.link_up = false;
        self.tripped = true;
        self.wd_g0 = self.wd_gain(t);
        self.wd_t0 = t;
        self.wd_up = false;
    }

    /// The model as rendered this tick and the proxy (paper eq. 4).
    fn render(&mut self, t: f64, x_m: f64) {
        if self.arch == Architecture::ModelMediated {
            self.spring_update(t, x_m);
            let mut obj = self.rendered_now(t);
            match self.trans {
                Trans::Move { t0, .. } if t - t0 >= self.t_move => self.trans = Trans::None,
                Trans::Fade { t0, .. } if t - t0 >= self.t_fade => {
                    self.trans = Trans::None;
                    obj = self.target.map(|x| (x, self.target_k));
                }
                _ => {}
            }
            self.rendered = obj.map(|o| o.0);
            self.rendered_k = obj.map_or(0.0, |o| o.1);
            // Paper eq. (4) for a wall; a spring k pushes k (x_m - x_obj),
            // so the proxy of the coupling Kp sits F / Kp inside the hand.
            self.proxy = match obj {
                None => x_m,
                Some((x, k)) => x_m - k * (x_m - x).max(0.0) / self.kp,
            };
        } else {
            self.rendered = None;
            self.proxy = x_m;
        }
    }

    /// The displayed force and the task force, faded and limited.
    fn output(&mut self, t: f64, x_m: f64) {
        let f_arch = match self.arch {
            Architecture::ModelMediated => self.kp * (self.proxy - x_m),
            Architecture::PositionPosition => {
                self.kp_pp * (self.x_s - x_m) + self.kv_pp * (self.v_s - self.v_m)
            }
            Architecture::PositionForce => -self.alpha * self.f_e,
        };
        // The task force is what is displayed: faded and limited.
        self.f_task = (self.kp * (x_m - self.proxy) * self.wd_gain(t)).min(self.f_max);
        let mut f = f_arch * self.wd_gain(t);
        if let Some((f0, t0, wall)) = self.carry {
            let s = ramp(t - t0, self.t_fade);
            let mut fc = f0 * (1.0 - s);
            if let Some((x_c, kp)) = wall {
                // The old wall bounds the fading push.
                fc = fc.max(kp * (x_c.min(x_m) - x_m));
            }
            f += fc;
            if s >= 1.0 {
                self.carry = None;
            }
        }
        self.f_m = f.clamp(-self.f_max, self.f_max);
    }
}

pub fn hello(arch: Architecture, params: MasterParams) -> Packet {
    Packet::Hello(Hello {
        version: PROTOCOL_VERSION,
        architecture: arch,
        params,
    })
}

/// Worst disagreements between the core and the reference.
#[derive(Debug, Clone, Copy, Default)]
pub struct Worst {
    pub force_n: f64,
    pub proxy_m: f64,
    pub f_task_n: f64,
    pub ticks: u64,
    /// What the sequence exercised (so agreement is not vacuous).
    pub max_force_n: f64,
    pub transition_ticks: u64,
    pub watchdog_ticks: u64,
    /// Ticks rendering a spring.
    pub spring_ticks: u64,
}

/// Drives a core and the reference with the same inputs.
pub struct Rig<K: Kinematics> {
    pub core: MasterCore<K>,
    pub reference: RefMaster,
    pub worst: Worst,
    pub now_us: u32,
    /// Reference position of the hand from the encoder counts, m.
    pub x_of_counts: fn([i32; 3]) -> f64,
}

impl<K: Kinematics> Rig<K> {
    pub fn new(
        core: MasterCore<K>,
        board_force_limit: f64,
        x_of_counts: fn([i32; 3]) -> f64,
    ) -> Self {
        Self {
            core,
            reference: RefMaster::new(board_force_limit),
            worst: Worst::default(),
            now_us: 0,
            x_of_counts,
        }
    }

    /// One tick at `now_us` with `counts`, after delivering `packets`.
    pub fn step(&mut self, now_us: u32, counts: [i32; 3], packets: &[Packet]) {
        self.now_us = now_us;
        let t = now_us as f64 * 1e-6;
        for p in packets {
            self.core.receive(now_us, Ok(*p));
            self.reference.receive(t, p);
        }
        self.core.tick(&TickInput {
            now_us,
            encoders: counts,
            rx: None,
        });
        self.reference.tick(t, (self.x_of_counts)(counts));
        let tel = self.core.telemetry();
        let df = (tel.f_m_un as f64 * 1e-6 - self.reference.f_m).abs();
        let dp = (tel.x_proxy_nm as f64 * 1e-9 - self.reference.proxy).abs();
        let dt = (tel.f_task_un as f64 * 1e-6 - self.reference.f_task).abs();
        self.worst.force_n = self.worst.force_n.max(df);
        self.worst.proxy_m = self.worst.proxy_m.max(dp);
        self.worst.f_task_n = self.worst.f_task_n.max(dt);
        self.worst.ticks += 1;
        self.worst.max_force_n = self.worst.max_force_n.max(self.reference.f_m.abs());
        self.worst.transition_ticks += tel.transition as u64;
        self.worst.watchdog_ticks += tel.watchdog as u64;
        self.worst.spring_ticks += tel.model_stiffness().is_some() as u64;
        if let Some(k) = tel.k_model_q16 {
            // The stiffness rendered, against the reference's, within 0.1%.
            let k_core = k as f64 / 65536.0 * 1e3;
            assert!(
                (k_core - self.reference.rendered_k).abs()
                    <= 1e-3 * self.reference.rendered_k + 0.1,
                "t={t:.4}s: stiffness core {k_core} N/m vs ref {} N/m",
                self.reference.rendered_k
            );
        }
        assert!(
            df <= 5e-3 && dp <= 2e-6,
            "t={t:.4}s: force core {} N vs ref {} N, proxy core {} m vs ref {} m",
            tel.f_m_un as f64 * 1e-6,
            self.reference.f_m,
            tel.x_proxy_nm as f64 * 1e-9,
            self.reference.proxy
        );
    }
}
