//! The model rendered in 3-D: up to three half-space surfaces, each with
//! its own jump rendering (paper section 4.2) along its normal, and the
//! haptic proxy over the rendered ones (paper eq. 4 in 3-D, the point of
//! free space closest to the hand, [`crate::spatial`]).
//!
//! Each slot renders its surface with a [`JumpRenderer`] in the
//! coordinate `s = -n . x` (for the normal `-x`, the paper's `x`), with its
//! own epoch: `t_move` for a surface that appears beyond the hand, the
//! removal fade for one removed under the hand, at once out of contact.
//! A spring of stiffness `k = r Kp_m` places that surface's proxy plane at
//! the depth `(1 - r)` of the hand's penetration (the 1-D rule of
//! [`super::render::haptic_proxy_nm`]), so the force along its normal is
//! `k` times the penetration.
//!
//! A normal that turns by more than [`NORMAL_JUMP_COS_Q30`] between two
//! packets is a jump of that surface: the rendered surface is carried over
//! to the new normal through the contact point and moves to the received
//! one like a detection; smaller turns pass through, like continuous
//! adjustments. The plane itself is not turned gradually (that would
//! rebuild the lines and vertex every tick), so a hand pressing with force
//! `F` feels it turn with the normal at once, a change of about
//! `F sin(turn)` (0.35 N for 2 N and 10 deg), and then the move.
//!
//! A slot's jump rendering sees the hand along its normal, or the proxy of
//! the other surfaces where that is farther: a surface that appears beyond
//! the hand while another one holds the proxy starts through that proxy,
//! so the proxy, the closest point of a free space that still contains it,
//! does not move; one removed fades to where it no longer holds the proxy.
//! A second or third surface appears or goes without a force step.

use super::jump::{JumpRenderer, Object, Received, Target};
use super::params::SessionParams;
use super::render::haptic_proxy_nm;
use crate::spatial::vec3::dot_q30;
use crate::spatial::{Contact, FreeSpace, Nm3, Surface, UnitNormal, REACH_NM};

/// Surfaces a model holds at most (a vertex of free space needs three).
pub const MAX_SURFACES: usize = 3;

/// A normal turning by more than 2 deg within one epoch is a jump: the
/// cosine of 2 deg in Q30. A normal estimate filtered on the slave side
/// moves far less than that in one packet; a re-estimated surface turns by
/// more.
pub const NORMAL_JUMP_COS_Q30: i32 = 1_073_087_729;

/// A received surface: normal as on the wire (Q14, any length), free space
/// `n . x >= offset_nm`, structure (`k_n_per_m`: a spring, N/m).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SurfaceIn {
    pub normal_q14: [i16; 3],
    pub offset_nm: i32,
    pub k_n_per_m: Option<u16>,
}

/// One slot of a received model: its epoch and surface (`None`: empty).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SlotIn {
    pub epoch: u8,
    pub surface: Option<SurfaceIn>,
}

/// One slot as rendered: its normal (decoded once per change) and its jump
/// rendering along it.
#[derive(Debug, Clone, Copy)]
struct Slot {
    normal_q14: [i16; 3],
    normal: Option<UnitNormal>,
    jump: JumpRenderer,
}

/// The surfaces of the model as the master renders them, and the proxy.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Surfaces {
    slots: [Slot; MAX_SURFACES],
    free: FreeSpace,
    /// Slots in `free`, in its order, and the normals it was built with.
    built: [Option<(usize, UnitNormal)>; MAX_SURFACES],
    /// Moves on (wrapping) whenever a slot's normal changes.
    normal_generation: u8,
    /// The rendered slots (bit `i`: slot `i`) and the normal generation
    /// `built` was last checked against: while both stay, so does `built`,
    /// and the tick skips comparing it (about 100 instructions on the M4).
    checked: Option<(u8, u8)>,
    /// The proxy of the last tick. After the free space changed, until
    /// the tick's proxy replaces it, only its active set means anything:
    /// renumbered for the new free space, the surfaces tried first.
    contact: Option<Contact>,
    /// Each slot's last received input if it was no jump: the same input
    /// again changes nothing (its target is already set), so it is skipped.
    settled: [Option<SlotIn>; MAX_SURFACES],
}

/// `-n . x`, nm: the coordinate a slot's jump renderer works in.
#[inline]
fn along(n: &UnitNormal, x: Nm3) -> i32 {
    n.dot(x.0).saturating_neg()
}

/// Surface bits of `active` in the free space built as `from`, as the one
/// built as `to` numbers the same slots.
fn renumber(
    active: u8,
    from: &[Option<(usize, UnitNormal)>; MAX_SURFACES],
    to: &[Option<(usize, UnitNormal)>; MAX_SURFACES],
) -> u8 {
    let mut bits = 0;
    for (k, f) in from.iter().enumerate() {
        let Some((slot, _)) = f else { continue };
        if active & (1 << k) != 0 {
            if let Some(j) = to
                .iter()
                .position(|t| matches!(t, Some((i, _)) if i == slot))
            {
                bits |= 1 << j;
            }
        }
    }
    bits
}

/// The point `p` of the plane `s = s_nm` of normal `n` on the normal
/// through the origin.
#[inline]
fn plane_point(n: &UnitNormal, s_nm: i32) -> Nm3 {
    let m = s_nm.saturating_neg() as i64;
    Nm3(n
        .q30()
        .map(|c| crate::fixed::sat((m * c as i64 + (1 << 29)) >> 30)))
}

impl Slot {
    /// This tick's jump rendering with the hand seen at `h_nm` along the
    /// normal: the normal and the proxy plane along it (`None`: nothing
    /// rendered). Not inlined: the three slots share one copy.
    #[inline(never)]
    fn render(
        &mut self,
        now_us: u32,
        (s_m, h_nm): (i32, i32),
        p: &SessionParams,
    ) -> Option<(UnitNormal, i32)> {
        let n = self.normal?;
        let s_obj = self.jump.render(now_us, h_nm, p)?;
        let r = self.jump.rendered_r_q30();
        Some((n, haptic_proxy_nm(Some(s_obj), r, s_m.max(s_obj))))
    }
}

impl Surfaces {
    pub fn new() -> Self {
        const SLOT: Slot = Slot {
            normal_q14: [0; 3],
            normal: None,
            jump: JumpRenderer::new(),
        };
        Self {
            slots: [SLOT; MAX_SURFACES],
            free: FreeSpace::new(&[]),
            built: [None; MAX_SURFACES],
            normal_generation: 0,
            checked: None,
            contact: None,
            settled: [None; MAX_SURFACES],
        }
    }

    /// A received model: each slot's jump rendering (see the module docs).
    #[inline(never)]
    pub fn receive(&mut self, now_us: u32, x_m: Nm3, model: &[SlotIn; 3], p: &SessionParams) {
        for (i, rx) in model.iter().enumerate() {
            self.receive_slot(now_us, x_m, i, rx, p);
        }
    }

    #[inline(never)]
    fn receive_slot(&mut self, now_us: u32, x_m: Nm3, i: usize, rx: &SlotIn, p: &SessionParams) {
        if self.settled[i].as_ref() == Some(rx) {
            return;
        }
        self.settled[i] = None;
        let input = *rx;
        let mut jump = None;
        if let Some(s) = rx
            .surface
            .filter(|s| s.normal_q14 != self.slots[i].normal_q14)
        {
            let Some(n_new) = UnitNormal::from_q14(s.normal_q14) else {
                return;
            };
            jump = self.turn(now_us, x_m, i, n_new, p);
            let slot = &mut self.slots[i];
            slot.normal_q14 = s.normal_q14;
            slot.normal = Some(n_new);
            self.normal_generation = self.normal_generation.wrapping_add(1);
        }
        let Some(n) = self.slots[i].normal else {
            return;
        };
        // Within the proxy's reach, so the rendered surface is where the
        // proxy meets it.
        let target = rx.surface.map(|s| Target {
            x_nm: s.offset_nm.saturating_neg().clamp(-REACH_NM, REACH_NM),
            k_n_per_m: s.k_n_per_m,
        });
        let rx = Received {
            epoch: rx.epoch,
            target,
            jump,
        };
        let h = match self.slots[i].jump.jumps(&rx) {
            true => self.hand_along(x_m, i, &n),
            false => {
                self.settled[i] = Some(input);
                along(&n, x_m)
            }
        };
        self.slots[i].jump.receive(now_us, h, rx, p);
    }

    /// The slot's rendered surface carried over to the normal `n_new` when
    /// it turns by more than the jump threshold: through the contact point
    /// when the slot holds the proxy, else through the surface's foot.
    fn turn(
        &self,
        now_us: u32,
        x_m: Nm3,
        i: usize,
        n_new: UnitNormal,
        p: &SessionParams,
    ) -> Option<Option<Object>> {
        let n_old = self.slots[i].normal?;
        let cos = (dot_q30(n_old.q30(), n_new.q30()) >> 30) as i32;
        if cos > NORMAL_JUMP_COS_Q30 {
            return None;
        }
        let cur = self.slots[i]
            .jump
            .rendered_at(now_us, along(&n_old, x_m), p);
        Some(cur.map(|c| {
            let q = match self.contact {
                Some(k) if self.holds(&k, i) => k.proxy,
                _ => plane_point(&n_old, c.x_nm),
            };
            Object {
                x_nm: along(&n_new, q),
                r_q30: c.r_q30,
            }
        }))
    }

    /// Whether the proxy `k` lies on slot `i`'s surface, pushing.
    fn holds(&self, k: &Contact, i: usize) -> bool {
        (0..MAX_SURFACES).any(|f| k.touches(f) && matches!(self.built[f], Some((s, _)) if s == i))
    }

    /// Where slot `i`'s jump rendering sees the hand along `n`: the hand,
    /// or the proxy of the other rendered surfaces where that is farther
    /// along `n` (pressing the table, a wall whose plane through the hand
    /// would cut the proxy off is placed through the proxy instead, and
    /// one removed fades to where it no longer holds the proxy).
    fn hand_along(&mut self, x_m: Nm3, i: usize, n: &UnitNormal) -> i32 {
        let s_m = along(n, x_m);
        let others = (0..MAX_SURFACES).fold(0u8, |m, k| match self.built[k] {
            Some((j, _)) if j != i => m | (1 << k),
            _ => m,
        });
        if others == 0 {
            return s_m;
        }
        let hint = self.contact.map_or(0, |c| c.active);
        match self.free.proxy_within(x_m, others, hint) {
            Some(q) => s_m.max(along(n, q)),
            None => s_m,
        }
    }

    /// The proxy of this tick over the rendered surfaces (ending finished
    /// transitions); the hand itself when nothing is rendered.
    pub fn render(&mut self, now_us: u32, x_m: Nm3, p: &SessionParams) -> Contact {
        // Along each normal: the hand, and the hand as its jump rendering
        // sees it.
        let mut hands = [(0, 0); MAX_SURFACES];
        for (i, h) in hands.iter_mut().enumerate() {
            if let Some(n) = self.slots[i].normal {
                let s_m = along(&n, x_m);
                *h = match self.slots[i].jump.fading() {
                    true => (s_m, self.hand_along(x_m, i, &n)),
                    false => (s_m, s_m),
                };
            }
        }
        let mut planes = [None; MAX_SURFACES];
        for ((slot, plane), h) in self.slots.iter_mut().zip(planes.iter_mut()).zip(hands) {
            *plane = slot.render(now_us, h, p);
        }
        self.place(&planes);
        let hint = self.contact.map_or(0, |k| k.active);
        let c = self.free.proxy_from(x_m, hint);
        self.contact = Some(c);
        c
    }

    /// Puts the rendered planes into the free space: moved in place when
    /// the same slots with the same normals are rendered, else rebuilt.
    fn place(&mut self, planes: &[Option<(UnitNormal, i32)>; MAX_SURFACES]) {
        let rendered = (0..MAX_SURFACES).fold(0u8, |m, i| m | ((planes[i].is_some() as u8) << i));
        let key = Some((rendered, self.normal_generation));
        // `checked` is set in both branches: set once before the test, the
        // M4 tick costs 3 instructions more (QEMU count).
        if key != self.checked && self.rebuild_if_changed(planes) {
            self.checked = key;
        } else {
            self.checked = key;
            self.free.build_one();
        }
        // The plane `-n . x = sp` is `n . x = -sp`.
        for (k, b) in self.built.iter().enumerate() {
            if let Some((_, sp)) = b.and_then(|(i, _)| planes[i]) {
                self.free.set_offset(k, sp.saturating_neg());
            }
        }
    }

    /// Starts a new free space if the rendered slots or their normals are
    /// not those `free` was built for; true if it did.
    #[inline(never)]
    fn rebuild_if_changed(&mut self, planes: &[Option<(UnitNormal, i32)>; MAX_SURFACES]) -> bool {
        let mut built = [None; MAX_SURFACES];
        let mut len = 0;
        for (i, pl) in planes.iter().enumerate() {
            if let Some((n, _)) = pl {
                built[len] = Some((i, *n));
                len += 1;
            }
        }
        if built == self.built {
            return false;
        }
        let mut s = [Surface {
            normal: UnitNormal::MINUS_X,
            point: Nm3::ZERO,
        }; MAX_SURFACES];
        for (k, b) in built.iter().enumerate().take(len) {
            if let Some((_, n)) = b {
                s[k].normal = *n;
            }
        }
        // Lines and vertex as the proxy first needs them, or one a tick
        // (`place`): no tick pays for all of them unless the hand is
        // already inside all the new surfaces.
        // The proxy is the same whatever is tried first; a hand held in a
        // corner whose normals all turned then builds the vertex it needs
        // without the three lines (2,360 instructions on the M4).
        self.contact = self.contact.map(|c| Contact {
            active: renumber(c.active, &self.built, &built),
            ..c
        });
        self.free = FreeSpace::start(&s[..len]);
        self.built = built;
        true
    }

    /// After a watchdog outage: each slot the hand is beyond is rendered
    /// like a detection from where it gives the force shown now (see
    /// [`JumpRenderer::reintroduce_at_hand`]). True if any was.
    #[cold]
    #[inline(never)]
    pub fn reintroduce_at_hand(
        &mut self,
        now_us: u32,
        x_m: Nm3,
        gain_q30: i32,
        p: &SessionParams,
    ) -> bool {
        let mut any = false;
        for slot in self.slots.iter_mut() {
            if let Some(n) = slot.normal {
                let s_m = along(&n, x_m);
                any |= slot.jump.reintroduce_at_hand(now_us, s_m, gain_q30, p);
            }
        }
        any
    }

    /// Slot `i`'s surface as rendered at the last tick, along its normal, nm.
    pub fn rendered_nm(&self, i: usize) -> Option<i32> {
        self.slots.get(i).and_then(|s| s.jump.rendered_nm())
    }

    /// Slot `i`'s spring stiffness as rendered at the last tick, Q16 uN/nm.
    pub fn rendered_spring_k_q16(&self, i: usize, kp_m_q16: i32) -> Option<i32> {
        self.slots
            .get(i)
            .and_then(|s| s.jump.rendered_spring_k_q16(kp_m_q16))
    }

    /// Some slot is in a jump transition.
    pub fn in_transition(&self) -> bool {
        self.slots.iter().any(|s| s.jump.in_transition())
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use protocol::defaults::MASTER_PARAMS;
    use protocol::Architecture;
    use std::vec::Vec;

    const KP_Q16: i32 = 262_144; // 4000 N/m in Q16 uN/nm

    fn params() -> SessionParams {
        SessionParams::from_hello(Architecture::ModelMediated, &MASTER_PARAMS, 20_000_000)
    }

    /// A surface of normal `n` (any length) through `point_mm`.
    fn slot(epoch: u8, n: [f64; 3], point_mm: [f64; 3], k: Option<u16>) -> SlotIn {
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let u = n.map(|c| c / len);
        let offset_mm: f64 = (0..3).map(|i| u[i] * point_mm[i]).sum();
        SlotIn {
            epoch,
            surface: Some(SurfaceIn {
                normal_q14: u.map(|c| (c * 16384.0).round() as i16),
                offset_nm: (offset_mm * 1e6).round() as i32,
                k_n_per_m: k,
            }),
        }
    }

    const EMPTY: SlotIn = SlotIn {
        epoch: 0,
        surface: None,
    };

    fn mm(x: [f64; 3]) -> Nm3 {
        Nm3(x.map(|c| (c * 1e6).round() as i32))
    }

    fn norm_un(f: [i32; 3]) -> f64 {
        f.iter().map(|&c| (c as f64).powi(2)).sum::<f64>().sqrt()
    }

    /// Runs `ticks` ms with the hand at `x_m(t)`, the model `model(t)`
    /// received every tick; the force of every tick, uN.
    fn run(
        s: &mut Surfaces,
        t0_ms: u32,
        ticks: u32,
        x_m: impl Fn(u32) -> Nm3,
        model: impl Fn(u32) -> [SlotIn; 3],
    ) -> Vec<[i32; 3]> {
        let p = params();
        (t0_ms..t0_ms + ticks)
            .map(|t| {
                let now = t * 1000;
                s.receive(now, x_m(t), &model(t), &p);
                s.render(now, x_m(t), &p).force_un(KP_Q16)
            })
            .collect()
    }

    fn largest_step_un(f: &[[i32; 3]]) -> f64 {
        f.windows(2)
            .map(|w| norm_un([0, 1, 2].map(|i| w[1][i] - w[0][i])))
            .fold(0.0, f64::max)
    }

    const TABLE: [f64; 3] = [0.0, 0.0, 1.0];
    const WALL: [f64; 3] = [-1.0, 0.0, 0.0];

    #[test]
    fn a_model_received_again_unchanged_renders_as_if_applied_in_full() {
        // Walls that appear, turn a little and a lot, become springs and
        // go, each model held for a while, against a moving hand.
        let model = |t: u32| match t / 150 {
            0 => [slot(1, TABLE, [0.0; 3], None), EMPTY, EMPTY],
            1 => [
                slot(1, TABLE, [0.0; 3], None),
                slot(1, WALL, [8.0, 0.0, 0.0], None),
                EMPTY,
            ],
            2 => [
                slot(1, [0.01, 0.0, 1.0], [0.0; 3], None),
                slot(1, [-1.0, 0.0, 0.3], [8.0, 0.0, 0.0], Some(800)),
                slot(1, [0.0, -1.0, 0.0], [0.0, 6.0, 0.0], None),
            ],
            3 => [EMPTY, slot(2, WALL, [9.0, 0.0, 0.0], Some(800)), EMPTY],
            _ => [EMPTY; 3],
        };
        let x = |t: u32| mm([0.07 * t as f64 - 20.0, 0.01 * t as f64, -1.0]);
        let (mut skipping, mut full) = (Surfaces::new(), Surfaces::new());
        let p = params();
        for t in 0..750 {
            full.settled = [None; MAX_SURFACES];
            for s in [&mut skipping, &mut full] {
                s.receive(t * 1000, x(t), &model(t), &p);
            }
            let a = skipping.render(t * 1000, x(t), &p);
            let b = full.render(t * 1000, x(t), &p);
            assert_eq!(a, b, "tick {t}");
        }
    }

    #[test]
    fn a_tilted_wall_pushes_along_its_normal_by_kp_times_depth() {
        // 60 deg from -x toward +z; the hand at x = 5 mm is 2.5 mm deep.
        let u = [-0.5, 0.0, 3f64.sqrt() / 2.0];
        let mut s = Surfaces::new();
        let x = |_| mm([5.0, 0.0, 0.0]);
        // Detected beyond the hand: it moves there over t_move (500 ms).
        let f = run(&mut s, 0, 600, x, |_| {
            [slot(1, u, [0.0; 3], None), EMPTY, EMPTY]
        });
        // 4000 N/m * 2.5 mm = 10 N along the normal.
        for i in 0..3 {
            let want = 10e6 * u[i];
            assert!((f[599][i] as f64 - want).abs() < 5e3, "{:?}", f[599]);
        }
    }

    #[test]
    fn a_spring_surface_gives_k_times_its_penetration_along_its_normal() {
        let n = [0.0, -1.0, 1.0];
        let mut s = Surfaces::new();
        let depth_mm = 4.0;
        let x = [0.0, depth_mm / 2f64.sqrt(), -depth_mm / 2f64.sqrt()];
        let model = |_| [EMPTY, slot(3, n, [0.0; 3], Some(1000)), EMPTY];
        let f = run(&mut s, 0, 600, |_| mm(x), model);
        // 1000 N/m * 4 mm = 4 N = 4e6 uN along n.
        let got = norm_un(f[599]);
        assert!((got - 4e6).abs() < 2e3, "{got}");
        assert!(f[599][1] < 0 && f[599][2] > 0);
    }

    #[test]
    fn a_corner_of_three_holds_the_hand_at_its_vertex() {
        let mut s = Surfaces::new();
        let corner = |_| {
            [
                slot(1, TABLE, [0.0; 3], None),
                slot(1, WALL, [10.0, 0.0, 0.0], None),
                slot(1, [0.0, -1.0, 0.0], [0.0, 10.0, 0.0], None),
            ]
        };
        let p = params();
        let x = mm([12.0, 13.0, -2.0]);
        s.receive(0, mm([0.0; 3]), &corner(0), &p);
        let c = s.render(0, mm([0.0; 3]), &p);
        assert_eq!(c.active, 0);
        let c = s.render(1000, x, &p);
        assert_eq!(c.active, 0b111);
        assert_eq!(c.proxy, mm([10.0, 10.0, 0.0]));
    }

    #[test]
    fn a_corner_renumbered_under_the_pressed_hand_holds_it_at_the_vertex() {
        // The same three walls, each slot taking the next one's surface at
        // once (three jumps, three new normals): free space is unchanged,
        // so the proxy stays at the vertex and the force does not step.
        let walls = [
            slot(1, TABLE, [0.0; 3], None),
            slot(1, WALL, [10.0, 0.0, 0.0], None),
            slot(1, [0.0, -1.0, 0.0], [0.0, 10.0, 0.0], None),
        ];
        let turned: [SlotIn; 3] = core::array::from_fn(|k| SlotIn {
            epoch: 2,
            ..walls[(k + 1) % 3]
        });
        let mut s = Surfaces::new();
        let x = |t: u32| match t {
            0..100 => mm([0.0; 3]),
            _ => mm([12.0, 13.0, -2.0]),
        };
        let f = run(&mut s, 0, 1500, x, |t| if t < 900 { walls } else { turned });
        let p = params();
        let c = s.render(1_500_000, x(1500), &p);
        assert_eq!(c.active, 0b111);
        assert_eq!(c.proxy, mm([10.0, 10.0, 0.0]));
        // 4000 N/m times the hand's 4.12 mm (2, 3 and 2 mm) from the vertex.
        let before = norm_un(f[899]);
        assert!(
            (before - 4000.0 * 17f64.sqrt() * 1e3).abs() < 1e3,
            "{before}"
        );
        assert!(
            largest_step_un(&f[899..]) < 1e3,
            "{}",
            largest_step_un(&f[899..])
        );
        assert!((norm_un(f[1499]) - before).abs() < 1e3);
    }

    #[test]
    fn surfaces_that_appear_or_go_while_another_is_pressed_do_not_step_the_force() {
        let mut s = Surfaces::new();
        // Pressing the table 5 mm deep, sliding toward +x at 50 mm/s to
        // x = 12 mm.
        let x = |t: u32| mm([(t as f64 * 0.05).min(12.0), 0.0, -5.0]);
        let table = slot(1, TABLE, [0.0; 3], None);
        // A wall at x = 20 mm appears at 100 ms out of contact and goes at
        // 1500 ms, still out of contact. An overhanging wall (normal -x and
        // down) through x = 5 mm appears beyond the hand at 300 ms: a plane
        // through the hand would cut the proxy on the table, so it starts
        // through the proxy. It goes under the hand at 1000 ms.
        let overhang = [-1.0, 0.0, -1.0];
        let model = |t: u32| {
            [
                table,
                match t {
                    100..1500 => slot(2, WALL, [20.0, 0.0, 0.0], None),
                    _ => EMPTY,
                },
                match t {
                    300..1000 => slot(3, overhang, [5.0, 0.0, 0.0], None),
                    _ => EMPTY,
                },
            ]
        };
        let f = run(&mut s, 0, 2000, x, model);
        // Tangent motion on the table changes nothing; the overhang moves
        // 5 mm in over 500 ms (the proxy on the line where it meets the
        // table, 0.1 N a tick) and fades over 300 ms; a step would be the
        // table's 20 N.
        let step = largest_step_un(&f[1..]);
        assert!(step < 0.1e6, "largest step {step} uN");
        // The overhang was felt, pushing toward -x.
        assert!(f[900][0] < -1_000_000, "{:?}", f[900]);
        assert_eq!(f[1999], [0, 0, 20_000_000]);
    }

    #[test]
    fn a_normal_that_turns_a_little_passes_through_and_more_is_a_jump() {
        let p = params();
        let mut s = Surfaces::new();
        let x = mm([3.0, 0.0, 0.0]);
        let at = |deg: f64| {
            let r = deg.to_radians();
            [
                slot(1, [-r.cos(), 0.0, r.sin()], [0.0; 3], None),
                EMPTY,
                EMPTY,
            ]
        };
        s.receive(0, mm([0.0; 3]), &at(0.0), &p);
        s.render(0, mm([0.0; 3]), &p);
        s.receive(1000, x, &at(1.5), &p);
        s.render(1000, x, &p);
        assert!(!s.in_transition(), "1.5 deg passes through");
        s.receive(2000, x, &at(10.0), &p);
        s.render(2000, x, &p);
        assert!(s.in_transition(), "10 deg is a jump");
        let f = run(&mut s, 3, 600, |_| x, |_| at(10.0));
        assert!(!s.in_transition());
        assert!(largest_step_un(&f) < 0.1e6);
        // At the end: depth 3 mm cos 10 deg along the new normal.
        let want = 4.0 * 3.0 * 10f64.to_radians().cos() * 1e6 / 1e3 * 1e3;
        assert!((norm_un(f[599]) - want).abs() < 5e3, "{:?} {want}", f[599]);
    }

    #[test]
    fn the_jump_threshold_is_the_cosine_of_two_degrees() {
        let c = (2f64.to_radians().cos() * (1u64 << 30) as f64).round() as i32;
        assert_eq!(NORMAL_JUMP_COS_Q30, c);
    }
}
