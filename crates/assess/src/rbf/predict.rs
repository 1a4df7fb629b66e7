//! The network on many input rows at once (the `train` feature): rows in
//! batches of [`BATCH`] lanes, each lane computed with the operations of
//! [`RbfNetwork::predict_scaled_into`] in its order (its input scale, the
//! squared distance to each centre in input order, the Gaussian, the
//! weighted sum in neuron order), so every row gets the bits the one-row
//! code (the stream's) gives, at every vector level.

use pulp::Simd;

use super::{RbfNetwork, gaussian_in, input_scale};
use crate::math::Lanewise;
use crate::matrix::MatrixRef;
use crate::simd::{self, BATCH, Batch, Level};

impl RbfNetwork {
    /// Writes the outputs of every row of `x` (R columns) into `out`
    /// (rows x S, row-major).
    pub(crate) fn predict_rows(&self, x: MatrixRef<'_>, out: &mut [f64]) {
        self.predict_rows_at(Level::active(), x, out)
    }

    /// [`Self::predict_rows`] compiled for `level`.
    fn predict_rows_at(&self, level: Level, x: MatrixRef<'_>, out: &mut [f64]) {
        struct Rows<'a> {
            net: &'a RbfNetwork,
            x: MatrixRef<'a>,
            out: &'a mut [f64],
        }
        impl pulp::WithSimd for Rows<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: Simd>(self, simd: S) {
                self.net.predict_batches(simd, self.x, self.out)
            }
        }
        simd::dispatch(level, Rows { net: self, x, out })
    }

    #[inline(always)]
    fn predict_batches<S: Simd>(&self, simd: S, x: MatrixRef<'_>, out: &mut [f64]) {
        let batch = Batch(simd);
        let (inputs, outputs) = (self.n_inputs(), self.n_outputs());
        let largest_center = self.largest_center();
        let whole = x.rows() / BATCH * BATCH;
        let mut scaled = vec![[0.0; BATCH]; inputs];
        let mut sums = vec![batch.splat(0.0); outputs];
        for start in (0..whole).step_by(BATCH) {
            let (mut scale, mut neg_b2) = ([0.0; BATCH], [0.0; BATCH]);
            for l in 0..BATCH {
                let row = x.row(start + l);
                let largest = row.iter().fold(largest_center, |m, v| m.max(v.abs()));
                (scale[l], neg_b2[l]) = input_scale(largest, self.width);
                for (c, v) in row.iter().enumerate() {
                    scaled[c][l] = v * scale[l];
                }
            }
            let (scale, neg_b2) = (batch.load(&scale), batch.load(&neg_b2));
            for (sum, b) in sums.iter_mut().zip(&self.bias) {
                *sum = batch.splat(*b);
            }
            for k in 0..self.n_neurons() {
                let mut squared = batch.splat(0.0);
                for (v, c) in scaled.iter().zip(self.centers.row(k)) {
                    let d = batch.sub(batch.load(v), batch.mul(batch.splat(*c), scale));
                    squared = batch.add(squared, batch.mul(d, d));
                }
                let g = gaussian_in(batch, squared, neg_b2);
                for (sum, w) in sums.iter_mut().zip(self.weights.row(k)) {
                    *sum = batch.add(*sum, batch.mul(batch.splat(*w), g));
                }
            }
            for (o, sum) in sums.iter().enumerate() {
                let mut lanes = [0.0; BATCH];
                batch.store(sum, &mut lanes);
                for (l, v) in lanes.iter().enumerate() {
                    out[(start + l) * outputs + o] = *v;
                }
            }
        }
        for i in whole..x.rows() {
            let o = &mut out[i * outputs..(i + 1) * outputs];
            self.predict_scaled_into(x.row(i), largest_center, o);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matrix::Matrix;

    /// A network whose rows of `x` span many input scales.
    fn network(width: f64) -> RbfNetwork {
        RbfNetwork {
            centers: Matrix::new(3, 2, vec![0.1, -0.4, 0.9, 0.2, -0.7, 0.5]).unwrap(),
            width,
            weights: Matrix::new(3, 2, vec![1.5, -0.2, -0.8, 0.3, 0.25, 2.0]).unwrap(),
            bias: vec![0.05, -1.0],
            selected: vec![0, 1, 2],
            mse_history: vec![0.3, 0.2, 0.1],
            stop_reason: crate::rbf::StopReason::NeuronLimit,
            pick_scores: vec![],
            pick_tolerances: vec![],
            pick_ties: vec![],
        }
    }

    #[test]
    fn batches_give_the_one_row_bits_at_every_level() {
        let rows = 2 * BATCH + 5;
        let data: Vec<f64> = (0..rows * 2)
            .map(|i| match i % 7 {
                0 => 1e300,
                1 => -3e-200,
                2 => 0.1,
                3 => -0.4,
                _ => ((i as f64) * 0.618_033_988_75).fract() * 2.0 - 1.0,
            })
            .collect();
        let x = Matrix::new(rows, 2, data).unwrap();
        for width in [0.83, 40.0, 1e200] {
            let net = network(width);
            let mut want = vec![0.0; rows * 2];
            for (i, o) in want.chunks_mut(2).enumerate() {
                net.predict_into(x.row(i), o);
            }
            for level in Level::available() {
                let mut out = vec![0.0; rows * 2];
                net.predict_rows_at(level, x.view(), &mut out);
                let same = out
                    .iter()
                    .zip(&want)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "width {width}, {level:?}: {out:?} vs {want:?}");
            }
        }
    }
}
