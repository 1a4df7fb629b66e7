"""hsa.Assessor, the whole method (spec method.md §2-7), against the
independent NumPy reference ``reference.pipeline`` (composed only of the
pieces in ``reference.method``).

Train on the normal run (seed 11) and assess the paper's four tests of
Table 12 (seeds 12..15), 600 s each with 2e-4 m of measurement noise.

Near-ties. Two correct implementations may split a near-tie of the RBF
selection the other way (tests/conformance.py checks that a split is one,
against the rounding bound hsa computes). On the reproduction's own
training run (seed 1) the threshold network's third pick is such a tie:
several candidates score within 2e-6 of each other, inside the rounding of
those scores, and the reference's BLAS decides it differently on different
CPUs. test_seed_1_knife_edge covers that run. When a network split a tie,
the assessment is compared with the tolerances that split was measured to
need (forcing the other candidate in the reference on seed 1): CV 2.1e-3,
MD 2.9e-2 relative, threshold 4.3e-6 mm after the threshold network's
third pick; CV 1.0e-2, MD 0.17 relative, residual 0.016 mm after the
observer's third pick. Expected values come from the reference, from the
spec's definitions or from numpy, never from hsa's own output.

Tolerances. The threshold network's design matrix has a condition number
near 4e10, so two correct least-squares solvers (numpy's SVD lstsq, LAPACK's
pivoted QR gelsy, Householder QR) already give thresholds 1e-8 mm apart, and
Burg on the nearly constant threshold windows (0.389 .. 0.397 mm) amplifies
that to AR coefficients 5e-5 apart. Measured between those solvers on these
very runs: threshold 2.6e-8 mm, CV 3.5e-5, MD 5e-4 relative, features
3.2e-4 of their standard deviation. Hence residual and threshold to 1e-7 mm,
CV to 1e-4, MD to 1e-3 relative, features to 1e-3 standard deviations; no
more is asked (spec issue note: the MD is only as good as the threshold).
"""

import json
import pickle
from types import SimpleNamespace

import numpy as np
import pytest

import hsa
from conformance import assert_mse_history, tie_split
from reference import method as ref
from reference import pipeline

TRAIN_SEED = 11
SCENARIO_SEEDS = {"normal": 12, "amplifier": 13, "sensor": 14, "leakage": 15}
DURATION, NOISE = 600.0, 2e-4
N_SAMPLES, N_SPOTS, ORDER = 6000, 120, 3

SIGNAL_ATOL = 1e-7   # mm, residual and threshold
CV_ATOL = 1e-4
MD_RTOL = 1e-3
FEATURE_TOL = 1e-3   # in standard deviations of the training features


class Tolerances(SimpleNamespace):
    """What the comparison with the reference allows."""


STRICT = Tolerances(residual=SIGNAL_ATOL, threshold=SIGNAL_ATOL, cv=CV_ATOL, md=MD_RTOL,
                    features=FEATURE_TOL)
# after a near-tie split the other way (measured on seed 1, see the docstring; x2 margin)
AFTER_THRESHOLD_TIE = Tolerances(residual=SIGNAL_ATOL, threshold=1e-5, cv=5e-3, md=6e-2, features=0.1)
AFTER_OBSERVER_TIE = Tolerances(residual=0.04, threshold=3e-4, cv=2.5e-2, md=0.4, features=0.5)


def with_problems(model, r, y):
    """The reference's networks with the arrays they were trained on."""
    model["observer"]["problem"] = (model["X"], 1000.0 * np.asarray(y), 2.0)
    model["threshold_net"]["problem"] = (model["threshold_inputs"], model["threshold_target"], 2.0)
    return model


def threshold_problem(assessor, r, y):
    """The arrays hsa's own threshold network was trained on: [r, yhat], |eps0| + beta."""
    residual = assessor.training_.residual
    yhat = 1000.0 * np.asarray(y) - residual
    return np.column_stack([r, yhat / 1000.0]), np.abs(residual) + 0.2, 2.0


def splits(assessor, model, r, y):
    """Where each network split a near-tie (or None), bounds checked."""
    observer = tie_split(assessor.observer_, model["observer"])
    threshold = tie_split(assessor.threshold_net_, model["threshold_net"],
                          threshold_problem(assessor, r, y))
    return observer, threshold


def tolerances(assessor, model, r, y):
    """STRICT, or the looser set for a near-tie either network split."""
    observer, threshold = splits(assessor, model, r, y)
    if observer is not None:
        return AFTER_OBSERVER_TIE
    if threshold is not None:
        return AFTER_THRESHOLD_TIE
    return STRICT

RESULT_FIELDS = ("cv", "md", "spot_time", "features", "residual", "threshold", "contributions")


# ---------------------------------------------------------------------------
# fixtures
# ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def data():
    """The five simulated runs and the reference fitted once on the training run."""
    def run(scenario, seed):
        return hsa.simulate(scenario, duration=DURATION, noise_std=NOISE, seed=seed)

    train = run("normal", TRAIN_SEED)
    tests = {name: run(name, seed) for name, seed in SCENARIO_SEEDS.items()}
    model = with_problems(pipeline.fit(train.r, train.y), train.r, train.y)
    expected = {name: pipeline.assess(model, t.r, t.y) for name, t in tests.items()}
    return SimpleNamespace(train=train, tests=tests, ref=model, expected=expected)


@pytest.fixture(scope="module")
def assessor(data):
    a = hsa.Assessor()
    assert a.fit(data.train.r, data.train.y) is a
    return a


@pytest.fixture(scope="module")
def half_fits(data):
    """Two fits on the first half of the training run (60 spots): the shape
    calibrated to a CV of 0.7, and the shape given explicitly."""
    r, y = data.train.r[:3000], data.train.y[:3000]
    level = hsa.Assessor(reference_level=0.7).fit(r, y)
    given = hsa.Assessor(reference_level=0.7, shape=1.5).fit(r, y)
    return SimpleNamespace(level=level, given=given)


def short(data, n=1000):
    return data.train.r[:n].copy(), data.train.y[:n].copy()


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------

def assert_float_array(value, shape, name):
    assert isinstance(value, np.ndarray), f"{name} is {type(value)}, not an ndarray"
    assert value.dtype == np.float64, f"{name} has dtype {value.dtype}"
    assert value.shape == shape, f"{name} has shape {value.shape}, expected {shape}"


def space_as_reference_dict(space):
    """hsa's fitted Mahalanobis space in the form reference.method uses."""
    C = np.asarray(space.correlation_, dtype=float)
    return {"mean": np.asarray(space.mean_, dtype=float), "std": np.asarray(space.std_, dtype=float),
            "correlation": C, "inverse": np.linalg.inv(C)}


def assert_conforms(got, want, feature_std, tol=STRICT, n_samples=N_SAMPLES, n_spots=N_SPOTS):
    """hsa's Assessment `got` against the reference's result dict `want`."""
    for name, shape in [("cv", (n_spots,)), ("md", (n_spots,)), ("spot_time", (n_spots,)),
                        ("features", (n_spots, ORDER)), ("contributions", (n_spots, ORDER)),
                        ("residual", (n_samples,)), ("threshold", (n_samples,))]:
        assert_float_array(getattr(got, name), shape, name)
    np.testing.assert_allclose(got.residual, want["residual"], rtol=0, atol=tol.residual)
    np.testing.assert_allclose(got.threshold, want["threshold"], rtol=0, atol=tol.threshold)
    np.testing.assert_allclose(got.features / feature_std, want["features"] / feature_std,
                               rtol=0, atol=tol.features, err_msg="features / training std")
    np.testing.assert_allclose(got.md, want["md"], rtol=tol.md, atol=0)
    np.testing.assert_allclose(got.cv, want["cv"], rtol=0, atol=tol.cv)
    assert np.all(got.status == "assessed") and np.all(got.bad_samples == 0)
    # spot i is stamped with the time of its first sample: 0, 5, 10, .. s
    np.testing.assert_allclose(got.spot_time, 5.0 * np.arange(n_spots), rtol=1e-12, atol=1e-9)
    # contributions: terms of Eq. 14 per feature, summing to the MD
    scale = np.abs(want["contributions"]) + want["md"][:, None]
    assert np.all(np.abs(got.contributions - want["contributions"]) <= 2 * tol.md * scale)


# ---------------------------------------------------------------------------
# conformance with the reference
# ---------------------------------------------------------------------------

def test_reference_guards(data):
    # the reference behaves as the spec says on these runs, so the
    # conformance tests below test something
    assert len(data.ref["md"]) == N_SPOTS
    assert data.ref["observer"]["stop_reason"] == "goal"
    assert data.ref["threshold_net"]["stop_reason"] == "no_eligible_candidate"  # the rank rule
    assert abs(data.ref["md"].mean() - (N_SPOTS - 1) / N_SPOTS) < 1e-10


def test_same_neurons_as_the_reference(data, assessor):
    # the same picks, or a near-tie split the other way (tests/conformance.py)
    r, y = data.train.r, data.train.y
    assert_mse_history(assessor.observer_, data.ref["observer"], rtol=1e-8)
    assert_mse_history(assessor.threshold_net_, data.ref["threshold_net"], rtol=1e-8,
                       trained_on=threshold_problem(assessor, r, y))


def test_space_and_shape_match_the_reference(data, assessor):
    want = data.ref["space"]
    feature_std = want["std"]
    tol = tolerances(assessor, data.ref, data.train.r, data.train.y)
    space = assessor.space_
    np.testing.assert_allclose(np.asarray(space.mean_) / feature_std, want["mean"] / feature_std,
                               rtol=0, atol=tol.features, err_msg="mean / training std")
    np.testing.assert_allclose(space.std_, want["std"], rtol=tol.md)
    np.testing.assert_allclose(space.correlation_, want["correlation"], rtol=0, atol=tol.md)
    assert isinstance(assessor.shape_, float)
    assert assessor.shape_ == pytest.approx(data.ref["shape"], rel=tol.md)


def test_training_run_matches_the_reference(data, assessor):
    assert_conforms(assessor.training_, data.ref, data.ref["space"]["std"],
                    tolerances(assessor, data.ref, data.train.r, data.train.y))


@pytest.mark.parametrize("scenario", list(SCENARIO_SEEDS))
def test_assessment_matches_the_reference(data, assessor, scenario):
    run = data.tests[scenario]
    got = assessor.assess(run.r, run.y)
    assert_conforms(got, data.expected[scenario], data.ref["space"]["std"],
                    tolerances(assessor, data.ref, data.train.r, data.train.y))
    # the parts fit together by the spec's formulas (hsa's own numbers, the
    # reference's formulas: tight)
    space = space_as_reference_dict(assessor.space_)
    np.testing.assert_allclose(got.md, ref.mahalanobis_distance(space, got.features), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(got.contributions, ref.mahalanobis_terms(space, got.features),
                               rtol=1e-9, atol=1e-12 * max(1.0, got.md.max()))
    np.testing.assert_allclose(got.contributions.sum(axis=1), got.md, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(got.cv, ref.confidence_value(got.md, assessor.shape_), rtol=0, atol=1e-12)


def test_the_faults_lower_the_confidence_value(data, assessor):
    # the paper's section 4.3, qualitatively: a clear drop after each fault
    cv = {name: assessor.assess(run.r, run.y).cv for name, run in data.tests.items()}
    for name, start in [("amplifier", 40), ("sensor", 40), ("leakage", 30)]:
        assert cv[name][:start].mean() - cv[name][start:].mean() > 0.1, name
    assert cv["normal"].mean() > 0.75


def test_training_result_is_the_assessment_of_the_training_run(data, assessor):
    again = assessor.assess(data.train.r, data.train.y)
    for name in ("residual", "threshold"):
        np.testing.assert_allclose(getattr(assessor.training_, name), getattr(again, name), rtol=0, atol=1e-10)
    np.testing.assert_allclose(assessor.training_.md, again.md, rtol=1e-8)
    np.testing.assert_allclose(assessor.training_.cv, again.cv, rtol=0, atol=1e-8)


# ---------------------------------------------------------------------------
# properties of the training run and the shape
# ---------------------------------------------------------------------------

def test_training_md_mean_is_n_minus_1_over_n(assessor, half_fits):
    for a, n in [(assessor, N_SPOTS), (half_fits.level, 60), (half_fits.given, 60)]:
        md = a.training_.md
        assert md.shape == (n,)
        assert abs(md.mean() - (n - 1) / n) < 1e-10


@pytest.mark.parametrize("which, level", [("default", 0.9), ("level", 0.7)])
def test_cv_of_the_median_training_md_is_the_reference_level(assessor, half_fits, which, level):
    a = assessor if which == "default" else half_fits.level
    assert a.get_params()["reference_level"] == level
    median = float(np.median(a.training_.md))   # numpy's median: mean of the middle two
    assert float(ref.confidence_value(median, a.shape_)) == pytest.approx(level, abs=1e-10)
    assert a.shape_ >= 0.0


def test_given_shape_is_used_as_is(half_fits):
    given, calibrated = half_fits.given, half_fits.level
    assert given.shape_ == 1.5
    assert calibrated.shape_ != pytest.approx(1.5, rel=1e-3)   # guard: calibration would differ
    # the shape changes the CV only, not the distances
    np.testing.assert_allclose(given.training_.md, calibrated.training_.md, rtol=1e-12, atol=0)
    np.testing.assert_allclose(given.training_.cv, ref.confidence_value(given.training_.md, 1.5),
                               rtol=0, atol=1e-12)


def test_exactly_enough_samples_fit(data):
    # (order + 1) spots of `window` samples are the fewest a Mahalanobis space
    # of `order` features needs (spec §5); with k + 1 spots every spot's MD
    # is k / (k + 1)
    r, y = short(data, 200)
    a = hsa.Assessor().fit(r, y)
    np.testing.assert_allclose(a.training_.md, 0.75, rtol=1e-6)
    assert a.training_.cv.shape == (4,)
    # the health space has one feature more (docs/health.md): too few spots
    # for it, so the model has the paper's outputs and severity only
    assert a.training_.health is None and a.training_.alarm is None
    assert a.alarm_limit_ is None
    assert np.isfinite(a.training_.severity).all()
    # so does one spot more: the health space's leave-one-out distances
    # (the alarm's calibration) need health features + 2 spots
    c = hsa.Assessor().fit(*short(data, 250))
    assert c.training_.health is None and c.alarm_limit_ is None
    # two spots more calibrate health too
    b = hsa.Assessor().fit(*short(data, 300))
    assert b.training_.health.shape == (6,) and b.alarm_limit_ is not None


# ---------------------------------------------------------------------------
# settings, persistence
# ---------------------------------------------------------------------------

def test_init_stores_the_settings(data):
    # the method's settings are the spec's; kernel_cache_mb is hsa's own
    # (memory for the training kernels, speed only); the health settings
    # are docs/health.md's
    health_defaults = dict(settle_samples=3, health_level=0.9, false_alarm_rate=1e-3,
                           alarm_confidence=0.9)
    # cyclic logs and extra channels (docs/health.md): each cycle a spot
    # when the log has cycles, channels trained to the neuron limit, cycles
    # of one move against their synchronous average
    real_axis_defaults = dict(spot="auto", channel_goal=0.0, synchronous=True)
    params = hsa.Assessor().get_params()
    assert params.pop("kernel_cache_mb") == 1024
    assert {k: params.pop(k) for k in health_defaults} == health_defaults
    assert {k: params.pop(k) for k in real_axis_defaults} == real_axis_defaults
    # durations: sample_time None is the data's (a Log's) or the spec's 0.1 s
    # for plain arrays; spot_seconds None keeps window in samples
    assert params.pop("spot_seconds") is None and params["sample_time"] is None
    assert params == {**pipeline.DEFAULTS, "sample_time": None}
    fitted = hsa.Assessor().fit(*short(data, 1500))
    assert fitted.sample_time_ == pipeline.DEFAULTS["sample_time"] and fitted.window_ == 50
    a = hsa.Assessor(window=25, order=2, beta=0.3, shape=2.0)
    params = a.get_params()
    assert set(params) == (set(pipeline.DEFAULTS) | set(health_defaults) | set(real_axis_defaults)
                           | {"kernel_cache_mb", "spot_seconds"})
    assert (params["window"], params["order"], params["beta"], params["shape"]) == (25, 2, 0.3, 2.0)
    assert a.set_params(window=40, reference_level=0.8) is a
    assert a.get_params()["window"] == 40 and a.get_params()["reference_level"] == 0.8
    assert a.get_params()["order"] == 2


def fitted_settings(a):
    """The settings a model was fitted with: sample_time and window as the
    fit resolved them (sample_time None: the data's; spot_seconds: the
    window), as a model file keeps them."""
    params = a.get_params()
    del params["spot_seconds"]
    # spot "auto" as the fit resolved it: whole cycles or windows
    params.update(sample_time=a.sample_time_, window=a.window_, spot=a.spot_)
    return params


def assert_same_model(a, b, data):
    assert fitted_settings(b) == fitted_settings(a)
    assert b.get_params()["spot_seconds"] is None
    assert b.shape_ == a.shape_
    assert list(b.observer_.selected_) == list(a.observer_.selected_)
    assert list(b.threshold_net_.selected_) == list(a.threshold_net_.selected_)
    for name in ("mean_", "std_", "correlation_"):
        np.testing.assert_array_equal(getattr(b.space_, name), getattr(a.space_, name))
    for scenario in ("amplifier", "leakage"):
        run = data.tests[scenario]
        want, got = a.assess(run.r, run.y), b.assess(run.r, run.y)
        for name in RESULT_FIELDS:
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)


def test_save_and_load_give_identical_results(data, assessor, tmp_path):
    path = tmp_path / "model.json"
    assessor.save(path)
    assert_same_model(assessor, hsa.Assessor.load(str(path)), data)


def test_pickle_gives_identical_results(data, assessor):
    assert_same_model(assessor, pickle.loads(pickle.dumps(assessor)), data)
    unfitted = pickle.loads(pickle.dumps(hsa.Assessor(window=25)))
    assert unfitted.get_params()["window"] == 25


def dicts_in(obj):
    if isinstance(obj, dict):
        yield obj
        for v in obj.values():
            yield from dicts_in(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from dicts_in(v)


def test_model_file_records_the_format_version_and_every_setting(data, half_fits, tmp_path):
    a = half_fits.given                      # non-default settings: shape 1.5, level 0.7
    path = tmp_path / "given.json"
    a.save(path)
    doc = json.loads(path.read_text())
    assert isinstance(doc, dict)
    assert doc["format"] == "hsa-assessor"
    assert doc["version"] == 6 and doc["checksum"].startswith("crc32:")
    params = fitted_settings(a)
    # a model file keeps whole_cycles, the resolved form of "spot"
    params["whole_cycles"] = params.pop("spot") == "cycle"
    holders = [d for d in dicts_in(doc) if set(params) <= set(d)]
    assert holders, f"no object in the file has every setting {sorted(params)}"
    assert any(all(d[k] == v for k, v in params.items()) for d in holders), (holders, params)
    b = hsa.Assessor.load(path)
    b_params = fitted_settings(b)
    b_params["whole_cycles"] = b_params.pop("spot") == "cycle"
    assert b_params == params and b.shape_ == 1.5


@pytest.mark.parametrize("damage", ["version 999", "wrong format", "truncated", "garbage", "empty"])
def test_loading_a_bad_file_is_an_hsa_error(half_fits, tmp_path, damage):
    good = tmp_path / "good.json"
    half_fits.given.save(good)
    text = good.read_text()
    if damage == "version 999":
        doc = json.loads(text)
        doc["version"] = 999
        text = json.dumps(doc)
    elif damage == "wrong format":
        doc = json.loads(text)
        doc["format"] = "something-else"
        text = json.dumps(doc)
    elif damage == "truncated":
        text = text[: len(text) // 2]
    elif damage == "garbage":
        text = "this is not an assessor \x00\x01"
    else:
        text = ""
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    with pytest.raises(hsa.HsaError) as info:
        hsa.Assessor.load(bad)
    assert isinstance(info.value, ValueError)
    if damage == "version 999":
        assert "999" in str(info.value) or "version" in str(info.value).lower()


# ---------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("n, settings, needed", [
    (199, {}, 200), (150, {}, 200), (10, {}, 200), (59, dict(window=20, order=2), 60),
])
def test_too_little_data_says_how_many_samples_are_needed(data, n, settings, needed):
    # (order + 1) * window samples: order + 1 spots for a Mahalanobis space
    # of `order` features (spec §5)
    r, y = short(data, n)
    with pytest.raises(hsa.DataError, match=rf"\b{needed}\b") as info:
        hsa.Assessor(**settings).fit(r, y)
    assert isinstance(info.value, hsa.HsaError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize("signal, index", [("r", 777), ("y", 123), ("y", 0), ("r", 999)])
def test_nan_in_fit_data_names_the_index(data, signal, index):
    r, y = short(data)
    (r if signal == "r" else y)[index] = np.nan
    with pytest.raises(hsa.DataError, match=rf"\b{index}\b"):
        hsa.Assessor().fit(r, y)


@pytest.mark.parametrize("signal, index", [("r", 4321), ("y", 2468)])
def test_nan_in_assessed_data_names_the_index_when_strict(data, assessor, signal, index):
    run = data.tests["sensor"]
    r, y = run.r.copy(), run.y.copy()
    (r if signal == "r" else y)[index] = np.nan
    with pytest.raises(hsa.DataError, match=rf"\b{index}\b"):
        assessor.assess(r, y, strict=True)
    # by default the spot holding it is reported invalid, as the stream does
    result = assessor.assess(r, y)
    spot = index // 50
    assert result.status[spot] == "invalid" and result.bad_samples[spot] == 1
    assert np.isnan(result.cv[spot]) and np.isnan(result.md[spot])
    assert np.all(result.status[np.arange(120) != spot] == "assessed")


def test_different_lengths_are_a_data_error(data, assessor):
    r, y = short(data)
    with pytest.raises(hsa.DataError):
        hsa.Assessor().fit(r, y[:-1])
    with pytest.raises(hsa.DataError):
        assessor.assess(r[:-1], y)


def test_assess_before_fit_is_not_fitted_error(data):
    r, y = short(data)
    with pytest.raises(hsa.NotFittedError) as info:
        hsa.Assessor().assess(r, y)
    assert isinstance(info.value, hsa.HsaError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize("settings, needle", [
    (dict(window=3), "window"),               # window < order + 1 (order 3)
    (dict(window=5, order=5), "window"),
    (dict(order=100), "must exceed `order`, the AR order"),  # the setting given is named too
    (dict(order=0), "order"),
    (dict(beta=-0.1), "beta"),
    (dict(output_scale=0.0), "output_scale"),
    (dict(output_scale=-1000.0), "output_scale"),
])
def test_bad_settings_are_a_parameter_error_at_fit(data, settings, needle):
    a = hsa.Assessor(**settings)              # __init__ only stores
    assert all(a.get_params()[k] == v for k, v in settings.items())
    r, y = short(data)
    with pytest.raises(hsa.ParameterError, match=needle) as info:
        a.fit(r, y)
    assert isinstance(info.value, hsa.HsaError) and isinstance(info.value, ValueError)


def test_seed_1_knife_edge():
    """The reproduction's training run (seed 1), whose threshold network has
    a near-tie at its third pick (see the module docstring): hsa's picks,
    given the reference's inputs and through its own observer, are the
    reference's or a tie split checked against hsa's own bound, and the
    assessment of a test run conforms within the tolerances for a split."""
    train = hsa.simulate("normal", duration=DURATION, noise_std=NOISE, seed=1)
    model = with_problems(pipeline.fit(train.r, train.y), train.r, train.y)
    a = hsa.Assessor().fit(train.r, train.y)
    assert_mse_history(a.observer_, model["observer"], rtol=1e-8)
    same_inputs = hsa.RBFNetwork(goal=0.001, spread=2.0, max_neurons=30).fit(
        model["threshold_inputs"], model["threshold_target"]
    )
    assert_mse_history(same_inputs, model["threshold_net"], rtol=1e-8)
    own = threshold_problem(a, train.r, train.y)
    assert_mse_history(a.threshold_net_, model["threshold_net"], rtol=1e-8, trained_on=own)
    # the tie is real: hsa reports candidates tied with its third pick, and
    # their accurate scores are within hsa's bound of the pick's
    ties = a.threshold_net_.pick_ties_[2]
    assert len(ties) > 0
    picks = list(a.threshold_net_.selected_)
    accurate = ref.exact_scores(*own, picks[:2], [picks[2], ties[0]])
    assert abs(accurate[0] - accurate[1]) <= 2 * a.threshold_net_.pick_tolerances_[2]
    tol = tolerances(a, model, train.r, train.y)
    test = hsa.simulate("leakage", duration=DURATION, noise_std=NOISE, seed=2)
    got, want = a.assess(test.r, test.y), pipeline.assess(model, test.r, test.y)
    assert_conforms(got, want, model["space"]["std"], AFTER_THRESHOLD_TIE if tol is STRICT else tol)
