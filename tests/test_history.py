"""The history (hsa.History, hsa trend) and the forecast (docs/prognosis.md)."""

import datetime
import pickle
import signal
import sqlite3
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import hsa
import example_scripts
from hsa import cli
from hsa.history import forecast_text
from postgres import Server
from reference import prognosis as ref

DAY = 86400.0


@pytest.fixture(scope="module")
def server():
    """Debian's PostgreSQL, started for these tests on a Unix socket."""
    started = Server()
    yield started
    started.stop()


@pytest.fixture(params=["sqlite", "postgresql"])
def target(request, tmp_path):
    """A new, empty history's target: an SQLite file, or a database on the
    PostgreSQL server; the same tests run against both."""
    if request.param == "sqlite":
        return str(tmp_path / "history.db")
    return request.getfixturevalue("server").new_database()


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
        time_, low, high, power, logarithmic = ref.forecast(days, health, 0.35)
        if time_ is None:
            assert ours.time is None
            continue
        span = days[-1] - days[0]
        assert ours.time == pytest.approx(time_, abs=1e-7 * span)
        assert ours.remaining == pytest.approx(time_ - days[-1], abs=1e-7 * span)
        assert ours.power == pytest.approx(power, abs=1e-9)
        assert ours.logarithmic == pytest.approx(logarithmic, abs=1e-9)
        for mine, theirs in ((ours.low, low), (ours.high, high)):
            assert (mine is None) == (theirs is None), (case, ours, low, high)
            if theirs is not None:
                assert mine == pytest.approx(theirs, abs=1e-6 * span)
        checked += 1
    assert checked >= 30


def test_the_interval_holds_a_runs_crossing_at_its_stated_rate():
    # histories drawn from the model itself, its transform from its prior
    # (the grids of powers of S and of e^S; S from 0.8 to 1.5 in twelve
    # runs, where S^2 stays 6 noise sds above 0): the time a run reaches the
    # limit (the true line's crossing, moved by one run's noise) lies in the
    # 80 % interval (of the later six runs' lines) for 80 % of them
    # (binomial, 500 draws: 0.80 +- 0.054 at three standard errors).
    rng = np.random.default_rng(11)
    days = np.arange(12, dtype=float)
    inside = 0
    for _ in range(500):
        kind, p = ref.TRANSFORMS[rng.integers(len(ref.TRANSFORMS))]
        start, end, level = (ref.transform(np.log([s]), kind, p)[0][0] for s in (0.8, 1.5, 0.65 / 0.35))
        slope = (end - start) / days[-1]
        sd = 0.1 * (end - start) / 1.6
        y = start + slope * days + rng.normal(0, sd, len(days))
        if kind == "power":
            log_s = np.log1p(p * y) / p if p > 0 else y
        else:
            log_s = np.log(np.log1p(p * y) / p)
        truth = (level - rng.normal(0, sd) - start) / slope
        f = hsa.forecast(days, 1 / (1 + np.exp(log_s)), limit=0.35, confidence=0.8)
        low = f.low if f.low is not None else -np.inf
        high = f.high if f.high is not None else np.inf
        inside += f.time is not None and low <= truth <= high
    assert 0.746 <= inside / 500 <= 0.854


def test_a_calibration_and_its_forecast_are_the_references():
    rng = np.random.default_rng(5)
    axes = []
    for _ in range(4):
        n = int(rng.integers(12, 30))
        days = np.arange(n, dtype=float) * rng.uniform(0.5, 2)
        z = -2 + rng.uniform(0.1, 0.3) * days + rng.normal(0, 0.1, n)
        axes.append((days, 1 / (1 + np.exp(z))))
    axes.append((np.arange(2.0), np.array([0.9, 0.2])))  # too short: passed over
    ours = hsa.calibrate(axes, limit=0.35, confidence=0.8)
    levels, median, forecasts, used = ref.calibration(axes, 0.35, confidence=0.8)
    assert (ours.forecasts, ours.axes) == (forecasts, used) and used >= 3
    assert ours.levels == pytest.approx(levels, abs=1e-7)
    assert ours.median == pytest.approx(median, abs=1e-7) and abs(median - 0.5) > 0.01
    assert (ours.confidence, ours.limit, ours.on) == (0.8, 0.35, "health")
    kept = pickle.loads(pickle.dumps(ours))
    assert (kept.levels, kept.median, kept.limit, kept.on, kept.confidence, kept.forecasts) == (
        ours.levels, ours.median, 0.35, "health", 0.8, forecasts)
    with pytest.raises(hsa.ParameterError, match="levels are two probabilities"):
        hsa.Calibration((0.9, 0.1), 0.35, "health", 0.8, 1, 1)
    with pytest.raises(hsa.ParameterError, match="the median level lies between the levels"):
        hsa.Calibration((0.6, 0.9), 0.35, "health", 0.8, 1, 1)  # a pickle from before the median: 0.5
    days, health = axes[0][0][:8], axes[0][1][:8]
    f = hsa.forecast(days, health, limit=0.35, calibration=ours)
    time_, low, high, *_ = ref.forecast(days, health, 0.35, levels=ours.levels, median=ours.median)
    span = days[-1] - days[0]
    assert f.levels == ours.levels and f.confidence == 0.8
    assert f.time == pytest.approx(time_, abs=1e-7 * span)
    assert f.low <= f.time <= f.high
    for mine, theirs in ((f.low, low), (f.high, high)):
        assert (mine is None) == (theirs is None)
        if theirs is not None:
            assert mine == pytest.approx(theirs, abs=1e-6 * span)
    with pytest.raises(hsa.ParameterError, match="confidence is its calibration's"):
        hsa.forecast(days, health, limit=0.35, confidence=0.9, calibration=ours)
    with pytest.raises(hsa.ParameterError, match="another index or limit"):
        hsa.forecast(days, health, limit=0.3, calibration=ours)
    with pytest.raises(hsa.DataError, match="calibration"):
        hsa.calibrate([(np.arange(10.0), np.full(10, 0.9))], limit=0.35)  # none reached the limit
    with pytest.raises(hsa.DataError, match="NaN in values at axis 1, run 1"):
        hsa.calibrate([axes[0], (np.arange(4.0), [0.9, np.nan, 0.5, 0.3])], limit=0.35)


def test_a_calibration_widens_an_interval_that_holds_the_truth_too_rarely():
    # degradation that levels off (ln S = -2 + 2.8 (1 - e^(-rt)), noise
    # 0.03): the later half's lines run ahead of it and the 80 % interval,
    # taken at 0.1 and 0.9, holds the true day too rarely; levels learned
    # from 20 such axes bring 20 others' near 0.8
    def population(seed):
        rng = np.random.default_rng(seed)
        t = np.arange(80.0)
        return [(t, 1 / (1 + np.exp(-2 + 2.8 * (1 - np.exp(-rng.uniform(0.04, 0.08) * t))
                                     + rng.normal(0, 0.03, len(t))))) for _ in range(20)]

    def coverage(axes, **interval):
        inside = []
        for t, h in axes:
            k = int(np.argmax(h <= 0.35))
            assert h[k] <= 0.35
            for j in range(max(k // 2, 2), k):
                f = hsa.forecast(t[: j + 1], h[: j + 1], limit=0.35, **interval)
                inside.append(f.low is not None and f.low <= t[k] and (f.high is None or t[k] <= f.high))
        return np.mean(inside)

    calibration = hsa.calibrate(population(1), limit=0.35, confidence=0.8)
    assert calibration.levels[1] > 0.95  # the truth falls late
    held_out = population(2)
    raw, calibrated = coverage(held_out, confidence=0.8), coverage(held_out, calibration=calibration)
    assert raw < 0.65 and 0.72 <= calibrated <= 0.88, (raw, calibrated)


def test_a_growing_leak_is_forecast_within_30_percent_from_mid_life():
    # examples/prognosis.py at a fast leak (0.02 mm a day: median health 0.35
    # about day 32), a seed the docs' table does not use: the prognosis
    # issue's target, >= 0.8 of the days from mid-life within alpha = 0.3
    # (the whole history's lines scored 0.0 here: the young leak's healthy
    # scatter bent them)
    example = example_scripts.load("prognosis")
    history, health = example.growing_leak(40, rate_mm=0.02, seed=2)
    result = example.score(history, health)
    assert 25 <= result["true_day"] <= 39
    assert result["accuracy"] >= 0.8, result["rows"]


def test_a_severity_forecast_crosses_its_limit_in_db():
    f = hsa.forecast([0, DAY, 2 * DAY, 3 * DAY], [-9.0, -7.1, -4.9, -3.0], limit=3.0, on="severity")
    time_, low, high, *_ = ref.forecast([0, 1, 2, 3], [-9.0, -7.1, -4.9, -3.0], 3.0, on="severity")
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
        ([0, 1, 2], [0.9, 0.8, 0.7], {"on": 5}, hsa.ParameterError),
        ([0, 1, 2], [0.9, 0.8, 0.7], {"calibration": "levels"}, hsa.ParameterError),
    ],
)
def test_bad_histories_are_clear_errors(times, values, kwargs, error):
    with pytest.raises(error):
        hsa.forecast(times, values, **{"limit": 0.35, **kwargs})


def test_runs_at_one_time_are_an_error_that_says_what_to_do():
    with pytest.raises(hsa.DataError, match="runs recorded at one time are one point: their median"):
        hsa.forecast([0, 1, 1, 2], [0.9, 0.8, 0.8, 0.7], limit=0.35)


@pytest.mark.parametrize(
    "axes, kwargs, words",
    [
        (5, {}, "axes must be a list of (times, values) pairs: got int"),
        ("ab", {}, "got a str"),
        ([1, 2], {}, "axes[0] is 1"),
        ([([0, 1, 2], [0.9, 0.5, 0.3], [1])], {}, "axes[0] is"),
        ([([0, 1, 2], [0.9, 0.5, 0.3])], {"on": 1.5}, "on must be"),
    ],
)
def test_calibrate_refuses_arguments_of_the_wrong_kind_with_a_parameter_error(axes, kwargs, words):
    with pytest.raises(hsa.ParameterError) as err:
        hsa.calibrate(axes, **{"limit": 0.35, **kwargs})
    assert words in str(err.value)


def test_a_history_calibrates_on_its_axes_that_reached_the_limit(target, model_and_runs, tmp_path, capsys):
    model, runs = model_and_runs
    worn = []
    for seed, clearance in enumerate((0.6, 0.9, 1.2)):
        run = hsa.simulate(None, duration=30, noise_std=1e-5, seed=60 + seed,
                           params=hsa.PlantParams(clearance=clearance * 1e-3))
        worn.append(model.assess(run.r, run.y))
    middle, worn = worn[0], worn[1:]
    assert 0.35 < np.median(middle.health) < 0.6 and all(np.median(a.health) <= 0.35 for a in worn)
    history = hsa.History(target)
    # C is heading for the limit, A and B reach it at their 21st run
    for axis, order in (("C", [0, 1, 3, 2]), ("A", [0, 1, 2, 3] * 5), ("B", [1, 0, 2, 3] * 5)):
        assessments = [runs[i] for i in order] + ([middle] if axis == "C" else worn)
        history.record_many([(axis, a, 1.8e9 + d * DAY) for d, a in enumerate(assessments)])
        if axis == "C":  # no other axis to learn from yet
            with pytest.raises(hsa.DataError, match=r"the calibration's axes \(those that reached the limit after their third run.*\) is too short: 1 needed, 0"):
                history.forecast("C", calibrate=True)
    series = [(history.trend(a)["at"].to_numpy(), history.trend(a)["health_median"].to_numpy()) for a in "AB"]
    expected = hsa.forecast(*(history.trend("C")[c].to_numpy() for c in ("at", "health_median")), limit=0.35,
                            calibration=hsa.calibrate(series, limit=0.35))
    ours = history.forecast("C", calibrate=True)
    assert ours.levels != history.forecast("C").levels
    assert (ours.time, ours.low, ours.high, ours.levels) == (expected.time, expected.low, expected.high,
                                                             expected.levels)
    # A and B fell to the limit at once, long before any forecast said: the
    # forecasts gave the truth tiny probabilities, and the calibrated time
    # (at their median) lies before anything this trend bounds
    assert history.calibration(excluding="C").median < 1e-3 and ours.time is None
    assert history.calibration(excluding="C").levels == expected.levels
    assert history.calibration().forecasts == 2 * 10  # each of A, B: forecasts from runs 1-11 ... 1-20
    # one of them alone has 10 forecasts, fewer than the 20 that place the 5 % and 95 % levels
    with pytest.raises(hsa.DataError, match="calibration's forecasts .* too short: 20 needed, 10 given"):
        hsa.calibrate(series[:1], limit=0.35)
    if "://" not in target:  # the CLI, on the SQLite file
        capsys.readouterr()
        assert cli.main(["trend", target, "C", "--calibrate"]) == 0
        assert "forecast (health): no time at the calibration's levels" in capsys.readouterr().out


def test_a_recorded_run_is_its_assessment(target, model_and_runs):
    _, runs = model_and_runs
    history = hsa.History(target)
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
    assert _sql(target, "select count(*) from runs") == [(len(runs),)]
    assert _sql(target, "select version from hsa_schema") == [(hsa.history.SCHEMA_VERSION,)]


def _sql(target, query):
    """Rows of a plain SQL query, by the database's own client library."""
    if "://" not in target:
        with sqlite3.connect(target) as plain:
            return plain.execute(query).fetchall()
    import psycopg

    name, host = target.split("/", 3)[3].split("?host=")
    with psycopg.connect(dbname=name, host=host, user="hsa") as plain:
        return plain.execute(query).fetchall()


def test_times_are_read_as_date_times_and_bad_ones_refused(target, model_and_runs):
    import datetime

    _, runs = model_and_runs
    history = hsa.History(target)
    history.record("A", runs[0], at=datetime.datetime(2026, 12, 1, 8, 0))  # naive: UTC
    history.record("A", runs[0], at="2026-12-02T08:00:00+01:00")
    assert list(history.trend("A")["at"]) == [1796112000.0, 1796194800.0]
    for bad in ("yesterday", float("nan"), [1, 2], True, np.float32(1.8e9)):  # a float32 is a minute off
        with pytest.raises(hsa.ParameterError):
            history.record("A", runs[0], at=bad)
    # beyond pandas' time stamps (trend could not give them): refused, nothing written
    for far in (1e15, -1e300, datetime.datetime(9999, 1, 1)):
        with pytest.raises(hsa.ParameterError, match="outside the dates a history holds"):
            history.record("A", runs[0], at=far)
    history.record("A", runs[0], at=datetime.datetime(2262, 4, 10))
    assert len(history.trend("A")) == 3
    for unknown in (history.trend, history.forecast):
        with pytest.raises(hsa.ParameterError, match="no axis 'B'.*recorded: 'A'"):
            unknown("B")
    with pytest.raises(hsa.ParameterError, match="severity forecast needs"):
        history.forecast("A", on="severity")


def test_a_batch_is_recorded_whole_or_not_at_all(target, model_and_runs):
    _, runs = model_and_runs
    history = hsa.History(target)
    with pytest.raises(hsa.ParameterError):
        history.record_many([("A", runs[0], 1.0), ("B", runs[1], 2.0), ("C", "not a run", 3.0)])
    assert history.axes() == []
    ids = history.record_many([("A", runs[0], 1.0), ("B", runs[1], 2.0)])
    assert len(ids) == 2 and history.axes() == ["A", "B"]


def test_a_database_error_while_writing_spots_is_a_file_error_and_leaves_nothing(target, model_and_runs):
    # the runs' and spots' rows go through the driver's own cursor: its error
    # must still be a FileError, and roll the whole batch back
    import sqlalchemy as sa
    _, runs = model_and_runs
    history = hsa.History(target)
    history.record("A", runs[0], at=1.0)
    refuse = {
        "sqlite": ["CREATE TRIGGER refuse BEFORE INSERT ON spots WHEN NEW.spot = 5 "
                   "BEGIN SELECT RAISE(ABORT, 'spot refused'); END"],
        "postgresql": ["CREATE FUNCTION refuse() RETURNS trigger AS $$ BEGIN IF NEW.spot = 5 THEN "
                       "RAISE EXCEPTION 'spot refused'; END IF; RETURN NEW; END $$ LANGUAGE plpgsql",
                       "CREATE TRIGGER refuse BEFORE INSERT ON spots FOR EACH ROW EXECUTE FUNCTION refuse()"],
    }
    engine = sa.create_engine(history.url)
    with engine.begin() as connection:
        for statement in refuse[engine.dialect.name]:
            connection.exec_driver_sql(statement)
    with pytest.raises(hsa.FileError, match="spot refused"):
        history.record_many([("A", runs[1], 2.0), ("B", runs[2], 3.0)])
    assert history.axes() == ["A"] and list(history.trend("A")["at"]) == [1.0]
    with engine.begin() as connection:
        assert connection.exec_driver_sql("SELECT count(*) FROM spots").scalar() == len(runs[0])
        connection.exec_driver_sql("DROP TRIGGER refuse" + (" ON spots" if engine.dialect.name == "postgresql" else ""))
    engine.dispose()
    history.record("B", runs[2], at=3.0)  # the history's connections are sound after the error
    assert history.axes() == ["A", "B"]


def test_a_batch_of_many_spots_keeps_every_spot_in_its_run(target, model_and_runs):
    # 25 runs of 6 spots: 150 rows, more than one multi-row INSERT holds
    # (hsa.history._SPOTS_PER_STATEMENT), and a remainder
    _, runs = model_and_runs
    batch = [(f"A{i % 3}", runs[i % 4], 1.8e9 + i * DAY) for i in range(25)]
    assert sum(len(run) for _, run, _ in batch) > hsa.history._SPOTS_PER_STATEMENT
    history = hsa.History(target)
    ids = history.record_many(batch)
    assert len(set(ids)) == 25
    for axis in ("A0", "A1", "A2"):
        spots = history.spots(axis)
        mine = [(run_id, run) for run_id, (name, run, _) in zip(ids, batch) if name == axis]
        assert sorted(set(spots.run)) == sorted(run_id for run_id, _ in mine)
        # each id is its own run's row: its time, its count of spots
        trend = history.trend(axis)
        expected = [(run_id, at, len(run)) for run_id, (name, run, at) in zip(ids, batch) if name == axis]
        assert list(zip(trend.run, trend["at"], trend.spots)) == expected
        for run_id, run in mine:
            got = spots[spots.run == run_id]
            np.testing.assert_array_equal(got.spot.to_numpy(), np.arange(len(run)))
            np.testing.assert_array_equal(got.md.to_numpy(), run.md)
            np.testing.assert_array_equal(got.health.to_numpy(), run.health)
            assert list(got.status) == list(run.status)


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
        print("recorded", i, flush=True)
    """
)


def _recorder(path, axis, batches, per_batch):
    return subprocess.Popen(
        [sys.executable, "-c", RECORDER, str(path), axis, str(batches), str(per_batch)],
        stdout=subprocess.PIPE, text=True,
    )


def test_two_processes_recording_at_once_lose_nothing(target):
    hsa.History(target)
    writers = [_recorder(target, axis, 40, 1) for axis in ("A", "B")]
    for w in writers:
        assert w.wait(timeout=300) == 0
    per_axis = _sql(target, "select a.name, count(*) from runs r join axes a on a.id = r.axis_id group by a.name")
    assert dict(per_axis) == {"A": 40, "B": 40}
    assert _sql(target, "select count(*) from spots") == [(80 * 12,)]


def test_a_process_killed_while_recording_leaves_no_partial_run(target):
    writer = _recorder(target, "A", 10_000, 20)
    assert writer.stdout.readline().strip() == "ready"
    # three batches committed, then killed in the middle of a later one
    for batch in range(3):
        assert writer.stdout.readline().strip() == f"recorded {batch}"
    writer.send_signal(signal.SIGKILL)
    writer.wait(timeout=30)
    history = hsa.History(target)
    trend = history.trend("A")
    assert len(trend) >= 60 and len(trend) % 20 == 0  # whole batches only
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
    # the table of runs, and the forecast's own time
    when = hsa.History(db).forecast("A7").time
    assert when is not None
    shown = datetime.datetime.fromtimestamp(when, datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    assert "2026-12-04 08:00:00+00:00" in out and f"forecast (health): {shown}" in out
    assert cli.main(["trend", db]) == 0
    assert capsys.readouterr().out.splitlines()[1].startswith("A7")
    # the report of a recorded run has the axis's trend and its forecast
    report = tmp_path / "report.html"
    assert cli.main(["assess", str(tmp_path / "m.json"), str(tmp_path / "day3.csv"), "--quiet", "--history", db,
                     "--axis", "A7", "--at", "2026-12-05T08:00:00Z", "--report", str(report)]) == 0
    page = report.read_text()
    assert "<h2>Trend</h2>" in page and "5 recorded runs of axis A7" in page and 'id="trend"' in page
    # a log of plain seconds without --at: recorded now, and said so
    capsys.readouterr()
    assert cli.main(["assess", str(tmp_path / "m.json"), str(tmp_path / "day3.csv"), "--history", db,
                     "--axis", "B1"]) == 0
    assert "the run is recorded at the time now (give the run's time with --at)" in capsys.readouterr().err
    when = hsa.History(db).forecast("A7").time
    assert when is not None
    shown = datetime.datetime.fromtimestamp(when, datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    assert f"reaches 0.35: {shown}" in page
    assert cli.main(["assess", str(tmp_path / "m.json"), str(tmp_path / "day0.csv"), "--history", db]) == 2
    assert "--history and --axis go together" in capsys.readouterr().err
    assert cli.main(["assess", str(tmp_path / "m.json"), str(tmp_path / "day0.csv"), "--at", "2026-12-05"]) == 2
    assert "--at is the time of the run recorded with --history" in capsys.readouterr().err
    # a mistyped history is an error, and not made
    for target in (str(tmp_path / "plnat.db"), f"sqlite:///{tmp_path / 'plnat.db'}"):
        for axis in ([], ["A7"]):
            assert cli.main(["trend", target, *axis]) == 2
            assert "no history at" in capsys.readouterr().err and not (tmp_path / "plnat.db").exists()
    assert cli.main(["trend", f"sqlite:///{db}", "A7"]) == 0  # the URL of one that is there


def test_a_fleet_records_every_axis_run_in_one_go(target):
    import pandas as pd

    train = hsa.simulate("normal", duration=150, noise_std=1e-5, seed=3)
    leak = hsa.simulate(None, duration=30, noise_std=1e-5, seed=4, params=hsa.PlantParams(clearance=3e-4))

    def frame(runs):
        return pd.concat([pd.DataFrame({"axis": axis, "t": run.t, "r": run.r, "y": run.y})
                          for axis, run in runs.items()], ignore_index=True)

    fleet = hsa.Fleet().fit(frame({1: train, 2: train}))
    table = fleet.assess(frame({1: train, 2: leak}), history=target, at="2026-12-21T08:00:00Z")
    history = hsa.History(target)
    assert history.axes() == ["1", "2"]
    for axis in (1, 2):
        rows = table[table.axis == axis]
        trend = history.trend(str(axis))
        assert list(trend["at"]) == [1797840000.0]
        assert trend.spots.iloc[0] == len(rows)
        assert trend.health_median.iloc[0] == float(np.median(rows.health))


def test_a_url_without_its_driver_names_the_extra(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_psycopg(name, *args, **kwargs):
        if name.split(".")[0] == "psycopg":
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_psycopg)
    with pytest.raises(hsa.MissingExtraError, match=r"hsa\[postgresql\]"):
        hsa.History("postgresql+psycopg://hsa@/nowhere?host=/nonexistent")
    with pytest.raises(hsa.ParameterError, match="cannot open history"):
        hsa.History("nosuchdialect://x")


def test_an_axis_past_the_limit_is_reached_and_listed_first(tmp_path, model_and_runs, capsys):
    days = np.arange(6.0) * DAY
    # past the limit at the last run only (the trend, fitted to the later
    # half, may still put the crossing after it); all along; never
    last_only = np.array([0.8, 0.7, 0.62, 0.55, 0.45, 0.34])
    all_along = np.array([0.32, 0.31, 0.33, 0.3, 0.32, 0.31])
    heading = np.array([0.8, 0.75, 0.7, 0.65, 0.6, 0.55])
    for series, reached in ((last_only, True), (all_along, True), (heading, False)):
        forecast = hsa.forecast(days, series, limit=0.35)
        assert forecast.reached is reached, series
    assert hsa.forecast(days, all_along, limit=0.35).time is None  # never crossing: past it all along
    assert hsa.forecast(days, -20 * np.log10(heading), limit=4.0, on="severity").reached  # severity 5.2 dB >= 4
    assert not hsa.forecast(days, -20 * np.log10(heading), limit=6.0, on="severity").reached
    # the CLI says so, and lists such an axis before those heading there
    _, runs = model_and_runs
    db = str(tmp_path / "plant.db")
    history = hsa.History(db)
    history.record_many([("H", run, 1.8e9 + d * DAY) for d, run in enumerate(runs)])
    health = history.trend("H")["health_median"].to_numpy()
    limit = float(health[-1]) + 1e-6  # the last run just past it
    assert history.forecast("H", limit=limit).reached and not history.forecast("H", limit=float(health.min()) / 2).reached
    capsys.readouterr()
    assert cli.main(["trend", db, "H", "--limit", repr(limit)]) == 0
    assert "forecast (health): reached: the last run is at or past the limit" in capsys.readouterr().out
    history.record_many([("G", run, 1.8e9 + d * DAY) for d, run in enumerate(runs[:3])])
    assert cli.main(["trend", db, "--limit", repr(limit)]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[1].startswith("H ") and "reached" in table[1] and table[2].startswith("G "), table
    # two runs, the last past the limit: too few to forecast, but reached, and first
    history.record_many([("F", runs[i], 1.8e9 + d * DAY) for d, i in enumerate((0, len(runs) - 1))])
    assert cli.main(["trend", db, "--limit", repr(limit)]) == 0
    table = capsys.readouterr().out.splitlines()
    first = [row for row in table[1:3] if row.startswith("F ")]
    assert first and "reached: the last run is at or past the limit (too few runs for a forecast)" in first[0], table


def test_a_history_and_a_forecast_pickle(tmp_path, model_and_runs):
    _, runs = model_and_runs
    history = hsa.History(str(tmp_path / "p.db"))
    history.record_many([("A7", run, 1.8e9 + d * DAY) for d, run in enumerate(runs)])
    copy = pickle.loads(pickle.dumps(history))
    assert copy.url == history.url and copy.trend("A7").equals(history.trend("A7"))
    forecast = history.forecast("A7", limit=0.2)
    again = pickle.loads(pickle.dumps(forecast))
    fields = ("time", "low", "high", "remaining", "reached", "confidence", "levels", "rate", "rate_se", "power",
              "logarithmic", "runs", "last", "model")
    assert [getattr(again, f) for f in fields] == [getattr(forecast, f) for f in fields]
    assert forecast.time is not None and again.time == forecast.time
    # the constructors pickling goes through refuse a negative count
    args = forecast.__reduce__()[1]
    with pytest.raises(hsa.ParameterError, match="runs is a count, not -1"):
        hsa.Forecast(*args[:6], -1, *args[7:])
    with pytest.raises(hsa.ParameterError, match="forecasts is a count, not -1"):
        hsa.Calibration((0.1, 0.9), 0.35, "health", 0.9, -1, 2)


def test_a_history_in_a_missing_folder_or_behind_a_password_says_so_plainly(tmp_path):
    with pytest.raises(hsa.FileError, match="the folder .*nowhere.* does not exist"):
        hsa.History(str(tmp_path / "nowhere" / "h.db"))
    assert not (tmp_path / "nowhere").exists()
    pytest.importorskip("psycopg")
    with pytest.raises(hsa.HsaError) as error:  # port 1: nothing listens there
        hsa.History("postgresql+psycopg://user:s3cret@127.0.0.1:1/x")
    message = str(error.value)
    assert "s3cret" not in message and "user:***@127.0.0.1:1/x" in message and "\n" not in message, message


def test_an_axis_without_an_assessed_spot_keeps_the_columns_numeric(target, model_and_runs, tmp_path, capsys):
    model, runs = model_and_runs
    run = hsa.simulate(None, duration=30, noise_std=1e-5, seed=60)
    dead = model.assess(run.r, np.full(len(run), np.nan))  # a dead sensor: every spot invalid
    assert not (dead.status == "assessed").any()
    history = hsa.History(target)
    history.record("dead", dead, at=1.0)
    history.record("A", runs[0], at=1.0)
    trend = history.trend("dead")
    for column in ("at", "health_median", "health_min", "severity_median"):
        assert trend[column].dtype == np.float64, column
    assert np.isnan(trend["health_median"].iloc[0])
    assert str(trend["time"].dtype) == "datetime64[ns, UTC]"
    # the overview of every axis goes on past it
    from hsa import cli

    assert cli.main(["trend", target]) == 0
    out = capsys.readouterr().out
    assert "dead" in out and "A" in out


def test_odd_targets_axes_and_settings_are_clear_errors(target, model_and_runs):
    _, runs = model_and_runs
    for memory in ("sqlite://", "sqlite:///:memory:"):
        with pytest.raises(hsa.ParameterError, match="an in-memory SQLite database is not a history"):
            hsa.History(memory)
    history = hsa.History(target)
    with pytest.raises(hsa.ParameterError, match="is not valid text"):
        history.record("\udcff\udcfe", runs[0], at=1.0)
    with pytest.raises(hsa.ParameterError, match="is not valid text"):
        history.trend("\udcff")
    # an unknown axis names the first ten recorded, quoted, and how many more
    history.record_many([(f"axis {i:02d}", runs[0], 1.0) for i in range(12)])
    with pytest.raises(hsa.ParameterError) as err:
        history.trend("nope")
    assert "(recorded: 'axis 00', 'axis 01'," in str(err.value) and "'axis 09' and 2 more)" in str(err.value)


def test_a_calibrated_forecast_refuses_another_confidence(model_and_runs, tmp_path):
    rng = np.random.default_rng(5)
    axes = []
    for _ in range(4):
        days = np.arange(20.0)
        axes.append((days, 1 / (1 + np.exp(-2 + 0.25 * days + rng.normal(0, 0.1, 20)))))
    calibration = hsa.calibrate(axes, limit=0.35)
    _, runs = model_and_runs
    history = hsa.History(tmp_path / "h.db")
    history.record_many([("A", run, float(day)) for day, run in enumerate(runs)])
    with pytest.raises(hsa.ParameterError, match="confidence = 0.5: a calibrated forecast's confidence is its"):
        history.forecast("A", calibrate=calibration, confidence=0.5)


def test_a_reader_does_not_wait_for_a_writer(model_and_runs, tmp_path):
    import sqlite3
    import time as clock

    _, runs = model_and_runs
    path = tmp_path / "h.db"
    hsa.History(path).record("A", runs[0], at=1.0)
    writer = sqlite3.connect(path, isolation_level=None)
    writer.execute("BEGIN IMMEDIATE")  # another process's long record_many holds the write lock
    try:
        start = clock.monotonic()
        assert len(hsa.History(path).trend("A")) == 1
        assert clock.monotonic() - start < 10  # it waited 60 s for the lock, then failed
    finally:
        writer.execute("ROLLBACK")
        writer.close()


def test_an_axis_name_with_dollars_is_drawn_as_text(model_and_runs, tmp_path):
    pytest.importorskip("matplotlib")
    from hsa.history import trend_figure

    _, runs = model_and_runs
    history = hsa.History(tmp_path / "h.db")
    name = "Pumpe $1 $2 A$\\undefined$"
    history.record_many([(name, run, float(day)) for day, run in enumerate(runs)])
    figure = trend_figure(history.trend(name), None, on="health", limit=0.35, title=name, path=tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 0
    assert figure.axes[0].get_title() == name.replace("$", "\\$")


def test_a_forecast_since_a_service_uses_only_the_runs_after_it(model_and_runs, tmp_path, capsys):
    _, runs = model_and_runs
    db = str(tmp_path / "h.db")
    history = hsa.History(db)
    # a leak worsening for 12 days, a repair, then 6 healthy days
    order = [0, 1, 2, 3] * 3 + [0, 1, 0, 1, 0, 1]
    history.record_many([("R", runs[i], 1.8e9 + d * DAY) for d, i in enumerate(order)])
    service = datetime.datetime.fromtimestamp(1.8e9 + 12 * DAY, datetime.timezone.utc)
    trend = history.trend("R")
    after = trend[trend["at"] >= 1.8e9 + 12 * DAY]
    expected = hsa.forecast(after["at"].to_numpy(), after["health_median"].to_numpy(), limit=0.35)
    ours = history.forecast("R", since=service)
    assert (ours.time, ours.low, ours.high, ours.runs) == (expected.time, expected.low, expected.high, expected.runs)
    assert history.forecast("R", since=1.8e9 + 12 * DAY).runs == ours.runs != history.forecast("R").runs
    with pytest.raises(hsa.ParameterError, match="since = 'last week' is neither a date-time"):
        history.forecast("R", since="last week")
    capsys.readouterr()
    assert cli.main(["trend", db, "R", "--since", service.isoformat()]) == 0
    assert f"forecast (health): {forecast_text(ours)}" in capsys.readouterr().out
    assert cli.main(["trend", db, "--since", service.isoformat()]) == 2
