"""Severity, health and alarm (docs/health.md) against the NumPy reference
``reference.health``, the targets of the health verdict on a few seeds, the
stream, and version-1 model files.

The reference starts from hsa's own residual and threshold (the networks are
compared with the reference in test_method.py), so these tests check the
health computation alone. Tolerances: Burg on the nearly constant threshold
windows amplifies rounding (test_method.py's docstring), and the reference's
Mahalanobis space inverts with LAPACK where hsa uses its own Cholesky, so
health is compared to 1e-6 and the severity, a ratio of sums, to 1e-12.
"""

import json
import math
import pickle

import numpy as np
import pytest

import hsa
from reference import health as ref

WINDOW, ORDER, SETTLE = 50, 3, 3
NOISE = 2e-4
SEEDS = {"train": 21, "normal": 22, "amplifier": 23, "sensor": 24, "leakage": 25}


@pytest.fixture(scope="module")
def runs():
    specs = [dict(scenario="normal" if name == "train" else name, noise_std=NOISE, seed=seed)
             for name, seed in SEEDS.items()]
    return dict(zip(SEEDS, hsa.simulate_many(specs)))


@pytest.fixture(scope="module")
def assessor(runs):
    return hsa.Assessor().fit(runs["train"].r, runs["train"].y)


@pytest.fixture(scope="module")
def results(assessor, runs):
    tests = [name for name in SEEDS if name != "train"]
    return dict(zip(tests, assessor.assess_many([runs[name] for name in tests])))


@pytest.fixture(scope="module")
def reference(assessor):
    training = assessor.training_
    return ref.fit(ref.health_inputs(training.residual, training.threshold))


def test_severity_is_the_power_ratio_of_each_window(results):
    for name, result in results.items():
        e, t = result.residual, result.threshold
        expected = [ref.severity(e[w], t[w]) for w in ref.spot_windows(len(result), WINDOW, SETTLE, {0})]
        np.testing.assert_allclose(result.severity, expected, rtol=1e-12, atol=1e-12, err_msg=name)


def test_health_and_alarm_equal_the_reference(assessor, reference, results):
    training = assessor.training_
    np.testing.assert_allclose(assessor.alarm_limit_, reference["alarm_limit"], rtol=1e-9)
    np.testing.assert_allclose(assessor.severity_low_limit_, reference["severity_low_limit"], rtol=1e-9)
    # the distance limit: the reference refits the space n times, hsa uses
    # the closed form of the leave-one-out distance
    np.testing.assert_allclose(assessor.health_limit_, ref.health_limit(reference), rtol=1e-7)
    np.testing.assert_allclose(
        training.health, ref.health(reference, ref.health_inputs(training.residual, training.threshold)), atol=1e-6)
    for name, result in results.items():
        inputs = ref.health_inputs(result.residual, result.threshold)
        np.testing.assert_allclose(result.health, ref.health(reference, inputs), atol=1e-6, err_msg=name)
        # no spot sits on a limit, so rounding cannot flip an alarm
        for limit in ("alarm_limit", "severity_low_limit"):
            assert np.min(np.abs(result.severity - reference[limit])) > 1e-6
        assert np.min(np.abs(result.health - ref.health_limit(reference))) > 1e-5
        np.testing.assert_array_equal(result.alarm, ref.alarm(reference, inputs), err_msg=name)


def test_the_alarm_fires_on_each_of_its_three_rules(assessor, results):
    # each rule alone puts a spot in alarm: above, below, and far
    lo, hi, hl = assessor.severity_low_limit_, assessor.alarm_limit_, assessor.health_limit_
    assert lo < assessor.training_.severity.min() and hi > assessor.training_.severity.max()
    for name, result in results.items():
        high = result.severity > hi
        low = result.severity < lo
        far = result.health < hl
        np.testing.assert_array_equal(result.alarm, high | low | far, err_msg=name)
    # the leakage is above; the distance sees every fault too
    assert (results["leakage"].severity > hi).sum() > 50
    assert all((results[name].health < hl).any() for name in ("amplifier", "sensor", "leakage"))


def test_the_median_training_spot_has_the_health_level(assessor):
    # 120 spots: the level lies between the two middle spots' health (the
    # median distance is their mean)
    for model, level in [(assessor, 0.9), (hsa.Assessor(health_level=0.8).fit(*_training_signals(assessor)), 0.8)]:
        health = np.sort(model.training_.health)
        assert health[59] <= level <= health[60]
        assert health[60] - health[59] < 0.01


def _training_signals(assessor):
    run = hsa.simulate("normal", noise_std=NOISE, seed=SEEDS["train"])
    return run.r, run.y


@pytest.mark.parametrize("n, alpha, confidence", [(120, 1e-3, 0.9), (30, 1e-2, 0.95), (1000, 1e-4, 0.5)])
def test_the_tolerance_factor_is_close_to_the_exact_one(n, alpha, confidence):
    # Natrella's closed form, which hsa uses, against the noncentral t
    assert ref.tolerance_factor(n, alpha, confidence) == pytest.approx(
        ref.exact_tolerance_factor(n, alpha, confidence), rel=5e-3)


def test_a_lower_false_alarm_rate_raises_the_limit(assessor):
    r, y = _training_signals(assessor)
    strict = hsa.Assessor(false_alarm_rate=1e-5).fit(r, y)
    loose = hsa.Assessor(false_alarm_rate=1e-1).fit(r, y)
    assert loose.alarm_limit_ < assessor.alarm_limit_ < strict.alarm_limit_
    # the paper's outputs do not depend on these settings
    np.testing.assert_array_equal(strict.training_.cv, assessor.training_.cv)


def test_targets_on_these_seeds(assessor, results):
    # a healthy axis sits near 0.9 and is not in alarm, its first spot included
    normal = results["normal"]
    assert 0.85 <= float(normal.health.mean()) <= 0.95
    assert normal.health[0] > 0.7
    assert not normal.alarm.any()
    # the paper's faults: in alarm within 2 spots of onset, never before
    for name, onset in [("amplifier", 40), ("sensor", 40), ("leakage", 30)]:
        alarm = results[name].alarm
        assert not alarm[:onset].any(), name
        assert alarm[onset : onset + 3].any(), name
    # leakage 1.0 < 1.1 < 1.2 mm, each step beyond 3 standard errors
    leakage = results["leakage"]
    for values, sign in [(leakage.severity, 1), (leakage.health, -1)]:
        phases = [values[start : start + 30] for start in (30, 60, 90)]
        means = [p.mean() for p in phases]
        errors = [p.std(ddof=1) / math.sqrt(len(p)) for p in phases]
        for k in range(2):
            assert sign * (means[k + 1] - means[k]) > 3 * math.hypot(errors[k], errors[k + 1])


def test_a_run_faulty_from_the_start_is_flagged_at_once(assessor):
    specs = [dict(duration=20.0, noise_std=NOISE, seed=31, faults=[hsa.Fault(time=0.0, **change)])
             for change in (dict(amplifier_gain=30.0), dict(sensor_gain=0.75), dict(clearance=1e-3))]
    for spec, result in zip(specs, assessor.assess_many(hsa.simulate_many(specs))):
        assert result.alarm[:2].any(), spec


def test_the_first_spot_settles_and_the_paper_cv_does_not(assessor, runs):
    # the training run's own first spot: the CV keeps the whole window (the
    # paper's), the health leaves out the start-up samples
    training = assessor.training_
    w = slice(0, WINDOW)
    settled = slice(SETTLE, WINDOW)
    assert training.severity[0] == pytest.approx(
        ref.severity(training.residual[settled], training.threshold[settled]), rel=1e-12)
    assert training.severity[0] != pytest.approx(ref.severity(training.residual[w], training.threshold[w]), rel=1e-6)
    unsettled = hsa.Assessor(settle_samples=0).fit(runs["train"].r, runs["train"].y)
    np.testing.assert_array_equal(unsettled.training_.cv, training.cv)
    assert unsettled.training_.severity[0] == pytest.approx(
        ref.severity(training.residual[w], training.threshold[w]), rel=1e-12)


def test_stream_equals_batch_with_health_and_a_restart(assessor, runs):
    run = runs["leakage"]
    y = run.y.copy()
    y[1234] = np.nan  # spot 24 invalid: spot 25 starts again, settled
    batch = assessor.assess(run.r, y)
    spots = assessor.stream().push_many(run.r, y)
    for name in ("md", "cv", "severity", "health"):
        np.testing.assert_array_equal([getattr(s, name) for s in spots], getattr(batch, name), err_msg=name)
    np.testing.assert_array_equal([s.alarm for s in spots], batch.alarm)
    assert spots[24].status == "invalid" and math.isnan(spots[24].health) and spots[24].alarm is False
    restart = assessor.assess(run.r[1250:], run.y[1250:])
    assert batch.severity[25] == restart.severity[0]
    assert batch.health[25] == restart.health[0]


def _version_1(text):
    doc = json.loads(text)
    doc["version"] = 1
    del doc["checksum"]  # came with version 6
    del doc["health"]
    del doc["envelope"]  # came with version 3
    for key in ("kernel_cache_mb", "settle_samples", "health_level", "false_alarm_rate", "alarm_confidence"):
        del doc["config"][key]
    return json.dumps(doc)


def test_a_version_1_model_file_loads_with_the_papers_outputs(assessor, results, runs, tmp_path):
    path = tmp_path / "v1.json"
    path.write_text(_version_1(assessor.model_.to_json()))
    old = hsa.Assessor.load(path)
    assert old.alarm_limit_ is None
    result = old.assess(runs["sensor"].r, runs["sensor"].y)
    np.testing.assert_array_equal(result.cv, results["sensor"].cv)
    np.testing.assert_array_equal(result.severity, results["sensor"].severity)
    assert result.health is None and result.alarm is None
    assert "spots" in repr(result)
    spot = old.stream().push_many(runs["sensor"].r[:50], runs["sensor"].y[:50])[0]
    assert spot.health is None and spot.alarm is None and spot.cv == results["sensor"].cv[0]
    # pickled and saved, it stays a version-1 model
    again = pickle.loads(pickle.dumps(old))
    again.save(tmp_path / "again.json")
    assert json.loads((tmp_path / "again.json").read_text())["version"] == 1
    # a version-1 file with a health calibration is not one
    doc = json.loads(path.read_text())
    doc["health"] = json.loads(assessor.model_.to_json())["health"]
    path.write_text(json.dumps(doc))
    with pytest.raises(hsa.HsaError, match="health"):
        hsa.Assessor.load(path)


def test_assessment_pickles_with_the_new_fields(results):
    result = results["leakage"]
    back = pickle.loads(pickle.dumps(result))
    for name in ("severity", "health", "alarm"):
        np.testing.assert_array_equal(getattr(back, name), getattr(result, name))
    assert "in alarm" in repr(result)


@pytest.mark.parametrize("values, expected", [
    ([1, 2, 3, 4], 1.0), ([4, 3, 2, 1], 1.0), ([1, 2, 1, 2], 1 / 3), ([1, 1, 1], 0.0), ([0.9, 0.8], 1.0),
])
def test_monotonicity(values, expected):
    assert hsa.monotonicity(values) == pytest.approx(expected, abs=1e-15)


@pytest.mark.parametrize("values", [[1.0], [], [1.0, float("nan")]])
def test_monotonicity_needs_two_finite_values(values):
    with pytest.raises(hsa.DataError):
        hsa.monotonicity(values)


@pytest.mark.parametrize("setting, value", [
    ("settle_samples", 47), ("health_level", 1.0), ("health_level", 0.0), ("false_alarm_rate", 0.0),
    ("false_alarm_rate", 0.5), ("alarm_confidence", 1.0), ("alarm_confidence", 0.1), ("settle_samples", -1),
])
def test_bad_health_settings_are_parameter_errors(runs, setting, value):
    with pytest.raises(hsa.ParameterError, match=setting):
        hsa.Assessor(**{setting: value}).fit(runs["train"].r[:2000], runs["train"].y[:2000])


def test_a_false_alarm_rate_out_of_range_says_why_at_either_end(runs):
    for value in (1.0, 1e-13):
        with pytest.raises(hsa.ParameterError, match="half the healthy spots or more tells nothing, and one rarer "
                                                     "than once in 1e12"):
            hsa.Assessor(false_alarm_rate=value).fit(runs["train"].r[:2000], runs["train"].y[:2000])


@pytest.fixture(scope="module")
def healthy_runs():
    """20 healthy runs of 120 spots (other seeds than the training runs')."""
    return hsa.simulate_many([dict(scenario="normal", noise_std=NOISE, seed=300 + i) for i in range(20)])


def test_at_most_one_false_alarm_per_1000_healthy_spots_over_20_runs(assessor, healthy_runs):
    # the alarm's three rules together, out of sample
    results = assessor.assess_many(healthy_runs)
    spots = sum(len(r) for r in results)
    alarms = sum(int(r.alarm.sum()) for r in results)
    assert spots == 2400 and alarms <= spots / 1000, alarms


def test_the_lower_severity_limit_leaves_room_for_the_heavier_lower_tail(healthy_runs):
    # a training run whose severities spread less than the healthy runs'
    # (seed 5): with limits mean -+ k sd on the dB values its lower limit
    # sat at -6.87 dB and 7 of the 2400 healthy spots fell below it; set
    # on the power ratio's cube root (docs/health.md) it sits at -7.16 dB
    # (measured: 2 below; over 24 training seeds 5 false alarms in all)
    train = hsa.simulate("normal", noise_std=NOISE, seed=5)
    assessor = hsa.Assessor().fit(train.r, train.y)
    results = assessor.assess_many(healthy_runs)
    low = sum(int(np.sum(r.severity < assessor.severity_low_limit_)) for r in results)
    alarms = sum(int(r.alarm.sum()) for r in results)
    assert low <= 3 and alarms <= 2400 / 1000, (low, alarms)
