//! The Gaussian kernel matrix of the training inputs, K_ij = phi(|x_i - x_j|),
//! and its products with vectors, tile by tile (spec `method.md` section 1:
//! O(Q * MN) memory). Its entries are computed on the fly, or, when the
//! whole matrix fits the memory budget, once and kept: both ways give the
//! same bits, the cache only saves the time of the exponentials.
//!
//! The selection's running scores only rank the candidates (the picks are
//! scored exactly from [`Kernel::column`]), so the products after each
//! pick may come from cheaper entries, [`Accuracy::Ranking`]: within
//! [`Kernel::ranking_error`] of the kernel's own, an error the selection's
//! bounds count. Issue 10, a fit of 50 neurons at Q = 40 000 on a 2-core Xeon,
//! the same network to the bit, two runs each in turn: 30.7 and 31.4 s
//! before, 21.3 and 21.5 s with the fused exponential, 20.9 and 20.7 s with
//! the [`Gram`] distances too; at the AVX2 level 39.8 and 40.9 s, 29.2 and
//! 28.8 s, 27.2 and 27.3 s.
//!
//! K is symmetric, so each entry of a tile pair (I, J), I < J, serves both
//! the rows of I (`K_IJ v_J`) and those of J (`K_IJ' v_I`): a product costs
//! Q^2 / 2 kernel entries.
//!
//! Every result is the same on every machine, level and thread count:
//! - lanes are fixed groups of [`LANES`] rows, each lane computed with the
//!   same operations as the scalar code ([`crate::rbf::gaussian`] through
//!   [`crate::math::Lanewise`]; fused multiply-adds only in the ranking
//!   entries, at the levels that have them, each rounded once), so the
//!   vector width (SSE2, AVX2, AVX-512) changes nothing;
//! - a tile pair's partial sums are computed by one task in a fixed order,
//!   and row i's result adds the partial sums of the tile pairs holding it
//!   in tile order, whichever thread computed them;
//! - the one sum across lanes is a fixed tree ([`lane_sum`]).
//!
//! Speed (issue 10): the distances and products are written with the
//! level's vectors (the compiler left the distances scalar); the
//! exponentials run [`BATCH`] lanes at a time, each operation over the
//! whole batch before the next, so that a small out-of-order scheduler
//! (AMD Zen 1) still overlaps their chains; and a kernel whose every
//! exponent is within exp's range skips the clamp ([`Form`]).

use std::ops::ControlFlow;

use rayon::prelude::*;

use crate::error::{AssessError, Result};
use crate::math::{
    EXP_FUSED_ERROR, Lanewise, exp_fused_in_range, exp_fused_nonpositive_in, exp_in_range,
    exp_nonpositive_in,
};
use crate::matrix::{MatrixRef, zeros};
use crate::simd::{self, BATCH, Batch, Level};
use pulp::Simd;

/// Rows per lane group.
pub const LANES: usize = 8;
/// Rows per tile (a multiple of [`LANES`]).
const TILE: usize = 256;
/// Tile pairs computed between two calls of the monitor.
const PAIRS_PER_BEAT: usize = 64;
/// Vectors multiplied in one pass over the kernel (kept in registers).
const MAX_VECTORS: usize = 4;

type Lanes = [f64; LANES];

/// Sum of the 8 lanes in a fixed tree.
#[inline(always)]
pub fn lane_sum(a: &Lanes) -> f64 {
    ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
}

/// The training inputs, padded with zero rows to a multiple of [`LANES`]
/// (padded rows carry zero weight in every product), with the kernel's
/// width and, when it fits, its cached entries.
pub struct Kernel {
    /// Row-major, `padded x inputs`.
    points: Vec<f64>,
    /// Lane group g, input c: rows 8g .. 8g + 7 of column c.
    groups: Vec<Lanes>,
    inputs: usize,
    rows: usize,
    padded: usize,
    /// -b^2, the factor of the squared distance in the exponent.
    neg_b2: f64,
    /// How the exponentials are evaluated.
    form: Form,
    level: Level,
    /// The entries, when they are kept.
    cache: Option<Cache>,
    /// The Gram form of the distances, for ranking entries, when its error
    /// is small enough.
    gram: Option<Gram>,
}

/// The distances of ranking entries in the Gram form, d^2 = |u_i|^2 +
/// |u_j|^2 - 2 u_i'u_j with u the inputs less their columns' midranges:
/// R + 1 fused operations an entry instead of 3R. To first order in the
/// unit roundoff u = eps / 2, with d^2 <= 2 (|u_i|^2 + |u_j|^2): its norms,
/// sum and R fused steps round by (3R + 1) u (|u_i|^2 + |u_j|^2), the
/// centring moves d^2 by 4 u (..) and the exact path's distance is off by
/// (R + 2) u d^2, so the two distances differ by at most (5R + 9) u
/// (|u_i|^2 + |u_j|^2), the exponents by [`Self::error`], and an entry by
/// a factor within e^error. Kept only when that is at most
/// [`EXP_FUSED_ERROR`] (inputs spread over few kernel widths), and for at
/// most 8 inputs.
struct Gram {
    /// Row-major, `padded x inputs`: u.
    points: Vec<f64>,
    /// Lane group g, input c: -2 u of rows 8g .. 8g + 7.
    groups: Vec<Lanes>,
    /// |u_j|^2 per row, padded.
    norms: Vec<f64>,
    /// (5R + 10) eps b^2 max_i |u_i|^2 over the real rows (the bound
    /// above, a unit to spare for the higher orders): the most an exponent
    /// is off.
    error: f64,
}

impl Gram {
    /// The Gram form of the kernel's `points` (`padded x inputs`, `rows`
    /// real), centred on `middles`; `None` where its error would pass
    /// [`EXP_FUSED_ERROR`].
    fn new(
        points: &[f64],
        rows: usize,
        inputs: usize,
        middles: &[f64],
        neg_b2: f64,
    ) -> Result<Option<Self>> {
        if inputs == 0 || inputs > 8 || !neg_b2.is_finite() {
            return Ok(None);
        }
        let mut centred = zeros(points.len(), "kernel inputs")?;
        for (u, p) in centred.iter_mut().zip(points) {
            *u = *p;
        }
        for row in centred.chunks_exact_mut(inputs) {
            for (u, m) in row.iter_mut().zip(middles) {
                *u -= m;
            }
        }
        let mut norms = zeros(points.len() / inputs, "kernel inputs")?;
        for (n, u) in norms.iter_mut().zip(centred.chunks_exact(inputs)) {
            *n = u.iter().fold(0.0, |sum, v| sum + v * v);
        }
        let largest = norms[..rows].iter().fold(0.0f64, |m, n| m.max(*n));
        let error = (5 * inputs + 10) as f64 * f64::EPSILON * -neg_b2 * largest;
        if error.is_nan() || error > EXP_FUSED_ERROR {
            return Ok(None);
        }
        Ok(Some(Self {
            groups: lane_groups(&centred, inputs, -2.0)?,
            points: centred,
            norms,
            error,
        }))
    }
}

/// The cached entries: per tile pair (in [`Kernel::pairs`] order), its
/// entries as the products read them, lane group by lane group, row j by
/// row j, all in one mapping of anonymous memory that Linux is asked to
/// back with huge pages, and filled in place. (Issue 10: in 4 KB pages
/// every 512 entries cost a page fault, and each tile pair's block was
/// copied out of a buffer; at Q = 6000 on a 2-core Xeon a fit of one
/// neuron, the fill and one product, took 79-97 ms, now 39-43 ms, and
/// the 50 products of a whole fit read faster too.)
struct Cache {
    memory: memmap2::MmapMut,
    /// Where each pair's block starts, in lane groups, and the end.
    starts: Vec<usize>,
}

impl Cache {
    /// The entries of pair `p`.
    fn block(&self, p: usize) -> &[Lanes] {
        let entries: &[Lanes] = pulp::bytemuck::cast_slice(&self.memory[..]);
        &entries[self.starts[p]..self.starts[p + 1]]
    }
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

/// Where a tile pair's entries come from, lane group by lane group.
trait Entries {
    /// The entries between the lane group at row g of tile I and every row
    /// of tile J, in `buffer` (length: the rows of J) or borrowed, computed
    /// with the vectors of `simd`.
    fn row<'a, S: Simd>(&'a self, simd: S, g: usize, buffer: &'a mut [Lanes]) -> &'a [Lanes];
}

/// A lane group in registers: its first `LANES / S::F64_LANES` vectors
/// (the rest unused and optimised away).
type Group<S> = [<S as Simd>::f64s; LANES];

/// The number of vectors of `S` in a lane group.
#[inline(always)]
fn parts<S: Simd>() -> usize {
    LANES / S::F64_LANES
}

/// The lanes as vectors of `S` (a view, no copy).
#[inline(always)]
fn vectors<S: Simd>(lanes: &Lanes) -> &[S::f64s] {
    S::as_simd_f64s(lanes).0
}

#[inline(always)]
fn vectors_mut<S: Simd>(lanes: &mut Lanes) -> &mut [S::f64s] {
    S::as_mut_simd_f64s(lanes).0
}

/// A lane group loaded into registers.
#[inline(always)]
fn load<S: Simd>(simd: S, lanes: &Lanes) -> Group<S> {
    let mut group = [simd.splat_f64s(0.0); LANES];
    group[..parts::<S>()].copy_from_slice(vectors::<S>(lanes));
    group
}

/// A lane group stored back from registers.
#[inline(always)]
fn store<S: Simd>(group: &Group<S>, lanes: &mut Lanes) {
    vectors_mut::<S>(lanes).copy_from_slice(&group[..parts::<S>()]);
}

/// `sum += a * b`, lane by lane (rounded product, then the sum).
#[inline(always)]
fn add_product<S: Simd>(simd: S, sum: S::f64s, a: S::f64s, b: S::f64s) -> S::f64s {
    simd.add_f64s(sum, simd.mul_f64s(a, b))
}

/// Which entries a product is computed from.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Accuracy {
    /// The kernel's own entries: the bits of [`Kernel::column`] and of the
    /// cache.
    Exact,
    /// Entries within [`Kernel::ranking_error`] of those, relative to
    /// each, when they are computed at a level with fused multiply-adds
    /// ([`Level::fuses`]; else exact ones): from
    /// [`crate::math::exp_fused_in_range`] (under half the exponential's
    /// operations) and, with few inputs spread over few widths, distances
    /// in the [`Gram`] form. A cached kernel reads its exact entries. The
    /// same bits on every level and thread count still.
    Ranking,
}

/// The most an entry of an [`Accuracy::Ranking`] product is off from the
/// kernel's own, relative to it: [`EXP_FUSED_ERROR`] from e^x, plus the
/// 1 ulp [`crate::math::exp`] may be off (2.2e-16), with room.
pub const RANKING_ERROR: f64 = 1.1 * EXP_FUSED_ERROR;

/// How [`gaussians`] evaluates exp(-b^2 d^2); each form gives the bits of
/// [`crate::rbf::gaussian`] on the kernel's inputs, with fewer operations.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Form {
    /// b^2 finite and -b^2 d^2 >= [`crate::math::EXP_MIN_ARGUMENT`] for
    /// every pair: the exponential without its clamp (and -b^2 0 = -0 has
    /// the exponential 1 exactly, so d = 0 needs no select).
    InRange,
    /// b^2 finite: [`exp_nonpositive_in`], its clamp included.
    Clamped,
    /// b^2 infinite: the select for d = 0 too.
    General,
}

impl Form {
    /// The form for inputs whose per-column ranges (max - min) are
    /// `ranges`: their sum of squares, summed in the kernel's order, bounds
    /// every computed d^2 (rounding is monotonic), so it bounds -b^2 d^2.
    fn of(ranges: &[f64], neg_b2: f64) -> Self {
        if !neg_b2.is_finite() {
            return Form::General;
        }
        let largest = ranges.iter().fold(0.0, |sum, r| sum + r * r);
        if neg_b2 * largest >= crate::math::EXP_MIN_ARGUMENT {
            Form::InRange
        } else {
            Form::Clamped
        }
    }
}

/// exp(-b^2 d^2) of every squared distance in `buffer`, in place,
/// [`BATCH`] lanes at a time, in the kernel's [`Form`], to `accuracy`. Its
/// own vectorised function (one per level, called once per lane group of a
/// tile), not inlined into every kernel product.
#[inline(always)]
fn gaussians<S: Simd>(simd: S, buffer: &mut [Lanes], neg_b2: f64, form: Form, accuracy: Accuracy) {
    struct Gaussians<'a> {
        buffer: &'a mut [Lanes],
        neg_b2: f64,
        form: Form,
        accuracy: Accuracy,
    }
    impl pulp::WithSimd for Gaussians<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            let (batch, neg_b2) = (Batch(simd), self.neg_b2);
            let mut chunks = self.buffer.chunks_exact_mut(BATCH / LANES);
            for chunk in &mut chunks {
                let flat = pulp::bytemuck::cast_slice_mut::<Lanes, f64>(chunk);
                let x = batch.load(flat);
                let exponent = batch.mul(batch.splat(neg_b2), x);
                let y = match (self.form, self.accuracy) {
                    (Form::InRange, Accuracy::Exact) => exp_in_range(batch, exponent),
                    (Form::InRange, Accuracy::Ranking) => exp_fused_in_range(batch, exponent),
                    (Form::Clamped, Accuracy::Exact) => exp_nonpositive_in(batch, exponent),
                    (Form::Clamped, Accuracy::Ranking) => exp_fused_nonpositive_in(batch, exponent),
                    (Form::General, _) => crate::rbf::gaussian_in(batch, x, batch.splat(neg_b2)),
                };
                batch.store(&y, flat);
            }
            for lanes in chunks.into_remainder() {
                for v in lanes.iter_mut() {
                    *v = crate::rbf::gaussian(*v, neg_b2);
                }
            }
        }
    }
    simd.vectorize(Gaussians {
        buffer,
        neg_b2,
        form,
        accuracy,
    })
}

/// Entries computed from the inputs, R of them known at compile time. The
/// squared distances of a whole row of the tile come first, then their
/// exponentials: each loop's iterations are independent, so the processor
/// overlaps them (one fused loop would wait on each exponential's chain).
struct Computed<'a, const R: usize> {
    kernel: &'a Kernel,
    i0: usize,
    j0: usize,
    accuracy: Accuracy,
}

impl<const R: usize> Entries for Computed<'_, R> {
    #[inline(always)]
    fn row<'a, S: Simd>(&'a self, simd: S, g: usize, buffer: &'a mut [Lanes]) -> &'a [Lanes] {
        self.distances(simd, g, buffer);
        let k = self.kernel;
        gaussians(simd, buffer, k.neg_b2, k.form, self.accuracy);
        buffer
    }
}

impl<const R: usize> Computed<'_, R> {
    /// The squared distances of the row's entries, in `buffer`: of ranking
    /// entries in the Gram form if the kernel has it.
    #[inline(always)]
    fn distances<S: Simd>(&self, simd: S, g: usize, buffer: &mut [Lanes]) {
        let k = self.kernel;
        if let (Accuracy::Ranking, Some(gram)) = (self.accuracy, &k.gram) {
            return self.gram_distances(simd, gram, g, buffer);
        }
        let mut group = [[simd.splat_f64s(0.0); LANES]; R];
        for (v, lanes) in group.iter_mut().zip(k.group(self.i0 + g)) {
            *v = load(simd, lanes);
        }
        let points = &k.points[self.j0 * R..(self.j0 + buffer.len()) * R];
        for (s, xj) in buffer.iter_mut().zip(points.chunks_exact(R)) {
            let mut sum = [simd.splat_f64s(0.0); LANES];
            for (v, x) in group.iter().zip(xj) {
                let x = simd.splat_f64s(*x);
                for h in 0..parts::<S>() {
                    let d = simd.sub_f64s(v[h], x);
                    sum[h] = add_product(simd, sum[h], d, d);
                }
            }
            store::<S>(&sum, s);
        }
    }

    /// [`Gram`]'s distances of the row's entries, in `buffer`: |u_i|^2 +
    /// |u_j|^2, then -2 u_i times u_j added input by input, fused.
    #[inline(always)]
    fn gram_distances<S: Simd>(&self, simd: S, gram: &Gram, g: usize, buffer: &mut [Lanes]) {
        let group = (self.i0 + g) / LANES;
        let mut minus_twice = [[simd.splat_f64s(0.0); LANES]; R];
        for (v, lanes) in minus_twice
            .iter_mut()
            .zip(&gram.groups[group * R..(group + 1) * R])
        {
            *v = load(simd, lanes);
        }
        let mut norms = [0.0; LANES];
        norms.copy_from_slice(&gram.norms[group * LANES..(group + 1) * LANES]);
        let norms_i = load(simd, &norms);
        let rows = self.j0..self.j0 + buffer.len();
        let points = &gram.points[rows.start * R..rows.end * R];
        for ((s, uj), nj) in buffer
            .iter_mut()
            .zip(points.chunks_exact(R))
            .zip(&gram.norms[rows])
        {
            let nj = simd.splat_f64s(*nj);
            let mut sum = [simd.splat_f64s(0.0); LANES];
            for h in 0..parts::<S>() {
                sum[h] = simd.add_f64s(norms_i[h], nj);
            }
            for (v, u) in minus_twice.iter().zip(uj) {
                let u = simd.splat_f64s(*u);
                for h in 0..parts::<S>() {
                    sum[h] = simd.mul_add_f64s(v[h], u, sum[h]);
                }
            }
            store::<S>(&sum, s);
        }
    }
}

/// Entries computed from the inputs, any number of them (the same sums
/// in the same order as [`Computed`]; exact distances, as [`Gram`] is
/// kept for at most 8 inputs).
struct ComputedAny<'a> {
    kernel: &'a Kernel,
    i0: usize,
    j0: usize,
    accuracy: Accuracy,
}

impl Entries for ComputedAny<'_> {
    #[inline(always)]
    fn row<'a, S: Simd>(&'a self, simd: S, g: usize, buffer: &'a mut [Lanes]) -> &'a [Lanes] {
        self.distances(simd, g, buffer);
        let k = self.kernel;
        gaussians(simd, buffer, k.neg_b2, k.form, self.accuracy);
        buffer
    }
}

impl ComputedAny<'_> {
    /// The squared distances of the row's entries, in `buffer`.
    #[inline(always)]
    fn distances<S: Simd>(&self, simd: S, g: usize, buffer: &mut [Lanes]) {
        let k = self.kernel;
        let group = k.group(self.i0 + g);
        for (jj, s) in buffer.iter_mut().enumerate() {
            let mut sum = [simd.splat_f64s(0.0); LANES];
            for (lanes, x) in group.iter().zip(k.point(self.j0 + jj)) {
                let (v, x) = (vectors::<S>(lanes), simd.splat_f64s(*x));
                for h in 0..parts::<S>() {
                    let d = simd.sub_f64s(v[h], x);
                    sum[h] = add_product(simd, sum[h], d, d);
                }
            }
            store::<S>(&sum, s);
        }
    }
}

/// Entries read from the cache.
struct Cached<'a> {
    block: &'a [Lanes],
    columns: usize,
}

impl Entries for Cached<'_> {
    #[inline(always)]
    fn row<'a, S: Simd>(&'a self, _: S, g: usize, _: &'a mut [Lanes]) -> &'a [Lanes] {
        let start = g / LANES * self.columns;
        &self.block[start..start + self.columns]
    }
}

/// Runs `$body` with `$source` the computed [`Entries`] of the tile pair at
/// rows `$i0`, `$j0` to `$accuracy` (specialised for 1 to 8 inputs).
macro_rules! with_computed {
    ($kernel:expr, $i0:expr, $j0:expr, $accuracy:expr, $source:ident => $body:expr) => {{
        let (kernel, i0, j0, accuracy) = ($kernel, $i0, $j0, $accuracy);
        macro_rules! computed {
            ($r:literal) => {{
                let $source = Computed::<$r> {
                    kernel,
                    i0,
                    j0,
                    accuracy,
                };
                $body
            }};
        }
        match kernel.inputs {
            1 => computed!(1),
            2 => computed!(2),
            3 => computed!(3),
            4 => computed!(4),
            5 => computed!(5),
            6 => computed!(6),
            7 => computed!(7),
            8 => computed!(8),
            _ => {
                let $source = ComputedAny {
                    kernel,
                    i0,
                    j0,
                    accuracy,
                };
                $body
            }
        }
    }};
}

impl Kernel {
    /// The inputs `x` (Q x R) of a network of width b. If the whole kernel
    /// (about Q^2 / 2 numbers) fits in `cache_bytes`, its entries are
    /// computed now and kept; the monitor is called between batches.
    pub fn new(
        x: MatrixRef<'_>,
        width: f64,
        level: Level,
        cache_bytes: usize,
        monitor: &mut dyn FnMut() -> ControlFlow<()>,
    ) -> Result<Self> {
        let (rows, inputs) = (x.rows(), x.cols());
        let padded = rows.div_ceil(LANES) * LANES;
        let size = padded
            .checked_mul(inputs)
            .ok_or_else(|| too_large("kernel inputs", rows))?;
        let mut points = zeros(size, "kernel inputs")?;
        // inputs scaled by a power of two (exact; see rbf::input_scale)
        let largest = x.as_slice().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (scale, neg_b2) = crate::rbf::input_scale(largest, width);
        for (p, v) in points.iter_mut().zip(x.as_slice()) {
            *p = v * scale;
        }
        let groups = lane_groups(&points, inputs, 1.0)?;
        let bounds: Vec<(f64, f64)> = (0..inputs)
            .map(|c| {
                let column = points[..rows * inputs].iter().skip(c).step_by(inputs);
                column.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(*v), hi.max(*v))
                })
            })
            .collect();
        let ranges: Vec<f64> = bounds.iter().map(|(lo, hi)| hi - lo).collect();
        let middles: Vec<f64> = bounds.iter().map(|(lo, hi)| 0.5 * (lo + hi)).collect();
        let gram = Gram::new(&points, rows, inputs, &middles, neg_b2)?;
        let mut kernel = Self {
            points,
            groups,
            inputs,
            rows,
            padded,
            neg_b2,
            form: Form::of(&ranges, neg_b2),
            level,
            cache: None,
            gram,
        };
        let tiles = padded.div_ceil(TILE);
        let entries = (tiles * (tiles + 1) / 2) as u128 * (TILE * TILE) as u128;
        if entries * 8 <= cache_bytes as u128 {
            kernel.cache = kernel.fill_cache(monitor)?;
        }
        Ok(kernel)
    }

    /// Number of (real) rows Q.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of rows with the padding.
    pub fn padded_rows(&self) -> usize {
        self.padded
    }

    /// Whether the entries are kept in memory.
    #[cfg(test)]
    fn is_cached(&self) -> bool {
        self.cache.is_some()
    }

    /// Whether [`Accuracy::Ranking`] products compute ranking entries: not
    /// from a cache, nor at a level where fused multiply-adds are slow
    /// ([`Level::fuses`]); there they are exact.
    fn ranks(&self) -> bool {
        self.cache.is_none() && self.level.fuses()
    }

    /// The most an entry of an [`Accuracy::Ranking`] product is off,
    /// relative to it: 0 where they are exact ([`Self::ranks`]), else
    /// [`RANKING_ERROR`] and the Gram form's e^error - 1 (at most 1e-14, so
    /// below 1.01 error).
    pub fn ranking_error(&self) -> f64 {
        match (self.ranks(), &self.gram) {
            (false, _) => 0.0,
            (true, Some(gram)) => RANKING_ERROR + 1.01 * gram.error,
            (true, None) => RANKING_ERROR,
        }
    }

    /// The most roundings any term of a product `K v` goes through: its
    /// product, at most [`TILE`] additions within its tile pair (a row of I
    /// sums J's columns in order; the rows of J take fewer: a lane per row
    /// over I's lane groups, then [`lane_sum`]), and one addition per tile
    /// when the pairs' sums are added. The same for the column sums of
    /// squares (their mask factor is exact).
    pub fn sum_depth(&self) -> usize {
        1 + TILE + self.tiles()
    }

    fn tiles(&self) -> usize {
        self.padded.div_ceil(TILE)
    }

    /// Every tile pair (I, J), I <= J, in a fixed order.
    fn pairs(&self) -> Vec<(usize, usize)> {
        let tiles = self.tiles();
        (0..tiles)
            .flat_map(|i| (i..tiles).map(move |j| (i, j)))
            .collect()
    }

    fn tile_len(&self, t: usize) -> usize {
        TILE.min(self.padded - t * TILE)
    }

    fn group(&self, row: usize) -> &[Lanes] {
        let g = row / LANES;
        &self.groups[g * self.inputs..(g + 1) * self.inputs]
    }

    fn point(&self, j: usize) -> &[f64] {
        &self.points[j * self.inputs..(j + 1) * self.inputs]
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
            fn with_simd<S: pulp::Simd>(self, simd: S) {
                let k = self.kernel;
                let whole = self.out.len() / LANES * LANES;
                let lanes = pulp::bytemuck::cast_slice_mut::<f64, Lanes>(&mut self.out[..whole]);
                // every squared distance first, then the Gaussians in batches
                with_computed!(k, 0, self.j, Accuracy::Exact, source => {
                    for (g, entry) in lanes.iter_mut().enumerate() {
                        source.distances(simd, g * LANES, std::slice::from_mut(entry));
                    }
                });
                gaussians(simd, lanes, k.neg_b2, k.form, Accuracy::Exact);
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

    /// The entries of every tile pair, computed in parallel into the
    /// cache's memory; `None` if the memory cannot be had.
    fn fill_cache(&self, monitor: &mut dyn FnMut() -> ControlFlow<()>) -> Result<Option<Cache>> {
        let pairs = self.pairs();
        let mut starts = vec![0];
        let mut end = 0;
        for &(i, j) in &pairs {
            end += self.tile_len(i) / LANES * self.tile_len(j);
            starts.push(end);
        }
        let bytes = end * std::mem::size_of::<Lanes>();
        let Ok(mut memory) = memmap2::MmapMut::map_anon(bytes) else {
            return Ok(None);
        };
        // a hint: refused, the cache is in 4 KB pages
        #[cfg(target_os = "linux")]
        let _ = memory.advise(memmap2::Advice::HugePage);
        let mut blocks = Vec::with_capacity(pairs.len());
        let mut rest: &mut [Lanes] = pulp::bytemuck::cast_slice_mut(&mut memory[..]);
        for bounds in starts.windows(2) {
            let (block, after) = rest.split_at_mut(bounds[1] - bounds[0]);
            blocks.push(block);
            rest = after;
        }
        for (batch, blocks) in pairs
            .chunks(PAIRS_PER_BEAT)
            .zip(blocks.chunks_mut(PAIRS_PER_BEAT))
        {
            batch
                .par_iter()
                .zip(blocks.par_iter_mut())
                .for_each(|(&(i, j), block)| self.fill_block(i, j, block));
            if monitor().is_break() {
                return Err(AssessError::Cancelled);
            }
        }
        Ok(Some(Cache { memory, starts }))
    }

    /// The entries of tile pair (ti, tj) into `block`, in the order the
    /// products read them.
    fn fill_block(&self, ti: usize, tj: usize, block: &mut [Lanes]) {
        struct Fill<'a> {
            kernel: &'a Kernel,
            tiles: (usize, usize),
            block: &'a mut [Lanes],
        }
        impl pulp::WithSimd for Fill<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, simd: S) {
                let k = self.kernel;
                let (ti, tj) = self.tiles;
                let (i0, j0) = (ti * TILE, tj * TILE);
                let columns = k.tile_len(tj);
                with_computed!(k, i0, j0, Accuracy::Exact, source => {
                    for (r, row) in self.block.chunks_exact_mut(columns).enumerate() {
                        source.row(simd, r * LANES, row);
                    }
                });
            }
        }
        simd::dispatch(
            self.level,
            Fill {
                kernel: self,
                tiles: (ti, tj),
                block,
            },
        )
    }

    /// `K v` for each of `vectors` (padded length, zero on padded rows),
    /// and, if `squares`, the column sums of squared entries `sum_r K_rj^2`
    /// over the real rows, from entries to `accuracy`. The monitor is
    /// called between batches of tiles; a `Break` gives
    /// [`AssessError::Cancelled`].
    pub fn products(
        &self,
        vectors: &[&[f64]],
        squares: bool,
        accuracy: Accuracy,
        monitor: &mut dyn FnMut() -> ControlFlow<()>,
    ) -> Result<(Vec<Vec<f64>>, Vec<f64>)> {
        if vectors.len() > MAX_VECTORS {
            // each vector's product is computed independently: in chunks
            let mut products = Vec::with_capacity(vectors.len());
            let mut column_squares = Vec::new();
            for (c, chunk) in vectors.chunks(MAX_VECTORS).enumerate() {
                let (p, sq) = self.products(chunk, squares && c == 0, accuracy, monitor)?;
                products.extend(p);
                if c == 0 {
                    column_squares = sq;
                }
            }
            return Ok((products, column_squares));
        }
        let accuracy = if self.ranks() {
            accuracy
        } else {
            Accuracy::Exact
        };
        let tiles = self.tiles();
        let pairs = self.pairs();
        let mask = self.mask()?;
        let mut sums: Vec<PairSums> = Vec::new();
        sums.try_reserve_exact(pairs.len())
            .map_err(|_| too_large("kernel tile sums", self.rows))?;
        for (b, batch) in pairs.chunks(PAIRS_PER_BEAT).enumerate() {
            let done: Vec<PairSums> = batch
                .par_iter()
                .enumerate()
                .map(|(k, &(i, j))| {
                    let cached = self.cache.as_ref().map(|c| c.block(b * PAIRS_PER_BEAT + k));
                    self.pair((i, j), vectors, squares, accuracy, &mask, cached)
                })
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

    /// 1 on real rows, 0 on padded ones.
    fn mask(&self) -> Result<Vec<f64>> {
        let mut mask = zeros(self.padded, "kernel mask")?;
        mask[..self.rows].fill(1.0);
        Ok(mask)
    }

    /// The sums of tile pair `tiles` at the kernel's level, from its
    /// cached entries if there are, else from entries to `accuracy`.
    fn pair(
        &self,
        tiles: (usize, usize),
        vectors: &[&[f64]],
        squares: bool,
        accuracy: Accuracy,
        mask: &[f64],
        cached: Option<&[Lanes]>,
    ) -> PairSums {
        struct Pair<'a> {
            kernel: &'a Kernel,
            tiles: (usize, usize),
            vectors: &'a [&'a [f64]],
            squares: bool,
            accuracy: Accuracy,
            mask: &'a [f64],
            cached: Option<&'a [Lanes]>,
        }
        impl pulp::WithSimd for Pair<'_> {
            type Output = PairSums;
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, simd: S) -> PairSums {
                let k = self.kernel;
                let (ti, tj) = self.tiles;
                let (i0, j0) = (ti * TILE, tj * TILE);
                let (vectors, squares, mask) = (self.vectors, self.squares, self.mask);
                // the number of vectors known at compile time keeps the
                // accumulators in registers
                macro_rules! sums {
                    ($source:expr) => {{
                        macro_rules! with {
                            ($m:literal) => {
                                k.pair_sums::<S, $m, _>(
                                    simd,
                                    (ti, tj),
                                    fixed(vectors),
                                    squares,
                                    mask,
                                    $source,
                                )
                            };
                        }
                        match vectors.len() {
                            0 => with!(0),
                            1 => with!(1),
                            2 => with!(2),
                            3 => with!(3),
                            _ => with!(4),
                        }
                    }};
                }
                match self.cached {
                    Some(block) => {
                        let columns = k.tile_len(tj);
                        let source = Cached { block, columns };
                        sums!(&source)
                    }
                    None => with_computed!(k, i0, j0, self.accuracy, source => sums!(&source)),
                }
            }
        }
        simd::dispatch(
            self.level,
            Pair {
                kernel: self,
                tiles,
                vectors,
                squares,
                accuracy,
                mask,
                cached,
            },
        )
    }

    /// The sums of tile pair (ti, tj), ti <= tj, its entries from
    /// `source`. On the diagonal only the rows of I are summed (the block
    /// is whole there). The rows of J get one partial sum per lane, over
    /// the lane groups of I in order, and a fixed [`lane_sum`] at the end.
    #[inline(always)]
    fn pair_sums<S: Simd, const M: usize, E: Entries>(
        &self,
        simd: S,
        (ti, tj): (usize, usize),
        vectors: [&[f64]; M],
        squares: bool,
        mask: &[f64],
        source: &E,
    ) -> PairSums {
        let m = M;
        let (i0, li) = (ti * TILE, self.tile_len(ti));
        let (j0, lj) = (tj * TILE, self.tile_len(tj));
        let off_diagonal = ti != tj;
        let zero = simd.splat_f64s(0.0);
        let mut rows_i = vec![0.0; li * m];
        let mut squares_i = vec![0.0; if squares { li } else { 0 }];
        let mut lanes_j = vec![[0.0; LANES]; if off_diagonal { lj * m } else { 0 }];
        let mut lanes_sq_j = vec![[0.0; LANES]; if squares && off_diagonal { lj } else { 0 }];
        let mut buffer = vec![[0.0; LANES]; lj];
        for g in (0..li).step_by(LANES) {
            let row = source.row(simd, g, &mut buffer);
            let mut weights = [[zero; LANES]; M];
            for (w, v) in weights.iter_mut().zip(vectors) {
                let mut lanes = [0.0; LANES];
                lanes.copy_from_slice(&v[i0 + g..i0 + g + LANES]);
                *w = load(simd, &lanes);
            }
            let mut mask_lanes = [0.0; LANES];
            mask_lanes.copy_from_slice(&mask[i0 + g..i0 + g + LANES]);
            let mask_i = load(simd, &mask_lanes);
            let mut acc = [[zero; LANES]; M];
            let mut acc_sq = [zero; LANES];
            for (jj, k) in row.iter().enumerate() {
                let j = j0 + jj;
                let k = load(simd, k);
                for (a, v) in acc.iter_mut().zip(vectors) {
                    let vj = simd.splat_f64s(v[j]);
                    for h in 0..parts::<S>() {
                        a[h] = add_product(simd, a[h], k[h], vj);
                    }
                }
                if off_diagonal {
                    for (lanes, w) in lanes_j[jj * m..(jj + 1) * m].iter_mut().zip(&weights) {
                        let s = vectors_mut::<S>(lanes);
                        for h in 0..parts::<S>() {
                            s[h] = add_product(simd, s[h], k[h], w[h]);
                        }
                    }
                }
                if squares {
                    let mj = simd.splat_f64s(mask[j]);
                    for h in 0..parts::<S>() {
                        acc_sq[h] = add_product(simd, acc_sq[h], simd.mul_f64s(k[h], k[h]), mj);
                    }
                    if off_diagonal {
                        let s = vectors_mut::<S>(&mut lanes_sq_j[jj]);
                        for h in 0..parts::<S>() {
                            s[h] = add_product(simd, s[h], simd.mul_f64s(k[h], k[h]), mask_i[h]);
                        }
                    }
                }
            }
            for (v, a) in acc.iter().enumerate() {
                let mut lanes = [0.0; LANES];
                store::<S>(a, &mut lanes);
                for (l, al) in lanes.iter().enumerate() {
                    rows_i[(g + l) * m + v] = *al;
                }
            }
            if squares {
                let mut lanes = [0.0; LANES];
                store::<S>(&acc_sq, &mut lanes);
                squares_i[g..g + LANES].copy_from_slice(&lanes);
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

/// `vectors` as an array of exactly `M` (the caller matched the length).
#[inline(always)]
fn fixed<'a, const M: usize>(vectors: &[&'a [f64]]) -> [&'a [f64]; M] {
    let mut out: [&[f64]; M] = [&[]; M];
    for (o, v) in out.iter_mut().zip(vectors) {
        *o = v;
    }
    out
}

/// `factor` times `points` (row-major, a multiple of [`LANES`] rows of
/// `inputs`) by lane group: group g, input c holds rows 8g .. 8g + 7 of
/// column c.
fn lane_groups(points: &[f64], inputs: usize, factor: f64) -> Result<Vec<Lanes>> {
    if inputs == 0 {
        return Ok(Vec::new());
    }
    let rows = points.len() / inputs;
    let mut groups = Vec::new();
    groups
        .try_reserve_exact(rows / LANES * inputs)
        .map_err(|_| too_large("kernel inputs", rows))?;
    for block in points.chunks_exact(LANES * inputs) {
        for c in 0..inputs {
            groups.push(std::array::from_fn(|l| factor * block[l * inputs + c]));
        }
    }
    Ok(groups)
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
    use crate::matrix::Matrix;

    fn inputs(q: usize, r: usize) -> Matrix {
        let data = (0..q * r)
            .map(|i| ((i as f64) * 0.618_033_988_75).fract() * 2.0 - 1.0)
            .collect();
        Matrix::new(q, r, data).unwrap()
    }

    fn go() -> ControlFlow<()> {
        ControlFlow::Continue(())
    }

    fn direct(x: &Matrix, width: f64, i: usize, j: usize) -> f64 {
        let d2: f64 = (0..x.cols())
            .map(|c| (x.get(i, c) - x.get(j, c)).powi(2))
            .sum();
        crate::rbf::gaussian(d2, -(width * width))
    }

    #[test]
    fn products_equal_the_direct_sums() {
        // 603 rows: three tiles (one partial) and a padded lane group
        let (q, width) = (603, 0.7);
        let x = inputs(q, 3);
        for cache in [0, usize::MAX] {
            let kernel = Kernel::new(x.view(), width, Level::Baseline, cache, &mut go).unwrap();
            assert_eq!(kernel.is_cached(), cache > 0);
            let mut v = vec![0.0; kernel.padded_rows()];
            for (i, vi) in v.iter_mut().take(q).enumerate() {
                *vi = (i as f64 * 0.37).sin();
            }
            let (products, squares) = kernel
                .products(&[&v], true, Accuracy::Exact, &mut go)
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
    }

    #[test]
    fn every_form_gives_the_gaussians_bits() {
        // 0.4: every exponent in range; 60: far pairs under exp's range
        // (clamped, 0); 1e200: b^2 overflows (only d = 0 gives 1)
        let x = inputs(300, 3);
        for (width, form) in [
            (0.4, Form::InRange),
            (60.0, Form::Clamped),
            (1e200, Form::General),
        ] {
            for level in Level::available() {
                let kernel = Kernel::new(x.view(), width, level, 0, &mut go).unwrap();
                assert_eq!(kernel.form, form, "width {width}");
                let mut column = vec![0.0; kernel.padded_rows()];
                for j in [0, 7, 299] {
                    kernel.column(j, &mut column);
                    for (i, c) in column.iter().take(300).enumerate() {
                        let want = direct(&x, width, i, j);
                        assert_eq!(
                            c.to_bits(),
                            want.to_bits(),
                            "width {width}, {level:?}, ({i}, {j})"
                        );
                    }
                }
                let v: Vec<f64> = (0..kernel.padded_rows())
                    .map(|i| if i < 300 { 1.0 } else { 0.0 })
                    .collect();
                let (products, _) = kernel
                    .products(&[&v], false, Accuracy::Exact, &mut go)
                    .unwrap();
                let want: f64 = (0..300).map(|j| direct(&x, width, 5, j)).sum();
                assert!(
                    (products[0][5] - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "width {width}"
                );
            }
        }
    }

    #[test]
    fn every_level_input_count_and_cache_gives_the_same_bits() {
        for r in [2, 4, 9] {
            let x = inputs(700, r);
            let mut results = Vec::new();
            for level in Level::available() {
                for cache in [0, usize::MAX] {
                    let kernel = Kernel::new(x.view(), 0.4, level, cache, &mut go).unwrap();
                    let v: Vec<f64> = (0..kernel.padded_rows())
                        .map(|i| if i < 700 { (i as f64).cos() } else { 0.0 })
                        .collect();
                    let (p, s) = kernel
                        .products(&[&v, &v], true, Accuracy::Exact, &mut go)
                        .unwrap();
                    let mut column = vec![0.0; kernel.padded_rows()];
                    kernel.column(17, &mut column);
                    results.push((p, s, column));
                }
            }
            for other in &results[1..] {
                assert!(
                    other == &results[0],
                    "{r} inputs: a level or the cache changed the bits"
                );
            }
        }
    }

    /// The entries of ranking products (a product with a unit vector is
    /// a column) are within [`Kernel::ranking_error`] of the exact ones,
    /// and not equal to them (the fused exponential's); the products are
    /// the same bits on every level with fused multiply-adds, exact ones
    /// at the others; a cached kernel gives its exact entries.
    #[test]
    fn ranking_entries_are_within_their_bound_on_every_level() {
        // width 0.4: every exponent in range, the Gram form's distances up
        // to 8 inputs (also far from the origin: they are centred); 60:
        // some exponents under exp's range, and the Gram form too coarse
        let cases = [
            (2, 0.4, 0.0, Form::InRange, true),
            (4, 0.4, 0.0, Form::InRange, true),
            (4, 0.4, 1000.0, Form::InRange, true),
            (9, 0.4, 0.0, Form::InRange, false),
            (3, 60.0, 0.0, Form::Clamped, false),
        ];
        for (r, width, offset, form, gram) in cases {
            let x = inputs(700, r);
            let shifted: Vec<f64> = x.as_slice().iter().map(|v| v + offset).collect();
            let x = Matrix::new(700, r, shifted).unwrap();
            let mut bits = Vec::new();
            for level in Level::available() {
                let kernel = Kernel::new(x.view(), width, level, 0, &mut go).unwrap();
                assert_eq!((kernel.form, kernel.gram.is_some()), (form, gram));
                let bound = kernel.ranking_error();
                let padded = kernel.padded_rows();
                let v: Vec<f64> = (0..padded)
                    .map(|i| if i < 700 { (i as f64).cos() } else { 0.0 })
                    .collect();
                let product = |kernel: &Kernel, accuracy| {
                    kernel.products(&[&v], false, accuracy, &mut go).unwrap().0
                };
                if !level.fuses() {
                    // exact entries there
                    assert_eq!(bound, 0.0);
                    assert!(
                        product(&kernel, Accuracy::Ranking) == product(&kernel, Accuracy::Exact)
                    );
                    continue;
                }
                assert!((RANKING_ERROR..=2.1 * RANKING_ERROR).contains(&bound));
                let (mut exact, mut worst) = (vec![0.0; padded], 0.0f64);
                for j in [0, 17, 350, 699] {
                    let mut unit = vec![0.0; padded];
                    unit[j] = 1.0;
                    let (ranking, _) = kernel
                        .products(&[&unit], false, Accuracy::Ranking, &mut go)
                        .unwrap();
                    kernel.column(j, &mut exact);
                    for (a, b) in ranking[0].iter().zip(&exact).take(700) {
                        let error = if *b == 0.0 {
                            a.abs()
                        } else {
                            (a / b - 1.0).abs()
                        };
                        worst = worst.max(error);
                    }
                }
                assert!(worst <= bound, "{r} inputs, width {width}: {worst:e}");
                assert!(
                    worst > 0.0,
                    "{r} inputs: the exact entries, not the ranking ones"
                );
                let cached = Kernel::new(x.view(), width, level, usize::MAX, &mut go).unwrap();
                let exact = product(&kernel, Accuracy::Exact);
                let from_cache = product(&cached, Accuracy::Ranking);
                assert_eq!((cached.ranking_error(), &from_cache), (0.0, &exact));
                bits.push(product(&kernel, Accuracy::Ranking));
            }
            for other in bits.iter().skip(1) {
                assert!(other == &bits[0], "{r} inputs: a level changed the bits");
            }
        }
    }

    #[test]
    fn the_monitor_can_cancel() {
        let x = inputs(5000, 2);
        let kernel = Kernel::new(x.view(), 0.4, Level::active(), 0, &mut go).unwrap();
        let v = vec![0.0; kernel.padded_rows()];
        let mut beats = 0;
        let err = kernel
            .products(&[&v], false, Accuracy::Ranking, &mut || {
                beats += 1;
                ControlFlow::Break(())
            })
            .err();
        assert_eq!(err, Some(AssessError::Cancelled));
        assert_eq!(beats, 1);
    }
}
