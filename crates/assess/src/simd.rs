//! Runtime choice of the vector instruction set for the training kernels
//! and batch predictions.
//!
//! The kernels ([`crate::rbf`] training and prediction) work on fixed
//! groups of lanes with pulp's vectors of the level (2, 4 or 8 lanes a
//! vector), every lane with the operations the scalar code uses (IEEE +,
//! -, x; the exponential through `Batch`, which is
//! [`hsa_math::Lanewise`]) and every sum in a fixed order: every level
//! gives bit-identical results, only the speed differs. (Fused
//! multiply-adds, rounded once, only in the RBF selection's ranking
//! entries, which the baseline computes exactly instead, [`Level::fuses`]:
//! they only rank, the networks are the same bits.) `dispatch` runs such
//! a kernel compiled for the level in force.
//!
//! The level is the best the CPU offers, or the one named by the
//! environment variable `HSA_SIMD` (`baseline`, `avx2` or `avx512`; read
//! once per process), capped at what the CPU offers. The tests use it to
//! show that every level gives the same model.

use std::sync::OnceLock;

/// An instruction-set level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// The target's baseline (SSE2 on x86-64).
    Baseline,
    /// x86-64-v3: AVX2 and FMA (FMA only in the RBF selection's ranking
    /// entries, rounded once as `f64::mul_add`).
    Avx2,
    /// x86-64-v4: AVX-512.
    Avx512,
}

/// The environment variable that forces a level.
pub const ENV: &str = "HSA_SIMD";

impl Level {
    /// Every level this build knows, lowest first.
    pub const ALL: [Level; 3] = [Level::Baseline, Level::Avx2, Level::Avx512];

    /// The name used by `HSA_SIMD`.
    pub fn name(self) -> &'static str {
        match self {
            Level::Baseline => "baseline",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }

    /// The level of a `HSA_SIMD` name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|l| l.name().eq_ignore_ascii_case(name.trim()))
    }

    /// Whether this CPU (and this build) can run the level.
    pub fn is_available(self) -> bool {
        match self {
            Level::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Level::Avx2 => pulp::x86::V3::try_new().is_some(),
            #[cfg(target_arch = "x86_64")]
            Level::Avx512 => pulp::x86::V4::try_new().is_some(),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Whether a fused multiply-add is one instruction at this level: at
    /// AVX2 and AVX-512, and at the baseline of targets that have it (as
    /// aarch64); else `f64::mul_add` is a call to the C library's `fma`,
    /// dozens of times slower, and the RBF selection's ranking entries
    /// are not worth it there.
    pub fn fuses(self) -> bool {
        match self {
            Level::Baseline => cfg!(any(target_arch = "aarch64", target_feature = "fma")),
            Level::Avx2 | Level::Avx512 => true,
        }
    }

    /// The levels this CPU can run, lowest first.
    pub fn available() -> Vec<Level> {
        Self::ALL.into_iter().filter(|l| l.is_available()).collect()
    }

    /// The level in force: `HSA_SIMD` if it names an available level (an
    /// unavailable one is capped at the best available), else the best.
    pub fn active() -> Level {
        static ACTIVE: OnceLock<Level> = OnceLock::new();
        *ACTIVE.get_or_init(|| {
            let best = *Self::available().last().unwrap_or(&Level::Baseline);
            match std::env::var(ENV).ok().as_deref().and_then(Self::from_name) {
                Some(asked) => asked.min(best),
                None => best,
            }
        })
    }
}

/// Runs `op` compiled for `level` (or the baseline if the CPU lacks it).
/// `op`'s `with_simd` and everything it calls must be `#[inline(always)]`,
/// so that it is compiled inside the level's target-feature function.
#[inline(always)]
pub(crate) fn dispatch<Op: pulp::WithSimd>(level: Level, op: Op) -> Op::Output {
    use pulp::Simd;
    #[cfg(target_arch = "x86_64")]
    {
        match level {
            Level::Avx512 => {
                if let Some(simd) = pulp::x86::V4::try_new() {
                    return Simd::vectorize(simd, op);
                }
            }
            Level::Avx2 => {
                if let Some(simd) = pulp::x86::V3::try_new() {
                    return Simd::vectorize(simd, op);
                }
            }
            Level::Baseline => {}
        }
    }
    let _ = level;
    Simd::vectorize(pulp::Scalar::new(), op)
}

/// Lanes in a [`Batch`].
pub(crate) const BATCH: usize = 16;

/// [`hsa_math::Lanewise`] on [`BATCH`] lanes held in vectors of a level:
/// the same operations lane by lane, so each lane gets the bits the scalar
/// code gives. Each operation is applied to every vector of the batch
/// before the next, so that their independent dependency chains stand side
/// by side in the instruction stream: a processor with a small scheduler
/// (AMD Zen 1's FP unit) then still overlaps them. (One vector at a time,
/// an exponential runs 40% slower there.)
#[derive(Clone, Copy)]
pub(crate) struct Batch<S>(pub S);

impl<S: pulp::Simd> Batch<S> {
    /// The vectors in use (the array's rest is never touched).
    #[inline(always)]
    pub(crate) fn len_of() -> usize {
        BATCH / S::F64_LANES
    }

    /// The lanes (exactly [`BATCH`] of them) into vectors.
    #[inline(always)]
    pub(crate) fn load(self, lanes: &[f64]) -> [S::f64s; BATCH] {
        let mut out = [self.0.splat_f64s(0.0); BATCH];
        out[..Self::len_of()].copy_from_slice(S::as_simd_f64s(lanes).0);
        out
    }

    /// The vectors back into lanes (exactly [`BATCH`] of them).
    #[inline(always)]
    pub(crate) fn store(self, vectors: &[S::f64s; BATCH], lanes: &mut [f64]) {
        S::as_mut_simd_f64s(lanes)
            .0
            .copy_from_slice(&vectors[..Self::len_of()]);
    }
}

/// `[e(0), e(1), ...]` over the vectors in use of a [`Batch`] (a loop, not
/// a closure: a closure left out of line would lose the level's target
/// features).
macro_rules! each {
    ($fill:expr, |$i:ident| $e:expr) => {{
        let mut out = [$fill; BATCH];
        for $i in 0..Self::len_of() {
            out[$i] = $e;
        }
        out
    }};
}

impl<S: pulp::Simd> hsa_math::Lanewise for Batch<S> {
    type F = [S::f64s; BATCH];
    #[inline(always)]
    fn splat(self, x: f64) -> Self::F {
        [self.0.splat_f64s(x); BATCH]
    }
    #[inline(always)]
    fn add(self, a: Self::F, b: Self::F) -> Self::F {
        each!(a[0], |i| self.0.add_f64s(a[i], b[i]))
    }
    #[inline(always)]
    fn sub(self, a: Self::F, b: Self::F) -> Self::F {
        each!(a[0], |i| self.0.sub_f64s(a[i], b[i]))
    }
    #[inline(always)]
    fn mul(self, a: Self::F, b: Self::F) -> Self::F {
        each!(a[0], |i| self.0.mul_f64s(a[i], b[i]))
    }
    #[inline(always)]
    fn mul_add(self, a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        // pulp: an FMA instruction, or f64::mul_add lane by lane (the
        // baseline level), both rounded once
        each!(a[0], |i| self.0.mul_add_f64s(a[i], b[i], c[i]))
    }
    #[inline(always)]
    fn max(self, a: Self::F, b: Self::F) -> Self::F {
        // maxpd gives its second operand where either is NaN, as f64::max
        // gives the number
        each!(a[0], |i| self.0.max_f64s(a[i], b[i]))
    }
    #[inline(always)]
    fn select_less(self, a: Self::F, b: Self::F, yes: Self::F, no: Self::F) -> Self::F {
        each!(a[0], |i| self.0.select_f64s(
            self.0.less_than_f64s(a[i], b[i]),
            yes[i],
            no[i]
        ))
    }
    #[inline(always)]
    fn select_equal(self, a: Self::F, b: Self::F, yes: Self::F, no: Self::F) -> Self::F {
        each!(a[0], |i| self.0.select_f64s(
            self.0.equal_f64s(a[i], b[i]),
            yes[i],
            no[i]
        ))
    }
    #[inline(always)]
    fn power_of_two(self, shifted: Self::F) -> Self::F {
        each!(shifted[0], |i| {
            let mut lanes = self.0.transmute_u64s_f64s(shifted[i]);
            let bits =
                pulp::bytemuck::cast_slice_mut::<S::u64s, u64>(std::slice::from_mut(&mut lanes));
            for b in bits {
                *b = hsa_math::power_of_two_bits(*b).to_bits();
            }
            self.0.transmute_f64s_u64s(lanes)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for level in Level::ALL {
            assert_eq!(Level::from_name(level.name()), Some(level));
        }
        assert_eq!(Level::from_name(" AVX2 "), Some(Level::Avx2));
        assert_eq!(Level::from_name("sse9"), None);
        assert!(Level::available().contains(&Level::Baseline));
        assert!(Level::active().is_available());
    }
}
