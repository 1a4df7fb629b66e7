//! The Gaussian kernel matrix of the training inputs, K_ij = phi(|x_i - x_j|),
//! never stored: its products with vectors are computed on the fly, tile by
//! tile (spec `method.md` section 1: O(Q * MN) memory).
//!
//! K is symmetric, so each entry computed in a tile pair (I, J), I < J,
//! serves both the rows of I (`K_IJ v_J`) and those of J (`K_IJ' v_I`): a
//! product costs Q^2 / 2 kernel entries.
//!
//! Every result is the same on every machine, level and thread count:
//! - lanes are fixed groups of [`LANES`] rows, each lane computed with the
//!   same scalar operations ([`crate::math::exp`], no FMA), so the vector
//!   width the compiler uses (SSE2, AVX2, AVX-512) changes nothing;
//! - a tile pair's partial sums are computed by one task in a fixed order,
//!   and row i's result adds the partial sums of the tile pairs holding it
//!   in tile order, whichever thread computed them;
//! - the one sum across lanes is a fixed tree ([`lane_sum`]).

use std::ops::ControlFlow;

use rayon::prelude::*;

use crate::error::{AssessError, Result};
use crate::matrix::{Matrix, zeros};
use crate::simd::{self, Level};

/// Rows per lane group.
pub const LANES: usize = 8;
/// Rows per tile (a multiple of [`LANES`]).
const TILE: usize = 256;
/// Tile pairs computed between two calls of the monitor.
const PAIRS_PER_BEAT: usize = 64;

/// The training inputs, column by column, padded with zero rows to a
/// multiple of [`LANES`]; padded rows carry zero weight in every product.
pub struct Kernel {
    columns: Vec<Vec<f64>>,
    rows: usize,
    padded: usize,
    /// -b^2, the factor of the squared distance in the exponent.
    neg_b2: f64,
    level: Level,
}

/// Sum of the 8 lanes in a fixed tree.
#[inline(always)]
pub fn lane_sum(a: &[f64; LANES]) -> f64 {
    ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
}

/// The products of one tile pair: rows of I (from the vectors on J) and
/// rows of J (from the vectors on I), `vectors` values per row, plus the
/// sums of squared entries when asked.
struct PairSums {
    rows_i: Vec<f64>,
    rows_j: Vec<f64>,
    squares_i: Vec<f64>,
    squares_j: Vec<f64>,
}

impl Kernel {
    /// The inputs `x` (Q x R) of a network of width b.
    pub fn new(x: &Matrix, width: f64, level: Level) -> Result<Self> {
        let rows = x.rows();
        let padded = rows.div_ceil(LANES) * LANES;
        let mut columns = Vec::new();
        columns
            .try_reserve_exact(x.cols())
            .map_err(|_| too_large("kernel inputs", rows))?;
        for c in 0..x.cols() {
            let mut column = zeros(padded, "kernel inputs")?;
            for (i, v) in column.iter_mut().take(rows).enumerate() {
                *v = x.get(i, c);
            }
            columns.push(column);
        }
        Ok(Self {
            columns,
            rows,
            padded,
            neg_b2: -(width * width),
            level,
        })
    }

    /// Number of (real) rows Q.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of rows with the padding.
    pub fn padded_rows(&self) -> usize {
        self.padded
    }

    /// The lane group of rows `start .. start + LANES`, column by column.
    #[inline(always)]
    fn group(&self, start: usize) -> Vec<[f64; LANES]> {
        self.columns
            .iter()
            .map(|col| {
                let mut lanes = [0.0; LANES];
                lanes.copy_from_slice(&col[start..start + LANES]);
                lanes
            })
            .collect()
    }

    /// Kernel entries between the rows of `group` and row j.
    #[inline(always)]
    fn entries(&self, group: &[[f64; LANES]], j: usize) -> [f64; LANES] {
        let mut squared = [0.0; LANES];
        for (lanes, col) in group.iter().zip(&self.columns) {
            let xj = col[j];
            for (s, xi) in squared.iter_mut().zip(lanes) {
                let d = xi - xj;
                *s += d * d;
            }
        }
        let mut out = [0.0; LANES];
        for (o, s) in out.iter_mut().zip(&squared) {
            *o = crate::math::exp(self.neg_b2 * s);
        }
        out
    }

    /// Column j of K (the candidate column p_j), padded length; the padded
    /// rows hold values that no product uses.
    pub fn column(&self, j: usize, out: &mut [f64]) {
        struct Column<'a> {
            kernel: &'a Kernel,
            j: usize,
            out: &'a mut [f64],
        }
        impl pulp::WithSimd for Column<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) {
                for (start, chunk) in self.out.chunks_exact_mut(LANES).enumerate() {
                    let group = self.kernel.group(start * LANES);
                    chunk.copy_from_slice(&self.kernel.entries(&group, self.j));
                }
            }
        }
        simd::dispatch(
            self.level,
            Column {
                kernel: self,
                j,
                out,
            },
        )
    }

    /// `K v` for each of `vectors` (padded length, zero on padded rows),
    /// and, if `squares`, the column sums of squared entries `sum_r K_rj^2`
    /// over the real rows. The monitor is called between batches of tiles;
    /// a `Break` gives [`AssessError::Cancelled`].
    pub fn products(
        &self,
        vectors: &[&[f64]],
        squares: bool,
        monitor: &mut dyn FnMut() -> ControlFlow<()>,
    ) -> Result<(Vec<Vec<f64>>, Vec<f64>)> {
        let tiles = self.padded.div_ceil(TILE);
        let pairs: Vec<(usize, usize)> = (0..tiles)
            .flat_map(|i| (i..tiles).map(move |j| (i, j)))
            .collect();
        let mask = self.mask()?;
        let mut sums: Vec<PairSums> = Vec::new();
        sums.try_reserve_exact(pairs.len())
            .map_err(|_| too_large("kernel tile sums", self.rows))?;
        for batch in pairs.chunks(PAIRS_PER_BEAT) {
            let done: Vec<PairSums> = batch
                .par_iter()
                .map(|&(i, j)| self.pair(i, j, vectors, squares, &mask))
                .collect();
            sums.extend(done);
            if monitor().is_break() {
                return Err(AssessError::Cancelled);
            }
        }
        // Row tile t adds, in tile order u = 0..tiles, the sums of pair
        // (u, t) (u < t: its transposed part), (t, t), and (t, u) (u > t).
        let index = |i: usize, j: usize| i * tiles - i * (i + 1) / 2 + j;
        let m = vectors.len();
        let per_tile: Vec<(Vec<f64>, Vec<f64>)> = (0..tiles)
            .into_par_iter()
            .map(|t| {
                let len = self.tile_len(t);
                let mut out = vec![0.0; len * m];
                let mut sq = vec![0.0; if squares { len } else { 0 }];
                for u in 0..tiles {
                    let (part, part_sq) = if u < t {
                        let s = &sums[index(u, t)];
                        (&s.rows_j, &s.squares_j)
                    } else {
                        let s = &sums[index(t, u)];
                        (&s.rows_i, &s.squares_i)
                    };
                    for (o, p) in out.iter_mut().zip(part) {
                        *o += p;
                    }
                    for (o, p) in sq.iter_mut().zip(part_sq) {
                        *o += p;
                    }
                }
                (out, sq)
            })
            .collect();
        let mut products = vec![vec![0.0; self.padded]; m];
        let mut column_squares = vec![0.0; if squares { self.padded } else { 0 }];
        for (t, (out, sq)) in per_tile.into_iter().enumerate() {
            let start = t * TILE;
            let len = self.tile_len(t);
            for (v, product) in products.iter_mut().enumerate() {
                for r in 0..len {
                    product[start + r] = out[r * m + v];
                }
            }
            if squares {
                column_squares[start..start + len].copy_from_slice(&sq);
            }
        }
        Ok((products, column_squares))
    }

    fn tile_len(&self, t: usize) -> usize {
        TILE.min(self.padded - t * TILE)
    }

    /// 1 on real rows, 0 on padded ones.
    fn mask(&self) -> Result<Vec<f64>> {
        let mut mask = zeros(self.padded, "kernel mask")?;
        mask[..self.rows].fill(1.0);
        Ok(mask)
    }

    /// The sums of tile pair (ti, tj) at the kernel's level.
    fn pair(
        &self,
        ti: usize,
        tj: usize,
        vectors: &[&[f64]],
        squares: bool,
        mask: &[f64],
    ) -> PairSums {
        struct Pair<'a> {
            kernel: &'a Kernel,
            tiles: (usize, usize),
            vectors: &'a [&'a [f64]],
            squares: bool,
            mask: &'a [f64],
        }
        impl pulp::WithSimd for Pair<'_> {
            type Output = PairSums;
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) -> PairSums {
                let (ti, tj) = self.tiles;
                self.kernel
                    .pair_sums(ti, tj, self.vectors, self.squares, self.mask)
            }
        }
        simd::dispatch(
            self.level,
            Pair {
                kernel: self,
                tiles: (ti, tj),
                vectors,
                squares,
                mask,
            },
        )
    }

    /// The sums of tile pair (ti, tj), ti <= tj. On the diagonal only the
    /// rows of I are summed (the block is whole there). The rows of J get
    /// one partial sum per lane, over the lane groups of I in order, and a
    /// fixed [`lane_sum`] at the end.
    #[inline(always)]
    fn pair_sums(
        &self,
        ti: usize,
        tj: usize,
        vectors: &[&[f64]],
        squares: bool,
        mask: &[f64],
    ) -> PairSums {
        let m = vectors.len();
        let (i0, li) = (ti * TILE, self.tile_len(ti));
        let (j0, lj) = (tj * TILE, self.tile_len(tj));
        let off_diagonal = ti != tj;
        let mut rows_i = vec![0.0; li * m];
        let mut squares_i = vec![0.0; if squares { li } else { 0 }];
        let mut lanes_j = vec![[0.0; LANES]; if off_diagonal { lj * m } else { 0 }];
        let mut lanes_sq_j = vec![[0.0; LANES]; if squares && off_diagonal { lj } else { 0 }];
        let mut weights = vec![[0.0; LANES]; m];
        let mut acc = vec![[0.0; LANES]; m];
        for g in (0..li).step_by(LANES) {
            let group = self.group(i0 + g);
            for (w, v) in weights.iter_mut().zip(vectors) {
                w.copy_from_slice(&v[i0 + g..i0 + g + LANES]);
            }
            let mut mask_i = [0.0; LANES];
            mask_i.copy_from_slice(&mask[i0 + g..i0 + g + LANES]);
            for a in acc.iter_mut() {
                *a = [0.0; LANES];
            }
            let mut acc_sq = [0.0; LANES];
            for jj in 0..lj {
                let j = j0 + jj;
                let k = self.entries(&group, j);
                for (a, v) in acc.iter_mut().zip(vectors) {
                    let vj = v[j];
                    for (al, kl) in a.iter_mut().zip(&k) {
                        *al += kl * vj;
                    }
                }
                if off_diagonal {
                    for (lanes, w) in lanes_j[jj * m..(jj + 1) * m].iter_mut().zip(&weights) {
                        for ((s, kl), wl) in lanes.iter_mut().zip(&k).zip(w) {
                            *s += kl * wl;
                        }
                    }
                }
                if squares {
                    let mj = mask[j];
                    for (s, kl) in acc_sq.iter_mut().zip(&k) {
                        *s += kl * kl * mj;
                    }
                    if off_diagonal {
                        for ((s, kl), mi) in lanes_sq_j[jj].iter_mut().zip(&k).zip(&mask_i) {
                            *s += kl * kl * mi;
                        }
                    }
                }
            }
            for (v, a) in acc.iter().enumerate() {
                for (l, al) in a.iter().enumerate() {
                    rows_i[(g + l) * m + v] = *al;
                }
            }
            if squares {
                squares_i[g..g + LANES].copy_from_slice(&acc_sq);
            }
        }
        PairSums {
            rows_i,
            rows_j: lanes_j.iter().map(lane_sum).collect(),
            squares_i,
            squares_j: lanes_sq_j.iter().map(lane_sum).collect(),
        }
    }
}

fn too_large(what: &'static str, rows: usize) -> AssessError {
    AssessError::TooLarge {
        what,
        detail: format!("{rows} rows"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(q: usize, r: usize) -> Matrix {
        let data = (0..q * r)
            .map(|i| ((i as f64) * 0.618_033_988_75).fract() * 2.0 - 1.0)
            .collect();
        Matrix::new(q, r, data).unwrap()
    }

    fn direct(x: &Matrix, width: f64, i: usize, j: usize) -> f64 {
        let d2: f64 = (0..x.cols())
            .map(|c| (x.get(i, c) - x.get(j, c)).powi(2))
            .sum();
        crate::rbf::gaussian(d2, width)
    }

    #[test]
    fn products_equal_the_direct_sums() {
        // 600 rows: three tiles (one partial) and a padded lane group
        let (q, width) = (603, 0.7);
        let x = inputs(q, 3);
        let kernel = Kernel::new(&x, width, Level::Baseline).unwrap();
        let mut v = vec![0.0; kernel.padded_rows()];
        for (i, vi) in v.iter_mut().take(q).enumerate() {
            *vi = (i as f64 * 0.37).sin();
        }
        let (products, squares) = kernel
            .products(&[&v], true, &mut || ControlFlow::Continue(()))
            .unwrap();
        for i in [0, 1, 255, 256, 400, 602] {
            let want: f64 = (0..q).map(|j| direct(&x, width, i, j) * v[j]).sum();
            assert!((products[0][i] - want).abs() < 1e-12 * q as f64, "row {i}");
            let want_sq: f64 = (0..q).map(|r| direct(&x, width, r, i).powi(2)).sum();
            assert!((squares[i] - want_sq).abs() < 1e-12 * q as f64, "row {i}");
        }
        let mut column = vec![0.0; kernel.padded_rows()];
        kernel.column(5, &mut column);
        for (i, c) in column.iter().take(q).enumerate() {
            assert_eq!(*c, direct(&x, width, i, 5), "entry {i} of column 5");
        }
    }

    #[test]
    fn every_level_gives_the_same_bits() {
        let x = inputs(700, 4);
        let results: Vec<_> = Level::available()
            .into_iter()
            .map(|level| {
                let kernel = Kernel::new(&x, 0.4, level).unwrap();
                let v: Vec<f64> = (0..kernel.padded_rows())
                    .map(|i| if i < 700 { (i as f64).cos() } else { 0.0 })
                    .collect();
                let (p, s) = kernel
                    .products(&[&v, &v], true, &mut || ControlFlow::Continue(()))
                    .unwrap();
                let mut column = vec![0.0; kernel.padded_rows()];
                kernel.column(17, &mut column);
                (p, s, column)
            })
            .collect();
        for other in &results[1..] {
            assert!(other == &results[0], "a level changed the bits");
        }
    }

    #[test]
    fn the_monitor_can_cancel() {
        let x = inputs(5000, 2);
        let kernel = Kernel::new(&x, 0.4, Level::active()).unwrap();
        let v = vec![0.0; kernel.padded_rows()];
        let mut beats = 0;
        let err = kernel
            .products(&[&v], false, &mut || {
                beats += 1;
                ControlFlow::Break(())
            })
            .err();
        assert_eq!(err, Some(AssessError::Cancelled));
        assert_eq!(beats, 1);
    }
}
