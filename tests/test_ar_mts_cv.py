"""Burg AR and AIC (spec method.md §4), the Mahalanobis space (§5) and the
confidence value (§6) against statsmodels, spectrum, scipy, numpy and the
independent NumPy reference ``reference.method``. No expected value here
comes from hsa's own output."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy.signal import lfilter
from scipy.spatial.distance import mahalanobis as scipy_mahalanobis

import spectrum
from statsmodels.regression.linear_model import burg as sm_burg

import hsa
from reference import method as ref


def ar_series(phi, N, seed, scale=1.0, offset=0.0, burn=500):
    """x_t = sum phi_i x_{t-i} + scale * e_t (scipy's lfilter), plus offset."""
    e = scale * np.random.default_rng(seed).standard_normal(N + burn)
    return lfilter([1.0], np.r_[1.0, -np.asarray(phi, dtype=float)], e)[burn:] + offset


# (N, p): the paper's 50-sample window, a long series, a high order, short
# series down to the shortest allowed (N = p + 1)
BURG_CASES = [(50, 3), (1000, 3), (200, 8), (50, 1), (7, 3), (4, 3)]


def burg_series(N, p):
    # nonzero mean on purpose: arburg does not remove it
    return ar_series([0.6, -0.3, 0.2], N, seed=100 * N + p, offset=0.3)


def scale_of(v):
    return np.max(np.abs(v))


# ---------------------------------------------------------------------------
# Burg
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("N, p", BURG_CASES)
def test_burg_matches_statsmodels_coefficients(N, p):
    x = burg_series(N, p)
    phi, _ = hsa.burg(x, order=p, demean=False)
    expected, _sigma2 = sm_burg(x, p, demean=False)  # same sign: x_t = sum phi_i x_{t-i}
    # (statsmodels' sigma2 normalizes differently; variance is checked against spectrum)
    np.testing.assert_allclose(phi, expected, rtol=0, atol=1e-12 * max(1.0, scale_of(expected)))


@pytest.mark.parametrize("N, p", BURG_CASES)
def test_burg_matches_spectrum_arburg(N, p):
    x = burg_series(N, p)
    phi, variance = hsa.burg(x, order=p)
    A, P, K = spectrum.arburg(x, p)  # A = a_1..a_p of [1, a_1..a_p]
    np.testing.assert_allclose(phi, -np.real(A), rtol=0, atol=1e-12 * max(1.0, scale_of(A)))
    assert variance == pytest.approx(float(P), rel=1e-12)
    k = hsa.reflection_coefficients(x, p)
    np.testing.assert_allclose(k, np.real(K), rtol=0, atol=1e-12)


@pytest.mark.parametrize("N, p", BURG_CASES)
def test_burg_matches_reference(N, p):
    x = burg_series(N, p)
    phi, variance = hsa.burg(x, order=p)
    ref_phi, ref_variance = ref.burg(x, p)
    assert isinstance(phi, np.ndarray) and phi.shape == (p,)
    assert isinstance(variance, float)
    np.testing.assert_allclose(phi, ref_phi, rtol=0, atol=1e-12 * max(1.0, scale_of(ref_phi)))
    assert variance == pytest.approx(ref_variance, rel=1e-12)
    k = hsa.reflection_coefficients(x, p)
    assert isinstance(k, np.ndarray) and k.shape == (p,)
    np.testing.assert_allclose(k, ref.burg_reflection(x, p), rtol=0, atol=1e-12)


def test_burg_sign_convention_and_variance_identity():
    x = ar_series([0.9], 2000, seed=5)
    (phi1,), _ = hsa.burg(x, order=1)
    (k1,) = hsa.reflection_coefficients(x, 1)
    assert phi1 == pytest.approx(0.9, abs=0.03)  # x_t = phi x_{t-1} + a_t, phi > 0
    assert k1 < 0 and phi1 == pytest.approx(-k1, rel=1e-14)  # MATLAB's sign
    # arburg's noise variance: E_p = (x'x / N) prod(1 - k_m^2)
    for p in (1, 3, 6):
        _, variance = hsa.burg(x, order=p)
        k = hsa.reflection_coefficients(x, p)
        assert variance == pytest.approx((x @ x / x.size) * np.prod(1 - k ** 2), rel=1e-12)
    # the order-p fit's coefficients follow from its reflection coefficients
    # (Levinson step a <- [a, 0] + k [0, flip(a)], a = [1, -phi])
    k = hsa.reflection_coefficients(x, 4)
    a = np.array([1.0])
    for km in k:
        a = np.r_[a, 0.0] + km * np.r_[0.0, a[::-1]]
    np.testing.assert_allclose(hsa.burg(x, order=4)[0], -a[1:], rtol=0, atol=1e-12)


def test_burg_on_matlabs_documented_arburg_example():
    """MATLAB's arburg page: A = [1 -2.7607 3.8106 -2.6535 0.9238];
    y = filter(1, A, 0.2*randn(1024, 1)); arburg(y, 4) gives
    [1 -2.7743 3.8408 -2.6843 0.9360]. MATLAB's randn stream cannot be
    reproduced here, so this is the same experiment with numpy noise: the
    polynomial [1, -phi] must recover A to sampling accuracy (across 50 noise
    seeds the largest coefficient error was 0.018 at the median, 0.11 at
    worst; MATLAB's own was 0.031) and the variance must be near 0.2^2."""
    A_true = np.array([1.0, -2.7607, 3.8106, -2.6535, 0.9238])
    A_matlab = np.array([1.0, -2.7743, 3.8408, -2.6843, 0.9360])
    y = ar_series(-A_true[1:], 1024, seed=0, scale=0.2, burn=2000)
    phi, variance = hsa.burg(y, order=4)
    A_est = np.r_[1.0, -phi]
    assert np.max(np.abs(A_est - A_true)) < 0.05
    assert np.max(np.abs(A_est - A_matlab)) < 0.08
    assert variance == pytest.approx(0.04, rel=0.1)
    np.testing.assert_allclose(phi, ref.burg(y, 4)[0], rtol=0, atol=1e-10)


def test_demean():
    x = burg_series(50, 3) + 5.0
    phi, variance = hsa.burg(x, order=3, demean=True)
    phi0, variance0 = hsa.burg(x - x.mean(), order=3)
    np.testing.assert_allclose(phi, phi0, rtol=0, atol=1e-12)
    assert variance == pytest.approx(variance0, rel=1e-12)
    np.testing.assert_allclose(phi, sm_burg(x, 3, demean=True)[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(phi, ref.burg(x, 3, demean=True)[0], rtol=0, atol=1e-12)
    # and demean=False really keeps the mean
    assert np.max(np.abs(hsa.burg(x, order=3, demean=False)[0] - phi)) > 1e-3


def test_burg_accepts_lists_and_series():
    x = burg_series(50, 3)
    phi, variance = hsa.burg(x, order=3)
    for other in (x.tolist(), pd.Series(x)):
        phi2, variance2 = hsa.burg(other, order=3)
        np.testing.assert_array_equal(phi2, phi)
        assert variance2 == variance


# ---------------------------------------------------------------------------
# AIC
# ---------------------------------------------------------------------------

def test_aic_matches_reference_and_definition():
    x = ar_series([0.5, -0.2, 0.3], 500, seed=3, offset=0.1)
    got = hsa.aic(x, max_order=10)
    assert isinstance(got, np.ndarray) and got.shape == (10,)
    np.testing.assert_allclose(got, ref.aic(x, 10), rtol=1e-12, atol=1e-9)
    # AIC(n) = N ln sigma^2(n) + 2n with sigma^2 the Burg variance of order n
    by_definition = [x.size * math.log(hsa.burg(x, order=n)[1]) + 2 * n for n in range(1, 11)]
    np.testing.assert_allclose(got, by_definition, rtol=1e-12, atol=1e-9)
    assert len(hsa.aic(x, max_order=4)) == 4


def test_aic_order_picks_three_on_an_ar3_series():
    """Poles 0.8 and 0.6 exp(+-2 pi i / 3). AIC is not a consistent
    criterion: on this model it picks 3 for 78 of 100 noise seeds (it never
    underfits: AIC(2) is more than 100 above AIC(3)); seed 0 is one of them,
    by a margin of 1.9 over order 4."""
    poly = np.real(np.poly([0.8, 0.6 * np.exp(2j * np.pi / 3), 0.6 * np.exp(-2j * np.pi / 3)]))
    x = ar_series(-poly[1:], 2000, seed=0)
    assert hsa.aic_order(x, max_order=10) == 3
    assert ref.aic_order(x, 10) == 3
    values = hsa.aic(x, max_order=10)
    assert int(np.argmin(values)) + 1 == 3
    assert values[1] - values[2] > 100  # order 2 is far worse
    assert isinstance(hsa.aic_order(x, max_order=10), int)
    # a white-noise series has order 1 (the smallest offered)
    noise = np.random.default_rng(1).standard_normal(2000)
    assert hsa.aic_order(noise, max_order=10) == ref.aic_order(noise, 10)


# ---------------------------------------------------------------------------
# Mahalanobis space
# ---------------------------------------------------------------------------

def features(n=120, k=3, seed=20240611):
    """Correlated features of very different scales and offsets."""
    rng = np.random.default_rng(seed)
    L = np.array([[1.0, 0.0, 0.0], [0.6, 0.8, 0.0], [-0.3, 0.2, 0.9]])[:k, :k]
    scales = np.array([0.1, 2.0, 0.01])[:k]
    offsets = np.array([0.5, -1.0, 3.0])[:k]
    return rng.standard_normal((n, k)) @ L.T * scales + offsets


def scipy_md(F_ref, F):
    VI = np.linalg.inv(np.cov(F_ref.T))
    mean = F_ref.mean(axis=0)
    k = F_ref.shape[1]
    return np.array([scipy_mahalanobis(f, mean, VI) ** 2 / k for f in F])


def test_mahalanobis_matches_scipy():
    F = features()
    ms = hsa.MahalanobisSpace().fit(F)
    np.testing.assert_allclose(ms.distance(F), scipy_md(F, F), rtol=1e-10, atol=1e-13)
    F_new = np.random.default_rng(2).standard_normal((10, 3)) * 3
    d_new = ms.distance(F_new)
    assert isinstance(d_new, np.ndarray) and d_new.shape == (10,)
    np.testing.assert_allclose(d_new, scipy_md(F, F_new), rtol=1e-10)
    np.testing.assert_allclose(d_new, ref.mahalanobis_distance(ref.mahalanobis_fit(F), F_new),
                               rtol=1e-10)


def test_fit_returns_the_space_and_its_statistics():
    F = features()
    ms = hsa.MahalanobisSpace()
    assert ms.fit(F) is ms
    assert ms.n_features_in_ == 3
    np.testing.assert_allclose(ms.mean_, F.mean(axis=0), rtol=1e-13)
    np.testing.assert_allclose(ms.std_, F.std(axis=0, ddof=1), rtol=1e-13)
    np.testing.assert_allclose(ms.correlation_, np.corrcoef(F.T), rtol=0, atol=1e-13)
    assert ms.correlation_.shape == (3, 3)


@pytest.mark.parametrize("n, k", [(120, 3), (10, 3), (4, 3), (50, 1), (30, 2)])
def test_mean_distance_on_the_reference_spots_is_n_minus_1_over_n(n, k):
    F = features(n, k, seed=n + k)
    d = hsa.MahalanobisSpace().fit(F).distance(F)
    assert abs(d.mean() - (n - 1) / n) < 1e-12


def test_one_feature_distance_is_the_squared_z_score():
    F = features(50, 1)
    z = (F[:, 0] - F[:, 0].mean()) / F[:, 0].std(ddof=1)
    np.testing.assert_allclose(hsa.MahalanobisSpace().fit(F).distance(F), z ** 2, rtol=1e-12)


def test_contributions_sum_to_the_distance():
    F = features()
    ms = hsa.MahalanobisSpace().fit(F)
    F_new = np.random.default_rng(3).standard_normal((15, 3)) * 2
    for G in (F, F_new):
        terms = ms.contributions(G)
        assert terms.shape == (len(G), 3)
        np.testing.assert_allclose(terms.sum(axis=1), ms.distance(G), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(terms, ref.mahalanobis_terms(ref.mahalanobis_fit(F), G),
                                   rtol=1e-10, atol=1e-12)


# ---------------------------------------------------------------------------
# confidence value
# ---------------------------------------------------------------------------

SHAPES = [0.0, 0.3, 1.0, 3.7, 20.0]


@pytest.mark.parametrize("a", SHAPES)
def test_cv_is_one_at_zero_and_half_at_sqrt_1_plus_a2(a):
    assert hsa.confidence_value(0.0, a) == pytest.approx(1.0, abs=1e-15)
    assert hsa.confidence_value(math.sqrt(1 + a * a), a) == pytest.approx(0.5, abs=1e-13)


@pytest.mark.parametrize("a", SHAPES)
def test_cv_decreases_strictly_within_0_and_1(a):
    d = np.linspace(0.0, 100.0, 1001)
    cv = hsa.confidence_value(d, a)
    assert isinstance(cv, np.ndarray) and cv.shape == d.shape
    assert np.all(np.diff(cv) < 0)
    assert np.all((cv >= 0) & (cv <= 1))
    far = hsa.confidence_value(np.array([1e3, 1e6, 1e12]), a)
    assert np.all((far >= 0) & (far <= 1)) and far[-1] < 1e-9


def test_cv_matches_reference_and_types():
    d = np.r_[0.0, np.geomspace(1e-6, 1e4, 60)]
    for a in SHAPES:
        np.testing.assert_allclose(hsa.confidence_value(d, a), ref.confidence_value(d, a),
                                   rtol=1e-12, atol=1e-14)
    value = hsa.confidence_value(0.8, 2.0)
    assert isinstance(value, float)
    assert value == pytest.approx(float(ref.confidence_value(0.8, 2.0)), rel=1e-12)


@pytest.mark.parametrize("level", [0.9, 0.7])
def test_calibrate_shape(level):
    F = features()
    d = hsa.MahalanobisSpace().fit(F).distance(F)  # 120 spots: an even count
    a = hsa.calibrate_shape(d, level=level)
    assert isinstance(a, float) and a >= 0
    expected = ref.calibrate_shape(scipy_md(F, F), level)
    assert a == pytest.approx(expected, rel=1e-9)
    assert float(ref.confidence_value(np.median(d), a)) == pytest.approx(level, abs=1e-12)
    assert hsa.confidence_value(float(np.median(d)), a) == pytest.approx(level, abs=1e-12)


def test_calibrate_shape_default_level_is_0_9():
    d = hsa.MahalanobisSpace().fit(features()).distance(features())
    assert hsa.calibrate_shape(d) == pytest.approx(hsa.calibrate_shape(d, level=0.9), rel=1e-15)


# ---------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------

def assert_hsa_error(info):
    assert isinstance(info.value, hsa.HsaError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "fn", [lambda x, p: hsa.burg(x, order=p), lambda x, p: hsa.reflection_coefficients(x, p)],
    ids=["burg", "reflection_coefficients"],
)
@pytest.mark.parametrize("N, p", [(3, 3), (1, 1), (8, 8)])
def test_too_short_series_is_a_data_error(fn, N, p):
    x = np.random.default_rng(N).standard_normal(N)
    with pytest.raises(hsa.DataError, match=r"(?i)short|samples|length|order") as info:
        fn(x, p)
    assert_hsa_error(info)


def test_zero_energy_window_is_a_data_error():
    with pytest.raises(hsa.DataError, match=r"(?i)zero|energy") as info:
        hsa.burg(np.zeros(50), order=3)
    assert_hsa_error(info)


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_non_finite_burg_input_is_a_data_error(value):
    x = burg_series(50, 3)
    x[20] = value
    with pytest.raises(hsa.DataError, match=r"(?i)nan|non-finite|finite|inf"):
        hsa.burg(x, order=3)
    with pytest.raises(hsa.DataError, match=r"(?i)nan|non-finite|finite|inf"):
        hsa.aic(x, max_order=5)


@pytest.mark.parametrize(
    "call, needle",
    [
        (lambda x: hsa.burg(x, order=0), "order"),
        (lambda x: hsa.reflection_coefficients(x, 0), "order"),
        (lambda x: hsa.aic(x, max_order=0), "order"),
        (lambda x: hsa.aic_order(x, max_order=0), "order"),
    ],
)
def test_bad_order_is_a_parameter_error(call, needle):
    with pytest.raises(hsa.ParameterError, match=needle):
        call(burg_series(50, 3))


def test_constant_feature_is_a_data_error():
    F = features()
    F[:, 1] = 0.25
    with pytest.raises(hsa.DataError, match=r"(?i)constant|feature 1|zero") as info:
        hsa.MahalanobisSpace().fit(F)
    assert_hsa_error(info)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_fewer_spots_than_features_plus_one_is_a_data_error(n):
    F = features(n, 3, seed=n)
    with pytest.raises(hsa.DataError, match=r"(?i)spots|too few|rows|samples"):
        hsa.MahalanobisSpace().fit(F)


def test_linearly_dependent_features_are_a_data_error():
    rng = np.random.default_rng(4)
    u = rng.standard_normal(30)
    F = np.c_[u, 2.0 * u + 1.0, rng.standard_normal(30)]
    with pytest.raises(hsa.DataError, match=r"(?i)singular|dependent|collinear|rank"):
        hsa.MahalanobisSpace().fit(F)


def test_non_finite_features_are_a_data_error():
    F = features()
    F[7, 2] = np.nan
    with pytest.raises(hsa.DataError, match=r"(?i)nan|non-finite|finite"):
        hsa.MahalanobisSpace().fit(F)


def test_distance_before_fit_is_not_fitted_error():
    for method in ("distance", "contributions"):
        with pytest.raises(hsa.NotFittedError, match=r"(?i)fit") as info:
            getattr(hsa.MahalanobisSpace(), method)(features())
        assert_hsa_error(info)


def test_distance_with_the_wrong_number_of_features_is_an_error():
    ms = hsa.MahalanobisSpace().fit(features())
    with pytest.raises(hsa.HsaError, match=r"(?i)feature|column|shape"):
        ms.distance(np.zeros((4, 2)))


def test_impossible_calibration_is_an_error():
    # median MD 0.02 < tan(0.05 pi) = 0.158: CV(median, a) > 0.9 for every a >= 0
    with pytest.raises(hsa.DataError, match=r"median training distance = 0.02 .* tan\(\(1 - 0.9\) pi/2\) = 0.158"):
        hsa.calibrate_shape([0.01, 0.02, 0.03])


def test_a_training_run_without_noise_is_a_clear_error_and_a_shape_fits_it():
    # a noise-free simulation: most spots alike, a few far; the median MD is
    # below 0.158 and no shape gives it CV 0.9 (it was a bare "numerical
    # failure"); with the shape given, or the run's noise, it fits
    run = hsa.simulate("normal", duration=300.0)
    with pytest.raises(hsa.DataError, match="a run without measurement noise"):
        hsa.Assessor().fit(run.r, run.y)
    assert hsa.Assessor(shape=1.0).fit(run.r, run.y).shape_ == 1.0
    noisy = hsa.simulate("normal", duration=300.0, noise_std=2e-4, seed=1)
    assert hsa.Assessor().fit(noisy.r, noisy.y).shape_ > 0


@pytest.mark.parametrize("level", [0.0, 1.0, 1.5])
def test_calibration_level_outside_0_1_is_a_parameter_error(level):
    with pytest.raises(hsa.ParameterError, match="level"):
        hsa.calibrate_shape([0.5, 1.0, 1.5], level=level)
