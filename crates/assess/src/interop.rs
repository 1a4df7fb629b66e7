//! Matrices at the Rust boundary for embedders that hold their data in
//! nalgebra or faer (features `nalgebra`, `faer`).
//!
//! [`Matrix`] (regressors, per-spot features, contributions) is row-major
//! and contiguous; `as_nalgebra` and `as_faer` give it as a view of the
//! other library's type without a copy. Distances and confidence values
//! are `Vec<f64>`: `nalgebra::DVectorView::from_slice(&a.md, a.md.len())`
//! and `faer::ColRef::from_slice(&a.md)` view them as they are.
//! The other way, without a copy, the fit entry points
//! (`RbfConfig::fit`, `MahalanobisSpace::fit`, `RbfNetwork::predict`) take
//! a [`MatrixRef`]: [`MatrixRef::from_nalgebra_columns`] reads a nalgebra
//! `DMatrix` holding one column per row (its column-major memory is our
//! row-major matrix, transposed). `from_nalgebra` and `from_faer` take any
//! other layout and make the one copy the method needs (its kernels read
//! contiguous rows). A faer matrix is always taken with that copy: faer
//! offers no safe view of a whole matrix as one slice (its owned `Mat`
//! pads its columns), and the crate has no `unsafe` code.
//!
//! Only the views are faer's: the fit and the assessment never run faer's
//! kernels, which pick their vector width, and with it the order of their
//! sums, at run time (docs/method.md, "The same model on every machine").

#[cfg(any(feature = "nalgebra", feature = "faer"))]
use crate::error::Result;
use crate::matrix::Matrix;
#[cfg(feature = "nalgebra")]
use crate::matrix::MatrixRef;

/// A `rows x cols` matrix of the entries `entry(i, j)`, copied row by row.
#[cfg(any(feature = "nalgebra", feature = "faer"))]
fn copied(rows: usize, cols: usize, entry: impl Fn(usize, usize) -> f64) -> Result<Matrix> {
    let data = (0..rows)
        .flat_map(|i| (0..cols).map(move |j| (i, j)))
        .map(|(i, j)| entry(i, j))
        .collect();
    Matrix::new(rows, cols, data)
}

#[cfg(feature = "nalgebra")]
impl Matrix {
    /// This matrix as a nalgebra view (row-major strides), no copy.
    pub fn as_nalgebra(
        &self,
    ) -> nalgebra::MatrixView<'_, f64, nalgebra::Dyn, nalgebra::Dyn, nalgebra::Dyn, nalgebra::U1>
    {
        let (rows, cols) = (self.rows(), self.cols());
        nalgebra::MatrixView::from_slice_with_strides_generic(
            self.as_slice(),
            nalgebra::Dyn(rows),
            nalgebra::Dyn(cols),
            nalgebra::Dyn(cols.max(1)),
            nalgebra::U1,
        )
    }

    /// A matrix with the entries of a nalgebra matrix or view of any
    /// layout (one copy, into rows).
    pub fn from_nalgebra<S>(
        m: &nalgebra::Matrix<f64, nalgebra::Dyn, nalgebra::Dyn, S>,
    ) -> Result<Self>
    where
        S: nalgebra::RawStorage<f64, nalgebra::Dyn, nalgebra::Dyn>,
    {
        let (rows, cols) = m.shape();
        copied(rows, cols, |i, j| m[(i, j)])
    }
}

#[cfg(feature = "nalgebra")]
impl<'a> MatrixRef<'a> {
    /// A `cols x rows` nalgebra matrix, one column per row of ours (a
    /// spot's features, a sample's regressors), as our `rows x cols`
    /// matrix: the same memory, no copy.
    pub fn from_nalgebra_columns(m: &'a nalgebra::DMatrix<f64>) -> Result<Self> {
        let (cols, rows) = m.shape();
        MatrixRef::new(rows, cols, m.as_slice())
    }
}

#[cfg(feature = "faer")]
impl Matrix {
    /// This matrix as a faer view, no copy.
    pub fn as_faer(&self) -> faer::MatRef<'_, f64> {
        faer::MatRef::from_row_major_slice(self.as_slice(), self.rows(), self.cols())
    }

    /// A matrix with the entries of a faer view of any layout (one copy,
    /// into rows).
    pub fn from_faer(m: faer::MatRef<'_, f64>) -> Result<Self> {
        copied(m.nrows(), m.ncols(), |i, j| m[(i, j)])
    }
}

#[cfg(test)]
mod tests {
    #[allow(unused_imports)]
    use super::*;

    #[cfg(feature = "nalgebra")]
    #[test]
    fn nalgebra_views_share_the_data_and_copies_keep_the_entries() {
        let m = Matrix::new(2, 3, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
        let view = m.as_nalgebra();
        assert_eq!((view.nrows(), view.ncols()), (2, 3));
        assert_eq!(view[(1, 0)], 4.0);
        assert!(std::ptr::eq(&view[(0, 0)], &m.as_slice()[0]));
        // column-major owned matrix back into rows
        let owned = nalgebra::DMatrix::from_row_slice(2, 3, m.as_slice());
        assert_eq!(Matrix::from_nalgebra(&owned).unwrap(), m);
        assert_eq!(Matrix::from_nalgebra(&view).unwrap(), m);
    }

    #[cfg(all(feature = "nalgebra", feature = "train"))]
    #[test]
    fn a_space_fitted_on_nalgebra_columns_is_the_space_of_the_same_rows() {
        use crate::mts::MahalanobisSpace;
        let rows: Vec<f64> = (0..40)
            .flat_map(|i| {
                let t = i as f64;
                [t.sin(), (1.3 * t).cos(), 0.1 * t - (0.7 * t).sin()]
            })
            .collect();
        let ours = Matrix::new(40, 3, rows.clone()).unwrap();
        // one column per spot: the same numbers in the same order
        let columns = nalgebra::DMatrix::from_column_slice(3, 40, &rows);
        let view = MatrixRef::from_nalgebra_columns(&columns).unwrap();
        assert!(std::ptr::eq(view.as_slice(), columns.as_slice()));
        assert_eq!(view.row(7), ours.row(7));
        let a = MahalanobisSpace::fit(view).unwrap();
        let b = MahalanobisSpace::fit(&ours).unwrap();
        assert_eq!(a, b);
    }

    #[cfg(feature = "faer")]
    #[test]
    fn faer_views_share_the_data_and_copies_keep_the_entries() {
        let m = Matrix::new(2, 3, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
        let view = m.as_faer();
        assert_eq!((view.nrows(), view.ncols()), (2, 3));
        assert_eq!(view[(1, 2)], 6.0);
        assert!(std::ptr::eq(&view[(0, 0)], &m.as_slice()[0]));
        assert_eq!(Matrix::from_faer(view.transpose().transpose()).unwrap(), m);
        let transposed = Matrix::from_faer(view.transpose()).unwrap();
        assert_eq!(transposed.row(0), &[1.0, 4.0]);
    }
}
