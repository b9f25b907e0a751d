//! What the proxy needs from the normals alone, computed when they change:
//! their cosines; for each pair of planes the direction from one plane to
//! the line where both meet and that direction's slope into the third
//! plane; for the three the vertex coefficients. A pair within
//! [`PARALLEL_SIN_Q30`] of parallel has no line, three normals within
//! [`COPLANAR_DET_Q30`] of one plane have no vertex.

use super::arith::{rsqrt_q30, shr_round};
use super::scaled::{Recip, Scaled1, Scaled3};
use super::vec3::{cross_q30, dot_q30, mul_q30, UnitNormal};
use crate::fixed::sat;

/// `sin` of the angle below which two planes count as parallel: 2^-8
/// (0.22 deg). The line of two planes at angle `a` moves `1 / sin a` times
/// as far as either plane, so the nm rounding of the tick grows by up to
/// 256 there; for planes closer than this the line is ignored (see
/// [`super::proxy`]).
pub const PARALLEL_SIN_Q30: i32 = 1 << 22;

/// `|n1 . (n2 x n3)|` below which three normals count as coplanar: 2^-8,
/// for the same reason (the vertex moves `1 / det` times as far as a plane).
pub const COPLANAR_DET_Q30: i32 = 1 << 22;

/// Rounding of the tick's inputs (the distances to the planes, rounded to
/// nm) and products, nm: the base of every tolerance below.
const ROUNDING_NM: i32 = 3;

/// Two planes `i < j` meeting in a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Pair {
    /// `n_i . n_j`, Q30.
    pub c_q30: i32,
    /// `(n_j - c n_i) / s^2`, `s = |n_i x n_j|`: from the foot of the hand
    /// on plane `i` to the line, per nm of `c d_i - d_j`.
    pub to_line: Scaled3,
    /// `n_k . to_line` for the third normal `n_k` (0 if there is none):
    /// the line's point enters plane `k` as `d_k - c_ik d_i + l_j third`.
    pub third: Scaled1,
    /// Bound on the error of a point on the line, nm: `ROUNDING_NM (1 + 1/s)`.
    pub tol_nm: i32,
}

impl Pair {
    // Construction runs when a normal changes: one copy, not one per pair.
    #[inline(never)]
    pub fn new(ni: &UnitNormal, nj: &UnitNormal, nk: Option<&UnitNormal>) -> Option<Self> {
        let (a, b) = (ni.q30(), nj.q30());
        let s = cross_q30(a, b);
        let s2_q30 = sat(shr_round(dot_q30(s, s), 30));
        // s^2 against the threshold's square, 2^-16 (2^14 in Q30).
        if s2_q30 < (PARALLEL_SIN_Q30 >> 15) * (PARALLEL_SIN_Q30 >> 15) {
            return None;
        }
        let c_q30 = sat(shr_round(dot_q30(a, b), 30));
        let v = [0, 1, 2].map(|k| b[k].saturating_sub(mul_q30(a[k], c_q30)));
        let r = Recip::of_q30(s2_q30)?;
        let (m, e) = rsqrt_q30(s2_q30 as u32);
        let inv_s = (m >> e) as i32 + 1;
        let to_line = Scaled3::div(v, r);
        Some(Self {
            c_q30,
            to_line,
            third: nk.map_or(Scaled1::default(), |n| to_line.dot_q30(n.q30())),
            tol_nm: ROUNDING_NM * (1 + inv_s),
        })
    }
}

/// Three planes meeting in a vertex.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Triple {
    /// `n2 x n3, n3 x n1, n1 x n2`, Q30, signed so that `det > 0`: the
    /// multiplier of plane `i` has the sign of `cross[i] . (x_proxy - x_m)`.
    pub cross: [[i32; 3]; 3],
    /// `cross[i] / det`: `x_vertex - x_m = -sum d_i vertex[i]`.
    pub vertex: [Scaled3; 3],
    /// Bound on the error of the vertex, nm: `ROUNDING_NM (1 + 2/det)`.
    pub tol_nm: i32,
}

impl Triple {
    #[inline(never)]
    pub fn new(n: &[UnitNormal; 3]) -> Option<Self> {
        let [a, b, c] = n.map(|v| v.q30());
        let mut cross = [cross_q30(b, c), cross_q30(c, a), cross_q30(a, b)];
        let mut det = sat(shr_round(dot_q30(a, cross[0]), 30));
        if det < 0 {
            cross = cross.map(|v| v.map(i32::saturating_neg));
            det = det.saturating_neg();
        }
        if det < COPLANAR_DET_Q30 {
            return None;
        }
        let r = Recip::of_q30(det)?;
        Some(Self {
            cross,
            vertex: cross.map(|v| Scaled3::div(v, r)),
            tol_nm: ROUNDING_NM * (1 + 2 * r.ceil() as i32),
        })
    }
}

/// The pairs `(0, 1), (0, 2), (1, 2)` and the triple of up to three
/// normals (`None` where absent, degenerate or not built yet).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Geometry {
    /// `n_i . n_k`, Q30 (0 where a normal is absent).
    pub cos_q30: [[i32; 3]; 3],
    pub pairs: [Option<Pair>; 3],
    pub triple: Option<Triple>,
    /// The normals, for the parts still to build.
    normals: [Option<UnitNormal>; 3],
    /// Parts not built yet: bit `p` the pair of index `p`, bit 3 the
    /// triple. Each costs an inverse square root or a reciprocal (600 and
    /// 1,100 instructions on a Cortex-M4), so a part is built the first
    /// time a candidate needs it, or in a tick with time to spare.
    unbuilt: u8,
}

/// The planes `(i, j, k)` of the pair of index `p`: `k` is the third.
const PAIR_PLANES: [(usize, usize, usize); 3] = [(0, 1, 2), (0, 2, 1), (1, 2, 0)];

/// Bit of the triple in [`Geometry::unbuilt`].
const TRIPLE_BIT: u8 = 1 << 3;

impl Geometry {
    /// Index of the pair `(i, j)`, `i < j < 3`, in [`Geometry::pairs`].
    pub const fn pair_index(i: usize, j: usize) -> usize {
        i + j - 1
    }

    /// The cosines now; each line and the vertex when first needed
    /// ([`Geometry::ensure`]) or by [`Geometry::build_one`].
    #[inline(never)]
    pub fn start(n: &[Option<UnitNormal>; 3]) -> Self {
        let cos = |i: usize, k: usize| match (&n[i], &n[k]) {
            (Some(a), Some(b)) => sat(shr_round(dot_q30(a.q30(), b.q30()), 30)),
            _ => 0,
        };
        let mut unbuilt = 0;
        for (p, &(i, j, _)) in PAIR_PLANES.iter().enumerate() {
            if n[i].is_some() && n[j].is_some() {
                unbuilt |= 1 << p;
            }
        }
        if n.iter().all(Option::is_some) {
            unbuilt |= TRIPLE_BIT;
        }
        Self {
            cos_q30: [0, 1, 2].map(|i| [0, 1, 2].map(|k| cos(i, k))),
            pairs: [None; 3],
            triple: None,
            normals: *n,
            unbuilt,
        }
    }

    /// Builds what the candidate of active set `mask` (bit `i`: plane
    /// `i`) needs, if not built yet: the line of a pair, the vertex of all
    /// three.
    #[inline]
    pub fn ensure(&mut self, mask: u8) {
        let part = match mask {
            0b011 => 1 << 0,
            0b101 => 1 << 1,
            0b110 => 1 << 2,
            0b111 => TRIPLE_BIT,
            _ => 0,
        };
        if self.unbuilt & part != 0 {
            self.build(part.trailing_zeros());
        }
    }

    /// Builds the next part not built yet (the pairs in order, then the
    /// triple); false once nothing is left.
    pub fn build_one(&mut self) -> bool {
        if self.unbuilt != 0 {
            self.build(self.unbuilt.trailing_zeros());
        }
        self.unbuilt != 0
    }

    /// Builds part `p`: pair `p` for `p < 3`, the triple for 3.
    #[inline(never)]
    fn build(&mut self, p: u32) {
        let n = &self.normals;
        if let Some(&(i, j, k)) = PAIR_PLANES.get(p as usize) {
            if let (Some(a), Some(b)) = (&n[i], &n[j]) {
                self.pairs[p as usize] = Pair::new(a, b, n[k].as_ref());
            }
        } else if let [Some(a), Some(b), Some(c)] = n {
            self.triple = Triple::new(&[*a, *b, *c]);
        }
        self.unbuilt &= !(1 << p);
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    /// A unit normal at `deg` degrees from `+x` in the x-y plane.
    fn at(deg: f64) -> UnitNormal {
        let r = deg.to_radians();
        UnitNormal::from_q14([(r.cos() * 16384.0) as i16, (r.sin() * 16384.0) as i16, 0]).unwrap()
    }

    #[test]
    fn planes_closer_than_the_threshold_have_no_line() {
        // 2^-8 rad = 0.224 deg.
        assert!(Pair::new(&at(0.0), &at(0.2), None).is_none());
        assert!(Pair::new(&at(0.0), &at(180.2), None).is_none());
        assert!(Pair::new(&at(0.0), &at(0.25), None).is_some());
        let p = Pair::new(&at(0.0), &at(90.0), None).unwrap();
        assert_eq!(p.c_q30, 0);
        assert!(
            (2 * ROUNDING_NM..=3 * ROUNDING_NM).contains(&p.tol_nm),
            "{}",
            p.tol_nm
        );
        let narrow = Pair::new(&at(0.0), &at(0.25), None).unwrap();
        let inv_s = 1.0 / 0.25f64.to_radians().sin();
        assert!(narrow.tol_nm as f64 >= ROUNDING_NM as f64 * (1.0 + inv_s));
    }

    #[test]
    fn coplanar_normals_have_no_vertex() {
        assert!(Triple::new(&[at(0.0), at(120.0), at(240.0)]).is_none());
        let z = UnitNormal::from_q14([0, 0, 16384]).unwrap();
        assert!(Triple::new(&[at(0.0), at(90.0), z]).is_some());
        // Ordered either way round, the multipliers' signs come out right.
        let t = Triple::new(&[at(90.0), at(0.0), z]).unwrap();
        let step = [-1000, -1000, -1000];
        assert!(t.cross.iter().all(|c| dot_q30(*c, step) < 0));
    }
}
