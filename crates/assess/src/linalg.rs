//! The few dense linear-algebra routines training needs, written out so
//! that their results do not depend on the machine: plain loops with every
//! sum in a fixed order and no runtime CPU dispatch (a BLAS or faer picks
//! kernels by the CPU's vector width, and the order of their sums with it).
//!
//! - [`dot`]: 8 interleaved partial sums and a fixed tree;
//! - [`Qr`]: Householder QR of a tall matrix built column by column, for
//!   the RBF output layer (spec `method.md` section 1 step 4);
//! - [`min_norm_solve`]: the minimum-norm least-squares solution from the QR
//!   factor by nalgebra's SVD of R, singular values below
//!   `eps * max(Q, n) * s_max` dropped (numpy's `lstsq` default);

use crate::error::{AssessError, Result};
use crate::rbf::kernel::{LANES, lane_sum};

/// a'b with 8 partial sums (element i goes to sum i mod 8) added by a
/// fixed tree: the same bits at every vector width.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; LANES];
    let chunks = a.len().min(b.len()) / LANES * LANES;
    for (ca, cb) in a[..chunks]
        .chunks_exact(LANES)
        .zip(b[..chunks].chunks_exact(LANES))
    {
        for ((s, x), y) in acc.iter_mut().zip(ca).zip(cb) {
            *s += x * y;
        }
    }
    for ((s, x), y) in acc.iter_mut().zip(&a[chunks..]).zip(&b[chunks..]) {
        *s += x * y;
    }
    lane_sum(&acc)
}

/// The most roundings any term of [`dot`] of two `len`-vectors goes
/// through: its product, at most ceil(len / 8) additions into its partial
/// sum and the 3 of the tree. The error of the sum is within depth eps
/// times sum |a_i b_i| <= |a||b|.
pub fn dot_depth(len: usize) -> usize {
    1 + len.div_ceil(LANES) + 3
}

/// Householder QR of a Q x n matrix whose columns arrive one at a time;
/// also carries Q'b for a set of right-hand sides.
#[derive(Debug, Clone)]
pub struct Qr {
    rows: usize,
    /// Householder vectors v_k (length Q, zero above k) and 2 / v'v.
    reflectors: Vec<(Vec<f64>, f64)>,
    /// Column k of R: k + 1 entries.
    r: Vec<Vec<f64>>,
    /// Q'b for each right-hand side.
    rhs: Vec<Vec<f64>>,
}

impl Qr {
    /// An empty factorisation of Q-row columns with right-hand sides `rhs`.
    pub fn new(rows: usize, rhs: Vec<Vec<f64>>) -> Self {
        Self {
            rows,
            reflectors: Vec::new(),
            r: Vec::new(),
            rhs,
        }
    }

    /// Number of columns so far.
    pub fn columns(&self) -> usize {
        self.r.len()
    }

    fn reflect(v: &[f64], beta: f64, from: usize, x: &mut [f64]) {
        let s = beta * dot(&v[from..], &x[from..]);
        for (xi, vi) in x[from..].iter_mut().zip(&v[from..]) {
            *xi -= s * vi;
        }
    }

    /// Appends a column (Q entries).
    pub fn push(&mut self, column: &[f64]) {
        let k = self.columns();
        let mut a = column[..self.rows].to_vec();
        for (m, (v, beta)) in self.reflectors.iter().enumerate() {
            Self::reflect(v, *beta, m, &mut a);
        }
        let mut r_column = a[..k.min(self.rows)].to_vec();
        if k < self.rows {
            let norm = dot(&a[k..], &a[k..]).sqrt();
            let alpha = if a[k] > 0.0 { -norm } else { norm };
            let mut v = vec![0.0; self.rows];
            v[k..].copy_from_slice(&a[k..]);
            v[k] -= alpha;
            let vv = dot(&v[k..], &v[k..]);
            let beta = if vv > 0.0 { 2.0 / vv } else { 0.0 };
            for b in self.rhs.iter_mut() {
                Self::reflect(&v, beta, k, b);
            }
            self.reflectors.push((v, beta));
            r_column.push(alpha);
        }
        self.r.push(r_column);
    }

    /// R as an n x n dense matrix (row-major), n = columns, and the first n
    /// entries of each Q'b.
    fn triangle(&self) -> (usize, Vec<f64>, Vec<Vec<f64>>) {
        let n = self.columns();
        let mut r = vec![0.0; n * n];
        for (c, column) in self.r.iter().enumerate() {
            for (row, value) in column.iter().enumerate() {
                r[row * n + c] = *value;
            }
        }
        let heads = self
            .rhs
            .iter()
            .map(|b| b[..n.min(b.len())].to_vec())
            .collect();
        (n, r, heads)
    }
}

/// Minimum-norm least-squares solutions of A x = b for each right-hand side
/// of `qr` (A = QR), singular values of A at or below
/// `eps * max(Q, n) * s_max` treated as zero. The SVD of R is nalgebra's
/// (Golub-Kahan bidiagonalisation and implicit QR: plain loops, no
/// run-time CPU dispatch, so the same bits on every machine).
pub fn min_norm_solve(qr: &Qr) -> Result<Vec<Vec<f64>>> {
    let (n, r, heads) = qr.triangle();
    let svd = nalgebra::DMatrix::from_row_slice(n, n, &r)
        .try_svd(true, true, f64::EPSILON, 0)
        .ok_or_else(|| {
            AssessError::Numerical("the SVD of the RBF output layer did not converge".into())
        })?;
    let (Some(u), Some(v_t)) = (&svd.u, &svd.v_t) else {
        return Err(AssessError::Numerical(
            "the SVD of the RBF output layer gave no singular vectors".into(),
        ));
    };
    let s = &svd.singular_values;
    let s_max = s.iter().copied().fold(0.0, f64::max);
    let cutoff = f64::EPSILON * qr.rows.max(n) as f64 * s_max;
    Ok(heads
        .iter()
        .map(|c| {
            let mut x = vec![0.0; n];
            for j in 0..n {
                if s[j] <= cutoff {
                    continue;
                }
                let coefficient = (0..n.min(c.len())).map(|i| u[(i, j)] * c[i]).sum::<f64>() / s[j];
                for (row, xi) in x.iter_mut().enumerate() {
                    *xi += v_t[(j, row)] * coefficient;
                }
            }
            x
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_is_the_plain_sum_up_to_rounding() {
        let a: Vec<f64> = (0..37).map(|i| (i as f64).sin()).collect();
        let b: Vec<f64> = (0..37).map(|i| (i as f64 * 0.3).cos()).collect();
        let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - plain).abs() < 1e-14);
        assert_eq!(dot(&[], &[]), 0.0);
    }

    #[test]
    fn least_squares_matches_the_normal_equations() {
        // fit b = 2 + 3 x - x^2 exactly from 20 points
        let xs: Vec<f64> = (0..20).map(|i| i as f64 / 19.0).collect();
        let b: Vec<f64> = xs.iter().map(|x| 2.0 + 3.0 * x - x * x).collect();
        let mut qr = Qr::new(20, vec![b]);
        qr.push(&[1.0; 20]);
        qr.push(&xs);
        qr.push(&xs.iter().map(|x| x * x).collect::<Vec<_>>());
        let x = &min_norm_solve(&qr).unwrap()[0];
        for (got, want) in x.iter().zip([2.0, 3.0, -1.0]) {
            assert!((got - want).abs() < 1e-12, "{x:?}");
        }
    }

    #[test]
    fn a_dependent_column_gets_the_minimum_norm_solution() {
        // columns 1 and x and x again: the two equal columns share the weight
        let xs: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let b: Vec<f64> = xs.iter().map(|x| 1.0 + 4.0 * x).collect();
        let mut qr = Qr::new(10, vec![b]);
        qr.push(&[1.0; 10]);
        qr.push(&xs);
        qr.push(&xs);
        let x = &min_norm_solve(&qr).unwrap()[0];
        assert!(
            (x[0] - 1.0).abs() < 1e-10 && (x[1] - 2.0).abs() < 1e-10 && (x[2] - 2.0).abs() < 1e-10,
            "{x:?}"
        );
    }
}
