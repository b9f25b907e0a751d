//! The 3-D haptic proxy: the point of free space closest to the hand, free
//! space being the intersection of up to three half-spaces
//! `n_i . (x - p_i) >= 0` (god-object of Zilles & Salisbury, 1995; virtual
//! proxy of Ruspini, 1997), and the force `Kp_m (x_proxy - x_m)` that
//! renders it (paper eq. 4 in 3-D).
//!
//! # Method
//! The closest point solves `min |x - x_m|^2` under the constraints; its
//! KKT conditions say `x = x_m + sum_A l_i n_i` over an active set `A` of
//! planes the point lies on, every `l_i >= 0`, every other constraint
//! met. With `d_i = n_i . (x_m - p_i)` (the hand's signed distance, `< 0`
//! inside object `i`) the candidates are: the hand itself; its foot
//! `x_m - d_i n_i` on one plane; the closest point of the line where two
//! planes meet; the vertex of three. They are tried in that order, the
//! first that satisfies the conditions (within the rounding bound of its
//! kind, module `geometry`) is the proxy: for a nonempty free space
//! exactly one does in exact arithmetic.
//!
//! # Degenerate cases (defined results)
//! - Planes within 0.22 deg of parallel ([`super::PARALLEL_SIN_Q30`]) have no
//!   line: the same plane twice, or a wall and its copy, act as the more
//!   restrictive one. Three normals within [`super::COPLANAR_DET_Q30`] of one
//!   plane have no vertex: free space is then a prism, and a plane or line
//!   of it is the answer (as it is for exactly coplanar normals).
//! - Empty free space (a slot whose walls cross: `n_1 = -n_2` with
//!   `p_1` and `p_2` the wrong way round, or three normals in one plane
//!   around an empty triangle), or a nearly parallel pair whose line would
//!   be needed: one surface is left out, the one whose omission leaves the
//!   proxy least deep inside it (a wall's near copy rather than the table
//!   under both); on a tie the later slot. If no pair of surfaces has a
//!   proxy, the best single one. [`Contact::kept`] says which surfaces the
//!   proxy satisfies. Where a line is ignored the proxy lands on one plane
//!   instead of the line: off by about `2^-8` of the hand's depth (39 um
//!   at 10 mm), and inside the other plane by about `2^-16` of it.
//! - A candidate farther than [`MAX_STEP_NM`] from the hand on any axis
//!   is not taken (free space that far away counts as empty).
//! - Positions are clamped to `±REACH_NM`; nothing overflows or panics
//!   in [`FreeSpace::proxy`], and it divides only where it first builds a
//!   line or the vertex (see [`FreeSpace::start`]).

use super::arith::shr_round;
use super::geometry::{Geometry, Pair, Triple};
use super::vec3::{dot_q30, mul_q30, Nm3, UnitNormal, REACH_NM};
use crate::fixed::sat;

/// Largest displacement of the proxy from the hand per axis, nm (2^30 nm,
/// 1.07 m, twice the clamped reach).
pub const MAX_STEP_NM: i32 = 1 << 30;

/// Rounding bound of a foot on one plane, nm (the distances and the three
/// products of the foot each round by half a nm).
const FOOT_TOL_NM: i32 = 3;

/// A half-space object's surface: unit normal pointing from the object
/// into free space, and a point on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Surface {
    pub normal: UnitNormal,
    pub point: Nm3,
}

/// Masks of the candidate active sets, hand first, vertex last.
const ORDER: [u8; 8] = [0b000, 0b001, 0b010, 0b100, 0b011, 0b101, 0b110, 0b111];

/// Free space of up to three surfaces, with what the proxy needs from
/// their normals (lines and vertex) computed once, all in
/// [`FreeSpace::new`] or each as a proxy first needs it after
/// [`FreeSpace::start`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FreeSpace {
    /// Normals (Q30) of slots `0..len`, and where each plane is along its
    /// normal: `n_k . p_k` for a point `p_k` on it, nm, within
    /// `±OFFSET_MAX_NM`. The hand's distance is then one dot product,
    /// `d_k = n_k . x_m - offset_k`, and moving a plane costs nothing.
    n: [[i32; 3]; 3],
    offset_nm: [i32; 3],
    len: usize,
    geometry: Geometry,
}

/// The proxy of one hand position.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Contact {
    /// The proxy, nm.
    pub proxy: Nm3,
    /// `proxy - x_m` (the hand clamped to the reach), nm.
    pub step: Nm3,
    /// Bit `i`: the proxy lies on surface `i` and it pushes (in contact).
    pub active: u8,
    /// `d_i = n_i . (x_m - p_i)`, nm: `< 0` when the hand is inside object
    /// `i`; `i32::MAX` for an empty slot.
    pub gap_nm: [i32; 3],
    /// Bit `i`: the proxy is in the free space of surface `i` (every
    /// surface unless their free space is empty, see the module doc).
    pub kept: u8,
}

impl Contact {
    /// `Kp_m (x_proxy - x_m)`, uN, for `kp_q16` in Q16 uN/nm. A force
    /// beyond `±2^31` uN (2147 N) on an axis is halved until it fits,
    /// keeping its direction (saturating each axis would turn it).
    pub fn force_un(&self, kp_q16: i32) -> [i32; 3] {
        let f = self.step.0.map(|s| s as i64 * kp_q16 as i64);
        let big = f.iter().map(|c| c.unsigned_abs()).max().unwrap_or(0);
        // |f| < 2^61: 16 bits of Q16, plus what keeps the result in 31 bits.
        match (64 - big.leading_zeros()).saturating_sub(16 + 31) {
            0 => f.map(|c| sat(shr_round(c, 16))),
            over => f.map(|c| sat(shr_round(c, 16 + over))),
        }
    }

    /// Surface `slot` is in contact.
    pub fn touches(&self, slot: usize) -> bool {
        slot < 3 && self.active & (1 << slot) != 0
    }
}

impl FreeSpace {
    /// Free space of the first three of `surfaces` (none: all of space).
    pub fn new(surfaces: &[Surface]) -> Self {
        let mut space = Self::start(surfaces);
        while space.build_one() {}
        space
    }

    /// [`FreeSpace::new`] with the lines of the pairs and the vertex left
    /// to be built the first time a proxy needs them, or by
    /// [`FreeSpace::build_one`]: a model change with the hand in free
    /// space then costs no inverse square root. The proxies are the same.
    #[inline(never)]
    pub fn start(surfaces: &[Surface]) -> Self {
        let slot = |k: usize| surfaces.get(k);
        Self {
            n: [0, 1, 2].map(|k| slot(k).map_or([0; 3], |s| s.normal.q30())),
            offset_nm: [0, 1, 2]
                .map(|k| slot(k).map_or(0, |s| offset_of(s.normal.q30(), s.point.within_reach()))),
            len: surfaces.len().min(3),
            geometry: Geometry::start(&[0, 1, 2].map(|k| slot(k).map(|s| s.normal))),
        }
    }

    /// Builds one line or the vertex left by [`FreeSpace::start`] (one
    /// tick's worth); false once the free space is complete.
    pub fn build_one(&mut self) -> bool {
        self.geometry.build_one()
    }

    /// Number of surfaces (at most 3).
    pub fn len(&self) -> usize {
        self.len
    }

    /// No surface: all of space is free.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Moves surface `slot` along its normal to the plane `n . x =
    /// offset_nm` (jump rendering, continuous adjustments): no
    /// recomputation. Ignored for an empty slot; clamped to
    /// `±OFFSET_MAX_NM`.
    pub fn set_offset(&mut self, slot: usize, offset_nm: i32) {
        if slot < self.len {
            if let Some(o) = self.offset_nm.get_mut(slot) {
                *o = offset_nm.clamp(-OFFSET_MAX_NM, OFFSET_MAX_NM);
            }
        }
    }

    /// The point of free space closest to `x_m`.
    pub fn proxy(&mut self, x_m: Nm3) -> Contact {
        self.proxy_from(x_m, 0)
    }

    /// [`FreeSpace::proxy`], trying the active set `hint` first (the last
    /// tick's [`Contact::active`]: in steady contact it is still right, and
    /// one candidate is computed instead of up to eight). The answer is the
    /// same within the rounding bounds whatever the hint.
    #[inline(never)]
    pub fn proxy_from(&mut self, x_m: Nm3, hint: u8) -> Contact {
        let x = x_m.within_reach();
        let mut gap_nm = [i32::MAX; 3];
        for (k, g) in gap_nm.iter_mut().enumerate().take(self.len) {
            *g = self.gap_nm(k, x);
        }
        let all = (1u8 << self.len.min(3)) - 1;
        let (step, active, kept) = match self.solve(&gap_nm, all, hint) {
            Some((step, active)) => (step, active, all),
            None => self.fallback(&gap_nm, all),
        };
        Contact {
            proxy: x.saturating_add(Nm3(step)),
            step: Nm3(step),
            active,
            gap_nm,
            kept,
        }
    }

    /// The proxy over the surfaces of `set` only (bit `k`: surface `k`),
    /// trying `hint` first; `None` where their free space is empty. A
    /// surface being removed needs where the proxy would be without it.
    pub fn proxy_within(&mut self, x_m: Nm3, set: u8, hint: u8) -> Option<Nm3> {
        let x = x_m.within_reach();
        let set = set & ((1u8 << self.len.min(3)) - 1);
        let mut gap_nm = [i32::MAX; 3];
        for (k, g) in gap_nm.iter_mut().enumerate().take(self.len) {
            if set & (1 << k) != 0 {
                *g = self.gap_nm(k, x);
            }
        }
        let (step, _) = self.solve(&gap_nm, set, hint)?;
        Some(x.saturating_add(Nm3(step)))
    }

    /// `d_k = n_k . x - offset_k` for `x` within reach, nm: `|d_k| <
    /// sqrt(3) REACH_NM + OFFSET_MAX_NM < 2^31`, no saturation.
    #[inline]
    fn gap_nm(&self, k: usize, x: Nm3) -> i32 {
        sat(shr_round(dot_q30(self.n[k], x.0), 30)).saturating_sub(self.offset_nm[k])
    }

    /// The first candidate over the surfaces of `set`, `hint` first, that
    /// satisfies the KKT conditions: `(proxy - x_m, active set)`. A set
    /// with no plane the hand is inside is skipped (its candidate is the
    /// hand, already tried first).
    fn solve(&mut self, d: &[i32; 3], set: u8, hint: u8) -> Option<([i32; 3], u8)> {
        let inside = (d[0] < 0) as u8 | ((d[1] < 0) as u8) << 1 | ((d[2] < 0) as u8) << 2;
        let hint = hint & set;
        let worth = |m: u8| m & !set == 0 && (m == 0 || m & inside != 0);
        // The hint alone first: in steady contact it is the answer.
        if hint != 0 && worth(hint) {
            if let Some(step) = self.try_candidate(hint, set, d) {
                return Some((step, hint));
            }
        }
        for mask in ORDER {
            if (mask != hint || mask == 0) && worth(mask) {
                if let Some(step) = self.try_candidate(mask, set, d) {
                    return Some((step, mask));
                }
            }
        }
        None
    }

    /// [`FreeSpace::candidate`], its line or vertex built first if needed.
    #[inline]
    fn try_candidate(&mut self, mask: u8, set: u8, d: &[i32; 3]) -> Option<[i32; 3]> {
        self.geometry.ensure(mask);
        self.candidate(mask, set, d)
    }

    /// No point meets every constraint of `all` (empty free space, or a
    /// nearly parallel pair whose line was needed): of the subsets with
    /// one surface fewer that have a proxy, the one whose proxy enters the
    /// left-out surfaces least, earlier slots first on a tie; then two
    /// fewer. `(step, active set, subset)`.
    #[inline(never)]
    fn fallback(&mut self, d: &[i32; 3], all: u8) -> ([i32; 3], u8, u8) {
        // Subsets by size, largest first; within a size, later slots go first.
        const SUBSETS: [u8; 7] = [0b011, 0b101, 0b110, 0b001, 0b010, 0b100, 0b000];
        let mut best: Option<(i64, [i32; 3], u8, u8)> = None;
        for set in SUBSETS {
            let size = set.count_ones();
            if set & !all != 0 || size >= all.count_ones() {
                continue;
            }
            if best.is_some_and(|b| b.3.count_ones() > size) {
                break;
            }
            if let Some((step, active)) = self.solve(d, set, 0) {
                let entry = self.depth_outside(d, all & !set, step);
                if best.is_none_or(|b| entry < b.0) {
                    best = Some((entry, step, active, set));
                }
            }
        }
        best.map_or(([0; 3], 0, 0), |b| (b.1, b.2, b.3))
    }

    /// How deep `x_m + step` is inside the surfaces of `set`, nm (0 if in
    /// the free space of all of them).
    fn depth_outside(&self, d: &[i32; 3], set: u8, step: [i32; 3]) -> i64 {
        let mut depth = 0;
        for (k, (&d_k, &n_k)) in d.iter().zip(&self.n).enumerate() {
            if set & (1 << k) != 0 {
                depth = depth.max(-(d_k as i64 + shr_round(dot_q30(n_k, step), 30)));
            }
        }
        depth
    }

    /// The candidate of active set `mask`, if its multipliers are
    /// nonnegative and it meets the other constraints of `set`. The tests
    /// are scalar (the foot or line point entering plane `k`, from the
    /// cosines and `Pair::third`); the step is computed once they pass.
    /// Not inlined, so that only the candidates tried are computed.
    #[inline(never)]
    fn candidate(&self, mask: u8, set: u8, d: &[i32; 3]) -> Option<[i32; 3]> {
        let others = set & !mask;
        match mask {
            0 => (0..3)
                .all(|k| others & (1 << k) == 0 || d[k] >= 0)
                .then_some([0; 3]),
            0b001 => self.single(0, others, d),
            0b010 => self.single(1, others, d),
            0b100 => self.single(2, others, d),
            0b011 => self.line(0, 1, 2, others, d),
            0b101 => self.line(0, 2, 1, others, d),
            0b110 => self.line(1, 2, 0, others, d),
            _ => vertex(self.geometry.triple.as_ref()?, d),
        }
    }

    /// The foot of the hand on plane `i`, `x_m - d_i n_i`.
    #[inline]
    fn foot(&self, i: usize, d_i: i32) -> [i32; 3] {
        self.n[i].map(|c| mul_q30(d_i, c).saturating_neg())
    }

    /// The foot on plane `i`, if the hand is inside it (multiplier `-d_i`)
    /// and the foot is outside the planes of `others`
    /// (`d_k - c_ik d_i >= 0`).
    #[inline]
    fn single(&self, i: usize, others: u8, d: &[i32; 3]) -> Option<[i32; 3]> {
        if d[i] > 0 {
            return None;
        }
        let cos = &self.geometry.cos_q30[i];
        for k in 0..3 {
            if others & (1 << k) != 0
                && (d[k] as i64 - mul_q30(d[i], cos[k]) as i64) < -(FOOT_TOL_NM as i64)
            {
                return None;
            }
        }
        Some(self.foot(i, d[i]))
    }

    /// The closest point of the line of planes `i < j`, if both
    /// multipliers, `(c d_j - d_i) / s^2` and `(c d_i - d_j) / s^2`, are
    /// nonnegative and the point is outside plane `k` when `others` has it.
    /// Not inlined, as [`FreeSpace::candidate`].
    #[inline(never)]
    fn line(&self, i: usize, j: usize, k: usize, others: u8, d: &[i32; 3]) -> Option<[i32; 3]> {
        let pair: &Pair = self.geometry.pairs[Geometry::pair_index(i, j)].as_ref()?;
        let cd = |m: usize| mul_q30(d[m], pair.c_q30) as i64;
        let l_i = cd(j) - d[i] as i64;
        let l_j = cd(i) - d[j] as i64;
        let tol = -(LAMBDA_TOL_NM as i64);
        if l_i < tol || l_j < tol || l_j.unsigned_abs() > MAX_STEP_NM as u64 {
            return None;
        }
        if others & (1 << k) != 0 {
            let foot_k = d[k] as i64 - mul_q30(d[i], self.geometry.cos_q30[i][k]) as i64;
            if foot_k + pair.third.times(l_j as i32) < -(pair.tol_nm as i64) {
                return None;
            }
        }
        let foot = self.foot(i, d[i]);
        let along = pair.to_line.times(l_j as i32);
        bounded([0, 1, 2].map(|m| foot[m] as i64 + along[m]))
    }
}

/// Rounding bound of a line's scaled multipliers `l_i s^2`, nm.
const LAMBDA_TOL_NM: i32 = 3;

/// The vertex of three planes, if every multiplier is nonnegative (not
/// inlined, as [`FreeSpace::candidate`]).
#[inline(never)]
fn vertex(t: &Triple, d: &[i32; 3]) -> Option<[i32; 3]> {
    let mut sum = [0i64; 3];
    for (w, &d_i) in t.vertex.iter().zip(d) {
        let p = w.times(d_i);
        for k in 0..3 {
            sum[k] -= p[k];
        }
    }
    let step = bounded(sum)?;
    let tol = -(t.tol_nm as i64);
    t.cross
        .iter()
        .all(|c| shr_round(dot_q30(*c, step), 30) >= tol)
        .then_some(step)
}

/// Largest `|offset|` of a plane, nm: twice the reach, farther than any
/// point within reach (`sqrt(3) REACH_NM`), so the side of every reachable
/// point is kept.
pub const OFFSET_MAX_NM: i32 = 2 * REACH_NM;

/// `n . p`, nm, for a Q30 normal and a point within reach.
fn offset_of(n_q30: [i32; 3], p: Nm3) -> i32 {
    sat(shr_round(dot_q30(n_q30, p.0), 30))
}

/// `v` if every component is within `±MAX_STEP_NM`.
fn bounded(v: [i64; 3]) -> Option<[i32; 3]> {
    v.iter()
        .all(|c| c.unsigned_abs() <= MAX_STEP_NM as u64)
        .then(|| v.map(sat))
}

// A hand anywhere in reach may take a proxy anywhere in reach.
const _: () = assert!(MAX_STEP_NM as i64 >= 2 * REACH_NM as i64);
