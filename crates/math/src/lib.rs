//! Elementary functions that give the same bits on every machine.
//!
//! `f64::exp` and `f64::atan` call the C library, and glibc picks its
//! implementation of `exp`, `atan`, `sin`, `log` at load time by the CPU
//! (FMA and non-FMA variants that round differently in the last bit). A
//! model must not depend on that (spec `method.md`, "Reproducibility"), so
//! the method uses these instead:
//!
//! - [`exp`]: written here from IEEE basic operations only (+, -, x and bit
//!   manipulation, no FMA, no table, no branch), so that it gives the same
//!   result lane by lane whether the compiler vectorises it for SSE2, AVX2
//!   or AVX-512 or not at all. It is the kernel of the RBF networks.
//! - [`exp_fused_in_range`]: a cheaper exponential within
//!   [`EXP_FUSED_ERROR`] of e^x, in fused multiply-adds (one IEEE
//!   operation each, so the same bits everywhere too), for sums that only
//!   rank (the RBF selection's running scores).
//! - [`tanh`] and [`tanh_of_scaled_roots`], for the plant's valve law:
//!   from [`exp`], and near 1 from a short exponential (a table of
//!   2^(j/128) and a quadratic: there only a few digits of 1 - tanh count);
//! - [`atan`], [`ln`], [`sin`]: the `libm` crate (a Rust port of musl's
//!   libm), compiled in, never the system's;
//! - [`students_t_cdf`], Student's t distribution function, from musl's
//!   `log`, `exp` and `lgamma` (statrs's goes through the C library).
//!
//! And [`readable`], the one way the crates' error messages show a number.

mod student;

pub use student::students_t_cdf;

/// log2(e).
const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// ln 2 split as in fdlibm: `LN2_HI` has 21 trailing zero bits, so `k *
/// LN2_HI` is exact for every |k| < 2^21 (here |k| <= 1023).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// 1.5 * 2^52 + 1023: adding it rounds to an integer k + 1023 held in the
/// low mantissa bits (for |k| < 1023, in the lowest 12 bits), so that
/// shifting the bits left by 52 gives 2^k.
const SHIFTER: f64 = ROUND_TO_INTEGER + 1023.0;
/// 1.5 * 2^52: adding it to a number below 2^51 in size rounds it to an
/// integer (subtracting it again gives that integer as a float).
const ROUND_TO_INTEGER: f64 = 6_755_399_441_055_744.0;
/// Below this the result would be subnormal: [`exp`] gives 0 there.
pub const EXP_MIN_ARGUMENT: f64 = -708.0;
/// Above this the result overflows: [`exp`] gives +inf there.
pub const EXP_MAX_ARGUMENT: f64 = 709.0;

/// 1/(n+1)! for n = 0 ..= 12: the Taylor series of (e^r - 1) / r.
const TAYLOR: [f64; 13] = [
    1.0,
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5_040.0,
    1.0 / 40_320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
    1.0 / 6_227_020_800.0,
];

/// e^x, within 1 ulp of the correctly rounded value for x in
/// [[`EXP_MIN_ARGUMENT`], [`EXP_MAX_ARGUMENT`]]; 0 below (where the true
/// value is below 3.3e-308), +inf above. NaN gives NaN.
///
/// x = k ln 2 + r with |r| <= ln2 / 2 (Cody-Waite), e^r = 1 + r q(r) with
/// the Taylor polynomial q of degree 12 (truncation below 1e-17) evaluated
/// by Estrin's scheme (a short dependency chain, so that many lanes run in
/// parallel), scaled by 2^k built from its bits. Branch-free: the range
/// limits are selects.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    let y = exp_reduced(x.clamp(EXP_MIN_ARGUMENT, EXP_MAX_ARGUMENT));
    let y = if x < EXP_MIN_ARGUMENT { 0.0 } else { y };
    if x > EXP_MAX_ARGUMENT {
        f64::INFINITY
    } else {
        y
    }
}

/// [`exp`] for x <= 0 (or -inf), the same bits with two selects fewer: the
/// exponent of a Gaussian kernel. Not for NaN or positive x.
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    exp_nonpositive_in(Scalar, x)
}

/// The IEEE operations [`exp`] is written in, applied lane by lane: on
/// single numbers ([`Scalar`]) or on vectors of lanes (the RBF kernels of
/// hsa-assess). One text of the algorithm then serves both, and each lane
/// of a vector gets the bits the scalar code gives.
pub trait Lanewise: Copy {
    /// A number, or a vector of them.
    type F: Copy;
    /// `x` in every lane.
    fn splat(self, x: f64) -> Self::F;
    fn add(self, a: Self::F, b: Self::F) -> Self::F;
    fn sub(self, a: Self::F, b: Self::F) -> Self::F;
    /// The product, rounded (never fused with an addition).
    fn mul(self, a: Self::F, b: Self::F) -> Self::F;
    /// `a * b + c` rounded once (IEEE fusedMultiplyAdd): the same bits
    /// from an FMA instruction and from `f64::mul_add` without one. Only
    /// [`exp_fused_in_range`] uses it.
    fn mul_add(self, a: Self::F, b: Self::F, c: Self::F) -> Self::F;
    /// `a.max(b)` for a number `b` (b if `a` is NaN).
    fn max(self, a: Self::F, b: Self::F) -> Self::F;
    /// `if a < b { yes } else { no }`, lane by lane.
    fn select_less(self, a: Self::F, b: Self::F, yes: Self::F, no: Self::F) -> Self::F;
    /// `if a == b { yes } else { no }`, lane by lane.
    fn select_equal(self, a: Self::F, b: Self::F, yes: Self::F, no: Self::F) -> Self::F;
    /// 2^k from `k + SHIFTER` (an integer k, |k| < 1023, held with its bias
    /// 1023 in the low 12 mantissa bits): the bits shifted left by 52.
    fn power_of_two(self, shifted: Self::F) -> Self::F;
}

/// [`Lanewise`] on single numbers.
#[derive(Debug, Clone, Copy)]
pub struct Scalar;

impl Lanewise for Scalar {
    type F = f64;
    #[inline(always)]
    fn splat(self, x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn add(self, a: f64, b: f64) -> f64 {
        a + b
    }
    #[inline(always)]
    fn sub(self, a: f64, b: f64) -> f64 {
        a - b
    }
    #[inline(always)]
    fn mul(self, a: f64, b: f64) -> f64 {
        a * b
    }
    #[inline(always)]
    fn mul_add(self, a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
    #[inline(always)]
    fn max(self, a: f64, b: f64) -> f64 {
        a.max(b)
    }
    #[inline(always)]
    fn select_less(self, a: f64, b: f64, yes: f64, no: f64) -> f64 {
        if a < b { yes } else { no }
    }
    #[inline(always)]
    fn select_equal(self, a: f64, b: f64, yes: f64, no: f64) -> f64 {
        if a == b { yes } else { no }
    }
    #[inline(always)]
    fn power_of_two(self, shifted: f64) -> f64 {
        power_of_two_bits(shifted.to_bits())
    }
}

/// 2^k from the bits of `k + SHIFTER` (see [`Lanewise::power_of_two`]):
/// the shift keeps only the biased exponent k + 1023.
#[inline(always)]
pub fn power_of_two_bits(shifted: u64) -> f64 {
    f64::from_bits(shifted << 52)
}

/// [`exp_nonpositive`] on the lanes of `x`.
#[inline(always)]
pub fn exp_nonpositive_in<A: Lanewise>(a: A, x: A::F) -> A::F {
    let min = a.splat(EXP_MIN_ARGUMENT);
    let y = exp_in_range(a, a.max(x, min));
    a.select_less(x, min, a.splat(0.0), y)
}

/// e^x for x in [[`EXP_MIN_ARGUMENT`], [`EXP_MAX_ARGUMENT`]].
#[inline(always)]
fn exp_reduced(x: f64) -> f64 {
    exp_in_range(Scalar, x)
}

/// [`exp`] on the lanes of `x`, every lane in [[`EXP_MIN_ARGUMENT`],
/// [`EXP_MAX_ARGUMENT`]] (no clamp: the caller knows they are). No
/// closures here: a closure that is not inlined would lose the vector
/// code's target features.
#[inline(always)]
pub fn exp_in_range<A: Lanewise>(a: A, x: A::F) -> A::F {
    let c = &TAYLOR;
    let shifted = a.add(a.mul(x, a.splat(LOG2_E)), a.splat(SHIFTER));
    let k = a.sub(shifted, a.splat(SHIFTER));
    let r = a.sub(
        a.sub(x, a.mul(k, a.splat(LN2_HI))),
        a.mul(k, a.splat(LN2_LO)),
    );
    let r2 = a.mul(r, r);
    let r4 = a.mul(r2, r2);
    let r8 = a.mul(r4, r4);
    let p01 = linear(a, c[0], c[1], r);
    let p23 = linear(a, c[2], c[3], r);
    let p45 = linear(a, c[4], c[5], r);
    let p67 = linear(a, c[6], c[7], r);
    let p89 = linear(a, c[8], c[9], r);
    let p1011 = linear(a, c[10], c[11], r);
    let q0 = a.add(p01, a.mul(p23, r2));
    let q1 = a.add(p45, a.mul(p67, r2));
    let q2 = a.add(p89, a.mul(p1011, r2));
    let o0 = a.add(q0, a.mul(q1, r4));
    let o1 = a.add(q2, a.mul(a.splat(c[12]), r4));
    let q = a.add(o0, a.mul(o1, r8));
    let e_r = a.add(a.splat(1.0), a.mul(r, q));
    a.mul(e_r, a.power_of_two(shifted))
}

/// The most [`exp_fused_in_range`] is off from e^x, relative to e^x: the
/// Taylor remainder of degree 11 on |r| <= ln2 / 2, e^(ln2/2) (ln2/2)^12 /
/// 12! = 8.9e-15, plus the rounding of its reduction and of its 11 fused
/// steps (each rounds once; below 4e-16 together), rounded up.
pub const EXP_FUSED_ERROR: f64 = 1.0e-14;

/// [`exp_in_range`]'s reduction, then the Taylor polynomial of degree 11
/// of e^r by Horner's rule in fused multiply-adds: 17 operations against
/// 38, within [`EXP_FUSED_ERROR`] of e^x (not [`exp`]'s bits). The same
/// bits on every level all the same: each step is one IEEE operation. For
/// sums where only that bound matters (the RBF selection's running
/// scores); every lane in [[`EXP_MIN_ARGUMENT`], 0].
#[inline(always)]
pub fn exp_fused_in_range<A: Lanewise>(a: A, x: A::F) -> A::F {
    let shifted = a.mul_add(x, a.splat(LOG2_E), a.splat(SHIFTER));
    let k = a.sub(shifted, a.splat(SHIFTER));
    // r = x - k ln2 in two fused steps, the first exact (see LN2_HI)
    let r = a.mul_add(k, a.splat(-LN2_HI), x);
    let r = a.mul_add(k, a.splat(-LN2_LO), r);
    // (e^r - 1) / r to degree 10 (TAYLOR[n] = 1/(n+1)!), then 1 + r (..)
    let mut p = a.splat(TAYLOR[10]);
    for c in TAYLOR[..10].iter().rev() {
        p = a.mul_add(p, r, a.splat(*c));
    }
    let p = a.mul_add(p, r, a.splat(1.0));
    a.mul(p, a.power_of_two(shifted))
}

/// [`exp_fused_in_range`] for x <= 0 (or -inf), 0 below
/// [`EXP_MIN_ARGUMENT`] as [`exp_nonpositive_in`].
#[inline(always)]
pub fn exp_fused_nonpositive_in<A: Lanewise>(a: A, x: A::F) -> A::F {
    let min = a.splat(EXP_MIN_ARGUMENT);
    let y = exp_fused_in_range(a, a.max(x, min));
    a.select_less(x, min, a.splat(0.0), y)
}

/// `c0 + c1 r`, lane by lane.
#[inline(always)]
fn linear<A: Lanewise>(a: A, c0: f64, c1: f64, r: A::F) -> A::F {
    a.add(a.splat(c0), a.mul(a.splat(c1), r))
}

/// The power-of-two scale 2^-e with e = [`binary_exponent`] of `x`:
/// multiplying by it is exact and brings |x| into [1, 2).
pub fn unit_scale(x: f64) -> f64 {
    power_of_two(-binary_exponent(x))
}

/// 2^n for n in [-1022, 1023] (a normal number), from its bits: the value
/// of `2f64.powi(n)` without its loop (predictions scale every row so).
#[inline]
pub fn power_of_two(n: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&n), "{n}");
    power_of_two_bits((n + 1023) as u64)
}

/// e with |x| in [2^e, 2^(e+1)), clamped to [-1000, 1000]; 0 for 0 and
/// non-finite x. Read from the bits (no libm).
pub fn binary_exponent(x: f64) -> i32 {
    let x = x.abs();
    if x == 0.0 || !x.is_finite() {
        return 0;
    }
    // subnormals: scale up first (exactly) to read their exponent
    let (x, extra) = if x < f64::MIN_POSITIVE {
        (x * 2f64.powi(64), 64)
    } else {
        (x, 0)
    };
    let e = ((x.to_bits() >> 52) & 0x7ff) as i32 - 1023 - extra;
    e.clamp(-1000, 1000)
}

/// Arc tangent (musl's, through the `libm` crate).
#[inline]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// Natural logarithm (musl's, through the `libm` crate).
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// Sine (musl's, through the `libm` crate).
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// Phi^-1(p), the standard normal quantile, for p in (0, 1): Acklam's
/// rational approximation (relative error 1.2e-9) refined by one Halley
/// step on erfc (musl's), which brings it to full precision. NaN outside
/// (0, 1).
pub fn normal_quantile(p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let low = 0.02425;
    let x = if p < low {
        let q = (-2.0 * ln(p)).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - low {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * ln(1.0 - p)).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    // one Halley step: e = Phi(x) - p, u = e sqrt(2 pi) exp(x^2 / 2)
    let e = 0.5 * libm::erfc(-x / std::f64::consts::SQRT_2) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * exp(0.5 * x * x);
    x - u / (1.0 + 0.5 * x * u)
}

/// From here on tanh rounds to 1 in f64.
const TANH_ONE: f64 = 19.1;
/// Below this, 1 - 2 / (e^2x + 1) loses digits to cancellation.
const TANH_SMALL: f64 = 0.55;

/// Hyperbolic tangent within 3 ulp, odd: exactly 1 for |x| >= 19.1;
/// 1 - 2E with E = e^-2|x| to the few digits it needs for |x| in
/// [10, 19.1) ([`tanh_tail`]; the plant's valve law calls it there
/// nearly always); 1 - 2 / (e^2|x| + 1) from [`exp`] in [0.55, 10); musl's
/// `tanh` below. Out of line (the plant ran fastest so:
/// [`tanh_of_scaled_roots`], inlined, takes its common case).
#[inline(never)]
pub fn tanh(x: f64) -> f64 {
    let a = x.abs();
    let t = if a >= TANH_ONE {
        1.0
    } else if a >= TANH_TAIL {
        1.0 - tanh_tail(a)
    } else {
        tanh_below_tail(a)
    };
    t.copysign(x)
}

/// `(tanh(k s1), tanh(k s2))` for square roots `s1 = sqrt(z1)`, `s2 =
/// sqrt(z2)`, given with their squares: the flow coefficients of a valve's
/// two metering edges (`s` a flow speed, k > 0). Outside [`tanh_tail`]'s
/// range the bits of [`tanh`]. When both are in it (nearly always in the
/// plant), the two are computed side by side, and the tail's exponent
/// -2 k s 128/ln2 as -sqrt(z (2 k 128/ln2)^2), from z: its square root is
/// then the only operation before the tail on the chain, not the root and
/// two products (issue 10: 5% of a plant step). The exponent's rounding
/// moves E by below 1e-14 relative, where 1.3e-8 is allowed: within 1 ulp
/// of [`tanh`].
#[inline(always)]
pub fn tanh_of_scaled_roots(k: f64, (z1, s1): (f64, f64), (z2, s2): (f64, f64)) -> (f64, f64) {
    let (x, y) = (k * s1, k * s2);
    let tail = |v: f64| (TANH_TAIL..TANH_ONE).contains(&v);
    if k > 0.0 && tail(x) && tail(y) {
        let scale = k * -TAIL_EXPONENT;
        let scale = scale * scale;
        let (ta, tb) = (
            tail_of_exponent(-(z1 * scale).sqrt()),
            tail_of_exponent(-(z2 * scale).sqrt()),
        );
        (1.0 - ta, 1.0 - tb)
    } else {
        (tanh(x), tanh(y))
    }
}

/// tanh(a) for a in [0, 10).
#[inline(never)]
fn tanh_below_tail(a: f64) -> f64 {
    if a >= TANH_SMALL {
        // 2a is within exp's range here: no clamp needed
        1.0 - 2.0 / (exp_reduced(2.0 * a) + 1.0)
    } else {
        libm::tanh(a)
    }
}

/// From here on 1 - tanh is below 4.2e-9, and a few digits of it suffice.
const TANH_TAIL: f64 = 10.0;

/// 2^(j/128), j = 0..127, correctly rounded.
const POW2_128THS: [f64; 128] = [
    f64::from_bits(0x3ff0000000000000),
    f64::from_bits(0x3ff0163da9fb3335),
    f64::from_bits(0x3ff02c9a3e778061),
    f64::from_bits(0x3ff04315e86e7f85),
    f64::from_bits(0x3ff059b0d3158574),
    f64::from_bits(0x3ff0706b29ddf6de),
    f64::from_bits(0x3ff0874518759bc8),
    f64::from_bits(0x3ff09e3ecac6f383),
    f64::from_bits(0x3ff0b5586cf9890f),
    f64::from_bits(0x3ff0cc922b7247f7),
    f64::from_bits(0x3ff0e3ec32d3d1a2),
    f64::from_bits(0x3ff0fb66affed31b),
    f64::from_bits(0x3ff11301d0125b51),
    f64::from_bits(0x3ff12abdc06c31cc),
    f64::from_bits(0x3ff1429aaea92de0),
    f64::from_bits(0x3ff15a98c8a58e51),
    f64::from_bits(0x3ff172b83c7d517b),
    f64::from_bits(0x3ff18af9388c8dea),
    f64::from_bits(0x3ff1a35beb6fcb75),
    f64::from_bits(0x3ff1bbe084045cd4),
    f64::from_bits(0x3ff1d4873168b9aa),
    f64::from_bits(0x3ff1ed5022fcd91d),
    f64::from_bits(0x3ff2063b88628cd6),
    f64::from_bits(0x3ff21f49917ddc96),
    f64::from_bits(0x3ff2387a6e756238),
    f64::from_bits(0x3ff251ce4fb2a63f),
    f64::from_bits(0x3ff26b4565e27cdd),
    f64::from_bits(0x3ff284dfe1f56381),
    f64::from_bits(0x3ff29e9df51fdee1),
    f64::from_bits(0x3ff2b87fd0dad990),
    f64::from_bits(0x3ff2d285a6e4030b),
    f64::from_bits(0x3ff2ecafa93e2f56),
    f64::from_bits(0x3ff306fe0a31b715),
    f64::from_bits(0x3ff32170fc4cd831),
    f64::from_bits(0x3ff33c08b26416ff),
    f64::from_bits(0x3ff356c55f929ff1),
    f64::from_bits(0x3ff371a7373aa9cb),
    f64::from_bits(0x3ff38cae6d05d866),
    f64::from_bits(0x3ff3a7db34e59ff7),
    f64::from_bits(0x3ff3c32dc313a8e5),
    f64::from_bits(0x3ff3dea64c123422),
    f64::from_bits(0x3ff3fa4504ac801c),
    f64::from_bits(0x3ff4160a21f72e2a),
    f64::from_bits(0x3ff431f5d950a897),
    f64::from_bits(0x3ff44e086061892d),
    f64::from_bits(0x3ff46a41ed1d0057),
    f64::from_bits(0x3ff486a2b5c13cd0),
    f64::from_bits(0x3ff4a32af0d7d3de),
    f64::from_bits(0x3ff4bfdad5362a27),
    f64::from_bits(0x3ff4dcb299fddd0d),
    f64::from_bits(0x3ff4f9b2769d2ca7),
    f64::from_bits(0x3ff516daa2cf6642),
    f64::from_bits(0x3ff5342b569d4f82),
    f64::from_bits(0x3ff551a4ca5d920f),
    f64::from_bits(0x3ff56f4736b527da),
    f64::from_bits(0x3ff58d12d497c7fd),
    f64::from_bits(0x3ff5ab07dd485429),
    f64::from_bits(0x3ff5c9268a5946b7),
    f64::from_bits(0x3ff5e76f15ad2148),
    f64::from_bits(0x3ff605e1b976dc09),
    f64::from_bits(0x3ff6247eb03a5585),
    f64::from_bits(0x3ff6434634ccc320),
    f64::from_bits(0x3ff6623882552225),
    f64::from_bits(0x3ff68155d44ca973),
    f64::from_bits(0x3ff6a09e667f3bcd),
    f64::from_bits(0x3ff6c012750bdabf),
    f64::from_bits(0x3ff6dfb23c651a2f),
    f64::from_bits(0x3ff6ff7df9519484),
    f64::from_bits(0x3ff71f75e8ec5f74),
    f64::from_bits(0x3ff73f9a48a58174),
    f64::from_bits(0x3ff75feb564267c9),
    f64::from_bits(0x3ff780694fde5d3f),
    f64::from_bits(0x3ff7a11473eb0187),
    f64::from_bits(0x3ff7c1ed0130c132),
    f64::from_bits(0x3ff7e2f336cf4e62),
    f64::from_bits(0x3ff80427543e1a12),
    f64::from_bits(0x3ff82589994cce13),
    f64::from_bits(0x3ff8471a4623c7ad),
    f64::from_bits(0x3ff868d99b4492ed),
    f64::from_bits(0x3ff88ac7d98a6699),
    f64::from_bits(0x3ff8ace5422aa0db),
    f64::from_bits(0x3ff8cf3216b5448c),
    f64::from_bits(0x3ff8f1ae99157736),
    f64::from_bits(0x3ff9145b0b91ffc6),
    f64::from_bits(0x3ff93737b0cdc5e5),
    f64::from_bits(0x3ff95a44cbc8520f),
    f64::from_bits(0x3ff97d829fde4e50),
    f64::from_bits(0x3ff9a0f170ca07ba),
    f64::from_bits(0x3ff9c49182a3f090),
    f64::from_bits(0x3ff9e86319e32323),
    f64::from_bits(0x3ffa0c667b5de565),
    f64::from_bits(0x3ffa309bec4a2d33),
    f64::from_bits(0x3ffa5503b23e255d),
    f64::from_bits(0x3ffa799e1330b358),
    f64::from_bits(0x3ffa9e6b5579fdbf),
    f64::from_bits(0x3ffac36bbfd3f37a),
    f64::from_bits(0x3ffae89f995ad3ad),
    f64::from_bits(0x3ffb0e07298db666),
    f64::from_bits(0x3ffb33a2b84f15fb),
    f64::from_bits(0x3ffb59728de5593a),
    f64::from_bits(0x3ffb7f76f2fb5e47),
    f64::from_bits(0x3ffba5b030a1064a),
    f64::from_bits(0x3ffbcc1e904bc1d2),
    f64::from_bits(0x3ffbf2c25bd71e09),
    f64::from_bits(0x3ffc199bdd85529c),
    f64::from_bits(0x3ffc40ab5fffd07a),
    f64::from_bits(0x3ffc67f12e57d14b),
    f64::from_bits(0x3ffc8f6d9406e7b5),
    f64::from_bits(0x3ffcb720dcef9069),
    f64::from_bits(0x3ffcdf0b555dc3fa),
    f64::from_bits(0x3ffd072d4a07897c),
    f64::from_bits(0x3ffd2f87080d89f2),
    f64::from_bits(0x3ffd5818dcfba487),
    f64::from_bits(0x3ffd80e316c98398),
    f64::from_bits(0x3ffda9e603db3285),
    f64::from_bits(0x3ffdd321f301b460),
    f64::from_bits(0x3ffdfc97337b9b5f),
    f64::from_bits(0x3ffe264614f5a129),
    f64::from_bits(0x3ffe502ee78b3ff6),
    f64::from_bits(0x3ffe7a51fbc74c83),
    f64::from_bits(0x3ffea4afa2a490da),
    f64::from_bits(0x3ffecf482d8e67f1),
    f64::from_bits(0x3ffefa1bee615a27),
    f64::from_bits(0x3fff252b376bba97),
    f64::from_bits(0x3fff50765b6e4540),
    f64::from_bits(0x3fff7bfdad9cbe14),
    f64::from_bits(0x3fffa7c1819e90d8),
    f64::from_bits(0x3fffd3c22b8f71f1),
];

/// ln2 / 128 and the next Taylor coefficient of e^(f ln2 / 128).
const TAIL_C1: f64 = std::f64::consts::LN_2 / 128.0;
const TAIL_C2: f64 = TAIL_C1 * TAIL_C1 / 2.0;

/// 1 - tanh(a) = 2E / (1 + E), E = e^(-2a), for a in [10, 19.1]: as 2E.
/// The next term, 2E^2, is below 8.5e-18, 0.08 ulp of the 1 the result is
/// subtracted from. The error counts relative to 1, so E needs a relative
/// accuracy of only 5.5e-17 / (2E), 1.3e-8 at a = 10.
///
/// E = 2^(u/128) with u = -2a 128/ln2 = n + f, n the nearest integer and
/// |f| <= 1/2 (exact: Sterbenz), so E = 2^(n/128) e^(f ln2/128): a table
/// of 2^(j/128) scaled by 2^(n >> 7), and the quadratic 1 + c1 f + c2 f^2
/// (truncation below 3.4e-9; u's own rounding, below 4.6e-13, moves E by
/// 2.5e-15). This is the plant step's longest chain (issue 10): f comes
/// from u in two roundings, not through y - n ln2/128, and the quadratic
/// takes two operations in a row fewer than the cubic of a 16-entry
/// table; n reaches the integer side through u + 1.5 2^52's bits.
#[inline(always)]
fn tanh_tail(a: f64) -> f64 {
    tail_of_exponent(a * TAIL_EXPONENT)
}

/// -2 128/ln2: [`tanh_tail`]'s u = a TAIL_EXPONENT.
const TAIL_EXPONENT: f64 = -256.0 * LOG2_E;

/// [`tanh_tail`] from its u = -2a 128/ln2.
#[inline(always)]
fn tail_of_exponent(u: f64) -> f64 {
    let shifted = u + ROUND_TO_INTEGER;
    let f = u - (shifted - ROUND_TO_INTEGER);
    // shifted's mantissa field holds 2^51 + n
    let n = (shifted.to_bits() & ((1 << 52) - 1)) as i64 - (1 << 51);
    let (m, j) = (n >> 7, (n & 127) as usize);
    let p = (1.0 + TAIL_C1 * f) + (TAIL_C2 * f) * f;
    // 2 2^(j/128) 2^m by adding m + 1 to the exponent field (exact: normal
    // numbers)
    let scale = f64::from_bits(
        POW2_128THS[j]
            .to_bits()
            .wrapping_add(((m + 1) as u64) << 52),
    );
    scale * p
}

/// A number as a person reads it: plain between 1e-4 and 1e15, in
/// exponent form outside (1e300 is not 301 digits).
pub fn readable(value: f64) -> String {
    let size = value.abs();
    if value == 0.0 || !value.is_finite() || (1e-4..1e15).contains(&size) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between two positive finite numbers.
    fn ulps(a: f64, b: f64) -> u64 {
        a.to_bits().abs_diff(b.to_bits())
    }

    #[test]
    fn exp_is_within_one_ulp_of_the_c_library() {
        // a dense sweep over the whole normal range plus the kernel's range
        let mut worst = 0;
        let n = 400_000;
        for i in 0..=n {
            let x = EXP_MIN_ARGUMENT + (EXP_MAX_ARGUMENT - EXP_MIN_ARGUMENT) * i as f64 / n as f64;
            worst = worst.max(ulps(exp(x), x.exp()));
        }
        for i in 0..=n {
            let x = -30.0 * i as f64 / n as f64;
            worst = worst.max(ulps(exp(x), x.exp()));
        }
        // the C library is itself within 1 ulp, so two such differ by <= 2
        assert!(worst <= 2, "worst difference {worst} ulp");
    }

    #[test]
    fn ln2_split_is_fdlibms() {
        assert!(ulps(LN2_HI + LN2_LO, std::f64::consts::LN_2) <= 1);
        assert_eq!(
            LN2_HI.to_bits() & ((1 << 21) - 1),
            0,
            "21 trailing zero bits"
        );
    }

    #[test]
    fn the_nonpositive_exp_is_exp() {
        for i in 0..=100_000 {
            let x = -750.0 * (i as f64 / 100_000.0).powi(3);
            assert_eq!(exp_nonpositive(x).to_bits(), exp(x).to_bits(), "{x}");
        }
        assert_eq!(exp_nonpositive(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp_nonpositive(-0.0), 1.0);
    }

    #[test]
    fn the_fused_exp_is_within_its_bound() {
        let relative = |x: f64| (exp_fused_in_range(Scalar, x) / x.exp() - 1.0).abs();
        let mut worst = 0.0f64;
        let n = 400_000;
        for i in 0..=n {
            worst = worst.max(relative(EXP_MIN_ARGUMENT * i as f64 / n as f64));
            worst = worst.max(relative(-30.0 * i as f64 / n as f64));
        }
        // the ends of the reduced range, |r| = ln2 / 2, where the
        // remainder is largest
        for k in 0..1021 {
            let x = -(k as f64 + 0.5) * std::f64::consts::LN_2;
            for x in [x, x * (1.0 + 1e-15), x * (1.0 - 1e-15)] {
                worst = worst.max(relative(x.max(EXP_MIN_ARGUMENT)));
            }
        }
        // the C library is within 1 ulp (2.2e-16) of e^x: inside the room
        assert!(worst <= EXP_FUSED_ERROR, "worst {worst:e}");
        // and the bound is the polynomial's, not loose (it widens the
        // selection's bounds)
        assert!(worst > EXP_FUSED_ERROR / 4.0, "worst {worst:e}");
        let fused = |x| exp_fused_nonpositive_in(Scalar, x);
        assert_eq!(fused(f64::NEG_INFINITY), 0.0);
        assert_eq!(fused(-800.0), 0.0);
        assert!(fused(EXP_MIN_ARGUMENT).is_normal());
        assert!((fused(0.0) - 1.0).abs() <= EXP_FUSED_ERROR);
    }

    #[test]
    fn exp_special_values() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-0.0), 1.0);
        assert!(ulps(exp(1.0), std::f64::consts::E) <= 1);
        assert_eq!(exp(-800.0), 0.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(710.0), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        assert!(exp(EXP_MIN_ARGUMENT) > 0.0 && exp(EXP_MIN_ARGUMENT).is_normal());
        assert!(exp(EXP_MAX_ARGUMENT).is_finite());
    }

    #[test]
    fn unit_scale_is_a_power_of_two_near_one_over_x() {
        for x in [1.0, 3.0, 0.75, 1e300, 1e-300, 1e-290, -8.0] {
            let s = unit_scale(x);
            let scaled = (x * s).abs();
            assert!((1.0..2.0).contains(&scaled), "{x}: {scaled}");
            assert_eq!(s, 2f64.powi(-binary_exponent(x)));
            assert_eq!(s.to_bits() & ((1u64 << 52) - 1), 0, "a power of two");
        }
        assert_eq!(binary_exponent(5e-324), -1000, "clamped");
        assert_eq!(binary_exponent(2e-310), -1000, "clamped");
        assert_eq!(unit_scale(0.0), 1.0);
        assert_eq!(unit_scale(f64::NAN), 1.0);
        for n in -1022..=1023 {
            assert_eq!(power_of_two(n), 2f64.powi(n), "{n}");
        }
    }

    #[test]
    fn tanh_is_within_three_ulp_of_musls() {
        let mut worst = 0;
        for i in 0..=200_000 {
            let x = 25.0 * i as f64 / 200_000.0;
            worst = worst.max(ulps(tanh(x), libm::tanh(x)));
            assert_eq!(tanh(-x), -tanh(x));
        }
        assert!(worst <= 3, "worst difference {worst} ulp");
        assert_eq!(tanh(TANH_ONE), 1.0);
        assert_eq!(libm::tanh(TANH_ONE), 1.0, "tanh is 1 in f64 from here on");
        assert!(tanh(f64::NAN).is_nan());
    }

    #[test]
    fn the_tanh_tail_needs_few_digits() {
        // 1 - 2E with the short exponential is within 1 ulp of musl's
        // tanh and of the exp formula it replaces over [10, 19.1)
        let mut worst = (0, 0);
        let n = 400_000;
        for i in 0..n {
            let x = TANH_TAIL + (TANH_ONE - TANH_TAIL) * i as f64 / n as f64;
            let exp_formula = 1.0 - 2.0 / (exp(2.0 * x) + 1.0);
            worst.0 = worst.0.max(ulps(tanh(x), libm::tanh(x)));
            worst.1 = worst.1.max(ulps(tanh(x), exp_formula));
        }
        assert!(
            worst.0 <= 1 && worst.1 <= 1,
            "worst difference {worst:?} ulp"
        );
    }

    #[test]
    fn the_tail_table_is_two_to_the_128ths() {
        // within 1 ulp of musl's exp2 (which is not always correctly
        // rounded; the table is, from 200-bit arithmetic)
        for (j, v) in POW2_128THS.iter().enumerate() {
            assert!(ulps(*v, libm::exp2(j as f64 / 128.0)) <= 1, "entry {j}");
        }
        assert_eq!(POW2_128THS[0], 1.0);
        assert_eq!(POW2_128THS[64], std::f64::consts::SQRT_2);
    }

    #[test]
    fn tanh_of_scaled_roots_is_tanh() {
        // outside the tail the same bits, inside within 1 ulp; both edges
        // in the tail or not, k of the valve and others
        let roots = [
            0.0, 0.3, 0.55, 3.0, 9.999, 10.0, 12.5, 14.0, 17.3, 19.0999, 19.1, 40.0,
        ];
        let mut tail_pairs = 0;
        for k in [1.0, 0.37, 2.9e-3, 1e3] {
            for a in roots {
                for b in roots {
                    let (s1, s2) = (a / k, b / k);
                    let (t1, t2) = tanh_of_scaled_roots(k, (s1 * s1, s1), (s2 * s2, s2));
                    let (x, y) = (k * s1, k * s2);
                    let both_tail = [x, y].iter().all(|v| (TANH_TAIL..TANH_ONE).contains(v));
                    if both_tail {
                        tail_pairs += 1;
                        assert!(
                            ulps(t1, tanh(x)) <= 1 && ulps(t2, tanh(y)) <= 1,
                            "{k} {a} {b}"
                        );
                    } else {
                        assert_eq!(
                            (t1.to_bits(), t2.to_bits()),
                            (tanh(x).to_bits(), tanh(y).to_bits())
                        );
                    }
                }
            }
        }
        assert!(tail_pairs > 50, "{tail_pairs}");
        // the valve's common case, densely: within 1 ulp of musl's tanh
        let k = 0.37;
        let mut worst = 0;
        for i in 0..100_000 {
            let s = (TANH_TAIL + (TANH_ONE - TANH_TAIL) * i as f64 / 100_000.0) / k;
            let (t, _) = tanh_of_scaled_roots(k, (s * s, s), (s * s, s));
            worst = worst.max(ulps(t, libm::tanh(k * s)));
        }
        assert!(worst <= 1, "worst difference {worst} ulp");
    }

    #[test]
    fn normal_quantiles() {
        // scipy.stats.norm.ppf
        for (p, want) in [
            (0.5, 0.0),
            (0.9, 1.2815515655446004),
            (0.999, 3.090232306167813),
            (1e-3, -3.090232306167813),
            (0.975, 1.959963984540054),
            (1e-9, -5.997807015007686),
        ] {
            let got = normal_quantile(p);
            assert!(
                (got - want).abs() <= 1e-14 * want.abs().max(1.0),
                "{p}: {got} {want}"
            );
        }
        assert!(normal_quantile(0.0).is_nan() && normal_quantile(1.0).is_nan());
    }

    #[test]
    fn exp_of_ln_half_is_a_half() {
        // the RBF width is defined by exp(-(b spread)^2) = 0.5
        let x = 0.5f64.ln();
        assert!(ulps(exp(x), 0.5) <= 1);
    }
}
