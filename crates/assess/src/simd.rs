//! Runtime choice of the vector instruction set for the training kernels.
//!
//! The kernels ([`crate::rbf`] training) are written as plain loops over
//! fixed groups of 8 lanes, with every sum in a fixed order, so the
//! compiler's vector code computes each lane exactly as the scalar code
//! would: every level gives bit-identical results, only the speed differs.
//! [`dispatch`] runs such a loop compiled for the level in force.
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
    /// x86-64-v3: AVX2 and FMA (FMA is never used: it would change the rounding).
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
