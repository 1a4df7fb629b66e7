"""Many runs at once: hsa.simulate_many and Assessor.assess_many give each
run's result exactly as one call would, in order, in parallel with the GIL
released once; errors name the run; Ctrl-C stops them all."""

import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import hsa

SPECS = [
    dict(scenario="normal", duration=20.0, noise_std=2e-4, seed=1),
    dict(scenario="leakage", duration=20.0, noise_std=2e-4, seed=2,
         faults=[hsa.Fault(time=5.0, clearance=1.0e-3)]),
    dict(duration=10.0, params=hsa.PlantParams(amplifier_gain=30.0), command=np.full(100, 0.02)),
]


def test_simulate_many_is_each_simulate():
    many = hsa.simulate_many(SPECS)
    assert len(many) == len(SPECS)
    for spec, run in zip(SPECS, many):
        one = hsa.simulate(spec.get("scenario"),
                           **{k: v for k, v in spec.items() if k != "scenario"})
        for name in ("t", "r", "y", "x", "force", "current", "final_state"):
            np.testing.assert_array_equal(getattr(run, name), getattr(one, name), err_msg=name)


@pytest.mark.parametrize("specs, cls, words", [
    ([dict(duration=1.0), dict(durration=1.0)], hsa.ParameterError, ["spec 1", "durration"]),
    ([dict(duration=1.0), dict(duration=-1.0)], hsa.ParameterError, ["spec 1", "duration"]),
    ([dict(duration=1.0, dt=1e-2)], hsa.IntegrationError, ["spec 0", "smaller step"]),
    ([1.0], hsa.ParameterError, ["dicts"]),
    ("normal", hsa.ParameterError, ["dicts"]),
])
def test_simulate_many_errors_name_the_spec(specs, cls, words):
    with pytest.raises(cls) as info:
        hsa.simulate_many(specs)
    for word in words:
        assert word in str(info.value)


def test_simulate_many_of_nothing_is_nothing():
    assert hsa.simulate_many([]) == []


def test_ctrl_c_stops_many_runs():
    script = textwrap.dedent(
        """
        import sys, hsa
        print("start", flush=True)
        try:
            hsa.simulate_many([dict(duration=600.0)] * 4)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(3)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "start"
    time.sleep(0.5)
    sent = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 3, (out, err)
    assert time.perf_counter() - sent < 2.0


@pytest.fixture(scope="module")
def fitted():
    train = hsa.simulate("normal", duration=100.0, noise_std=2e-4, seed=11)
    return hsa.Assessor().fit(train.r, train.y)


def test_assess_many_is_each_assess(fitted):
    runs = hsa.simulate_many([dict(scenario=s, duration=60.0, noise_std=2e-4, seed=20 + i)
                              for i, s in enumerate(hsa.SCENARIOS)])
    r = runs[0].r.copy()
    r[77] = np.nan  # an invalid spot too
    pairs = [(r, runs[0].y)] + runs[1:]
    many = fitted.assess_many(pairs)
    assert len(many) == 4 and many[0].status[1] == "invalid"
    for (one_r, one_y), result in zip([(r, runs[0].y)] + [(x.r, x.y) for x in runs[1:]], many):
        want = fitted.assess(one_r, one_y)
        for name in ("residual", "threshold", "features", "md", "cv", "contributions"):
            np.testing.assert_array_equal(getattr(result, name), getattr(want, name), err_msg=name)
        np.testing.assert_array_equal(result.status, want.status)


def test_strided_signals_read_as_their_copies(fitted):
    # every other sample of a run at twice the length: a strided view
    run = hsa.simulate("leakage", duration=60.0, noise_std=2e-4, seed=5)
    r, y = np.repeat(run.r, 2)[::2], np.repeat(run.y, 2)[::2]
    assert not r.flags.c_contiguous
    [many] = fitted.assess_many([(r, y)])
    for result in (fitted.assess(r, y), many):
        want = fitted.assess(run.r, run.y)
        np.testing.assert_array_equal(result.cv, want.cv)
        np.testing.assert_array_equal(result.residual, want.residual)


def test_assess_many_errors_name_the_run(fitted):
    run = hsa.simulate("normal", duration=20.0, seed=3)
    with pytest.raises(hsa.DataError, match="run 1"):
        fitted.assess_many([(run.r, run.y), (run.r, run.y[:-1])])
    with pytest.raises(hsa.DataError, match="run 0"):
        y = run.y.copy()
        y[5] = np.nan
        fitted.assess_many([(run.r, y)], strict=True)
    with pytest.raises(hsa.ParameterError, match="pairs"):
        fitted.assess_many([run.r])
    with pytest.raises(hsa.NotFittedError):
        hsa.Assessor().assess_many([(run.r, run.y)])
