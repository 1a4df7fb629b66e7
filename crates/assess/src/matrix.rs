//! A plain row-major matrix: the data type of the crate's inputs and of the
//! fitted models (serialisable, no linear-algebra crate in its layout).

use serde::{Deserialize, Serialize};

use crate::error::{AssessError, Result, check_finite};

/// `rows x cols` numbers stored row by row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawMatrix")]
pub struct Matrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

/// A borrowed `rows x cols` matrix stored row by row: a [`Matrix`]'s
/// memory or an embedder's (`crate::interop`), read without a copy. The
/// fit entry points take anything that turns into one (`&Matrix` does).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatrixRef<'a> {
    rows: usize,
    cols: usize,
    data: &'a [f64],
}

impl<'a> MatrixRef<'a> {
    /// A view of row-major `data`; its length must be `rows * cols`.
    pub fn new(rows: usize, cols: usize, data: &'a [f64]) -> Result<Self> {
        if rows.checked_mul(cols) != Some(data.len()) {
            return Err(AssessError::Shape {
                what: "matrix",
                detail: format!("{} values do not make {rows} x {cols}", data.len()),
            });
        }
        Ok(Self { rows, cols, data })
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &'a [f64] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// Entry (i, j).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.cols + j]
    }

    /// All entries, row-major.
    pub fn as_slice(&self) -> &'a [f64] {
        self.data
    }

    /// Error naming the first non-finite entry as `what[row, col]`.
    pub fn check_finite(&self, what: &'static str) -> Result<()> {
        let cols = self.cols;
        check_finite(what, self.data, |i| {
            format!("row {}, column {}", i / cols, i % cols)
        })
    }
}

impl<'a> From<&'a Matrix> for MatrixRef<'a> {
    fn from(m: &'a Matrix) -> Self {
        m.view()
    }
}

/// The serialised form, checked on the way in.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMatrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl TryFrom<RawMatrix> for Matrix {
    type Error = AssessError;

    fn try_from(raw: RawMatrix) -> Result<Self> {
        Matrix::new(raw.rows, raw.cols, raw.data)
    }
}

/// A zeroed vector of `len` numbers; an error instead of an abort when
/// memory runs out (`what` names it).
pub(crate) fn zeros(len: usize, what: &'static str) -> Result<Vec<f64>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len)
        .map_err(|_| AssessError::TooLarge {
            what,
            detail: format!("{len} numbers do not fit in memory"),
        })?;
    v.resize(len, 0.0);
    Ok(v)
}

impl Matrix {
    /// A matrix from row-major `data`; its length must be `rows * cols`.
    pub fn new(rows: usize, cols: usize, data: Vec<f64>) -> Result<Self> {
        if rows.checked_mul(cols) != Some(data.len()) {
            return Err(AssessError::Shape {
                what: "matrix",
                detail: format!("{} values do not make {rows} x {cols}", data.len()),
            });
        }
        Ok(Self { rows, cols, data })
    }

    /// One column.
    pub fn column(values: Vec<f64>) -> Self {
        Self {
            rows: values.len(),
            cols: 1,
            data: values,
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// Entry (i, j).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.cols + j]
    }

    /// All entries, row-major.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// The entries, row-major.
    pub fn into_vec(self) -> Vec<f64> {
        self.data
    }

    /// Error naming the first non-finite entry as `what[row, col]`.
    pub fn check_finite(&self, what: &'static str) -> Result<()> {
        self.view().check_finite(what)
    }

    /// This matrix as a borrowed view.
    pub fn view(&self) -> MatrixRef<'_> {
        MatrixRef {
            rows: self.rows,
            cols: self.cols,
            data: &self.data,
        }
    }
}
