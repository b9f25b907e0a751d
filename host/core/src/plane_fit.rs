//! A plane fitted to the points where the tool has touched one surface
//! (total least squares): the plane through the points' centroid whose
//! normal is the eigenvector of the points' covariance with the smallest
//! eigenvalue. On a rough surface the contact force is tilted inside its
//! friction cone by up to `atan(mu)`; the points are not, so once they
//! span the surface in two directions they carry its orientation.
//!
//! The eigenvectors come from cyclic Jacobi rotations on the symmetric
//! 3x3 covariance (Golub and Van Loan, *Matrix Computations*, 8.5): a few
//! sweeps reach machine precision, and repeated eigenvalues need no care.

use crate::vec3::Vec3;

/// Jacobi sweeps at most (each squares the off-diagonal; 3x3 needs ~4).
const JACOBI_SWEEPS: usize = 12;

/// The plane of the points so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneEstimate {
    /// Unit normal of the plane (its sign is arbitrary).
    pub normal: Vec3,
    /// Centroid of the points, m (on the plane).
    pub centroid: Vec3,
    /// RMS spread of the points along the second-widest direction, m:
    /// how far they span the surface in two directions.
    pub spread_m: f64,
    /// RMS distance of the points from the plane, m.
    pub thickness_m: f64,
    /// Unit direction along which the points spread widest (its sign is
    /// arbitrary): on a flat surface it lies in the surface, so a stroke
    /// along one line already tells one tangent.
    pub along: Vec3,
    /// RMS spread of the points along `along`, m.
    pub length_m: f64,
}

/// Running sums of the points, about the first one (so the sums stay
/// small and the covariance keeps its precision far from the origin).
#[derive(Debug, Clone, Default)]
pub struct PlaneFit {
    origin: Option<Vec3>,
    last: Option<Vec3>,
    n: f64,
    sum: [f64; 3],
    sum_sq: [[f64; 3]; 3],
}

impl PlaneFit {
    pub fn new() -> Self {
        PlaneFit::default()
    }

    /// Forget every point (a new contact, a new surface).
    pub fn clear(&mut self) {
        *self = PlaneFit::default();
    }

    /// Number of points taken.
    pub fn len(&self) -> usize {
        self.n as usize
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0.0
    }

    /// Take `p` if it is at least `min_step_m` from the last point taken,
    /// so a tool resting in one place does not outweigh a stroke.
    pub fn add(&mut self, p: Vec3, min_step_m: f64) {
        if matches!(self.last, Some(q) if (p - q).norm() < min_step_m) {
            return;
        }
        self.last = Some(p);
        let d = p - *self.origin.get_or_insert(p);
        for i in 0..3 {
            self.sum[i] += d.0[i];
            for j in 0..3 {
                self.sum_sq[i][j] += d.0[i] * d.0[j];
            }
        }
        self.n += 1.0;
    }

    /// The fitted plane; `None` before three points.
    pub fn estimate(&self) -> Option<PlaneEstimate> {
        let origin = self.origin?;
        if self.n < 3.0 {
            return None;
        }
        let mean = self.sum.map(|s| s / self.n);
        let mut cov = [[0.0; 3]; 3];
        for (i, row) in cov.iter_mut().enumerate() {
            for (j, c) in row.iter_mut().enumerate() {
                *c = self.sum_sq[i][j] / self.n - mean[i] * mean[j];
            }
        }
        let (values, vectors) = symmetric_eigen(cov);
        let mut order = [0, 1, 2];
        order.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
        let column = |k: usize| Vec3([vectors[0][k], vectors[1][k], vectors[2][k]]);
        Some(PlaneEstimate {
            normal: column(order[2]).unit()?,
            centroid: origin + Vec3(mean),
            spread_m: values[order[1]].max(0.0).sqrt(),
            thickness_m: values[order[2]].max(0.0).sqrt(),
            along: column(order[0]).unit()?,
            length_m: values[order[0]].max(0.0).sqrt(),
        })
    }
}

/// Eigenvalues and eigenvectors (the columns of the second) of a
/// symmetric 3x3 matrix, by cyclic Jacobi rotations.
pub fn symmetric_eigen(mut a: [[f64; 3]; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let scale: f64 = a.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
    for _ in 0..JACOBI_SWEEPS {
        let off = (a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2]).sqrt();
        if off <= 1e-15 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            rotate(&mut a, &mut v, p, q);
        }
    }
    ([a[0][0], a[1][1], a[2][2]], v)
}

/// One Jacobi rotation zeroing `a[p][q]`: `a := J^T a J`, `v := v J`.
fn rotate(a: &mut [[f64; 3]; 3], v: &mut [[f64; 3]; 3], p: usize, q: usize) {
    if a[p][q] == 0.0 {
        return;
    }
    let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
    // The smaller root of t^2 + 2 theta t - 1 = 0 (|angle| <= pi/4).
    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
    let c = 1.0 / (t * t + 1.0).sqrt();
    let s = t * c;
    for row in a.iter_mut() {
        let (akp, akq) = (row[p], row[q]);
        row[p] = c * akp - s * akq;
        row[q] = s * akp + c * akq;
    }
    let (row_p, row_q) = (a[p], a[q]);
    a[p] = [0, 1, 2].map(|k| c * row_p[k] - s * row_q[k]);
    a[q] = [0, 1, 2].map(|k| s * row_p[k] + c * row_q[k]);
    for row in v.iter_mut() {
        let (vp, vq) = (row[p], row[q]);
        row[p] = c * vp - s * vq;
        row[q] = s * vp + c * vq;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_diagonalises_a_symmetric_matrix() {
        let m = [[4.0, 1.0, -2.0], [1.0, 2.0, 0.5], [-2.0, 0.5, 3.0]];
        let (w, v) = symmetric_eigen(m);
        for k in 0..3 {
            for i in 0..3 {
                let av: f64 = (0..3).map(|j| m[i][j] * v[j][k]).sum();
                assert!((av - w[k] * v[i][k]).abs() < 1e-12, "{k} {i}");
            }
        }
    }

    #[test]
    fn points_on_a_tilted_plane_give_its_normal_and_their_spread() {
        let n = Vec3::new(-0.5, 0.0, 3f64.sqrt() / 2.0);
        let (t1, t2) = (Vec3::new(0.0, 1.0, 0.0), n.cross(Vec3::new(0.0, 1.0, 0.0)));
        let p0 = Vec3::new(0.3, -0.2, 1.0);
        let mut fit = PlaneFit::new();
        for k in 0..200 {
            let a = k as f64 * 0.1;
            fit.add(
                p0 + t1 * (0.02 * a.sin()) + t2 * (0.01 * (2.0 * a).cos()),
                1e-4,
            );
        }
        let e = fit.estimate().unwrap();
        assert!(e.normal.dot(n).abs() > 1.0 - 1e-12, "{e:?}");
        assert!(e.thickness_m < 1e-9 && e.spread_m > 0.005, "{e:?}");
    }

    #[test]
    fn points_along_a_line_do_not_span_a_plane() {
        let mut fit = PlaneFit::new();
        for k in 0..100 {
            fit.add(Vec3::new(1e-3 * k as f64, 0.0, 0.0), 1e-4);
        }
        let e = fit.estimate().unwrap();
        assert!(e.spread_m < 1e-9, "{e:?}");
        // They tell their own direction, and how far they reach along it
        // (RMS about the mean of 0, 1, .. 99 mm: sqrt((100^2 - 1) / 12) mm).
        assert!(e.along.0[0].abs() > 1.0 - 1e-12, "{e:?}");
        let rms_m = 1e-3 * ((100.0f64 * 100.0 - 1.0) / 12.0).sqrt();
        assert!((e.length_m - rms_m).abs() < 1e-12, "{e:?}");
    }
}
