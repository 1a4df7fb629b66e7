"""The Python face of the plant: arrays, settings, errors, pickling, the GIL."""

import pickle
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pandas as pd
import pytest

import hsa


def test_scenarios_are_the_papers_four():
    assert hsa.SCENARIOS == ("normal", "amplifier", "sensor", "leakage")


def test_a_600_s_run_has_6000_float64_samples():
    run = hsa.simulate("leakage", duration=600.0)
    for name in ("t", "r", "y", "x", "force", "current"):
        values = getattr(run, name)
        assert values.dtype == np.float64 and values.shape == (6000,), name
        assert np.all(np.isfinite(values)), name
    assert len(run) == 6000
    assert run.t[0] == 0.0 and run.t[-1] == pytest.approx(599.9)
    np.testing.assert_allclose(run.r, 0.1 * np.sin(run.t / (2 * np.pi)), atol=1e-15)
    # the three leakage faults each make the axis lag more (Table 12)
    error = np.abs(run.r - run.y)
    phases = [error[a:b].max() for a, b in [(0, 1500), (1500, 3000), (3000, 4500), (4500, 6000)]]
    assert phases[0] < phases[1] < phases[2] < phases[3], phases


def test_noise_is_seeded_gaussian_on_y_only():
    a = hsa.simulate("normal", duration=50.0, noise_std=2e-4, seed=3)
    b = hsa.simulate("normal", duration=50.0, noise_std=2e-4, seed=3)
    c = hsa.simulate("normal", duration=50.0, noise_std=2e-4, seed=4)
    clean = hsa.simulate("normal", duration=50.0)
    np.testing.assert_array_equal(a.y, b.y)
    assert not np.array_equal(a.y, c.y)
    np.testing.assert_array_equal(a.x, clean.x)
    noise = a.y - clean.y
    assert noise.std() == pytest.approx(2e-4, rel=0.1)
    assert abs(noise.mean()) < 4 * 2e-4 / np.sqrt(len(noise))


def test_user_faults_and_params():
    params = hsa.PlantParams(supply_pressure=150e5)
    assert params.supply_pressure == 150e5 and params.mass == 10.0
    run = hsa.simulate(
        None, duration=20.0, faults=[hsa.Fault(time=10.0, amplifier_gain=0.0)], params=params
    )
    # with no amplifier gain the valve closes: the axis stops following r
    late = slice(120, 200)
    assert np.ptp(run.x[late]) < 1e-3 * np.ptp(run.r[late])
    assert np.all(run.current[late] == 0.0)


def test_sampled_command_from_list_array_and_series():
    values = [0.0] * 5 + [0.01] * 95
    runs = [
        hsa.simulate(None, duration=10.0, command=c)
        for c in (values, np.array(values), pd.Series(values), hsa.Command.sampled(values, 0.1))
    ]
    for run in runs[1:]:
        np.testing.assert_array_equal(run.y, runs[0].y)
    np.testing.assert_array_equal(runs[0].r, values)
    assert runs[0].y[-1] == pytest.approx(0.01, abs=1e-4)


def test_linear_command_interpolates():
    c = hsa.Command.sampled([0.0, 1.0], interval=2.0, interpolation="linear")
    assert c.at(0.5) == 0.25 and c.at(5.0) == 1.0
    assert hsa.Command.paper().at(np.pi**2) == pytest.approx(0.1)


def test_settings_pickle_and_compare():
    params = hsa.PlantParams(mass=12.0, clearance=2e-8)
    assert pickle.loads(pickle.dumps(params)) == params
    assert params.replace(mass=11.0).mass == 11.0 and params.mass == 12.0
    assert params.to_dict()["clearance"] == 2e-8
    fault = hsa.Fault(time=150.0, clearance=1.0e-3)
    assert pickle.loads(pickle.dumps(fault)) == fault
    assert fault.changes == {"clearance": 1.0e-3} and fault.time == 150.0


@pytest.mark.parametrize(
    "call, needle",
    [
        (lambda: hsa.PlantParams(mass=0.0), "mass"),
        (lambda: hsa.PlantParams(mas=1.0), "mas"),
        (lambda: hsa.PlantParams(bulk_modulus=float("nan")), "bulk_modulus"),
        (lambda: hsa.simulate("leak", duration=1.0), "leak"),
        (lambda: hsa.simulate(None, duration=-1.0), "duration"),
        (lambda: hsa.simulate(None, duration=1.0, dt=3e-5), "multiple of dt"),
        (lambda: hsa.simulate(None, duration=1.05), "duration"),
        (lambda: hsa.simulate(None, duration=1.0, noise_std=-1.0), "noise_std"),
        (lambda: hsa.simulate(None, duration=1.0, command=[0.0, float("inf")]), "sample 1"),
        (lambda: hsa.simulate(None, duration=1.0, initial_state=[0.0] * 5), "initial_state"),
        (lambda: hsa.Fault(time=1.0), "at least one"),
        (lambda: hsa.Fault(time=-1.0, clearance=1e-3), "time"),
        (lambda: hsa.Fault(time=1.0, cleareance=1e-3), "cleareance"),
        (lambda: hsa.simulate(None, duration=1.0, faults=[hsa.Fault(time=0.5, stiction=-1.0)]), "stiction"),
    ],
)
def test_bad_input_is_a_parameter_error_naming_it(call, needle):
    with pytest.raises(hsa.ParameterError, match=needle) as info:
        call()
    assert isinstance(info.value, hsa.HsaError) and isinstance(info.value, ValueError)


def test_divergence_names_the_time_and_suggests_a_smaller_step():
    with pytest.raises(hsa.IntegrationError, match=r"t = [0-9.]+ s; try a smaller step"):
        hsa.simulate(None, duration=1.0, dt=1e-2)


def test_simulate_releases_the_gil():
    ticks = 0
    done = threading.Event()

    def count():
        nonlocal ticks
        while not done.is_set():
            ticks += 1
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    start = time.perf_counter()
    hsa.simulate("normal", duration=60.0)
    elapsed = time.perf_counter() - start
    done.set()
    counter.join()
    # a thread holding the GIL for the whole run would leave ~0 ticks
    assert ticks > 0.2 * elapsed / 0.001, (ticks, elapsed)


def test_ctrl_c_stops_a_long_run():
    script = textwrap.dedent(
        """
        import sys, hsa
        print("start", flush=True)
        try:
            hsa.simulate("normal", duration=600.0, progress=True)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(3)
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "start"
    time.sleep(0.5)
    sent = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 3, (out, err)
    assert "interrupted" in out
    assert time.perf_counter() - sent < 2.0


def test_progress_bar_does_not_change_the_run():
    a = hsa.simulate("sensor", duration=5.0, progress=True)
    b = hsa.simulate("sensor", duration=5.0)
    np.testing.assert_array_equal(a.y, b.y)


def test_resume_continues_a_run_exactly():
    whole = hsa.simulate("amplifier", duration=30.0)
    first = hsa.simulate("amplifier", duration=20.0)
    rest = hsa.simulate(
        "amplifier", duration=10.1, start_time=19.9, initial_state=first.final_state
    )
    np.testing.assert_array_equal(rest.y, whole.y[199:])


def test_console_command_prints_a_summary():
    out = subprocess.run(
        [sys.executable, "-m", "hsa.cli", "simulate", "normal", "sensor", "--duration", "20"],
        capture_output=True, text=True, check=True,
    ).stdout
    lines = out.strip().splitlines()
    assert lines[0].split()[:2] == ["scenario", "samples"]
    assert [line.split()[0] for line in lines[1:]] == ["normal", "sensor"]
    assert all(line.split()[1] == "200" for line in lines[1:])
