"""Property tests of the Python API with random shapes, dtypes and values.

Every call either returns finite results in range, or raises an
``hsa.HsaError``; anything else (another exception, NaN or inf in a result,
a value out of range) fails. The ranges checked:

* burg: len(phi) == order, phi finite, noise variance finite and >= 0,
  |reflection coefficient| <= 1; power-of-two scaling leaves phi unchanged;
* aic / aic_order: AIC finite, order in 1..max_order and at the AIC minimum;
* confidence_value: CV in [0, 1], same shape as d, 1 at d = 0;
* MahalanobisSpace: MD finite and >= 0, contributions finite and summing to MD;
* RBFNetwork: predictions finite, MSE history finite and >= 0, at most
  max_neurons distinct picks that are rows of X;
* Assessor.assess: one spot per window; an assessed spot has a finite MD >= 0
  and a CV in [0, 1]; other spots NaN; bad_samples counts the unusable
  samples of its window (non-finite r, or y * output_scale not finite) and
  a spot is invalid exactly when it has some;
  strict=True raises DataError exactly when a sample is non-finite (or a
  position overflows in output units, y * output_scale);
* Stream.push_many: the same spots however the samples are chunked, equal to
  Assessor.assess on the same samples;
* simulate: duration / sample_time samples, finite arrays, t on the grid.

Deterministic (derandomize=True, no example database) and small so the
file runs in well under a minute.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import hypothesis  # noqa: E402
from hypothesis import HealthCheck, assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402

import hsa  # noqa: E402

HsaError = hsa.HsaError


def fast(max_examples):
    return settings(
        derandomize=True,
        database=None,
        max_examples=max_examples,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
    )


def finite(*arrays):
    return all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays)


# ---------------------------------------------------------------- strategies

DTYPES = [np.float64, np.float32, np.float16, np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint64]


@st.composite
def scaled_series(draw, min_size=0, max_size=120, allow_bad=True):
    """A float64 series of O(1) values times 10**e (e from -310 to 308), with
    now and then a NaN, an inf, a run of zeros or a repeated value."""
    n = draw(st.integers(min_size, max_size))
    base = draw(hnp.arrays(np.float64, n, elements=st.floats(-1.0, 1.0, allow_nan=False)))
    exponent = draw(st.integers(-310, 308))
    with np.errstate(all="ignore"):
        x = base * 10.0**exponent
    if n and allow_bad and draw(st.booleans()):
        kind = draw(st.sampled_from(["nan", "inf", "zeros", "constant", "huge"]))
        i = draw(st.integers(0, n - 1))
        if kind == "nan":
            x[i] = np.nan
        elif kind == "inf":
            x[i] = -np.inf
        elif kind == "zeros":
            x[i:] = 0.0
        elif kind == "constant":
            x[:] = x[i]
        else:
            x[i] = 1.7e308
    return x


any_array = hnp.arrays(
    dtype=st.sampled_from(DTYPES),
    shape=hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=60),
)


# ------------------------------------------------------------------- burg


def check_burg(x, order, demean):
    try:
        phi, variance = hsa.burg(x, order, demean=demean)
    except HsaError:
        return None
    assert phi.shape == (order,)
    assert finite(phi), phi
    assert np.isfinite(variance) and variance >= 0.0, variance
    return phi


@fast(300)
@given(x=scaled_series(), order=st.integers(0, 10), demean=st.booleans())
def test_burg_scaled_series(x, order, demean):
    check_burg(x, order, demean)
    try:
        k = hsa.reflection_coefficients(x, order)
    except HsaError:
        return
    assert k.shape == (order,) and finite(k) and np.all(np.abs(k) <= 1.0), k


@fast(200)
@given(x=any_array, order=st.integers(0, 6), demean=st.booleans())
def test_burg_any_dtype_and_shape(x, order, demean):
    phi = check_burg(x, order, demean)
    if phi is not None:
        assert x.ndim == 1, "a non-1-D array was accepted"


@fast(80)
@given(x=scaled_series(min_size=20, allow_bad=False), order=st.integers(1, 6), e=st.integers(-200, 200))
def test_burg_power_of_two_scaling_leaves_phi(x, order, e):
    assume(np.all(np.abs(x[np.nonzero(x)]) > 1e-290) if np.any(x) else False)  # no subnormal inputs
    with np.errstate(over="ignore"):
        scaled = x * 2.0**e
    assume(np.all(np.isfinite(scaled)) and np.all(np.abs(scaled[np.nonzero(scaled)]) > 1e-290))
    try:
        phi = hsa.burg(x, order)[0]
        phi_scaled = hsa.burg(scaled, order)[0]
    except HsaError:
        return
    np.testing.assert_allclose(phi_scaled, phi, rtol=0, atol=1e-9)


@fast(200)
@given(x=scaled_series(), max_order=st.integers(0, 10))
def test_aic_order_in_range(x, max_order):
    try:
        values = hsa.aic(x, max_order)
        order = hsa.aic_order(x, max_order)
    except HsaError:
        return
    assert values.shape == (max_order,) and finite(values), values
    assert 1 <= order <= max_order and values[order - 1] == values.min()


# ------------------------------------------------------- confidence value


@fast(300)
@given(
    d=hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=8)),
    a=st.one_of(st.floats(), st.integers(-(10**20), 10**20)),
)
def test_confidence_value_in_range(d, a):
    try:
        cv = hsa.confidence_value(d, a)
    except HsaError:
        return
    cv = np.asarray(cv)
    assert cv.shape == d.shape
    assert np.all((cv >= 0.0) & (cv <= 1.0)), (d, a, cv)
    assert np.all(cv[d == 0] == 1.0)


@fast(60)
@given(d=hnp.arrays(np.float64, st.integers(0, 20)), level=st.floats())
def test_calibrate_shape_hits_its_level(d, level):
    try:
        a = hsa.calibrate_shape(d, level=level)
    except HsaError:
        return
    assert np.isfinite(a) and a >= 0.0
    assert abs(hsa.confidence_value(float(np.median(d)), a) - level) < 1e-9


# ------------------------------------------------------- Mahalanobis space


@st.composite
def reference_spots(draw):
    k = draw(st.integers(1, 4))
    n = draw(st.integers(1, 40))
    base = draw(hnp.arrays(np.float64, (n, k), elements=st.floats(-1.0, 1.0, allow_nan=False)))
    exponent = draw(st.integers(-250, 250))
    m = draw(st.integers(1, 5))
    if draw(st.booleans()):
        spots = draw(hnp.arrays(np.float64, (m, k), elements=st.floats(-3.0, 3.0))) * 10.0**exponent
    else:  # any finite spot, however far from the reference
        spots = draw(hnp.arrays(np.float64, (m, k), elements=st.floats(allow_nan=False, allow_infinity=False)))
    return base * 10.0**exponent, spots


@fast(250)
@given(data=reference_spots())
def test_mahalanobis_distance_is_a_distance(data):
    F, G = data
    try:
        space = hsa.MahalanobisSpace().fit(F)
        md = space.distance(G)
        terms = space.contributions(G)
    except HsaError:
        return
    assert md.shape == (len(G),) and terms.shape == G.shape
    assert finite(md) and np.all(md >= 0.0), md
    assert finite(terms)
    np.testing.assert_allclose(terms.sum(axis=1), md, rtol=1e-6, atol=1e-9 * max(1.0, float(np.max(md, initial=0))))


# -------------------------------------------------------------- RBFNetwork


@st.composite
def rbf_problem(draw):
    n = draw(st.integers(1, 25))
    d = draw(st.integers(1, 3))
    scale = 10.0 ** draw(st.integers(-150, 150))
    X = draw(hnp.arrays(np.float64, (n, d), elements=st.floats(-1.0, 1.0))) * scale
    t = draw(hnp.arrays(np.float64, n, elements=st.floats(-1e3, 1e3)))
    spread = draw(st.floats(1e-3, 1e3)) * scale
    return X, t, spread


@fast(150)
@given(problem=rbf_problem(), max_neurons=st.integers(1, 10), goal=st.sampled_from([0.0, 1e-6, 1.0]),
       metric=st.sampled_from(["mse", "sse"]))
def test_rbf_small_fit(problem, max_neurons, goal, metric):
    X, t, spread = problem
    try:
        net = hsa.RBFNetwork(goal=goal, spread=spread, max_neurons=max_neurons, goal_metric=metric).fit(X, t)
        y = net.predict(X)
    except HsaError:
        return
    assert y.shape == t.shape and finite(y), y
    assert finite(net.mse_history_) and np.all(net.mse_history_ >= 0)
    picks = net.selected_
    assert 1 <= len(picks) <= max_neurons and len(set(picks)) == len(picks)
    assert all(0 <= j < len(X) for j in picks)


# --------------------------------------------------------- Assessor, Stream


@functools.lru_cache(maxsize=1)
def fitted():
    train = hsa.simulate("normal", duration=60.0, noise_std=2e-4, seed=1)
    test = hsa.simulate("leakage", duration=30.0, noise_std=2e-4, seed=2)
    return hsa.Assessor().fit(train.r, train.y), test


def span(x):
    finite = x[np.isfinite(x)]
    return float(finite.max() - finite.min()) if finite.size else 0.0


@functools.lru_cache(maxsize=1)
def training_spans():
    train = hsa.simulate("normal", duration=60.0, noise_std=2e-4, seed=1)
    return span(train.r), span(train.y)


def in_another_unit(r, y):
    """Whether the run spans more than 100 times the training run (r or
    y), or r less than 1/100 (README: such a run is an error naming
    --units); a still command or position is not compared."""
    train_r, train_y = training_spans()
    ratios = [(span(r) / train_r, True), (span(y) / train_y, False)]
    return any(q > 0 and (q > 100 or (low and q < 0.01)) for q, low in ratios)


@st.composite
def assess_input(draw):
    """A stretch of the test run, perhaps rescaled, with some samples made
    NaN, inf or huge; or plain random values."""
    _, run = fitted()
    if draw(st.integers(0, 4)) == 0:
        n = draw(st.integers(0, 300))
        r = draw(hnp.arrays(np.float64, n))
        y = draw(hnp.arrays(np.float64, n))
        return r, y
    start = draw(st.integers(0, 150))
    n = draw(st.integers(0, len(run.r) - start))
    r, y = run.r[start : start + n].copy(), run.y[start : start + n].copy()
    if draw(st.booleans()):
        y = y * 10.0 ** draw(st.integers(-300, 300))
    for _ in range(draw(st.integers(0, 4))):
        if n:
            i = draw(st.integers(0, n - 1))
            target = r if draw(st.booleans()) else y
            target[i] = draw(st.sampled_from([np.nan, np.inf, -np.inf, 1e300, -1e306, 0.0]))
    return r, y


@fast(120)
@given(data=assess_input())
def test_assess_spots_in_range(data):
    r, y = data
    assessor, _ = fitted()
    window = assessor.window
    try:
        result = assessor.assess(r, y)
    except HsaError as err:
        assert len(r) < window or (in_another_unit(r, y) and "--units" in str(err)), \
            f"assess raised on a run with at least one spot: {err}"
        return
    assert not in_another_unit(r, y), "a run in another unit was assessed"
    n = len(r) // window
    assert len(result.cv) == len(result.md) == len(result.status) == len(result.bad_samples) == n
    with np.errstate(over="ignore", invalid="ignore"):  # a position that overflows in output units is bad too
        bad = ~(np.isfinite(r) & np.isfinite(y * assessor.output_scale))
    for i in range(n):
        count = int(bad[i * window : (i + 1) * window].sum())
        assert result.bad_samples[i] == count
        assert (result.status[i] == "invalid") == (count > 0)
        if result.status[i] == "assessed":
            assert np.isfinite(result.md[i]) and result.md[i] >= 0, result.md[i]
            assert 0.0 <= result.cv[i] <= 1.0, result.cv[i]
            assert finite(result.features[i], result.contributions[i])
        else:
            assert result.status[i] in ("invalid", "degenerate", "standing")
            assert np.isnan(result.cv[i]) and np.isnan(result.md[i])
    try:
        strict = assessor.assess(r, y, strict=True)
    except hsa.DataError:
        return
    assert not bad.any(), "strict=True accepted a non-finite sample"
    np.testing.assert_array_equal(strict.cv, result.cv)


@fast(80)
@given(data=assess_input(), cuts=st.lists(st.integers(0, 400), max_size=6))
def test_stream_chunks_agree_with_assess(data, cuts):
    r, y = data
    assessor, _ = fitted()
    whole = assessor.stream().push_many(r, y)
    stream, pieces = assessor.stream(), []
    bounds = [0, *sorted(c for c in cuts if c <= len(r)), len(r)]
    for a, b in zip(bounds, bounds[1:]):
        pieces += stream.push_many(r[a:b], y[a:b])
    key = lambda spots: [(s.index, s.status, s.bad_samples, s.md, s.cv) for s in spots]  # noqa: E731
    np.testing.assert_equal(key(pieces), key(whole))
    if len(r) <= 120:
        one = assessor.stream()
        singles = [spot for a, b in zip(r, y) if (spot := one.push(float(a), float(b))) is not None]
        np.testing.assert_equal(key(singles), key(whole))
    for s in whole:
        assert s.status in ("assessed", "invalid", "degenerate", "standing")
        if s.status == "assessed":
            assert np.isfinite(s.md) and s.md >= 0 and 0.0 <= s.cv <= 1.0
    if len(r) >= assessor.window and not in_another_unit(r, y):
        batch = assessor.assess(r, y)
        assert [s.status for s in whole] == list(batch.status)
        np.testing.assert_array_equal([s.cv for s in whole], batch.cv)


# ---------------------------------------------------------------- simulate

SCALABLE = ["supply_pressure", "bulk_modulus", "rated_flow", "mass", "viscous_friction", "coulomb_friction",
            "stiction", "clearance", "amplifier_gain", "sensor_gain", "valve_natural_frequency", "valve_damping"]


@fast(50)
@given(
    samples=st.integers(1, 30),
    dt=st.sampled_from([1e-4, 5e-5, 2.5e-5, 1e-3, 1e-2, 0.1, 3e-5]),
    noise=st.one_of(st.just(0.0), st.floats(0.0, 1e-2), st.sampled_from([1e300, -1.0])),
    seed=st.integers(0, 2**64 - 1),
    changes=st.dictionaries(st.sampled_from(SCALABLE), st.floats(-3.0, 3.0), max_size=3),
    scenario=st.sampled_from([None, *hsa.SCENARIOS]),
    start_steps=st.integers(0, 2**20),
)
def test_simulate_short_runs(samples, dt, noise, seed, changes, scenario, start_steps):
    defaults = hsa.PlantParams()
    try:
        params = hsa.PlantParams(**{k: getattr(defaults, k) * 10.0**v for k, v in changes.items()})
        run = hsa.simulate(
            scenario, duration=samples * 0.1, dt=dt, noise_std=noise, seed=seed, params=params,
            start_time=start_steps * dt,
        )
    except HsaError:
        return
    assert len(run) == samples
    for name in ("t", "r", "y", "x", "force", "current", "final_state"):
        assert finite(getattr(run, name)), f"{name} is not finite"
    assert np.all(np.diff(run.t) > 0)
    np.testing.assert_allclose(run.t[0], start_steps * dt, rtol=1e-12)
