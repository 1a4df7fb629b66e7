"""The history (hsa.History, hsa trend) and the forecast (docs/prognosis.md)."""

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import hsa
from hsa import cli
from reference import prognosis as ref

DAY = 86400.0


@pytest.fixture(scope="module")
def model_and_runs():
    train = hsa.simulate("normal", duration=150, noise_std=1e-5, seed=3)
    model = hsa.Assessor().fit(train.r, train.y)
    runs = []
    for day in range(4):
        leak = hsa.PlantParams(clearance=(0.2 + 0.03 * day) * 1e-3)
        run = hsa.simulate(None, duration=30, noise_std=1e-5, seed=40 + day, params=leak)
        runs.append(model.assess(run.r, run.y))
    return model, runs


def test_the_forecast_is_the_reference_on_noisy_histories():
    rng = np.random.default_rng(7)
    checked = 0
    for case in range(40):
        n = int(rng.integers(4, 30))
        days = np.sort(rng.choice(np.arange(200), size=n, replace=False)).astype(float)
        z = -2 + rng.uniform(0.005, 0.05) * days + rng.normal(0, rng.uniform(0.01, 0.3), n)
        health = 1 / (1 + np.exp(z))
        ours = hsa.forecast(days, health, limit=0.35)
        time_, low, high = ref.forecast(days, health, 0.35)
        if time_ is None:
            assert ours.time is None
            continue
        span = days[-1] - days[0]
        assert ours.time == pytest.approx(time_, abs=1e-7 * span)
        assert ours.remaining == pytest.approx(time_ - days[-1], abs=1e-7 * span)
        for mine, theirs in ((ours.low, low), (ours.high, high)):
            assert (mine is None) == (theirs is None), (case, ours, low, high)
            if theirs is not None:
                assert mine == pytest.approx(theirs, abs=1e-6 * span)
        checked += 1
    assert checked >= 30


def test_the_interval_holds_the_trends_crossing_at_its_stated_rate():
    # histories drawn from the model itself: the true line's crossing of
    # the limit lies in the 80 % interval for 80 % of them (binomial, 500
    # draws: 0.80 +- 0.045 at three standard errors)
    rng = np.random.default_rng(11)
    days = np.arange(12, dtype=float)
    truth = (np.log(0.65 / 0.35) + 2) / 0.08
    inside = 0
    for _ in range(500):
        z = -2 + 0.08 * days + rng.normal(0, 0.15, len(days))
        f = hsa.forecast(days, 1 / (1 + np.exp(z)), limit=0.35, confidence=0.8)
        low = f.low if f.low is not None else -np.inf
        high = f.high if f.high is not None else np.inf
        inside += f.time is not None and low <= truth <= high
    assert 0.755 <= inside / 500 <= 0.845


def test_a_severity_forecast_crosses_its_limit_in_db():
    f = hsa.forecast([0, DAY, 2 * DAY, 3 * DAY], [-9.0, -7.1, -4.9, -3.0], limit=3.0, on="severity")
    time_, low, high = ref.forecast([0, 1, 2, 3], [-9.0, -7.1, -4.9, -3.0], 3.0, on="severity")
    assert f.time == pytest.approx(time_ * DAY, rel=1e-9)
    assert f.low < f.time < f.high


@pytest.mark.parametrize(
    "times, values, kwargs, error",
    [
        ([0, 1], [0.9, 0.8], {}, hsa.DataError),  # two runs: a line and no noise
        ([0, 2, 1], [0.9, 0.8, 0.7], {}, hsa.DataError),  # not in time order
        ([0, 1, 2], [0.9, np.nan, 0.7], {}, hsa.DataError),
        ([0, 1, 2], [0.9, 1.3, 0.7], {}, hsa.DataError),  # not a health
        ([0, 1, 2], [0.9, 0.8, 0.7], {"limit": 1.2}, hsa.ParameterError),
        ([0, 1, 2], [0.9, 0.8, 0.7], {"confidence": 1.0}, hsa.ParameterError),
        ([0, 1, 2], [0.9, 0.8, 0.7], {"on": "cv"}, hsa.ParameterError),
    ],
)
def test_bad_histories_are_clear_errors(times, values, kwargs, error):
    with pytest.raises(error):
        hsa.forecast(times, values, **{"limit": 0.35, **kwargs})


def test_a_recorded_run_is_its_assessment(tmp_path, model_and_runs):
    _, runs = model_and_runs
    history = hsa.History(tmp_path / "plant.db")
    assert history.schema_version == hsa.history.SCHEMA_VERSION
    for day, run in enumerate(runs):
        history.record("A7", run, at=1.8e9 + day * DAY)
    trend = history.trend("A7")
    assert list(trend["at"]) == [1.8e9 + d * DAY for d in range(len(runs))]
    for row, run in zip(trend.itertuples(), runs):
        assert row.spots == len(run)
        assert row.health_median == pytest.approx(float(np.median(run.health)), abs=0)
        assert row.health_min == float(np.min(run.health))
        assert row.severity_median == float(np.median(run.severity))
        assert row.alarms == int(run.alarm.sum())
    spots = history.spots("A7")
    assert len(spots) == sum(len(r) for r in runs)
    first = spots[spots.run == trend.run.iloc[0]]
    np.testing.assert_array_equal(first.health.to_numpy(), runs[0].health)
    np.testing.assert_array_equal(first.alarm.to_numpy(dtype=bool), runs[0].alarm)
    # the forecast is the one of the medians
    f = history.forecast("A7")
    ours = hsa.forecast(trend["at"].to_numpy(), trend["health_median"].to_numpy(), limit=0.35)
    assert f.time == ours.time
    # any SQL client reads it
    with sqlite3.connect(tmp_path / "plant.db") as plain:
        assert plain.execute("select count(*) from runs").fetchone() == (len(runs),)
        assert plain.execute("select version from hsa_schema").fetchone() == (hsa.history.SCHEMA_VERSION,)


def test_times_are_read_as_date_times_and_bad_ones_refused(tmp_path, model_and_runs):
    import datetime

    _, runs = model_and_runs
    history = hsa.History(tmp_path / "h.db")
    history.record("A", runs[0], at=datetime.datetime(2026, 12, 1, 8, 0))  # naive: UTC
    history.record("A", runs[0], at="2026-12-02T08:00:00+01:00")
    assert list(history.trend("A")["at"]) == [1796112000.0, 1796194800.0]
    for bad in ("yesterday", float("nan"), [1, 2]):
        with pytest.raises(hsa.ParameterError):
            history.record("A", runs[0], at=bad)
    with pytest.raises(hsa.ParameterError, match="recorded: A"):
        history.trend("B")
    with pytest.raises(hsa.ParameterError, match="severity forecast needs"):
        history.forecast("A", on="severity")


def test_a_batch_is_recorded_whole_or_not_at_all(tmp_path, model_and_runs):
    _, runs = model_and_runs
    history = hsa.History(tmp_path / "h.db")
    with pytest.raises(hsa.ParameterError):
        history.record_many([("A", runs[0], 1.0), ("B", runs[1], 2.0), ("C", "not a run", 3.0)])
    assert history.axes() == []
    ids = history.record_many([("A", runs[0], 1.0), ("B", runs[1], 2.0)])
    assert len(ids) == 2 and history.axes() == ["A", "B"]


def test_a_history_of_a_newer_schema_or_another_program_is_refused(tmp_path, model_and_runs):
    path = tmp_path / "h.db"
    hsa.History(path)
    with sqlite3.connect(path) as plain:
        plain.execute("update hsa_schema set version = 99")
    with pytest.raises(hsa.FileError, match="schema version 99"):
        hsa.History(path)
    other = tmp_path / "other.db"
    with sqlite3.connect(other) as plain:
        plain.execute("create table customers (id integer)")
    with pytest.raises(hsa.FileError, match="not an hsa history"):
        hsa.History(other)


RECORDER = textwrap.dedent(
    """
    import sys, hsa
    train = hsa.simulate("normal", duration=60, noise_std=1e-5, seed=1)
    model = hsa.Assessor().fit(train.r, train.y)
    run = model.assess(train.r, train.y)
    history = hsa.History(sys.argv[1])
    print("ready", flush=True)
    for i in range(int(sys.argv[3])):
        history.record_many([(sys.argv[2], run, float(i))] * int(sys.argv[4]))
    """
)


def _recorder(path, axis, batches, per_batch):
    return subprocess.Popen(
        [sys.executable, "-c", RECORDER, str(path), axis, str(batches), str(per_batch)],
        stdout=subprocess.PIPE, text=True,
    )


def test_two_processes_recording_at_once_lose_nothing(tmp_path):
    path = tmp_path / "shared.db"
    hsa.History(path)
    writers = [_recorder(path, axis, 40, 1) for axis in ("A", "B")]
    for w in writers:
        assert w.wait(timeout=300) == 0
    with sqlite3.connect(path) as plain:
        per_axis = dict(plain.execute("select a.name, count(*) from runs r join axes a on a.id = r.axis_id group by a.name"))
        assert per_axis == {"A": 40, "B": 40}
        spots = plain.execute("select count(*) from spots").fetchone()[0]
        assert spots == 80 * 12


def test_a_process_killed_while_recording_leaves_no_partial_run(tmp_path):
    path = tmp_path / "killed.db"
    writer = _recorder(path, "A", 10_000, 20)
    assert writer.stdout.readline().strip() == "ready"
    time.sleep(1.0)  # let it record a few batches, then kill it in the middle of one
    writer.send_signal(signal.SIGKILL)
    writer.wait(timeout=30)
    history = hsa.History(path)
    trend = history.trend("A")
    assert len(trend) > 0 and len(trend) % 20 == 0  # whole batches only
    assert (trend.spots == 12).all()
    assert len(history.spots("A")) == 12 * len(trend)


def test_the_cli_records_runs_and_shows_the_trend(tmp_path, capsys):
    train = hsa.simulate("normal", duration=150, noise_std=1e-5, seed=3)
    header = "t,r,y\n"

    def write(path, run):
        path.write_text(header + "\n".join(f"{float(t)!r},{float(r)!r},{float(y)!r}" for t, r, y in zip(run.t, run.r, run.y)) + "\n")

    write(tmp_path / "train.csv", train)
    assert cli.main(["fit", str(tmp_path / "train.csv"), "-o", str(tmp_path / "m.json"), "--quiet"]) == 0
    db = str(tmp_path / "plant.db")
    for day in range(4):
        leak = hsa.PlantParams(clearance=(0.2 + 0.05 * day) * 1e-3)
        write(tmp_path / f"day{day}.csv", hsa.simulate(None, duration=30, noise_std=1e-5, seed=day, params=leak))
        assert cli.main(["assess", str(tmp_path / "m.json"), str(tmp_path / f"day{day}.csv"), "--quiet",
                         "--history", db, "--axis", "A7", "--at", f"2026-12-0{day + 1}T08:00:00Z"]) == 0
    capsys.readouterr()
    assert cli.main(["trend", db, "A7"]) == 0
    out = capsys.readouterr().out
    assert "2026-12-04 08:00:00+00:00" in out and "forecast (health): 2026-12-" in out
    assert cli.main(["trend", db]) == 0
    assert capsys.readouterr().out.splitlines()[1].startswith("A7")
    assert cli.main(["assess", str(tmp_path / "m.json"), str(tmp_path / "day0.csv"), "--history", db]) == 2
    assert "--history and --axis go together" in capsys.readouterr().err
