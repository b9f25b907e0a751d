//! An f64 reference of the 3-D proxy, written from the geometry and not
//! from the fixed-point solver: the projection of the hand onto a convex
//! polyhedron is the feasible point nearest to it, and it is the nearest
//! point of the affine hull of some subset of the planes. So every subset
//! is solved as a small least-squares problem with equality constraints
//! (Gaussian elimination with partial pivoting), and the nearest candidate
//! that meets every constraint wins. No multipliers, no tolerances tied to
//! the fixed-point rounding, nothing shared with `firmware::spatial`.
#![allow(dead_code)]

/// A half-space `n . (x - p) >= 0`, nm, `n` of unit length.
#[derive(Debug, Clone, Copy)]
pub struct Plane {
    pub n: [f64; 3],
    pub p: [f64; 3],
}

impl Plane {
    /// The plane of a Q14 normal (normalised here in f64) through `p` (nm).
    pub fn from_q14(raw: [i16; 3], p: [i32; 3]) -> Self {
        let v = raw.map(|c| c as f64);
        let len = dot(v, v).sqrt();
        Self {
            n: v.map(|c| c / len),
            p: p.map(|c| c as f64),
        }
    }

    /// Signed distance of `x`, nm (`< 0` inside the object).
    pub fn gap(&self, x: [f64; 3]) -> f64 {
        dot(self.n, sub(x, self.p))
    }
}

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Constraint slack allowed for a candidate, nm (f64 rounding only).
const FEASIBLE_NM: f64 = 1e-3;

/// The nearest point of `x + span(rows)` on every plane of `rows`, or
/// `None` when their normals are (numerically) dependent.
fn on_planes(planes: &[Plane], rows: &[usize], x: [f64; 3]) -> Option<[f64; 3]> {
    let k = rows.len();
    // G lambda = r with G_ab = n_a . n_b, r_a = -gap_a(x); y = x + sum lambda_a n_a.
    let mut g = [[0.0f64; 4]; 3];
    for (a, &ra) in rows.iter().enumerate() {
        for (b, &rb) in rows.iter().enumerate() {
            g[a][b] = dot(planes[ra].n, planes[rb].n);
        }
        g[a][k] = -planes[ra].gap(x);
    }
    for col in 0..k {
        let piv = (col..k).max_by(|&a, &b| g[a][col].abs().total_cmp(&g[b][col].abs()))?;
        if g[piv][col].abs() < 1e-9 {
            return None;
        }
        g.swap(col, piv);
        for r in 0..k {
            if r != col {
                let f = g[r][col] / g[col][col];
                let pivot_row = g[col];
                for (e, p) in g[r].iter_mut().zip(pivot_row).skip(col) {
                    *e -= f * p;
                }
            }
        }
    }
    let mut y = x;
    for (a, &ra) in rows.iter().enumerate() {
        let lambda = g[a][k] / g[a][a];
        for (yi, ni) in y.iter_mut().zip(planes[ra].n) {
            *yi += lambda * ni;
        }
    }
    Some(y)
}

/// The point of free space nearest to `x` (nm), or `None` if no subset
/// gives a feasible point (empty free space).
pub fn proxy(planes: &[Plane], x: [f64; 3]) -> Option<[f64; 3]> {
    let mut best: Option<[f64; 3]> = None;
    for mask in 0u32..(1 << planes.len()) {
        let rows: Vec<usize> = (0..planes.len()).filter(|i| mask & (1 << i) != 0).collect();
        let Some(y) = on_planes(planes, &rows, x) else {
            continue;
        };
        if planes.iter().all(|p| p.gap(y) >= -FEASIBLE_NM)
            && best.is_none_or(|b| norm(sub(y, x)) < norm(sub(b, x)))
        {
            best = Some(y);
        }
    }
    best
}
