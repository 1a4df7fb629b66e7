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
//! row-major matrix, transposed); [`MatrixRef::from_faer`] reads a faer
//! view whose rows are contiguous and follow each other (row stride =
//! columns, column stride = 1), such as `MatRef::from_row_major_slice`
//! or the transpose of a `from_column_major_slice` view. `Matrix::from_nalgebra`
//! and `Matrix::from_faer` take any other layout (a faer `Mat` pads its
//! columns) and make the one copy the method needs (its kernels read
//! contiguous rows).
//!
//! faer has no safe call that gives a whole matrix as one slice, so
//! `MatrixRef::from_faer` holds the crate's one `unsafe` block: it checks
//! the strides first, and the slice it makes covers exactly the elements
//! the view already borrows.
//!
//! Only the views are faer's: the fit and the assessment never run faer's
//! kernels, which pick their vector width, and with it the order of their
//! sums, at run time (docs/method.md, "The same model on every machine").

#[cfg(any(feature = "nalgebra", feature = "faer"))]
use crate::error::Result;
use crate::matrix::Matrix;
#[cfg(any(feature = "nalgebra", feature = "faer"))]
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

#[cfg(feature = "faer")]
impl<'a> MatrixRef<'a> {
    /// A faer view as our matrix on the same memory, no copy, when its rows
    /// are contiguous and follow each other; any other layout is a
    /// [`AssessError::Shape`](crate::AssessError::Shape) that says to use
    /// `Matrix::from_faer` (one copy).
    pub fn from_faer(m: faer::MatRef<'a, f64>) -> Result<Self> {
        let (rows, cols) = (m.nrows(), m.ncols());
        let contiguous =
            (rows <= 1 || m.row_stride() == cols as isize) && (cols <= 1 || m.col_stride() == 1);
        if !contiguous {
            return Err(crate::AssessError::Shape {
                what: "faer view",
                detail: format!(
                    "{rows} x {cols} with strides ({}, {}) is not one row after another \
                     (row stride {cols}, column stride 1); Matrix::from_faer copies any layout",
                    m.row_stride(),
                    m.col_stride()
                ),
            });
        }
        if rows == 0 || cols == 0 {
            return MatrixRef::new(rows, cols, &[]);
        }
        // SAFETY: `m` borrows, for 'a, the elements at offsets
        // i * row_stride + j * col_stride from `m.as_ptr()`, i < rows,
        // j < cols. With the strides checked above these offsets are exactly
        // 0..rows * cols (element (i, j) at i * cols + j), so the slice covers
        // initialised f64s that `m` already borrows immutably for 'a, and
        // `rows * cols` elements fit in memory because they are allocated.
        #[allow(unsafe_code)]
        let data = unsafe { std::slice::from_raw_parts(m.as_ptr(), rows * cols) };
        MatrixRef::new(rows, cols, data)
    }
}

#[cfg(test)]
mod tests {
    #[allow(unused_imports)]
    use super::*;

    /// 40 spots of 3 features, row after row, for fitting a space.
    #[cfg(feature = "train")]
    fn spots() -> Vec<f64> {
        (0..40)
            .flat_map(|i| {
                let t = i as f64;
                [t.sin(), (1.3 * t).cos(), 0.1 * t - (0.7 * t).sin()]
            })
            .collect()
    }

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
        let rows = spots();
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

    #[cfg(feature = "faer")]
    #[test]
    fn faer_rows_after_rows_are_read_in_place_and_other_layouts_refused() {
        let data = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let rows = faer::MatRef::from_row_major_slice(&data, 2, 3);
        let ours = MatrixRef::from_faer(rows).unwrap();
        assert!(std::ptr::eq(ours.as_slice(), &data[..]));
        assert_eq!(ours.row(1), &[4.0, 5.0, 6.0]);
        // one column per row of ours, transposed: the same memory again
        let columns = faer::MatRef::from_column_major_slice(&data, 3, 2);
        let ours = MatrixRef::from_faer(columns.transpose()).unwrap();
        assert!(std::ptr::eq(ours.as_slice(), &data[..]));
        assert_eq!(ours.row(0), &[1.0, 2.0, 3.0]);
        // a column-major 2 x 3 view, a sub-matrix, a reversed view: refused
        let column_major = faer::MatRef::from_column_major_slice(&data, 2, 3);
        assert!(MatrixRef::from_faer(column_major).is_err());
        assert!(MatrixRef::from_faer(rows.subcols(1, 2)).is_err());
        assert!(MatrixRef::from_faer(rows.reverse_rows()).is_err());
        // one row or one column: any stride of the other axis is fine
        let row = MatrixRef::from_faer(rows.subrows(1, 1)).unwrap();
        assert_eq!(row.as_slice(), &[4.0, 5.0, 6.0]);
        let column = MatrixRef::from_faer(column_major.subcols(1, 1)).unwrap();
        assert!(std::ptr::eq(column.as_slice(), &data[2..4]));
        // a column whose entries are not neighbours is refused
        assert!(MatrixRef::from_faer(column_major.transpose().subcols(0, 1)).is_err());
        let empty = MatrixRef::from_faer(rows.subrows(0, 0)).unwrap();
        assert_eq!((empty.rows(), empty.cols()), (0, 3));
    }

    #[cfg(all(feature = "faer", feature = "train"))]
    #[test]
    fn a_space_fitted_on_a_faer_view_is_the_space_of_the_same_rows() {
        use crate::mts::MahalanobisSpace;
        let rows = spots();
        let ours = Matrix::new(40, 3, rows.clone()).unwrap();
        let view = faer::MatRef::from_row_major_slice(&rows, 40, 3);
        let a = MahalanobisSpace::fit(MatrixRef::from_faer(view).unwrap()).unwrap();
        assert_eq!(a, MahalanobisSpace::fit(&ours).unwrap());
    }
}
