//! The 3-D contact estimate of one surface ([`slave_core::force3`],
//! [`slave_core::normal3`], [`slave_core::surface3`]) measured on synthetic
//! data from a small independent 3-D point-contact generator: a 7 kg arm
//! under a PD position law plus an 8 N press, a 0.3 kg tool on a 10 kN/m
//! mount, a wrist sensor with 0.2 N rms noise per axis, and a plane of any
//! orientation with 30 kN/m stiffness and Coulomb friction `mu` (with
//! stiction: an elastic bristle that slips at `mu` times the normal force).

use plant::Gaussian;
use slave_core::force3::{ContactForce3, ToolMount};
use slave_core::surface3::{inside_cone, match_surface, Surface3, SurfaceSettings};
use slave_core::vec3::Vec3;

const DT: f64 = 1e-3;
const SUBSTEPS: usize = 10;
const ARM_KG: f64 = 7.0;
const TOOL_KG: f64 = 0.3;
const MOUNT_N_PER_M: f64 = 10_000.0;
const MOUNT_NS_PER_M: f64 = 60.0;
/// The mount as the estimator knows it.
const MOUNT: ToolMount = ToolMount {
    stiffness_n_per_m: MOUNT_N_PER_M,
    damping_ns_per_m: MOUNT_NS_PER_M,
};
const WALL_N_PER_M: f64 = 30_000.0;
const WALL_NS_PER_M: f64 = 50.0;
const BRISTLE_N_PER_M: f64 = 30_000.0;
const KP: f64 = 2000.0;
const KV: f64 = 150.0;
const PRESS_N: f64 = 8.0;
const NOISE_N: f64 = 0.2;
const F_THRESHOLD: f64 = 1.0;

/// A plane with outward normal `n` through `p`, friction `mu`.
#[derive(Clone, Copy)]
struct Plane {
    n: Vec3,
    p: Vec3,
    mu: f64,
}

/// Where the arm is told to be, how fast, and how hard it presses.
struct Command {
    x: Vec3,
    v: Vec3,
    press: Vec3,
}

/// One 1 ms sample, as the slave sees it (and the truth).
struct Tick {
    x_arm: Vec3,
    v_arm: Vec3,
    f_wrist: Vec3,
    in_touch: bool,
}

struct Rig {
    x_a: Vec3,
    v_a: Vec3,
    x_t: Vec3,
    v_t: Vec3,
    plane: Option<Plane>,
    /// Stuck point of the bristle on the plane.
    anchor: Option<Vec3>,
    noise: [Gaussian; 3],
}

impl Rig {
    fn new(x0: Vec3, plane: Plane, seed: u64) -> Rig {
        Rig {
            x_a: x0,
            v_a: Vec3::ZERO,
            x_t: x0,
            v_t: Vec3::ZERO,
            plane: Some(plane),
            anchor: None,
            noise: [0, 1, 2].map(|i| Gaussian::new(seed * 3 + i)),
        }
    }

    fn mount(&self) -> Vec3 {
        (self.x_a - self.x_t) * MOUNT_N_PER_M + (self.v_a - self.v_t) * MOUNT_NS_PER_M
    }

    /// Force of the plane on the tool: penalty normal force, bristle
    /// friction that sticks until `mu` times the normal force.
    fn env(&mut self) -> Vec3 {
        let Some(pl) = self.plane else {
            return Vec3::ZERO;
        };
        let depth = -pl.n.dot(self.x_t - pl.p);
        if depth <= 0.0 {
            self.anchor = None;
            return Vec3::ZERO;
        }
        let f_n = (WALL_N_PER_M * depth - WALL_NS_PER_M * pl.n.dot(self.v_t)).max(0.0);
        let anchor = *self.anchor.get_or_insert(self.x_t);
        let stretch = (self.x_t - anchor).reject(pl.n);
        let mut f_t = stretch * -BRISTLE_N_PER_M;
        let limit = pl.mu * f_n;
        if f_t.norm() > limit {
            f_t = f_t.unit().map_or(Vec3::ZERO, |u| u * limit);
            self.anchor = Some(self.x_t + f_t * (1.0 / BRISTLE_N_PER_M));
        }
        pl.n * f_n + f_t
    }

    fn step(&mut self, cmd: &Command) -> Tick {
        let h = DT / SUBSTEPS as f64;
        let mut f_mount = Vec3::ZERO;
        for _ in 0..SUBSTEPS {
            let f_ctrl = (cmd.x - self.x_a) * KP + (cmd.v - self.v_a) * KV + cmd.press;
            f_mount = self.mount();
            let f_env = self.env();
            self.v_a += (f_ctrl - f_mount) * (h / ARM_KG);
            self.v_t += (f_mount + f_env) * (h / TOOL_KG);
            self.x_a += self.v_a * h;
            self.x_t += self.v_t * h;
        }
        let noise = Vec3([0, 1, 2].map(|i| NOISE_N * self.noise[i].sample()));
        Tick {
            x_arm: self.x_a,
            v_arm: self.v_a,
            f_wrist: f_mount + noise,
            in_touch: self.anchor.is_some(),
        }
    }
}

/// Two unit tangents of a plane of normal `n`.
fn tangents(n: Vec3) -> (Vec3, Vec3) {
    let seed = if n.0[1].abs() < 0.9 {
        Vec3::new(0.0, 1.0, 0.0)
    } else {
        Vec3::new(1.0, 0.0, 0.0)
    };
    let t1 = seed.reject(n).unit().unwrap();
    (t1, n.cross(t1))
}

/// Approach from 10 mm in front along `-n` at 20 mm/s, press 8 N from
/// 0.4 s, stroke from 0.7 s along `path(tau)` (tangent offsets, m, and
/// their rate) given in the plane's tangents.
fn command(pl: &Plane, t: f64, path: &dyn Fn(f64) -> (f64, f64, f64, f64)) -> Command {
    let (t1, t2) = tangents(pl.n);
    let gap = (0.01 - 0.02 * t).max(0.0);
    let v_gap = if gap > 0.0 { -0.02 } else { 0.0 };
    let (u, w, du, dw) = if t > 0.7 {
        path(t - 0.7)
    } else {
        (0.0, 0.0, 0.0, 0.0)
    };
    let ramp = ((t - 0.4) / 0.2).clamp(0.0, 1.0);
    Command {
        x: pl.p + pl.n * gap + t1 * u + t2 * w,
        v: pl.n * v_gap + t1 * du + t2 * dw,
        press: pl.n * (-PRESS_N * ramp),
    }
}

/// A figure eight 8 cm by 4 cm, 0.3 Hz: it spans the plane in two
/// directions and never stops.
fn figure_eight(tau: f64) -> (f64, f64, f64, f64) {
    let w = std::f64::consts::TAU * 0.3;
    let (a, b) = (0.04, 0.02);
    (
        a * (w * tau).sin(),
        b * (2.0 * w * tau).sin(),
        a * w * (w * tau).cos(),
        2.0 * b * w * (2.0 * w * tau).cos(),
    )
}

/// A wall tilted `deg` from facing `-x` toward `+z`.
fn tilted_wall(deg: f64, mu: f64) -> Plane {
    let r = deg.to_radians();
    Plane {
        n: Vec3::new(-r.cos(), 0.0, r.sin()),
        p: Vec3::new(0.3, 0.0, 0.1),
        mu,
    }
}

/// What one estimation run measured, degrees.
#[derive(Debug, Default)]
struct Errors {
    /// Mean angle of the raw force direction from the truth while sliding.
    force_sliding_deg: f64,
    /// Largest estimate error from 0.5 s after detection, and once the
    /// stroke has spanned the surface (after one period of the eight).
    estimate_deg: f64,
    spanned_deg: f64,
    /// Largest change of the estimate in one tick, from 0.1 s after
    /// detection (the blend into the fit must not jump).
    step_deg: f64,
    /// Stroke time at which the plane fit starts to count and at which it
    /// carries the normal alone, s.
    fit_from_s: Option<f64>,
    fit_full_s: Option<f64>,
    detections: usize,
}

/// Detect on the first firm contact, then follow it with one surface.
fn estimate(
    settings: SurfaceSettings,
    pl: Plane,
    seed: u64,
    t_end: f64,
    path: &dyn Fn(f64) -> (f64, f64, f64, f64),
) -> Errors {
    let mut rig = Rig::new(pl.p + pl.n * 0.01, pl, seed);
    let mut force = ContactForce3::new(TOOL_KG, Some(50.0), DT, Some(MOUNT));
    let mut surface: Option<(f64, Surface3)> = None;
    let mut e = Errors::default();
    let (mut sum, mut count) = (0.0, 0);
    let mut last_n: Option<Vec3> = None;
    let deg = |a: Vec3, b: Vec3| a.angle_to(b).to_degrees();
    for k in 0..(t_end / DT) as usize {
        let t = k as f64 * DT;
        let tick = rig.step(&command(&pl, t, path));
        let fc = force.step(DT, tick.v_arm, tick.f_wrist).f_contact;
        let firm = fc.norm() >= F_THRESHOLD;
        if surface.is_none() && firm {
            surface = Surface3::detect(settings, tick.x_arm, fc).map(|s| (t, s));
            e.detections += 1;
        }
        let Some((t_det, s)) = surface.as_mut() else {
            continue;
        };
        let sample = s
            .follow(DT, (tick.x_arm, tick.v_arm), fc, firm)
            .expect("an estimated normal");
        let n = s.normal();
        if let (true, Some(d)) = (sample.sliding && tick.in_touch, sample.force_direction) {
            sum += deg(d, pl.n);
            count += 1;
        }
        if t > *t_det + 0.5 {
            e.estimate_deg = e.estimate_deg.max(deg(n, pl.n));
        }
        if t > 0.7 + 1.0 / 0.3 {
            e.spanned_deg = e.spanned_deg.max(deg(n, pl.n));
        }
        if let (Some(m), true) = (last_n.replace(n), t > *t_det + 0.1) {
            e.step_deg = e.step_deg.max(deg(m, n));
        }
        if sample.fit_weight > 0.0 {
            e.fit_from_s.get_or_insert(t - 0.7);
        }
        if sample.fit_weight > 0.99 {
            e.fit_full_s.get_or_insert(t - 0.7);
        }
    }
    e.force_sliding_deg = sum / count.max(1) as f64;
    e
}

/// The settings with the plane fit out of reach: the motion alone.
fn without_fit() -> SurfaceSettings {
    let mut s = SurfaceSettings::default();
    s.normal.fit_spread_m = (1e3, 2e3);
    s
}

#[test]
fn friction_tilts_the_force_by_atan_mu_but_the_estimate_stays_within_5_deg() {
    println!(
        "largest error, deg: force direction (mean while sliding) | estimate from 0.5 s after \
         detection | once spanned | motion alone, once spanned | largest step per tick; \
         fit counts from / alone from (s into the stroke)"
    );
    for &tilt in &[0.0, 30.0, 60.0] {
        for &mu in &[0.0, 0.3, 0.5] {
            for seed in 1..=3 {
                let pl = tilted_wall(tilt, mu);
                let e = estimate(SurfaceSettings::default(), pl, seed, 5.5, &figure_eight);
                let motion = estimate(without_fit(), pl, seed, 5.5, &figure_eight);
                println!(
                    "tilt {tilt:2.0} mu {mu:.1} seed {seed}: {:6.2} | {:5.2} | {:6.3} | {:5.2} | \
                     {:5.3}; {:.2} / {:.2}",
                    e.force_sliding_deg,
                    e.estimate_deg,
                    e.spanned_deg,
                    motion.spanned_deg,
                    e.step_deg,
                    e.fit_from_s.unwrap_or(f64::NAN),
                    e.fit_full_s.unwrap_or(f64::NAN),
                );
                assert_eq!(e.detections, 1);
                assert!(
                    e.estimate_deg < 5.0 && motion.spanned_deg < 5.0,
                    "{e:?} {motion:?}"
                );
                assert!(e.step_deg < 0.5, "the blend must not jump: {e:?}");
                let atan_mu = mu.atan().to_degrees();
                assert!(
                    (e.force_sliding_deg - atan_mu).abs() < 3.0,
                    "{tilt} {mu}: {e:?}"
                );
                assert!(e.spanned_deg < 5.0, "{tilt} {mu}: {e:?}");
            }
        }
    }
}

/// A table (normal `+z`) with friction `mu`.
fn table(mu: f64) -> Plane {
    Plane {
        n: Vec3::new(0.0, 0.0, 1.0),
        p: Vec3::new(0.3, 0.0, 0.0),
        mu,
    }
}

/// Back and forth along one tangent, 10 cm, 0.5 Hz, from rest: the tool
/// stops and sticks at every reversal.
fn back_and_forth(tau: f64) -> (f64, f64, f64, f64) {
    let w = std::f64::consts::TAU * 0.5;
    let (s, c) = (w * tau).sin_cos();
    (0.05 * (1.0 - c), 0.0, 0.05 * w * s, 0.0)
}

#[test]
fn a_static_friction_reversal_on_a_rough_table_is_not_a_new_surface() {
    let pl = table(0.5);
    for seed in 1..=3 {
        let mut rig = Rig::new(pl.p + pl.n * 0.01, pl, seed);
        let mut force = ContactForce3::new(TOOL_KG, Some(50.0), DT, Some(MOUNT));
        let mut known: Vec<Surface3> = Vec::new();
        let (mut new_surfaces, mut beyond_angle, mut tilt_deg): (usize, usize, f64) = (0, 0, 0.0);
        for k in 0..6000 {
            let t = k as f64 * DT;
            let tick = rig.step(&command(&pl, t, &back_and_forth));
            let fc = force.step(DT, tick.v_arm, tick.f_wrist).f_contact;
            if fc.norm() < F_THRESHOLD {
                continue;
            }
            let x = (tick.x_arm, tick.v_arm);
            match match_surface(known.iter().enumerate(), fc) {
                Some(i) => {
                    let n = known[i].normal();
                    tilt_deg = tilt_deg.max(n.angle_to(-fc).to_degrees());
                    beyond_angle += usize::from(!inside_cone(fc, n, 20f64.to_radians(), 0.0));
                    known[i].follow(DT, x, fc, true);
                }
                None => {
                    new_surfaces += usize::from(!known.is_empty());
                    known.extend(Surface3::detect(SurfaceSettings::default(), tick.x_arm, fc));
                }
            }
        }
        let n_err = known[0].normal().angle_to(pl.n).to_degrees();
        println!(
            "seed {seed}: force up to {tilt_deg:.1} deg from the normal, {beyond_angle} ticks \
             beyond a 20 deg cone, new surfaces {new_surfaces}, normal error {n_err:.2} deg"
        );
        assert!(tilt_deg > 20.0, "the reversals must test the friction rule");
        assert_eq!(new_surfaces, 0);
        assert!(n_err < 5.0);
    }
}

#[test]
fn a_removals_ringing_is_not_a_new_surface_facing_the_other_way() {
    let pl = table(0.3);
    let still = |_: f64| (0.0, 0.0, 0.0, 0.0);
    println!("contact force after the removal, 3 seeds:");
    let cases = [
        ("tool on its mount", TOOL_KG, Some(MOUNT)),
        ("tool moving with the arm", TOOL_KG, None),
        ("no inertia taken off", 0.0, None),
    ];
    for (case, tool_kg, mount) in cases {
        let (mut peak, mut reverse): (f64, f64) = (0.0, 0.0);
        let mut phantoms = 0;
        for seed in 1..=3 {
            let mut rig = Rig::new(pl.p + pl.n * 0.01, pl, seed);
            let mut force = ContactForce3::new(tool_kg, Some(50.0), DT, mount);
            let mut surface: Option<Surface3> = None;
            for k in 0..2000 {
                let t = k as f64 * DT;
                if k == 1200 {
                    rig.plane = None;
                }
                let tick = rig.step(&command(&pl, t, &still));
                let fc = force.step(DT, tick.v_arm, tick.f_wrist).f_contact;
                let firm = fc.norm() >= F_THRESHOLD;
                match surface.as_mut() {
                    None if firm => {
                        surface = Surface3::detect(SurfaceSettings::default(), tick.x_arm, fc)
                    }
                    Some(s) if k < 1200 => {
                        s.follow(DT, (tick.x_arm, tick.v_arm), fc, firm);
                    }
                    Some(s) => {
                        peak = peak.max(fc.norm());
                        reverse = reverse.max(fc.dot(s.normal()));
                        phantoms += usize::from(firm && fc.dot(s.normal()) > 0.0);
                    }
                    None => {}
                }
            }
        }
        println!(
            "{case:>24}: {peak:5.2} N peak, {reverse:5.2} N the other way, {phantoms} firm ticks"
        );
        if mount.is_some() {
            assert_eq!(phantoms, 0);
        }
    }
}
