"""Inputs whose errors used to come from a third party, or name the wrong
cause (issue 23, section 4): each is now a clear hsa error or works."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import hsa

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def train():
    return hsa.simulate("normal", duration=120.0, noise_std=2e-4, seed=21)


@pytest.fixture(scope="module")
def model(train):
    return hsa.Assessor().fit(train.r, train.y)


def write_log(path, run, t0=0.0):
    path.write_text("t,r,y\n" + "".join(f"{t + t0!r},{r!r},{y!r}\n" for t, r, y in
                                       zip(run.t.tolist(), run.r.tolist(), run.y.tolist())))
    return path


def test_a_huge_csv_field_is_a_data_error(tmp_path):
    path = tmp_path / "huge.csv"
    path.write_text('t,r,y\n0,0,"' + "1" * 200_000 + '"\n')
    with pytest.raises(hsa.DataError, match="huge.csv: not a CSV log"):
        hsa.read_log(path)


def test_a_corrupt_parquet_file_is_a_data_error(tmp_path):
    path = tmp_path / "broken.parquet"
    path.write_bytes(b"PAR1 this is not a parquet file at all PAR1")
    with pytest.raises(hsa.DataError, match="broken.parquet: not a readable Parquet file"):
        hsa.read_log(path)
    done = subprocess.run([sys.executable, "-m", "hsa", "fit", str(path), "-o", str(tmp_path / "m.json")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and done.stderr.startswith("hsa: error:") and "Traceback" not in done.stderr


def test_a_dollar_in_the_title_is_text_not_math(model, train, tmp_path):
    pytest.importorskip("matplotlib")
    result = model.assess(train.r, train.y)
    path = tmp_path / "fig.png"
    result.plot(title="run_$a_$.csv", path=path)
    assert path.stat().st_size > 1000


def test_a_polars_lazy_frame_is_read_as_its_result(train):
    polars = pytest.importorskip("polars")
    frame = polars.DataFrame({"t": train.t, "r": train.r, "y": train.y})
    lazy, eager = hsa.read_log(frame.lazy()), hsa.read_log(frame)
    np.testing.assert_array_equal(lazy.y, eager.y)
    assert lazy.sample_time == eager.sample_time


def test_integer_and_digit_column_names(train):
    pd = pytest.importorskip("pandas")
    frame = pd.DataFrame({0: train.t, 1: train.r, 2: train.y})
    with pytest.raises(hsa.ParameterError, match="t names a column"):
        hsa.read_log(frame, t=0, r=1, y=2)
    log = hsa.read_log(frame, t="0", r="1", y="2")
    np.testing.assert_array_equal(log.r, train.r)


def test_fleet_n_jobs_minus_one_is_every_cpu(train):
    pd = pytest.importorskip("pandas")
    frame = pd.concat([pd.DataFrame({"axis": a, "t": train.t, "r": train.r, "y": train.y}) for a in (1, 2)])
    every = hsa.Fleet(n_jobs=-1).fit(frame)
    one = hsa.Fleet(n_jobs=1).fit(frame)
    np.testing.assert_array_equal(every[2].training_.md, one[2].training_.md)
    for bad in (0, 1.5, "all"):
        with pytest.raises(hsa.ParameterError, match="n_jobs"):
            hsa.Fleet(n_jobs=bad).fit(frame)


def test_a_false_alarm_rate_beyond_double_precision_is_a_setting_error(train):
    with pytest.raises(hsa.ParameterError, match="false_alarm_rate"):
        hsa.Assessor(false_alarm_rate=1e-17).fit(train.r, train.y)
    assert hsa.Assessor(false_alarm_rate=1e-12).fit(train.r, train.y).alarm_limit_ > 0


def test_strict_on_a_gap_names_the_gap(model, train):
    keep = np.r_[0:300, 310:len(train.t)]
    log = hsa.read_log({"t": train.t[keep], "r": train.r[keep], "y": train.y[keep]})
    with pytest.raises(hsa.DataError, match=r"strict: the log has 1 gap\(s\), the first 1 s \(10 samples\)"):
        model.assess(log, strict=True)
    assert list(model.assess(log).status).count("invalid") >= 1


def test_a_model_file_field_of_the_wrong_type_is_named(model, tmp_path):
    document = json.loads(_saved(model, tmp_path))
    del document["checksum"]  # edited by hand
    document["observer"]["centers"] = "x"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(document))
    with pytest.raises(hsa.DataError, match="`observer.centers`"):
        hsa.Assessor.load(path)


def _saved(model, tmp_path):
    path = tmp_path / "model.json"
    model.save(path)
    return path.read_text()


def test_a_diverging_plant_names_the_parameter_far_from_the_papers():
    with pytest.raises(hsa.IntegrationError, match="force_sensor_gain = 1e308"):
        hsa.simulate("normal", duration=2.0, params=hsa.PlantParams(force_sensor_gain=1e308))


def test_hsa_assess_fail_on_alarm_gives_an_exit_status(model, tmp_path):
    path = tmp_path / "model.json"
    model.save(path)
    healthy = write_log(tmp_path / "healthy.csv", hsa.simulate("normal", duration=60.0, noise_std=2e-4, seed=22))
    faulty = write_log(tmp_path / "faulty.csv", hsa.simulate("leakage", duration=200.0, noise_std=2e-4, seed=23))

    def assess(log, *flags):
        return subprocess.run([sys.executable, "-m", "hsa", "assess", str(path), str(log), "--quiet", *flags],
                              capture_output=True, text=True, timeout=300).returncode

    assert assess(healthy, "--fail-on-alarm") == 0
    assert assess(faulty, "--fail-on-alarm") == 3
    assert assess(faulty) == 0
    # a log shorter than one spot is an error (2), as --help says, not "nothing assessed" (4)
    short = write_log(tmp_path / "short.csv", hsa.simulate("normal", duration=3.0, noise_std=2e-4, seed=24))
    assert assess(short, "--fail-on-alarm") == 2


def test_the_fleet_example_without_dask_says_what_to_install():
    blocked = ("import runpy, sys; sys.modules['dask'] = None; sys.modules['dask.dataframe'] = None; "
               "sys.argv = ['fleet.py']; runpy.run_path(sys.argv[0] and 'examples/fleet.py', run_name='__main__')")
    done = subprocess.run([sys.executable, "-c", blocked], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
    assert "pip install 'hsa[dask]'" in done.stderr


def test_a_dict_with_columns_of_different_lengths_is_a_data_error():
    t = np.arange(100) * 0.1
    for y in (np.sin(np.arange(99)), np.sin(np.arange(150))):
        with pytest.raises(hsa.DataError, match=f"differ in length.*'y' has {len(y)}"):
            hsa.read_log({"t": t, "r": np.sin(t), "y": y})


def test_fleet_settings_and_history_targets_are_checked(train):
    pd = pytest.importorskip("pandas")
    frame = pd.DataFrame({"axis": 1, "t": train.t, "r": train.r, "y": train.y})
    with pytest.raises(hsa.ParameterError, match="'foo' is not an Assessor setting"):
        hsa.Fleet(settings={"foo": 1}).fit(frame)
    with pytest.raises(hsa.ParameterError, match="file path or an SQLAlchemy URL, got NoneType"):
        hsa.History(None)
