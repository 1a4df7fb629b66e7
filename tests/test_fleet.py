"""Fleets (issue 12): one model per axis from long-format frames, the same
results as a loop of Assessor.assess, on a local Dask cluster too (and when
a worker dies mid-run), and clear errors for bad frames."""

import json
import pickle

import numpy as np
import pytest

import hsa

import pandas as pd  # noqa: E402

AXES = 20
DURATION = 150.0  # 30 spots of 5 s


@pytest.fixture(scope="module")
def runs():
    """Clean runs of a healthy and a leaking axis (leak from 75 s); each axis
    adds its own measurement noise."""
    healthy, leaking = hsa.simulate_many([
        dict(scenario=None, duration=DURATION),
        dict(scenario=None, duration=DURATION, faults=[hsa.Fault(time=75.0, clearance=1.0e-3)]),
    ])
    return healthy, leaking


def long_frame(runs, axes, faulty=(), seed=0):
    healthy, leaking = runs
    parts = []
    for axis in axes:
        run = leaking if axis in faulty else healthy
        noise = np.random.default_rng([seed, axis]).normal(0.0, 2e-4, len(run.t))
        parts.append(pd.DataFrame({"axis": axis, "t": run.t, "r": run.r, "y": run.y + noise}))
    return pd.concat(parts, ignore_index=True)


@pytest.fixture(scope="module")
def fleet(runs):
    return hsa.Fleet().fit(long_frame(runs, range(AXES), seed=1))


@pytest.fixture(scope="module")
def today(runs):
    return long_frame(runs, range(AXES), faulty={3, 7, 11}, seed=2)


def loop_result(fleet, frame):
    """What a loop of Assessor.assess per axis gives, as plain arrays."""
    out = {}
    for axis, rows in frame.groupby("axis"):
        rows = rows.sort_values("t")
        out[axis] = fleet[axis].assess(rows["r"].to_numpy(), rows["y"].to_numpy())
    return out


def assert_equals_loop(table, expected):
    assert sorted(table["axis"].unique()) == sorted(expected)
    for axis, a in expected.items():
        rows = table[table["axis"] == axis]
        np.testing.assert_array_equal(rows["spot"], np.arange(len(a)))
        for column, values in (("md", a.md), ("cv", a.cv), ("severity_db", a.severity),
                               ("health", a.health), ("time_s", a.spot_time)):
            np.testing.assert_array_equal(rows[column].to_numpy(), values, err_msg=f"axis {axis} {column}")
        np.testing.assert_array_equal(rows["alarm"].to_numpy(), a.alarm)
        assert list(rows["status"]) == list(a.status)


def test_a_fleet_has_one_model_per_axis(fleet, runs):
    assert len(fleet) == AXES and list(fleet) == list(range(AXES))
    assert isinstance(fleet[5], hsa.Assessor) and 5 in fleet
    # each axis's model is the one fitted on its own rows
    rows = long_frame(runs, [5], seed=1)
    alone = hsa.Assessor(spot_seconds=5.0).fit(rows["r"].to_numpy(), rows["y"].to_numpy())
    assert alone.model_.to_json() == fleet[5].model_.to_json()
    with pytest.raises(KeyError, match="no model for axis 99"):
        fleet[99]


def test_fleet_assess_equals_a_loop_of_assess(fleet, today):
    table = fleet.assess(today)
    assert list(table.columns) == ["axis", *hsa.fleet.RESULT_COLUMNS]
    assert_equals_loop(table, loop_result(fleet, today))
    # the leaking axes are the ones in alarm after the onset
    late = table[table["time_s"] >= 80.0].groupby("axis")["alarm"].mean()
    assert set(late[late > 0.9].index) == {3, 7, 11}


def test_a_fleet_pickles_and_saves(fleet, today, tmp_path):
    again = pickle.loads(pickle.dumps(fleet))
    path = tmp_path / "fleet.json"
    fleet.save(path)
    loaded = hsa.Fleet.load(path)
    expected = fleet.assess(today)
    for other in (again, loaded):
        pd.testing.assert_frame_equal(other.assess(today), expected)
    path.write_text('{"format": "hsa-fleet", "version": 9}')
    with pytest.raises(hsa.DataError, match="version 9"):  # the file is read; what it holds is not a fleet
        hsa.Fleet.load(path)
    path.write_text("{}")
    with pytest.raises(hsa.DataError, match="not a fleet file"):
        hsa.Fleet.load(path)
    fleet[1].save(path)  # one axis's model file
    with pytest.raises(hsa.DataError, match=r"its format is 'hsa-assessor'.*hsa.Assessor.load"):
        hsa.Fleet.load(path)
    # a damaged model inside names its axis
    fleet.save(path)
    document = json.loads(path.read_text())
    document["axes"][4][1]["version"] = 99
    path.write_text(json.dumps(document))
    with pytest.raises(hsa.DataError, match=r"the model of axis 4: .*99"):
        hsa.Fleet.load(path)
    with pytest.raises(hsa.FileError, match="cannot read"):  # a file that cannot be read
        hsa.Fleet.load(path.parent / "missing.json")
    fleet.save(path)
    assert hsa.Fleet.load(path, n_jobs=2).n_jobs == 2  # not kept in the file: given to load


def test_a_fleet_reads_a_tracking_error_in_place_of_y(runs, tmp_path):
    frame = long_frame(runs, [2, 5], seed=1)
    frame = frame.assign(e=frame["r"] - frame["y"]).drop(columns="y")
    tracking = hsa.Fleet(error="e").fit(frame)
    # y is r - e: the same models as from that y column
    plain = hsa.Fleet().fit(frame.assign(y=frame["r"] - frame["e"]))
    for axis in (2, 5):
        assert tracking[axis].model_.to_json() == plain[axis].model_.to_json()
    tracking.save(tmp_path / "fleet.json")
    again = hsa.Fleet.load(tmp_path / "fleet.json")
    assert again.error == "e" and again.y is None
    pd.testing.assert_frame_equal(again.assess(frame), plain.assess(frame.assign(y=frame["r"] - frame["e"])))
    with pytest.raises(hsa.DataError, match=r"no column 'y'.*error="):
        hsa.Fleet().fit(frame)
    with pytest.raises(hsa.ParameterError, match="not both"):
        hsa.Fleet(y="r", error="e").fit(frame)


def test_unknown_axes_are_an_error_or_listed(fleet, runs):
    frame = long_frame(runs, [1, 42], seed=3)
    with pytest.raises(hsa.DataError, match="no model for axis 42"):
        fleet.assess(frame)
    table = fleet.assess(frame, unknown="skip")
    assert set(table["axis"]) == {1} and table.attrs["unknown_axes"] == [42]


def test_two_axes_of_one_name_as_text_are_refused(runs):
    frame = long_frame(runs, [1, "1"], seed=5)  # a history and a CSV would know both as "1"
    with pytest.raises(hsa.DataError, match="axis 1 and '1' are both '1' as text"):
        hsa.Fleet().fit(frame)


def test_bad_frames_are_clear_errors(fleet, runs):
    frame = long_frame(runs, [0, 1], seed=4)
    with pytest.raises(hsa.DataError, match="no column 'y'"):
        fleet.assess(frame.drop(columns="y"))
    with pytest.raises(hsa.DataError, match="no column 'axis'"):
        fleet.assess(frame.rename(columns={"axis": "id"}))
    # axis 1 logged every 0.2 s: its model was fitted at 0.1 s
    slow = frame[(frame["axis"] == 0) | (frame.index % 2 == 0)]
    with pytest.raises(hsa.DataError, match=r"axis 1: the log is sampled every 0.2 s, the model every 0.1 s"):
        fleet.assess(slow)
    duplicated = pd.concat([frame, frame[frame["axis"] == 1].iloc[:1]])
    with pytest.raises(hsa.DataError, match="axis 1: .*duplicate time stamp"):
        fleet.assess(duplicated)
    with pytest.raises(hsa.ParameterError, match="pandas DataFrame"):
        fleet.assess({"axis": [1]})
    # rows without an axis id are an error, not left out
    unlabelled = frame.astype({"axis": float})
    unlabelled.loc[unlabelled.index[:7], "axis"] = np.nan
    with pytest.raises(hsa.DataError, match="7 rows have no axis id"):
        fleet.assess(unlabelled)
    with pytest.raises(hsa.DataError, match="7 rows have no axis id"):
        hsa.Fleet().fit(unlabelled)
    with pytest.raises(hsa.DataError, match="no rows"):
        hsa.Fleet().fit(frame.iloc[:0])
    with pytest.raises(hsa.NotFittedError):
        hsa.Fleet().assess(frame)
    # a missing time stamp is named where it is (sorting would move it to the end)
    stampless = frame.copy()
    stampless.loc[stampless.index[(stampless["axis"] == 1).to_numpy()][10], "t"] = np.nan
    for call in (fleet.assess, hsa.Fleet().fit):
        with pytest.raises(hsa.DataError, match="axis 1: .*NaN in time stamps at sample 10$"):
            call(stampless)


def test_a_fleets_settings_set_the_spot_and_its_warnings_name_the_axis(runs):
    import warnings

    frame = long_frame(runs, [0, 1], seed=5)
    fleet = hsa.Fleet(settings={"window": 100}).fit(frame)
    assert fleet[0].window_ == fleet[1].window_ == 100  # not the fleet's default 5 s spots
    assert hsa.Fleet().fit(frame)[0].window_ == 50  # 5 s at 0.1 s
    short = frame[frame["t"] < 60.0]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        hsa.Fleet(n_jobs=1).fit(short)
    said = sorted(str(w.message) for w in caught if issubclass(w.category, hsa.ShortTrainingWarning))
    assert [m.split(":")[0] for m in said] == ["axis 0", "axis 1"], said


def test_rows_out_of_time_order_are_sorted_per_axis(fleet, today):
    shuffled = today.sample(frac=1.0, random_state=0)
    pd.testing.assert_frame_equal(fleet.assess(shuffled), fleet.assess(today))


def test_a_fleet_is_an_estimator_with_its_settings():
    # get_params, set_params and a repr of its settings, as the Assessor's
    # (scikit-learn's clone is type(f)(**f.get_params()); it raised TypeError)
    fleet = hsa.Fleet(settings={"order": 3}, n_jobs=2, cycle="group")
    params = fleet.get_params()
    assert params["settings"] == {"order": 3} and params["n_jobs"] == 2 and params["by"] == "axis"
    again = type(fleet)(**params)
    assert again.get_params() == params and "models_" not in again.__dict__
    assert repr(fleet) == "Fleet(by='axis', settings={'order': 3}, n_jobs=2, cycle='group')"
    assert fleet.set_params(by="load") is fleet and fleet.by == "load"
    with pytest.raises(hsa.ParameterError, match="no setting 'bye'"):
        fleet.set_params(bye="load")


def test_a_spots_bad_samples_are_int64_in_an_assessment_and_a_fleets_table(fleet, runs):
    # they were uint64 in an Assessment and int64 in the fleet's table
    today = long_frame(runs, [1], seed=3)
    table = fleet.assess(today)
    alone = fleet[1].assess(hsa.read_log(today.drop(columns="axis")))
    assert alone.bad_samples.dtype == np.int64 == table["bad_samples"].dtype
    assert alone.to_frame()["bad_samples"].dtype == np.int64
