"""Bad, odd and concurrent input, the way an adversarial new user gives it.

The promise under test (README, ``hsa._core`` docstrings): every bad input
gives a clear ``hsa.HsaError`` (a ValueError) of the right subclass --
ParameterError for settings, DataError for data, IntegrationError for the
simulation, FileError (also an OSError) for files, NotFittedError (also an
AttributeError) for use before fit -- whose message names the cause; or a
correct result. Never a crash, a PanicException, a TypeError or
OverflowError for a wrong value, a hang that ignores Ctrl-C, NaN or inf in a
result, an out-of-range CV, or a model file emptied, truncated or replaced.

Every case asserts the exact exception class and a substring naming the
cause, or checks the result against what it must be. Data are small
(runs of 1-60 s) so that the whole file takes well under two minutes.
"""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest

import hsa
from hsa import _core

import pandas as pd  # noqa: E402  (a test dependency: missing, the module fails)

ParameterError = hsa.ParameterError
DataError = hsa.DataError
IntegrationError = hsa.IntegrationError
FileError = hsa.FileError
NotFittedError = hsa.NotFittedError
HsaError = hsa.HsaError


def expect(cls, call, *words, exact=True):
    """Calls ``call``; it must raise ``cls`` (exactly that class unless
    ``exact`` is False or ``cls`` is HsaError, which means any hsa error)
    with every word of ``words`` in its message. Returns the message."""
    try:
        call()
    except BaseException as err:  # noqa: BLE001 - anything else is the failure we report
        if exact and cls is not HsaError:
            assert type(err) is cls, f"expected {cls.__name__}, got {type(err).__name__}: {err}"
        else:
            assert isinstance(err, cls), f"expected {cls.__name__}, got {type(err).__name__}: {err}"
        message = str(err)
        for word in words:
            assert word in message, f"{word!r} not in message: {message}"
        return message
    raise AssertionError(f"expected {cls.__name__}, nothing was raised")


def all_finite(*arrays):
    return all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays)


# ---------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def train():
    return hsa.simulate("normal", duration=60.0, noise_std=2e-4, seed=1)


@pytest.fixture(scope="module")
def test_run():
    return hsa.simulate("leakage", duration=30.0, noise_std=2e-4, seed=2)


@pytest.fixture(scope="module")
def assessor(train):
    return hsa.Assessor().fit(train.r, train.y)


@pytest.fixture(scope="module")
def model_text(assessor):
    return assessor.model_.to_json()


@pytest.fixture(scope="module")
def series():
    k = np.arange(200)
    return np.sin(0.3 * k) + 0.1 * np.cos(1.7 * k) + 0.05 * np.sin(0.037 * k * k)


@pytest.fixture(scope="module")
def features():
    rng = np.random.default_rng(1)
    return rng.normal(size=(120, 3)), rng.normal(size=(10, 3))


@pytest.fixture(scope="module")
def space(features):
    return hsa.MahalanobisSpace().fit(features[0])


@pytest.fixture(scope="module")
def rbf_data():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (60, 2))
    return X, np.sin(3 * X[:, 0]) * X[:, 1]


@pytest.fixture(scope="module")
def net(rbf_data):
    X, t = rbf_data
    return hsa.RBFNetwork(spread=0.5, max_neurons=10).fit(X, t)


# ------------------------------------------------------ exception hierarchy


def test_hierarchy_every_error_is_a_value_error():
    for cls in (ParameterError, DataError, IntegrationError, FileError, NotFittedError):
        assert issubclass(cls, HsaError) and issubclass(cls, ValueError)


def test_hierarchy_file_error_is_an_os_error():
    # README/brief: FileError is also an OSError (so `except OSError` catches it)
    assert issubclass(hsa.FileError, OSError)


def test_hierarchy_not_fitted_error_is_an_attribute_error():
    assert issubclass(hsa.NotFittedError, AttributeError)
    assert not hasattr(hsa.Assessor(), "shape_")


# ---------------------------------------------------------------- simulate

SIMULATE_BAD = [
    # (id, kwargs, class, words in the message)
    ("duration=0", dict(duration=0.0), ParameterError, ["duration"]),
    ("duration=-1", dict(duration=-1.0), ParameterError, ["duration"]),
    ("duration=nan", dict(duration=float("nan")), ParameterError, ["duration"]),
    ("duration=inf", dict(duration=float("inf")), ParameterError, ["duration"]),
    ("duration=1e9", dict(duration=1e9), ParameterError, ["duration"]),
    ("duration=1e300", dict(duration=1e300), ParameterError, ["duration"]),
    ("duration=10**400", dict(duration=10**400), ParameterError, ["duration"]),
    ("duration=1.05 not a multiple", dict(duration=1.05), ParameterError, ["duration", "multiple"]),
    ("duration=str", dict(duration="2"), ParameterError, ["duration"]),
    ("duration=True", dict(duration=True), ParameterError, ["duration"]),
    ("duration=array", dict(duration=np.array([1.0])), ParameterError, ["duration"]),
    ("dt=0", dict(duration=1.0, dt=0.0), ParameterError, ["dt"]),
    ("dt=-1e-5", dict(duration=1.0, dt=-1e-5), ParameterError, ["dt"]),
    ("dt=nan", dict(duration=1.0, dt=float("nan")), ParameterError, ["dt"]),
    ("dt=3e-5 does not divide", dict(duration=1.0, dt=3e-5), ParameterError, ["multiple of dt"]),
    ("dt=1e-300", dict(duration=1.0, dt=1e-300), ParameterError, ["`dt`"]),
    ("dt=1e-9 over 100 s", dict(duration=100.0, dt=1e-9), ParameterError, ["dt"]),
    ("dt=str", dict(duration=1.0, dt="1e-5"), ParameterError, ["dt"]),
    ("dt=True", dict(duration=1.0, dt=True), ParameterError, ["dt"]),
    ("sample_time=0", dict(duration=1.0, sample_time=0.0), ParameterError, ["sample_time"]),
    ("sample_time=nan", dict(duration=1.0, sample_time=float("nan")), ParameterError, ["sample_time"]),
    ("sample_time=1e-300", dict(duration=1.0, sample_time=1e-300), ParameterError, ["`sample_time`"]),
    ("noise_std=-1", dict(duration=1.0, noise_std=-1.0), ParameterError, ["noise_std"]),
    ("noise_std=nan", dict(duration=1.0, noise_std=float("nan")), ParameterError, ["noise_std"]),
    ("noise_std=inf", dict(duration=1.0, noise_std=float("inf")), ParameterError, ["noise_std"]),
    ("noise_std=str", dict(duration=1.0, noise_std="x"), ParameterError, ["noise_std"]),
    ("seed=-1", dict(duration=1.0, seed=-1), ParameterError, ["seed"]),
    ("seed=2**64", dict(duration=1.0, seed=2**64), ParameterError, ["seed"]),
    ("seed=1.5", dict(duration=1.0, seed=1.5), ParameterError, ["seed"]),
    ("seed=str", dict(duration=1.0, seed="1"), ParameterError, ["seed"]),
    ("seed=True", dict(duration=1.0, seed=True), ParameterError, ["seed"]),
    ("start_time=-1", dict(duration=1.0, start_time=-1.0), ParameterError, ["start_time"]),
    ("start_time=nan", dict(duration=1.0, start_time=float("nan")), ParameterError, ["start_time"]),
    ("start_time=1e15", dict(duration=1.0, start_time=1e15), ParameterError, ["start_time"]),
    ("start_time=1e300", dict(duration=1.0, start_time=1e300), ParameterError, ["start_time"]),
    ("start_time off the grid", dict(duration=1.0, start_time=1.23456789e-6), ParameterError, ["start_time"]),
    ("scenario=unknown", dict(scenario="foo", duration=1.0), ParameterError, ["foo", "normal"]),
    ("scenario=int", dict(scenario=3, duration=1.0), ParameterError, ["scenario"]),
    ("params=dict", dict(duration=1.0, params={"mass": 1.0}), ParameterError, ["params"]),
    ("faults=int", dict(duration=1.0, faults=3), ParameterError, ["faults"]),
    ("faults=[str]", dict(duration=1.0, faults=["x"]), ParameterError, ["faults"]),
    ("progress=1", dict(duration=1.0, progress=1), ParameterError, ["progress"]),
    ("command=[]", dict(duration=1.0, command=[]), ParameterError, ["command"]),
    ("command with NaN", dict(duration=1.0, command=[0.0, np.nan]), ParameterError, ["sample 1"]),
    ("command 2-D", dict(duration=1.0, command=np.zeros((3, 3))), ParameterError, ["command"]),
    ("command=str", dict(duration=1.0, command="sine"), ParameterError, ["command"]),
    ("command complex", dict(duration=1.0, command=np.zeros(5) + 1j), HsaError, ["complex"]),
    ("initial_state 3 values", dict(duration=1.0, initial_state=[0, 0, 0]), ParameterError, ["initial_state", "6"]),
    ("initial_state NaN", dict(duration=1.0, initial_state=[0, 0, np.nan, 0, 0, 0]), ParameterError, ["initial_state.pa"]),
    ("initial_state str", dict(duration=1.0, initial_state="abcdef"), DataError, ["initial_state"]),
]


@pytest.mark.parametrize(
    "kwargs, cls, words", [c[1:] for c in SIMULATE_BAD], ids=[c[0] for c in SIMULATE_BAD]
)
def test_simulate_bad(kwargs, cls, words):
    kwargs = dict(kwargs)
    scenario = kwargs.pop("scenario", None)
    start = time.monotonic()
    expect(cls, lambda: hsa.simulate(scenario, **kwargs), *words)
    assert time.monotonic() - start < 2.0, "a bad time base must be refused before running"


SIMULATE_DIVERGES = [
    ("dt=0.1 and valve_natural_frequency=1e12", dict(duration=10.0, dt=0.1, params=dict(valve_natural_frequency=1e12))),
    ("dt=0.1", dict(duration=10.0, dt=0.1)),
    ("dt=1e-3", dict(duration=10.0, dt=1e-3)),
    ("command of 1e300 m", dict(duration=1.0, command=[1e300] * 10)),
    ("mass=1e-300", dict(duration=1.0, params=dict(mass=1e-300))),
    ("bulk_modulus=1e300", dict(duration=1.0, params=dict(bulk_modulus=1e300))),
    ("amplifier_gain=1e300", dict(duration=1.0, params=dict(amplifier_gain=1e300))),
    ("sensor_offset=1e308", dict(duration=1.0, params=dict(sensor_offset=1e308))),
]


@pytest.mark.parametrize("kwargs", [c[1] for c in SIMULATE_DIVERGES], ids=[c[0] for c in SIMULATE_DIVERGES])
def test_simulate_divergence_is_an_integration_error(kwargs):
    kwargs = dict(kwargs)
    if "params" in kwargs:
        kwargs["params"] = hsa.PlantParams(**kwargs["params"])
    expect(IntegrationError, lambda: hsa.simulate(**kwargs), "t =")


@pytest.mark.parametrize(
    "state, name",
    [([0, 0, 1e300, 1e300, 0, 0], "initial_state.pa"), ([0.2, 0, 1e7, 1e7, 0, 0], "initial_state.x"),
     ([0, 0, 1e7, 1e7, 1.5, 0], "initial_state.xs")],
    ids=["pressures 1e300", "x beyond the stroke", "spool beyond its travel"],
)
def test_simulate_an_initial_state_the_plant_cannot_be_in_is_a_parameter_error(state, name):
    expect(ParameterError, lambda: hsa.simulate(duration=1.0, initial_state=state), name)


@pytest.mark.parametrize("time_", [1e300, 1e15], ids=["1e300", "1e15"])
def test_simulate_fault_beyond_the_run_never_applies(time_):
    plain = hsa.simulate(duration=2.0)
    late = hsa.simulate(duration=2.0, faults=[hsa.Fault(time=time_, clearance=1e-3)])
    np.testing.assert_array_equal(late.x, plain.x)
    np.testing.assert_array_equal(late.y, plain.y)


def test_simulate_late_start_is_exact():
    run = hsa.simulate(duration=1.0, start_time=1e9)
    assert len(run) == 10 and run.t[0] == 1e9 and all_finite(run.x, run.y, run.force)


def test_simulate_huge_noise_gives_no_inf():
    # noise_std=1e308 is "finite", but y + 1e308 * N(0, 1) overflows
    try:
        run = hsa.simulate(duration=10.0, noise_std=1e308, seed=1)
    except ParameterError as err:
        assert "noise_std" in str(err)
    else:
        assert all_finite(run.y), "y holds inf"


def test_simulate_fault_with_bad_value_names_the_fault():
    expect(
        ParameterError,
        lambda: hsa.simulate(duration=1.0, faults=[hsa.Fault(time=0.5, clearance=-1.0)]),
        "clearance",
        "fault at 0.5",
    )


def test_simulate_numpy_scalars_are_numbers():
    run = hsa.simulate(duration=np.float32(1.0), seed=np.uint64(5), noise_std=np.float64(1e-4))
    assert len(run) == 10 and all_finite(run.y)


def test_simulate_message_for_a_huge_number_is_readable():
    message = expect(ParameterError, lambda: hsa.simulate(duration=1e300), "duration")
    assert len(message) < 200, f"{len(message)} characters: {message[:120]}..."


def test_simulate_message_keeps_the_sign_of_a_huge_negative_int():
    message = expect(ParameterError, lambda: hsa.simulate(duration=-(10**400)), "duration")
    assert "= inf" not in message, message


# ----------------------------------------------------------------- PlantParams

PARAMS_BAD = [
    ("supply_pressure=True", dict(supply_pressure=True), ["supply_pressure"]),
    ("supply_pressure=np.True_", dict(supply_pressure=np.True_), ["supply_pressure"]),
    ("supply_pressure=str", dict(supply_pressure="1e7"), ["supply_pressure"]),
    ("supply_pressure=None", dict(supply_pressure=None), ["supply_pressure"]),
    ("supply_pressure=nan", dict(supply_pressure=float("nan")), ["supply_pressure"]),
    ("supply_pressure=inf", dict(supply_pressure=float("inf")), ["supply_pressure"]),
    ("supply_pressure=-1", dict(supply_pressure=-1.0), ["supply_pressure"]),
    ("supply_pressure=10**30", dict(supply_pressure=10**30), ["supply_pressure"]),
    ("supply_pressure=list", dict(supply_pressure=[1e7]), ["supply_pressure"]),
    ("supply_pressure=complex", dict(supply_pressure=1e7 + 0j), ["supply_pressure"]),
    ("mass=0", dict(mass=0.0), ["mass"]),
    ("unknown field", dict(foo=1.0), ["foo"]),
    ("rod_diameter>=piston", dict(rod_diameter=0.1), ["rod_diameter"]),
    ("tank_pressure>=supply", dict(tank_pressure=200e5), ["tank_pressure"]),
    ("stroke_limit>chamber", dict(stroke_limit=1.0), ["stroke_limit"]),
]


@pytest.mark.parametrize("kwargs, words", [c[1:] for c in PARAMS_BAD], ids=[c[0] for c in PARAMS_BAD])
def test_plant_params_bad(kwargs, words):
    expect(ParameterError, lambda: hsa.PlantParams(**kwargs), *words)


def test_plant_params_replace_is_checked():
    expect(ParameterError, lambda: hsa.PlantParams().replace(mass=-1.0), "mass")
    expect(ParameterError, lambda: hsa.PlantParams().replace(foo=1.0), "foo")


@pytest.mark.parametrize(
    "value", [10**7, np.int64(10**7), np.float64(1e7), Decimal("1e7"), Fraction(10**7, 1)],
    ids=["int", "np.int64", "np.float64", "Decimal", "Fraction"],
)
def test_plant_params_numbers_of_every_kind(value):
    assert hsa.PlantParams(supply_pressure=value).supply_pressure == 1e7


# ----------------------------------------------------------------------- Fault

FAULT_BAD = [
    ("time=nan", dict(time=float("nan"), clearance=1e-3), ["time"]),
    ("time=-1", dict(time=-1.0, clearance=1e-3), ["time"]),
    ("time=inf", dict(time=float("inf"), clearance=1e-3), ["time"]),
    ("time=10**400", dict(time=10**400, clearance=1e-3), ["time"]),
    ("time=str", dict(time="1", clearance=1e-3), ["time"]),
    ("time=None", dict(time=None, clearance=1e-3), ["time"]),
    ("no change", dict(time=1.0), ["at least one"]),
    ("only None", dict(time=1.0, clearance=None), ["at least one"]),
    ("unknown field", dict(time=1.0, mass=3.0), ["mass"]),
    ("clearance=str", dict(time=1.0, clearance="a"), ["clearance"]),
    ("clearance=True", dict(time=1.0, clearance=True), ["clearance"]),
    ("clearance=nan", dict(time=1.0, clearance=float("nan")), ["clearance"]),
    ("clearance=array", dict(time=1.0, clearance=np.array([1e-3])), ["clearance"]),
]


@pytest.mark.parametrize("kwargs, words", [c[1:] for c in FAULT_BAD], ids=[c[0] for c in FAULT_BAD])
def test_fault_bad(kwargs, words):
    expect(ParameterError, lambda: hsa.Fault(**kwargs), *words)


# --------------------------------------------------------------------- Command

COMMAND_BAD = [
    ("sine amplitude=nan", lambda: hsa.Command.sine(amplitude=float("nan")), ["finite"]),
    ("sine amplitude=str", lambda: hsa.Command.sine(amplitude="x"), ["amplitude"]),
    ("sampled interval=0", lambda: hsa.Command.sampled([1.0, 2.0], 0.0), ["interval"]),
    ("sampled interval=nan", lambda: hsa.Command.sampled([1.0, 2.0], float("nan")), ["interval"]),
    ("sampled start=nan", lambda: hsa.Command.sampled([1.0, 2.0], 0.1, start_time=float("nan")), ["start"]),
    ("sampled no values", lambda: hsa.Command.sampled([], 0.1), ["no samples"]),
    ("sampled cubic", lambda: hsa.Command.sampled([1.0, 2.0], 0.1, interpolation="cubic"), ["interpolation"]),
    ("sampled interpolation=3", lambda: hsa.Command.sampled([1.0, 2.0], 0.1, interpolation=3), ["interpolation"]),
    ("at(str)", lambda: hsa.Command.paper().at("1"), ["t"]),
    ("at(nan)", lambda: hsa.Command.paper().at(float("nan")), ["t"]),
    ("at(inf)", lambda: hsa.Command.paper().at(float("inf")), ["t"]),
    ("sampled at(nan)", lambda: hsa.Command.sampled([1.0, 2.0, 3.0], 0.1, interpolation="linear").at(float("nan")), ["t"]),
]


@pytest.mark.parametrize("call, words", [c[1:] for c in COMMAND_BAD], ids=[c[0] for c in COMMAND_BAD])
def test_command_bad(call, words):
    expect(ParameterError, call, *words)


def test_command_sampled_2d_values():
    expect(DataError, lambda: hsa.Command.sampled([[1.0, 2.0]], 0.1), "values", "1-D")


@pytest.mark.parametrize(
    "values, t, expected",
    [([1e308, -1e308], 0.5, 0.0), ([-1.7e308, 1.7e308], 0.25, -0.85e308)],
    ids=["midpoint of +-1e308", "quarter of +-1.7e308"],
)
def test_command_linear_interpolation_of_large_values(values, t, expected):
    value = hsa.Command.sampled(values, 1.0, interpolation="linear").at(t)
    assert np.isfinite(value) and abs(value - expected) <= 1e-12 * max(1.0, abs(expected)), value


# ------------------------------------------------------------ burg, AIC, Burg

BURG_BAD = [
    ("order=10**10", lambda x: hsa.burg(x, 10**10), DataError, ["too short", "10000000001"]),
    ("order=2**63", lambda x: hsa.burg(x, 2**63), DataError, ["too short"]),
    ("order=2**70", lambda x: hsa.burg(x, 2**70), ParameterError, ["order"]),
    ("order=-3", lambda x: hsa.burg(x, -3), ParameterError, ["order"]),
    ("order=0", lambda x: hsa.burg(x, 0), ParameterError, ["order"]),
    ("order=3.0", lambda x: hsa.burg(x, 3.0), ParameterError, ["order"]),
    ("order=True", lambda x: hsa.burg(x, True), ParameterError, ["order"]),
    ("order=str", lambda x: hsa.burg(x, "3"), ParameterError, ["order"]),
    ("zeros", lambda x: hsa.burg(np.zeros(50), 3), DataError, ["zero energy"]),
    ("constant demeaned", lambda x: hsa.burg(np.ones(50), 3, demean=True), DataError, ["zero energy"]),
    ("NaN", lambda x: hsa.burg(np.r_[x[:5], np.nan, x[6:]], 3), DataError, ["NaN", "sample 5"]),
    ("inf", lambda x: hsa.burg(np.r_[x[:5], np.inf, x[6:]], 3), DataError, ["inf", "sample 5"]),
    ("complex", lambda x: hsa.burg(x + 0j, 3), DataError, ["complex"]),
    ("str", lambda x: hsa.burg("abc", 3), DataError, ["x"]),
    ("2-D", lambda x: hsa.burg(np.c_[x, x], 3), DataError, ["1-D"]),
    ("scalar", lambda x: hsa.burg(3.0, 3), DataError, ["1-D"]),
    ("empty", lambda x: hsa.burg([], 3), DataError, ["too short"]),
    ("boolean", lambda x: hsa.burg(np.ones(10, bool), 3), DataError, ["boolean"]),
    ("object", lambda x: hsa.burg(np.array([1, None, 3] * 10, dtype=object), 3), DataError, ["object"]),
    ("exactly predictable", lambda x: hsa.burg(np.tile([1.0, -1.0], 20), 3), DataError, ["order 2"]),
    ("reflection order=10**10", lambda x: hsa.reflection_coefficients(x, 10**10), DataError, ["too short"]),
    ("aic max_order=0", lambda x: hsa.aic(x, 0), ParameterError, ["max_order"]),
    ("aic max_order=10**12", lambda x: hsa.aic(x, 10**12), DataError, ["too short"]),
    ("aic_order max_order=-1", lambda x: hsa.aic_order(x, -1), ParameterError, ["max_order = -1 is out of range"]),
    ("burg order=-1", lambda x: hsa.burg(x, -1), ParameterError, ["order = -1 is out of range"]),
    ("burg order=0", lambda x: hsa.burg(x, 0), ParameterError, ["order", "at least 1"]),
    ("burg order=1.0", lambda x: hsa.burg(x, 1.0), ParameterError, ["order must be a non-negative integer"]),
    ("aic_order NaN", lambda x: hsa.aic_order(np.r_[np.nan, x], 5), DataError, ["NaN"]),
    ("aic_order exactly predictable", lambda x: hsa.aic_order(np.tile([1.0, -1.0], 20), 3), DataError, ["order 2"]),
]


@pytest.mark.parametrize("call, cls, words", [c[1:] for c in BURG_BAD], ids=[c[0] for c in BURG_BAD])
def test_burg_aic_bad(series, call, cls, words):
    expect(cls, lambda: call(series), *words)


@pytest.mark.parametrize("flag, meaning", [(1, True), (0, False), ("yes", None)], ids=["1", "0", "str"])
def test_burg_demean_of_the_wrong_type(series, flag, meaning):
    """A truthy int may mean the bool; anything else is a ParameterError naming demean."""
    if meaning is None:
        expect(ParameterError, lambda: hsa.burg(series, 3, demean=flag), "demean")
        return
    try:
        got = hsa.burg(series, 3, demean=flag)[0]
    except ParameterError as err:
        assert "demean" in str(err)
    else:
        np.testing.assert_array_equal(got, hsa.burg(series, 3, demean=meaning)[0])


@pytest.mark.parametrize("scale", [1e150, 1e-160, 1e-300], ids=["x1e150", "x1e-160", "x1e-300"])
def test_burg_is_scale_invariant(series, scale):
    # the coefficients do not depend on the size; the noise variance of
    # the 1e-300 series (~1e-600) is no float: a DataError says so
    phi, _ = hsa.burg(series, 3)
    try:
        phi_scaled, variance = hsa.burg(series * scale, 3)
    except DataError as err:
        assert scale == 1e-300 and "noise variance" in str(err)
    else:
        np.testing.assert_allclose(phi_scaled, phi, rtol=0, atol=1e-12)
        assert variance > 0.0
    np.testing.assert_allclose(hsa.reflection_coefficients(series * scale, 3),
                               hsa.reflection_coefficients(series, 3), rtol=0, atol=1e-12)


def test_burg_scaled_by_1e300(series):
    # Burg is scale invariant: the coefficients exist; only the noise
    # variance (~1e598) does not fit in a float. Either the same
    # coefficients with a finite variance, or a DataError that says so.
    phi, _ = hsa.burg(series, 3)
    try:
        phi_scaled, variance = hsa.burg(series * 1e300, 3)
    except HsaError as err:
        assert type(err) is DataError, f"{type(err).__name__}: {err}"
        assert "noise variance" in str(err)
    else:
        np.testing.assert_allclose(phi_scaled, phi, rtol=0, atol=1e-12)
        assert np.isfinite(variance)


def test_reflection_coefficients_are_scale_invariant(series):
    # they do not involve the noise variance at all
    k = hsa.reflection_coefficients(series, 3)
    np.testing.assert_allclose(hsa.reflection_coefficients(series * 1e300, 3), k, rtol=0, atol=1e-12)


def test_burg_noise_variance_of_a_tiny_series_is_not_zero(series):
    # a zero noise variance claims the series is exactly predictable
    try:
        _, variance = hsa.burg(series * 1e-300, 3)
    except DataError as err:
        assert "noise variance" in str(err)
    else:
        assert variance > 0.0, "noise variance 0 for a series that is not exactly predictable"


def test_burg_subnormal_values_are_not_all_zeros(series):
    # 1e-315 is subnormal: the input itself keeps ~8 digits; its noise
    # variance (~1e-630) is no float, the coefficients are
    expect(DataError, lambda: hsa.burg(series * 1e-315, 3), "noise variance")
    np.testing.assert_allclose(hsa.reflection_coefficients(series * 1e-315, 3),
                               hsa.reflection_coefficients(series, 3), atol=1e-4)


def test_aic_order_is_scale_invariant(series):
    order = hsa.aic_order(series, 10)
    assert hsa.aic_order(series * 1e300, 10) == order
    assert hsa.aic_order(series * 1e-300, 10) == order


@pytest.mark.parametrize(
    "values", [np.float16, np.float32, np.int32, np.uint8], ids=["float16", "float32", "int32", "uint8"]
)
def test_burg_accepts_every_real_dtype(series, values):
    x = (series * 100).astype(values) if values in (np.int32, np.uint8) else series.astype(values)
    phi, variance = hsa.burg(x, 2)
    assert all_finite(phi, variance) and variance > 0


# ---------------------------------------------------- confidence value, shape

CV_BAD = [
    ("d=-1", lambda: hsa.confidence_value(-1.0, 1.0), DataError, [">= 0"]),
    ("d=nan", lambda: hsa.confidence_value(float("nan"), 1.0), DataError, ["NaN"]),
    ("a=nan", lambda: hsa.confidence_value(1.0, float("nan")), ParameterError, ["shape"]),
    ("a=inf", lambda: hsa.confidence_value(1.0, float("inf")), ParameterError, ["shape"]),
    ("a=str", lambda: hsa.confidence_value(1.0, "x"), ParameterError, ["a"]),
    ("a=None", lambda: hsa.confidence_value(1.0, None), ParameterError, ["a"]),
    ("a=True", lambda: hsa.confidence_value(1.0, True), ParameterError, ["a"]),
    ("a=10**400", lambda: hsa.confidence_value(1.0, 10**400), ParameterError, ["a"]),
    ("a=array", lambda: hsa.confidence_value(1.0, np.array([1.0, 2.0])), ParameterError, ["a"]),
    ("d=str", lambda: hsa.confidence_value("x", 1.0), DataError, ["d"]),
    ("d=complex", lambda: hsa.confidence_value(1 + 1j, 1.0), DataError, ["complex"]),
    ("d=complex array", lambda: hsa.confidence_value(np.array([1 + 2j]), 1.0), DataError, ["complex"]),
    ("calibrate empty", lambda: hsa.calibrate_shape([]), DataError, ["too short"]),
    ("calibrate level=1", lambda: hsa.calibrate_shape([1.0, 2.0, 3.0], level=1.0), ParameterError, ["level"]),
    ("calibrate level=nan", lambda: hsa.calibrate_shape([1.0, 2.0, 3.0], level=float("nan")), ParameterError, ["level"]),
    ("calibrate level=True", lambda: hsa.calibrate_shape([1.0, 2.0, 3.0], level=True), ParameterError, ["level"]),
    ("calibrate inf", lambda: hsa.calibrate_shape([1.0, np.inf, 3.0]), DataError, ["inf"]),
    ("calibrate negative distances", lambda: hsa.calibrate_shape([-1.0, -2.0, -3.0]), DataError, ["-"]),
    ("calibrate 2-D", lambda: hsa.calibrate_shape([[1.0, 2.0]]), DataError, ["1-D"]),
]


@pytest.mark.parametrize("call, cls, words", [c[1:] for c in CV_BAD], ids=[c[0] for c in CV_BAD])
def test_confidence_value_bad(call, cls, words):
    expect(cls, call, *words)


def test_confidence_value_negative_distance_is_not_called_non_finite():
    message = expect(DataError, lambda: hsa.confidence_value(-1.0, 1.0))
    assert "non-finite" not in message, message


@pytest.mark.parametrize("a", [0.0, 1.0, 5.0, 1e16, 1e200, -5.0], ids=str)
def test_confidence_value_range(a):
    d = np.array([0.0, 1e-300, 0.5, 1.0, 10.0, 1e16, 1e300, np.inf])
    cv = hsa.confidence_value(d, a)
    assert np.all((cv >= 0.0) & (cv <= 1.0)) and cv[0] == 1.0 and cv[-1] == 0.0, cv
    assert np.all(np.diff(cv) <= 0.0), "CV must not grow with the distance"


def test_confidence_value_keeps_the_shape_of_its_input():
    assert isinstance(hsa.confidence_value(1.0, 1.0), float)
    assert hsa.confidence_value([[1.0, 2.0], [3.0, 4.0]], 1.0).shape == (2, 2)
    assert hsa.confidence_value([], 1.0).shape == (0,)


def test_calibrate_shape_hits_the_level():
    d = [0.2, 0.9, 0.5, 1.4, 0.7, 3.0]
    a = hsa.calibrate_shape(d, level=0.9)
    assert a >= 0 and abs(hsa.confidence_value(float(np.median(d)), a) - 0.9) < 1e-12


# -------------------------------------------------------- Mahalanobis space


@pytest.mark.parametrize(
    "scale", [1e150, 1e-150, 1e160, 1e200, 1e300, 1e-200, 1e-300], ids=lambda s: f"x{s:g}"
)
def test_mahalanobis_distance_is_scale_invariant(features, scale):
    F, G = features
    expected = hsa.MahalanobisSpace().fit(F).distance(G)
    got = hsa.MahalanobisSpace().fit(F * scale).distance(G * scale)
    np.testing.assert_allclose(got, expected, rtol=1e-9)


def _finite_or_data_error(call):
    try:
        value = call()
    except DataError:
        return
    assert all_finite(value), f"got {value}"


def test_mahalanobis_far_spot_distance(space):
    _finite_or_data_error(lambda: space.distance([[1e300, -1e300, 1e300]]))


def test_mahalanobis_far_spot_contributions(space):
    _finite_or_data_error(lambda: space.contributions([[1e300, -1e300, 1e300]]))


MTS_BAD = [
    ("distance NaN", lambda s, F: s.distance([[np.nan, 0, 0]]), ["NaN", "feature 0"]),
    ("distance 2 features", lambda s, F: s.distance([[0.0, 0.0]]), ["2 features", "3"]),
    ("distance 1-D", lambda s, F: s.distance([0.0, 0.0, 0.0]), ["features"]),
    ("distance 3-D", lambda s, F: s.distance(np.zeros((1, 1, 3))), ["2-D"]),
    ("distance complex", lambda s, F: s.distance(np.zeros((1, 3)) + 1j), ["complex"]),
    ("distance str", lambda s, F: s.distance("abc"), ["spots"]),
    ("contributions inf", lambda s, F: s.contributions([[0, np.inf, 0]]), ["inf"]),
    ("fit too few", lambda s, F: hsa.MahalanobisSpace().fit(F[:3]), ["too short", "4 needed"]),
    ("fit constant feature", lambda s, F: hsa.MahalanobisSpace().fit(np.c_[F[:, :2], np.ones(len(F))]), ["feature 2", "constant"]),
    ("fit collinear", lambda s, F: hsa.MahalanobisSpace().fit(np.c_[F[:, :2], 2 * F[:, 0]]), ["positive definite"]),
    ("fit NaN", lambda s, F: hsa.MahalanobisSpace().fit(np.where(F > 2.5, np.nan, F)), ["NaN", "row"]),
    ("fit no columns", lambda s, F: hsa.MahalanobisSpace().fit(np.zeros((5, 0))), ["no feature"]),
    ("fit empty", lambda s, F: hsa.MahalanobisSpace().fit([]), ["too short"]),
    ("fit str", lambda s, F: hsa.MahalanobisSpace().fit([["a", "b"]]), ["F"]),
]


@pytest.mark.parametrize("call, words", [c[1:] for c in MTS_BAD], ids=[c[0] for c in MTS_BAD])
def test_mahalanobis_bad(space, features, call, words):
    expect(DataError, lambda: call(space, features[0]), *words)


def test_mahalanobis_no_spots_keep_their_width(space):
    assert space.distance(np.zeros((0, 3))).shape == (0,)
    assert space.contributions(np.zeros((0, 3))).shape == (0, 3)


def test_mahalanobis_unfitted():
    expect(NotFittedError, lambda: hsa.MahalanobisSpace().distance([[0.0]]), "fit")


def _space_json(space, **changes):
    data = json.loads(space.space_.to_json())
    data.update(changes)
    return json.dumps(data)


def _matrix(rows, cols, data):
    return {"rows": rows, "cols": cols, "data": list(data)}


MTS_JSON_BAD = [
    ("no features", dict(mean=[], std=[], correlation=_matrix(0, 0, []), inverse=_matrix(0, 0, [])), [[[]]]),
    ("indefinite correlation", dict(mean=[0, 0], std=[1, 1], correlation=_matrix(2, 2, [1, 2, 2, 1]),
                                    inverse=_matrix(2, 2, [-1 / 3, 2 / 3, 2 / 3, -1 / 3])), [[1.0, -1.0]]),
    ("asymmetric correlation", dict(mean=[0, 0], std=[1, 1], correlation=_matrix(2, 2, [1, 0.5, 0, 1]),
                                    inverse=_matrix(2, 2, [1, -0.5, 0, 1])), [[1.0, -1.0]]),
    ("std 1e-300", dict(std=[1e-300, 1.0, 1.0]), [[1e10, 0.0, 0.0]]),
    ("mean 1e308", dict(mean=[1e308, 0.0, 0.0]), [[-1e308, 0.0, 0.0]]),
]


@pytest.mark.parametrize("changes, spot", [c[1:] for c in MTS_JSON_BAD], ids=[c[0] for c in MTS_JSON_BAD])
def test_mahalanobis_from_inconsistent_json_then_used(space, changes, spot):
    """Either the JSON is refused, or every distance is a number >= 0."""
    try:
        built = _core.MahalanobisSpace(_space_json(space, **changes))
        d = built.distance(np.array(spot, dtype=float).reshape(len(spot), -1))
    except DataError:
        return
    assert all_finite(d) and np.all(d >= 0), f"distance {d}"


MTS_JSON_REFUSED = [
    ("negative std", dict(std=[-1.0, 1.0, 1.0]), ["standard deviation"]),
    ("2 means for 3", dict(mean=[0.0, 0.0]), ["means"]),
    ("inverse is not the inverse", None, ["inverse"]),
    ("unknown field", dict(foo=1), ["foo"]),
    ("matrix data short", dict(correlation=_matrix(3, 3, [1.0])), ["3 x 3"]),
]


@pytest.mark.parametrize("changes, words", [c[1:] for c in MTS_JSON_REFUSED], ids=[c[0] for c in MTS_JSON_REFUSED])
def test_mahalanobis_json_refused(space, changes, words):
    if changes is None:
        changes = dict(inverse=json.loads(space.space_.to_json())["correlation"])
    expect(DataError, lambda: _core.MahalanobisSpace(_space_json(space, **changes)), *words)


@pytest.mark.parametrize("text", ["nope", None, 3], ids=["not JSON", "None", "int"])
def test_mahalanobis_json_not_text(text):
    expect(DataError, lambda: _core.MahalanobisSpace(text), "JSON")


# ------------------------------------------------------------------ RBFNetwork

RBF_SETTINGS_BAD = [
    ("spread=0", dict(spread=0.0), ParameterError, ["spread"]),
    ("spread=nan", dict(spread=float("nan")), ParameterError, ["spread"]),
    ("spread=str", dict(spread="1"), ParameterError, ["spread"]),
    ("spread=None", dict(spread=None), ParameterError, ["spread"]),
    ("goal=-1", dict(goal=-1.0), ParameterError, ["goal"]),
    ("goal=inf", dict(goal=float("inf")), ParameterError, ["goal"]),
    ("max_neurons=-1", dict(max_neurons=-1), ParameterError, ["max_neurons"]),
    ("max_neurons=0", dict(max_neurons=0), ParameterError, ["max_neurons"]),
    ("max_neurons=2**70", dict(max_neurons=2**70), ParameterError, ["max_neurons"]),
    ("max_neurons=1.5", dict(max_neurons=1.5), ParameterError, ["max_neurons"]),
    ("max_neurons=True", dict(max_neurons=True), ParameterError, ["max_neurons"]),
    ("goal_metric=rmse", dict(goal_metric="rmse"), ParameterError, ["goal_metric"]),
    ("goal_metric=3", dict(goal_metric=3), ParameterError, ["goal_metric"]),
    ("rank_tol=1", dict(rank_tol=1.0), ParameterError, ["rank_tol"]),
    ("rank_tol=-1", dict(rank_tol=-1.0), ParameterError, ["rank_tol"]),
]


@pytest.mark.parametrize("kwargs, cls, words", [c[1:] for c in RBF_SETTINGS_BAD], ids=[c[0] for c in RBF_SETTINGS_BAD])
def test_rbf_settings_bad(rbf_data, kwargs, cls, words):
    X, t = rbf_data
    expect(cls, lambda: hsa.RBFNetwork(**kwargs).fit(X, t), *words)


RBF_DATA_BAD = [
    ("X NaN", lambda X, t: (np.where(X > 0.9, np.nan, X), t), ["NaN", "inputs", "row"]),
    ("t inf", lambda X, t: (X, np.where(t > 0.5, np.inf, t)), ["inf", "targets"]),
    ("rows differ", lambda X, t: (X, t[:-1]), ["60", "59"]),
    ("no rows", lambda X, t: (np.zeros((0, 2)), np.zeros(0)), ["too short"]),
    ("no input columns", lambda X, t: (np.zeros((5, 0)), np.zeros(5)), ["too short"]),
    ("no target columns", lambda X, t: (X, np.zeros((60, 0))), ["too short"]),
    ("X 3-D", lambda X, t: (np.zeros((3, 3, 3)), np.zeros(3)), ["2-D"]),
    ("X complex", lambda X, t: (X + 0j, t), ["complex"]),
    ("X str", lambda X, t: ([["a", "b"]], [1.0]), ["X"]),
]


@pytest.mark.parametrize("make, words", [c[1:] for c in RBF_DATA_BAD], ids=[c[0] for c in RBF_DATA_BAD])
def test_rbf_data_bad(rbf_data, make, words):
    X, t = make(*rbf_data)
    expect(DataError, lambda: hsa.RBFNetwork().fit(X, t), *words)


@pytest.mark.parametrize("scale", [1e100, 1e-100], ids=["x1e100", "x1e-100"])
def test_rbf_targets_scaled(rbf_data, scale):
    X, t = rbf_data
    plain = hsa.RBFNetwork(spread=0.5, max_neurons=10).fit(X, t)
    scaled = hsa.RBFNetwork(spread=0.5, max_neurons=10).fit(X, t * scale)
    assert scaled.selected_ == plain.selected_
    np.testing.assert_allclose(scaled.predict(X[:5]) / scale, plain.predict(X[:5]), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(scaled.mse_history_ / scale**2, plain.mse_history_, rtol=1e-9)


@pytest.mark.parametrize("scale", [1e200, 1e-200], ids=["x1e200", "x1e-200"])
def test_rbf_targets_whose_mse_is_no_number(rbf_data, scale):
    # the MSE of targets ~1e200 is ~1e399 (inf), of targets ~1e-200 ~1e-401
    # (0): neither is a number, so the fit says so instead of reporting it
    X, t = rbf_data
    expect(DataError, lambda: hsa.RBFNetwork(spread=0.5, max_neurons=10).fit(X, t * scale),
           "RBF targets", "rescale")


@pytest.mark.parametrize("scale", [1e100, 1e200, 1e-200], ids=["x1e100", "x1e200", "x1e-200"])
def test_rbf_inputs_and_spread_scaled(rbf_data, net, scale):
    X, t = rbf_data
    scaled = hsa.RBFNetwork(spread=0.5 * scale, max_neurons=10).fit(X * scale, t)
    np.testing.assert_allclose(scaled.predict(X[:5] * scale), net.predict(X[:5]), atol=1e-9)


def test_rbf_tiny_spread(rbf_data):
    # width = sqrt(ln 2) / spread overflows its square; each neuron then
    # answers only at its own centre, which is still a well-defined network
    X, t = rbf_data
    try:
        fitted = hsa.RBFNetwork(spread=1e-300, max_neurons=10).fit(X, t)
    except ParameterError as err:
        assert "spread" in str(err)
    else:
        assert all_finite(fitted.predict(X))


PREDICT_BAD = [
    ("3 columns", lambda n: n.predict(np.zeros((3, 3))), DataError, ["2 inputs", "3 columns"]),
    ("NaN", lambda n: n.predict([[np.nan, 0.0]]), DataError, ["NaN"]),
    ("3-D", lambda n: n.predict(np.zeros((1, 1, 2))), DataError, ["2-D"]),
    ("unfitted", lambda n: hsa.RBFNetwork().predict([[0.0, 0.0]]), NotFittedError, ["fit"]),
    ("unfitted centers_", lambda n: hsa.RBFNetwork().centers_, NotFittedError, ["fit"]),
    ("set_params unknown", lambda n: hsa.RBFNetwork().set_params(foo=1), ParameterError, ["foo"]),
]


@pytest.mark.parametrize("call, cls, words", [c[1:] for c in PREDICT_BAD], ids=[c[0] for c in PREDICT_BAD])
def test_rbf_predict_bad(net, call, cls, words):
    expect(cls, lambda: call(net), *words)


def test_rbf_predict_far_away_is_finite(net):
    assert all_finite(net.predict([[1e300, -1e300]]))


def _net_json(net, **changes):
    data = json.loads(net.model_.to_json())
    data.update(changes)
    return json.dumps(data)


def test_rbf_from_json_with_huge_weights_then_used(net):
    k = len(net.selected_)
    text = _net_json(net, weights=_matrix(k, 1, [1e308] * k))
    centre = np.asarray(net.centers_[:1])
    _finite_or_data_error(lambda: _core.RbfNetwork(text).predict(centre))


RBF_JSON_BAD = [
    ("no neurons", dict(centers=_matrix(0, 2, [])), ["no neurons"]),
    ("rows 2**64-1", dict(centers=_matrix(2**64 - 1, 2, [])), ["2"]),
    ("no outputs", dict(bias=[]), ["no outputs"]),
    ("unknown field", dict(foo=1), ["foo"]),
    ("stop reason", dict(stop_reason="foo"), ["foo"]),
]


@pytest.mark.parametrize("changes, words", [c[1:] for c in RBF_JSON_BAD], ids=[c[0] for c in RBF_JSON_BAD])
def test_rbf_json_refused(net, changes, words):
    expect(DataError, lambda: _core.RbfNetwork(_net_json(net, **changes)), *words)


@pytest.mark.parametrize("text", ["{", None, 3], ids=["not JSON", "None", "int"])
def test_rbf_json_not_text(text):
    expect(DataError, lambda: _core.RbfNetwork(text), "JSON")


# -------------------------------------------------------------- Assessor.fit

ASSESSOR_SETTINGS_BAD = [
    ("input_lags=10**9", dict(input_lags=10**9), "input_lags"),
    ("input_lags=0", dict(input_lags=0), "input_lags"),
    ("input_lags=-1", dict(input_lags=-1), "input_lags"),
    ("input_lags=2.0", dict(input_lags=2.0), "input_lags"),
    ("input_lags=True", dict(input_lags=True), "input_lags"),
    ("input_lags=2**64", dict(input_lags=2**64), "input_lags"),
    ("input_lags=str", dict(input_lags="2"), "input_lags"),
    ("output_lags=10**9", dict(output_lags=10**9), "output_lags"),
    ("observer_neurons=0", dict(observer_neurons=0), "observer_neurons"),
    ("observer_neurons=-1", dict(observer_neurons=-1), "observer_neurons"),
    ("threshold_neurons=0", dict(threshold_neurons=0), "threshold_neurons"),
    ("window=3 (<= order)", dict(window=3), "window"),
    ("window=2**40", dict(window=2**40), "window"),
    ("order=0", dict(order=0), "order"),
    ("order=-3", dict(order=-3), "order"),
    ("order=2**70", dict(order=2**70), "order"),
    ("beta=-1", dict(beta=-1.0), "beta"),
    ("beta=nan", dict(beta=float("nan")), "beta"),
    ("output_scale=0", dict(output_scale=0.0), "output_scale"),
    ("output_scale=inf", dict(output_scale=float("inf")), "output_scale"),
    ("shape=nan", dict(shape=float("nan")), "shape"),
    ("shape=str", dict(shape="1"), "shape"),
    ("reference_level=0", dict(reference_level=0.0), "reference_level"),
    ("reference_level=1", dict(reference_level=1.0), "reference_level"),
    ("sample_time=0", dict(sample_time=0.0), "sample_time"),
    ("sample_time=-1", dict(sample_time=-1.0), "sample_time"),
    ("observer_goal=-1", dict(observer_goal=-1.0), "observer_goal"),
    ("threshold_goal=-1", dict(threshold_goal=-1.0), "threshold_goal"),
    ("observer_spread=0", dict(observer_spread=0.0), "observer_spread"),
    ("threshold_spread=0", dict(threshold_spread=0.0), "threshold_spread"),
    ("rank_tol=1", dict(rank_tol=1.0), "rank_tol"),
]


@pytest.mark.parametrize("kwargs, name", [c[1:] for c in ASSESSOR_SETTINGS_BAD], ids=[c[0] for c in ASSESSOR_SETTINGS_BAD])
def test_assessor_settings_bad(train, kwargs, name):
    expect(ParameterError, lambda: hsa.Assessor(**kwargs).fit(train.r, train.y), name)


def test_assessor_set_params_unknown():
    expect(ParameterError, lambda: hsa.Assessor().set_params(foo=1), "foo")


ASSESSOR_DATA_BAD = [
    ("too short", lambda r, y: (r[:150], y[:150]), ["200 needed", "150"]),
    ("empty", lambda r, y: (r[:0], y[:0]), ["too short", "200 needed, 0 given"]),
    ("lengths differ", lambda r, y: (r, y[:-1]), ["600", "599"]),
    ("NaN in r", lambda r, y: (np.r_[r[:10], np.nan, r[11:]], y), ["command r", "sample 10"]),
    ("inf in y", lambda r, y: (r, np.r_[y[:20], np.inf, y[21:]]), ["position y", "sample 20"]),
    ("2-D r", lambda r, y: (np.c_[r, r], y), ["r", "1-D"]),
    ("DataFrame r", lambda r, y: (pd.DataFrame({"r": r, "y": y}), y), ["r", "1-D"]),
    ("one-column DataFrame y", lambda r, y: (r, pd.DataFrame({"y": y})), ["y", "1-D"]),
    ("complex y", lambda r, y: (r, y + 1j), ["complex"]),
    ("str r", lambda r, y: (np.array(["a"] * len(r)), y), ["r"]),
    ("all zeros", lambda r, y: (np.zeros(600), np.zeros(600)), ["command r", "never changes"]),
]


@pytest.mark.parametrize("make, words", [c[1:] for c in ASSESSOR_DATA_BAD], ids=[c[0] for c in ASSESSOR_DATA_BAD])
def test_assessor_fit_data_bad(train, make, words):
    r, y = make(train.r, train.y)
    expect(DataError, lambda: hsa.Assessor().fit(r, y), *words)


def test_assessor_fit_finite_1e306_is_not_called_non_finite(train):
    y = np.r_[train.y[:-1], 1e306]
    message = expect(DataError, lambda: hsa.Assessor().fit(train.r, y))
    assert "non-finite" not in message, message


def test_assessor_fit_accepts_pandas_series(train, assessor):
    fitted = hsa.Assessor().fit(pd.Series(train.r), pd.Series(train.y))
    assert fitted.shape_ == assessor.shape_


def test_assessor_huge_sample_time_gives_finite_spot_times(train):
    try:
        fitted = hsa.Assessor(sample_time=1e308).fit(train.r, train.y)
    except ParameterError as err:
        assert "sample_time" in str(err)
    else:
        assert all_finite(fitted.training_.spot_time), fitted.training_.spot_time


def test_assessor_shape_1e16_gives_cv_in_range(train, test_run):
    result = hsa.Assessor(shape=1e16).fit(train.r, train.y).assess(test_run.r, test_run.y)
    assert np.all((result.cv >= 0) & (result.cv <= 1))


def test_assessor_training_is_the_fits_assessment(assessor, train):
    again = assessor.assess(train.r, train.y)
    np.testing.assert_array_equal(again.cv, assessor.training_.cv)
    cv = assessor.training_.cv
    assert np.all((cv >= 0) & (cv <= 1)) and np.all(assessor.training_.md >= 0)


# ------------------------------------------------------------ Assessor.assess


def test_assess_one_nan_gives_an_invalid_spot(assessor, test_run):
    y = test_run.y.copy()
    y[75] = np.nan
    result = assessor.assess(test_run.r, y)
    clean = assessor.assess(test_run.r, test_run.y)
    assert list(result.status) == ["assessed", "invalid"] + ["assessed"] * 4
    assert list(result.bad_samples) == [0, 1, 0, 0, 0, 0]
    assert np.isnan(result.cv[1]) and np.isnan(result.md[1])
    assert result.cv[0] == clean.cv[0]
    assessed = result.status == "assessed"
    assert np.all((result.cv[assessed] >= 0) & (result.cv[assessed] <= 1))


def test_a_masked_sample_is_missing_as_nan_is(assessor, test_run):
    mask = np.zeros(len(test_run.y), dtype=bool)
    mask[75] = True
    y = test_run.y.copy()
    y[75] = np.nan
    nan = assessor.assess(test_run.r, y)
    result = assessor.assess(test_run.r, np.ma.masked_array(test_run.y, mask))
    assert list(result.bad_samples) == [0, 1, 0, 0, 0, 0]
    np.testing.assert_array_equal(result.cv, nan.cv)
    spots = assessor.stream().push_many(np.ma.masked_array(test_run.r, mask), test_run.y)
    assert [s.bad_samples for s in spots] == [0, 1, 0, 0, 0, 0]
    expect(DataError, lambda: assessor.assess(test_run.r, np.ma.masked_array(test_run.y, mask), strict=True),
           "position y", "sample 75")


def test_assess_one_nan_strict_is_a_data_error(assessor, test_run):
    y = test_run.y.copy()
    y[75] = np.nan
    expect(DataError, lambda: assessor.assess(test_run.r, y, strict=True), "position y", "sample 75")


ASSESS_BAD = [
    ("too short", lambda r, y: (r[:49], y[:49]), {}, ["50 needed", "49"]),
    ("lengths differ", lambda r, y: (r, y[:-1]), {}, ["300", "299"]),
    ("2-D r", lambda r, y: (np.c_[r, r], y), {}, ["1-D"]),
    ("DataFrame r", lambda r, y: (pd.DataFrame({"r": r, "y": y}), y), {}, ["1-D"]),
    ("complex r", lambda r, y: (r + 1j, y), {}, ["complex"]),
    ("all NaN strict", lambda r, y: (np.full(300, np.nan), np.full(300, np.nan)), {"strict": True}, ["NaN", "sample 0"]),
]


@pytest.mark.parametrize("make, kwargs, words", [c[1:] for c in ASSESS_BAD], ids=[c[0] for c in ASSESS_BAD])
def test_assess_bad(assessor, test_run, make, kwargs, words):
    r, y = make(test_run.r, test_run.y)
    expect(DataError, lambda: assessor.assess(r, y, **kwargs), *words)


@pytest.mark.parametrize("flag, meaning", [(1, True), (None, False), ("yes", None)], ids=["1", "None", "str"])
def test_assess_strict_of_the_wrong_type(assessor, test_run, flag, meaning):
    """strict=1 may mean True and None the default; a str is a ParameterError naming strict."""
    call = lambda: assessor.assess(test_run.r, test_run.y, strict=flag)  # noqa: E731
    if meaning is None:
        expect(ParameterError, call, "strict")
        return
    try:
        got = call()
    except ParameterError as err:
        assert "strict" in str(err)
    else:
        np.testing.assert_array_equal(got.cv, assessor.assess(test_run.r, test_run.y, strict=meaning).cv)


def test_assess_finite_1e306_strict_is_not_called_non_finite(assessor, test_run):
    y = np.r_[test_run.y[:-60], np.full(60, 1e306)]
    message = expect(DataError, lambda: assessor.assess(test_run.r, y, strict=True))
    assert "non-finite" not in message, message


def test_assess_all_nan_gives_invalid_spots(assessor):
    result = assessor.assess(np.full(300, np.nan), np.full(300, np.nan))
    assert list(result.status) == ["invalid"] * 6 and np.all(np.isnan(result.cv))


@pytest.mark.parametrize(
    "make, what", [(lambda r, y: (r, y * 1e200), "position y"), (lambda r, y: (r * 1e300, y), "command r"),
                   (lambda r, y: (r * 1e3, y * 1e3), "command r"), (lambda r, y: (r * 1e-3, y * 1e-3), "command r")],
    ids=["y x1e200", "r x1e300", "SI read as mm", "mm read as SI"],
)
def test_assess_a_run_in_another_unit_is_an_error_naming_units(assessor, test_run, make, what):
    r, y = make(test_run.r, test_run.y)
    message = expect(DataError, lambda: assessor.assess(r, y), what)
    assert "--units" in message and "times the" in message, message
    # within a factor of 100 of the training spans, the run is assessed
    result = assessor.assess(test_run.r * 5, test_run.y * 5)
    assert np.all(result.status == "assessed")


@pytest.mark.parametrize("strict", [False, True])
def test_assess_a_standing_axis_is_not_scored(assessor, strict):
    result = assessor.assess(np.zeros(300), np.zeros(300), strict=strict)
    assert list(result.status) == ["standing"] * 6
    assert np.all(np.isnan(result.cv)) and np.all(np.isnan(result.md))
    assert result.alarm is None or not np.any(result.alarm)


UNFITTED = [
    ("assess", lambda a, tmp: a.assess([0.0] * 100, [0.0] * 100)),
    ("stream", lambda a, tmp: a.stream()),
    ("save", lambda a, tmp: a.save(tmp / "never-written.json")),
    ("shape_", lambda a, tmp: a.shape_),
    ("observer_", lambda a, tmp: a.observer_),
    ("space_", lambda a, tmp: a.space_),
    ("training_", lambda a, tmp: a.training_),
]


@pytest.mark.parametrize("call", [c[1] for c in UNFITTED], ids=[c[0] for c in UNFITTED])
def test_assessor_unfitted(call, tmp_path):
    expect(NotFittedError, lambda: call(hsa.Assessor(), tmp_path), "fit")
    assert not (tmp_path / "never-written.json").exists()


# --------------------------------------------------------------------- Stream

STREAM_BAD = [
    ("push str", lambda s, r, y: s.push("a", 1.0), ParameterError, ["r"]),
    ("push None", lambda s, r, y: s.push(0.0, None), ParameterError, ["y"]),
    ("push True", lambda s, r, y: s.push(True, 1.0), ParameterError, ["r"]),
    ("push array", lambda s, r, y: s.push(np.array([1.0]), 1.0), ParameterError, ["r"]),
    ("push complex", lambda s, r, y: s.push(1j, 1.0), ParameterError, ["r"]),
    ("push numpy complex", lambda s, r, y: s.push(np.complex128(0.01 + 5j), 1.0), ParameterError, ["r"]),
    ("push numpy complex64", lambda s, r, y: s.push(0.0, np.complex64(0.01)), ParameterError, ["y"]),
    ("push_many lengths differ", lambda s, r, y: s.push_many(r, y[:-1]), DataError, ["300", "299"]),
    ("push_many 2-D", lambda s, r, y: s.push_many(np.c_[r, r], y), DataError, ["1-D"]),
    ("push_many scalar", lambda s, r, y: s.push_many(1.0, 1.0), DataError, ["1-D"]),
    ("push_many complex", lambda s, r, y: s.push_many(r + 1j, y), DataError, ["complex"]),
]


@pytest.mark.parametrize("call, cls, words", [c[1:] for c in STREAM_BAD], ids=[c[0] for c in STREAM_BAD])
def test_stream_bad(assessor, test_run, call, cls, words):
    expect(cls, lambda: call(assessor.stream(), test_run.r, test_run.y), *words)


def test_stream_equals_assess_and_marks_nan_spots(assessor, test_run):
    y = test_run.y.copy()
    y[75] = np.nan
    spots = assessor.stream().push_many(test_run.r, y)
    batch = assessor.assess(test_run.r, y)
    assert [s.status for s in spots] == list(batch.status)
    assert [s.bad_samples for s in spots] == list(batch.bad_samples)
    np.testing.assert_array_equal([s.cv for s in spots], batch.cv)


def test_stream_empty_push_many(assessor):
    assert assessor.stream().push_many([], []) == []


# ---------------------------------------------------------------- model files


@pytest.fixture()
def model_path(tmp_path, assessor):
    path = tmp_path / "model.json"
    assessor.save(path)
    return path


def _edit(model_text, tmp_path, edit):
    """The model file edited by hand (its checksum deleted, as the
    checksum's message says to: else every edit is "damaged")."""
    data = json.loads(model_text)
    data.pop("checksum")
    edit(data)
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(data))
    return path


MODEL_BAD = [
    ("input_lags=2**64-2", lambda d: d["config"].update(input_lags=2**64 - 2), ["input_lags"]),
    ("input_lags=2**64", lambda d: d["config"].update(input_lags=2**64), ["input_lags"]),
    ("window*order overflows", lambda d: d["config"].update(window=2**63, order=2**62), ["window"]),
    ("window=2**40", lambda d: d["config"].update(window=2**40), ["window"]),
    ("order disagrees with the space", lambda d: d["config"].update(order=4), ["Mahalanobis"]),
    ("input_lags disagrees with the observer", lambda d: d["config"].update(input_lags=3), ["observer"]),
    ("unknown top-level field", lambda d: d.update(extra=1), ["extra"]),
    ("unknown config field", lambda d: d["config"].update(extra=1), ["extra"]),
    ("missing shape", lambda d: d.pop("shape"), ["shape"]),
    ("shape null", lambda d: d.update(shape=None), ["null"]),
    ("missing config.window", lambda d: d["config"].pop("window"), ["window"]),
    ("version 7", lambda d: d.update(version=7), ["version"]),
    ("version 2 with the version-3 limits", lambda d: d.update(version=2), ["version-2"]),
    ("version 1 with health", lambda d: d.update(version=1), ["version-1", "health"]),
    ("version 2 without health", lambda d: (d.pop("health"), d.update(version=2)), ["version 2 needs", "health"]),
    ("health half distance negative", lambda d: d["health"].update(half_distance=-1.0), ["half distance"]),
    ("health space of the wrong size", lambda d: d["health"].update(space=d["space"]), ["health"]),
    ("version -1", lambda d: d.update(version=-1), ["-1"]),
    ("format", lambda d: d.update(format="other"), ["format"]),
    ("observer without neurons", lambda d: d["observer"].update(centers=_matrix(0, 4, [])), ["observer", "no neurons"]),
    ("space std negative", lambda d: d["space"].update(std=[-1.0, 1.0, 1.0]), ["standard deviation"]),
]


@pytest.mark.parametrize("edit, words", [c[1:] for c in MODEL_BAD], ids=[c[0] for c in MODEL_BAD])
def test_model_file_bad(model_text, tmp_path, edit, words):
    path = _edit(model_text, tmp_path, edit)
    expect(DataError, lambda: hsa.Assessor.load(path), "invalid model file", *words)


@pytest.mark.parametrize(
    "text", ["", "[]", "\x00\xff", "{}", "null", '{"format": "hsa-assessor", "version": 1, "config": ' + "[" * 100000],
    ids=["empty", "array", "binary", "empty object", "null", "deep nesting"],
)
def test_model_file_garbage(tmp_path, text):
    path = tmp_path / "garbage.json"
    path.write_text(text)
    expect(DataError, lambda: hsa.Assessor.load(path), "invalid model file")


def test_model_file_truncated(model_text, tmp_path):
    for cut in (1, len(model_text) // 3, len(model_text) // 2, len(model_text) - 2):
        path = tmp_path / "truncated.json"
        path.write_text(model_text[:cut])
        expect(DataError, lambda: hsa.Assessor.load(path), "invalid model file", "truncated.json")


def test_model_file_not_utf8(tmp_path):
    path = tmp_path / "latin1.json"
    path.write_bytes(b"\xff\xfe\x00garbage")
    expect(FileError, lambda: hsa.Assessor.load(path), str(path), exact=False)


def test_model_file_version_message_is_plain(model_text, tmp_path):
    path = _edit(model_text, tmp_path, lambda d: d.update(version=7))
    message = expect(DataError, lambda: hsa.Assessor.load(path), "version")
    assert "Some(" not in message, message


@pytest.mark.parametrize(
    "edit",
    [
        lambda d: d["space"].update(
            correlation=_matrix(3, 3, [1, 2, 0, 2, 1, 0, 0, 0, 1]),
            inverse=_matrix(3, 3, [-1 / 3, 2 / 3, 0, 2 / 3, -1 / 3, 0, 0, 0, 1]),
        ),
        lambda d: d["space"].update(std=[1e-300] * 3),
        lambda d: d["threshold"]["weights"].update(data=[1e308] * len(d["threshold"]["weights"]["data"])),
    ],
    ids=["indefinite correlation", "std 1e-300", "threshold weights 1e308"],
)
def test_model_file_inconsistent_then_used(model_text, tmp_path, train, edit):
    """Refused on load, or every assessed spot has a finite MD >= 0 and a CV in [0, 1]."""
    path = _edit(model_text, tmp_path, edit)
    try:
        result = hsa.Assessor.load(path).assess(train.r[:200], train.y[:200])
    except DataError:
        return
    assessed = result.status == "assessed"
    md, cv = result.md[assessed], result.cv[assessed]
    assert np.all(np.isfinite(md)) and np.all(md >= 0), f"md {result.md} status {result.status}"
    assert np.all((cv >= 0) & (cv <= 1))


LOAD_BAD = [
    ("missing", lambda p: p.parent / "nope.json", FileError, ["nope.json"]),
    ("a folder", lambda p: p.parent, FileError, ["directory"]),
    ("None", lambda p: None, HsaError, []),
    ("int", lambda p: 3, HsaError, []),
]


@pytest.mark.parametrize("where, cls, words", [c[1:] for c in LOAD_BAD], ids=[c[0] for c in LOAD_BAD])
def test_load_bad_path(model_path, where, cls, words):
    expect(cls, lambda: hsa.Assessor.load(where(model_path)), *words)


def test_load_bytes_path(model_path, assessor):
    assert hsa.Assessor.load(os.fsencode(model_path)).shape_ == assessor.shape_


def test_load_round_trip(model_path, assessor, test_run):
    loaded = hsa.Assessor.load(model_path)
    np.testing.assert_array_equal(
        loaded.assess(test_run.r, test_run.y).cv, assessor.assess(test_run.r, test_run.y).cv
    )


def test_save_unfitted_over_an_existing_file_leaves_it(model_path):
    before = model_path.read_bytes()
    expect(NotFittedError, lambda: hsa.Assessor().save(model_path), "fit")
    assert model_path.read_bytes() == before


SAVE_BAD = [
    ("into a folder's place", lambda p: p.parent, ["directory"]),
    ("missing folder", lambda p: p.parent / "nope" / "m.json", ["nope"]),
    ("under a regular file", lambda p: p / "m.json", ["m.json"]),
    ("empty path", lambda p: "", []),
    ("trailing slash", lambda p: str(p.parent / "q.json") + "/", ["q.json"]),
]


@pytest.mark.parametrize("where, words", [c[1:] for c in SAVE_BAD], ids=[c[0] for c in SAVE_BAD])
def test_save_bad_path(assessor, model_path, where, words):
    before = model_path.read_bytes()
    expect(FileError, lambda: assessor.save(where(model_path)), *words)
    assert model_path.read_bytes() == before
    assert sorted(os.listdir(model_path.parent)) == ["model.json"], "a temporary file was left behind"


def test_save_to_a_path_of_the_wrong_type(assessor):
    expect(HsaError, lambda: assessor.save(None))


def test_save_onto_a_fifo_keeps_it(assessor, tmp_path):
    # (the same code path replaces /dev/null by a regular file when run as root)
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # so that a write to it cannot block
    try:
        assessor.save(fifo)
    except FileError:
        pass
    finally:
        os.close(reader)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode), "the FIFO was replaced by a regular file"


def test_save_through_a_symlink_updates_its_target(assessor, train, tmp_path):
    target = tmp_path / "target.json"
    assessor.save(target)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    other = hsa.Assessor(window=40).fit(train.r, train.y)
    other.save(link)
    assert link.is_symlink(), "the link was replaced by a file"
    assert json.loads(target.read_text())["config"]["window"] == 40, "the target still holds the old model"


# --------------------------------------------------------------- concurrency


def test_concurrent_push_many_on_one_stream(assessor, train):
    stream = assessor.stream()
    r, y = np.tile(train.r, 200), np.tile(train.y, 200)
    errors, spots = [], []

    def work():
        try:
            spots.append(stream.push_many(r, y))
        except BaseException as err:  # noqa: BLE001
            errors.append(err)

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for err in errors:
        assert isinstance(err, HsaError), f"{type(err).__name__}: {err}"
    if not errors:
        assert sum(len(s) for s in spots) == 2 * len(r) // assessor.window


def test_concurrent_assess_on_one_assessor(assessor, test_run):
    expected = assessor.assess(test_run.r, test_run.y).cv
    results = []
    threads = [
        threading.Thread(target=lambda: results.append(assessor.assess(test_run.r, test_run.y).cv)) for _ in range(4)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 4 and all(np.array_equal(c, expected) for c in results)


def test_concurrent_simulate_is_deterministic():
    results = []
    threads = [
        threading.Thread(target=lambda: results.append(hsa.simulate("normal", duration=3.0, noise_std=1e-4, seed=3).y))
        for _ in range(4)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 4 and all(np.array_equal(y, results[0]) for y in results)


def test_concurrent_save_and_load_never_see_a_partial_file(assessor, train, tmp_path):
    other = hsa.Assessor(window=40).fit(train.r, train.y)
    path = tmp_path / "m.json"
    assessor.save(path)
    errors, stop = [], threading.Event()

    def reader():
        while not stop.is_set():
            try:
                hsa.Assessor.load(path)
            except BaseException as err:  # noqa: BLE001
                errors.append(err)

    def writer(model):
        for _ in range(30):
            model.save(path)

    read = threading.Thread(target=reader)
    read.start()
    writers = [threading.Thread(target=writer, args=(m,)) for m in (assessor, other, assessor)]
    for t in writers:
        t.start()
    for t in writers:
        t.join()
    stop.set()
    read.join()
    assert errors == [] and os.listdir(tmp_path) == ["m.json"]


# -------------------------------------------------------------------- Ctrl-C

CHILD = """
import sys, numpy as np, hsa
{setup}
print("ready", flush=True)
try:
    {call}
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(42)
print("finished", flush=True)
"""

CTRL_C = [
    ("simulate 600 s", "", "hsa.simulate(duration=600.0)"),
    (
        "RBFNetwork.fit 6000 rows",
        "rng = np.random.default_rng(0); X = rng.uniform(-1, 1, (6000, 2)); t = rng.normal(size=6000)",
        "hsa.RBFNetwork(spread=0.5).fit(X, t)",
    ),
    (
        "Assessor.fit",
        "run = hsa.simulate(duration=60.0, noise_std=2e-4, seed=1)\n"
        "r = np.tile(run.r, 10); y = np.tile(run.y, 10) + np.random.default_rng(0).normal(0, 1e-4, 6000)",
        "hsa.Assessor(observer_goal=0, observer_neurons=3000).fit(r, y)",
    ),
]


def interrupted(command, started, pause, timeout, env=None):
    """Runs ``command`` in a child process, waits until ``started`` holds
    for its first line of output and ``pause`` s more (so that SIGINT lands
    inside the long call), sends SIGINT: (return code, stdout, stderr, the
    seconds from SIGINT to its end)."""
    child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert started(child.stdout.readline())
        time.sleep(pause)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=timeout)
        return child.returncode, out, err, time.monotonic() - sent
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()


def test_ctrl_c_in_push_many_leaves_the_stream_as_before_the_call():
    code = """
import sys, numpy as np, hsa
run = hsa.simulate(duration=600.0, noise_std=2e-4, seed=1)
model = hsa.Assessor().fit(run.r, run.y)
stream = model.stream()
stream.push_many(run.r[:10], run.y[:10])
r, y = np.tile(run.r, 2000), np.tile(run.y, 2000)
print("ready", flush=True)
try:
    stream.push_many(r, y)
except KeyboardInterrupt:
    spots = stream.push_many(run.r[10:10 + 2 * model.window_], run.y[10:10 + 2 * model.window_])
    print("interrupted", [s.index for s in spots], flush=True)
    sys.exit(42)
"""
    returncode, out, err, _ = interrupted([sys.executable, "-c", code], lambda line: line.strip() == "ready", 0.5, 30)
    assert returncode == 42, f"rc {returncode}, stdout {out!r}, stderr {err[-500:]!r}"
    # only the 10 samples before the call were taken: the next spots are the first two
    assert out.strip() == "interrupted [0, 1]", out


@pytest.mark.parametrize("setup, call", [c[1:] for c in CTRL_C], ids=[c[0] for c in CTRL_C])
def test_ctrl_c_stops_long_work(setup, call):
    code = CHILD.format(setup=setup, call=call)
    returncode, out, err, waited = interrupted([sys.executable, "-c", code], lambda line: line.strip() == "ready",
                                               0.4, 15)
    assert returncode == 42, f"rc {returncode}, stdout {out!r}, stderr {err[-500:]!r}"
    assert waited < 3.0, f"Ctrl-C took {waited:.1f} s"


# ----------------------------------------------------------------------- CLI


def run_cli(*args, timeout=60):
    return subprocess.run(
        [sys.executable, "-m", "hsa.cli", *args], capture_output=True, text=True, timeout=timeout
    )


def assert_one_line_error(result):
    lines = result.stderr.strip().splitlines()
    assert "Traceback" not in result.stderr, result.stderr[-800:]
    assert result.returncode == 2, f"rc {result.returncode}: {result.stderr[-300:]}"
    assert len(lines) == 1 and lines[0].startswith("hsa: error: "), result.stderr


@pytest.fixture()
def a_file(tmp_path):
    path = tmp_path / "a_file"
    path.write_text("not a folder")
    return path


def test_cli_simulate_csv_under_a_file(a_file):
    assert_one_line_error(run_cli("simulate", "normal", "--duration", "2", "--csv", str(a_file / "sub" / "x_")))


def test_cli_simulate_csv_in_a_missing_folder(tmp_path):
    """Either the folder is made and the file written, or one line of error."""
    result = run_cli("simulate", "normal", "--duration", "2", "--csv", str(tmp_path / "nope" / "x_"))
    if result.returncode == 0:
        assert (tmp_path / "nope" / "x_normal.csv").is_file() and "Traceback" not in result.stderr
    else:
        assert_one_line_error(result)


def test_cli_simulate_csv_target_is_a_folder(tmp_path):
    (tmp_path / "x_normal.csv").mkdir()
    result = run_cli("simulate", "normal", "--duration", "2", "--csv", str(tmp_path / "x_"))
    assert_one_line_error(result)
    assert "normal " not in result.stdout, "the problem was found only after computing"


def test_cli_simulate_csv_problem_is_found_before_computing(a_file):
    result = run_cli("simulate", "normal", "amplifier", "--duration", "2", "--csv", str(a_file / "x_"))
    assert "normal " not in result.stdout and "amplifier " not in result.stdout, result.stdout
    assert result.returncode == 2


def test_cli_reproduce_out_under_a_file(a_file):
    assert_one_line_error(run_cli("reproduce", "--out", str(a_file / "sub"), "--quiet", timeout=30))


def test_cli_reproduce_out_is_a_file(a_file):
    assert_one_line_error(run_cli("reproduce", "--out", str(a_file), "--quiet", timeout=30))


@pytest.mark.parametrize(
    "args, words",
    [
        (("simulate", "normal", "--duration", "-1"), ["duration"]),
        (("simulate", "normal", "--duration", "nan"), ["duration"]),
        (("simulate", "normal", "--duration", "2", "--seed", "-1"), ["seed"]),
        (("simulate", "normal", "--duration", "2", "--dt", "1e-300"), ["`dt`"]),
        (("reproduce", "--out", "unused-out", "--seeds", "0", "--quiet"), ["seeds"]),
    ],
    ids=["duration=-1", "duration=nan", "seed=-1", "dt=1e-300", "seeds=0"],
)
def test_cli_bad_values(tmp_path, args, words):
    result = subprocess.run(
        [sys.executable, "-m", "hsa.cli", *args], capture_output=True, text=True, timeout=30, cwd=tmp_path
    )
    assert_one_line_error(result)
    for word in words:
        assert word in result.stderr, result.stderr
    assert not (tmp_path / "unused-out").exists()


def test_cli_ctrl_c_exits_130():
    # the header line: the run has begun
    returncode, _, err, _ = interrupted([sys.executable, "-m", "hsa.cli", "simulate", "normal", "--duration", "600"],
                                        lambda line: line.startswith("scenario"), 0.3, 15,
                                        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    assert returncode == 130 and "hsa: interrupted" in err and "Traceback" not in err, err


# ------------------------------------------------------- reproduce() from Python


@pytest.mark.parametrize(
    "kwargs, cls, word",
    [
        (dict(seeds=0), ParameterError, "seeds"),
        (dict(seeds=-1), ParameterError, "seeds"),
        (dict(seeds=1.5), ParameterError, "seeds"),
        (dict(seeds="1"), ParameterError, "seeds"),
        (dict(noise=-1.0), ParameterError, "noise"),
    ],
    ids=["seeds=0", "seeds=-1", "seeds=1.5", "seeds=str", "noise=-1"],
)
def test_reproduce_bad_arguments(tmp_path, kwargs, cls, word):
    out = tmp_path / "out"
    expect(cls, lambda: hsa.reproduce(out, progress=False, **kwargs), word)
    assert not out.exists() or os.listdir(out) == [], "files were written for a bad request"


def test_reproduce_out_under_a_file(a_file):
    expect(FileError, lambda: hsa.reproduce(a_file / "sub", progress=False), "sub")


# ------------------------------------- arguments of the wrong kind (a new user's trial)


def test_arguments_of_the_wrong_kind_are_parameter_errors_naming_them(train, assessor):
    # each was a TypeError or AttributeError from deep inside
    frame = pd.DataFrame({"axis": 1, "t": train.t, "r": train.r, "y": train.y})
    expect(ParameterError, lambda: hsa.Assessor().fit(train.r, train.y, aux={1: train.pa}), "channel's name", "1")
    expect(ParameterError, lambda: hsa.Fleet(settings=[1]).fit(frame), "settings", "[1]")
    expect(ParameterError, lambda: hsa.signatures("x"), "hsa.Assessor", "str")
    one = assessor.assess(train.r, train.y)
    expect(ParameterError, lambda: hsa.Diagnoser().fit(one, ["x"]), "sequence of Assessments")


def test_a_boolean_column_of_a_log_is_refused_as_a_boolean_array_is(train, assessor):
    expect(DataError, lambda: hsa.read_log({"t": train.t, "r": train.r, "y": train.y > 0}), "'y' is boolean")
    expect(DataError, lambda: assessor.assess(train.r, train.y > 0), "boolean")


def test_a_model_file_damaged_since_it_was_written_is_refused_and_one_edited_on_purpose_read(model_text, tmp_path):
    # a digit flipped on disk loaded with other results (1014 of 2419
    # single-digit changes did); the checksum refuses it, and says how to
    # keep an edit made on purpose
    data = json.loads(model_text)
    assert data["version"] == 6 and list(data)[-1] == "checksum" and list(data)[:2] == ["format", "version"]
    damaged = tmp_path / "damaged.json"
    damaged.write_text(model_text.replace(f'"shape": {data["shape"]!r}', f'"shape": {data["shape"] * 1.5!r}'))
    assert damaged.read_text() != model_text
    expect(DataError, lambda: hsa.Assessor.load(damaged), "damaged since it was written", 'delete its "checksum" line')
    edited = _edit(model_text, tmp_path, lambda d: d.update(shape=d["shape"] * 1.5))
    assert hsa.Assessor.load(edited).shape_ == data["shape"] * 1.5
