"""Logs of your own axis (issue 11): reading CSV, Parquet and frames,
sampling checks and gaps, units, sample times of models, partial spots."""

import math
import sys
import warnings

import numpy as np
import pytest

import hsa

DT = 0.01


@pytest.fixture(scope="module")
def run():
    # 60 s at 0.01 s, the simulator's own run (command and measured position)
    return hsa.simulate("normal", duration=60.0, sample_time=DT, noise_std=2e-4, seed=3)


def write_csv(path, t, r, y, header="t,r,y", scale=1.0):
    with open(path, "w") as f:
        f.write(header + "\n")
        for row in zip(t, r * scale, y * scale):
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    return path


def with_gap(run, start, length):
    keep = np.r_[0:start, start + length : len(run.t)]
    return run.t[keep], run.r[keep], run.y[keep]


def test_a_csv_log_gives_its_sample_time_and_gaps(run, tmp_path):
    t, r, y = with_gap(run, 1234, 37)
    log = hsa.read_log(write_csv(tmp_path / "a.csv", t, r, y))
    assert log.sample_time == pytest.approx(DT, rel=1e-9)
    assert len(log) == len(run.t)
    assert len(log.gaps) == 1
    gap = log.gaps[0]
    assert gap.missing == 37 and gap.after == pytest.approx(run.t[1233]) and gap.duration == pytest.approx(0.37)
    # the gap is NaN samples; the stamps are filled in; the rest is the run
    assert np.isnan(log.r[1234:1271]).all() and np.isnan(log.y[1234:1271]).all()
    np.testing.assert_allclose(log.t, run.t, atol=1e-9)
    np.testing.assert_array_equal(log.y[:1234], run.y[:1234])
    np.testing.assert_array_equal(log.y[1271:], run.y[1271:])
    assert "1 gap" in repr(log)


def test_a_column_named_twice_is_an_error(run, tmp_path):
    path = write_csv(tmp_path / "twice.csv", run.t, run.r, run.y, header="t,r,y")
    text = path.read_text().splitlines()
    path.write_text("\n".join(["t,r,y,y"] + [line + ",0.0" for line in text[1:]]) + "\n")
    with pytest.raises(hsa.DataError, match='column "y": appears more than once'):
        hsa.read_log(path)
    import pandas as pd

    frame = pd.DataFrame(np.column_stack([run.t, run.r, run.y, run.y]), columns=["t", "r", "y", "y"])
    with pytest.raises(hsa.DataError, match='column "y": appears more than once'):
        hsa.read_log(frame)


def test_units_and_time_units_are_converted(run, tmp_path):
    path = tmp_path / "mm.csv"
    with open(path, "w") as f:
        f.write("time_ms,cmd,pos\n")
        for t, r, y in zip(run.t[:500] * 1e3, run.r[:500] * 1e3, run.y[:500] * 1e3):
            f.write(f"{float(t)!r},{float(r)!r},{float(y)!r}\n")
    log = hsa.read_log(path, t="time_ms", r="cmd", y="pos", units="mm", time_units="ms")
    np.testing.assert_allclose(log.y, run.y[:500], rtol=1e-12)
    assert log.sample_time == pytest.approx(DT)


def test_a_tracking_error_gives_the_position(run):
    # a drive logs the following error e = r - y: y is r - e, in its units
    r, y = run.r[:500] * 1e3, run.y[:500] * 1e3
    log = hsa.read_log({"t": run.t[:500], "r": r, "e": r - y, "y": np.zeros(500)}, error="e", units="mm")
    np.testing.assert_array_equal(log.y, (r - (r - y)) * 1e-3)
    np.testing.assert_allclose(log.y, run.y[:500], rtol=1e-12, atol=1e-15)
    with pytest.raises(hsa.ParameterError, match=r"\(y='y'\) or the tracking error's \(error='e'.*not both"):
        hsa.read_log({"t": run.t, "r": run.r, "e": run.r - run.y}, y="y", error="e")
    with pytest.raises(hsa.ParameterError, match="given as both r and error"):
        hsa.read_log({"t": run.t, "r": run.r}, error="r")
    with pytest.raises(hsa.DataError, match='column "e": not in the header'):
        hsa.read_log({"t": run.t, "r": run.r, "y": run.y}, error="e")


def test_millimetres_read_as_metres_get_a_hint(run, tmp_path):
    path = write_csv(tmp_path / "mm.csv", run.t, run.r, run.y, scale=1e3)
    # the paper's axis moves +-10 mm; as metres that spans 20 m
    with pytest.warns(hsa.UnitsWarning, match="units='mm'"):
        hsa.read_log(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hsa.read_log(path, units="mm")


def test_r_and_y_in_different_units_get_a_hint(run):
    with pytest.warns(hsa.UnitsWarning, match="same unit"):
        hsa.read_log({"t": run.t, "r": run.r * 1e3 / 1e3, "y": run.y * 1e-3})


def test_frames_and_parquet(run, tmp_path):
    import pandas as pd
    import polars as pl
    frame = pd.DataFrame({"t": run.t, "r": run.r, "y": run.y, "other": 0.0})
    expected = hsa.read_log({"t": run.t, "r": run.r, "y": run.y})
    for source in (frame, pl.from_pandas(frame)):
        log = hsa.read_log(source)
        np.testing.assert_array_equal(log.y, expected.y)
        assert log.sample_time == expected.sample_time
    path = tmp_path / "log.parquet"
    pl.from_pandas(frame).write_parquet(path)
    np.testing.assert_array_equal(hsa.read_log(path).r, expected.r)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda t: np.r_[t[:10], t[9], t[11:]], "duplicate time stamp"),
        (lambda t: np.r_[t[:10], t[9] - 0.005, t[11:]], "backwards"),
        (lambda t: t + np.where(np.arange(len(t)) == 20, 0.004, 0.0), "not uniformly sampled"),
        (lambda t: np.r_[t[:10], np.nan, t[11:]], "non-finite"),
    ],
    ids=["duplicate", "backwards", "off-grid", "nan-stamp"],
)
def test_bad_time_stamps_are_errors(run, change, message):
    t = change(run.t[:200].copy())
    with pytest.raises(hsa.DataError, match=message):
        hsa.read_log({"t": t, "r": run.r[:200], "y": run.y[:200]})


def test_bad_files_are_errors(run, tmp_path):
    with pytest.raises(hsa.DataError, match='column "y": not in the header .columns: t, r, x'):
        hsa.read_log(write_csv(tmp_path / "a.csv", run.t[:9], run.r[:9], run.y[:9], header="t,r,x"))
    bad = tmp_path / "b.csv"
    bad.write_text("t,r,y\n0.0,0.0,0.0\n0.01,abc,0.0\n")
    with pytest.raises(hsa.DataError, match="line 3: r = 'abc' is not a number"):
        hsa.read_log(bad)
    empty = tmp_path / "c.csv"
    empty.write_text("")
    with pytest.raises(hsa.DataError, match="empty"):
        hsa.read_log(empty)
    with pytest.raises(hsa.FileError, match="no log file"):
        hsa.read_log(tmp_path / "missing.csv")
    with pytest.raises(hsa.ParameterError, match="units"):
        hsa.read_log(bad, units="inch")
    with pytest.raises(hsa.ParameterError, match="a log is a path"):
        hsa.read_log(42)


def test_an_empty_field_is_a_missing_sample(tmp_path):
    path = tmp_path / "a.csv"
    rows = [f"{k * 0.1!r},{float(np.sin(k * 0.1))!r},{'' if k == 5 else repr(float(np.sin(k * 0.1 - 0.05)))}" for k in range(20)]
    path.write_text("t,r,y\n" + "\n".join(rows) + "\n")
    log = hsa.read_log(path)
    assert np.isnan(log.y[5]) and np.isfinite(np.delete(log.y, 5)).all()


@pytest.fixture(scope="module")
def fitted(run):
    log = hsa.read_log({"t": run.t, "r": run.r, "y": run.y})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # 60 spots: no short-training warning
        return hsa.Assessor(spot_seconds=1.0).fit(log), log


def test_a_model_takes_the_logs_sample_time_and_spot_seconds(fitted):
    assessor, log = fitted
    assert assessor.sample_time_ == pytest.approx(DT) and assessor.window_ == 100
    assert assessor.sample_time is None and assessor.spot_seconds == 1.0  # settings unchanged
    result = assessor.assess(log)
    np.testing.assert_allclose(result.spot_time, np.arange(60) * 1.0, atol=1e-9)

def test_a_saved_model_keeps_its_sample_time(fitted, tmp_path):
    assessor, log = fitted
    assessor.save(tmp_path / "m.json")
    loaded = hsa.Assessor.load(tmp_path / "m.json")
    assert loaded.sample_time_ == pytest.approx(DT) and loaded.window_ == 100
    np.testing.assert_array_equal(loaded.assess(log).cv, assessor.assess(log).cv)


def test_another_sample_time_is_an_error_that_offers_resample(fitted, run):
    assessor, _ = fitted
    slow = hsa.read_log({"t": run.t[::10], "r": run.r[::10], "y": run.y[::10]})
    with pytest.raises(hsa.DataError, match=r"every 0.1 s, the model every 0.01 s.*hsa.resample"):
        assessor.assess(slow)
    with pytest.raises(hsa.DataError, match="every 0.01 s, the model every 0.1 s"):
        hsa.Assessor(sample_time=0.1).fit(hsa.read_log({"t": run.t, "r": run.r, "y": run.y}))


def test_resample_brings_a_log_to_a_slower_rate(run):
    log = hsa.read_log({"t": run.t, "r": run.r, "y": run.y})
    slow = hsa.resample(log, 0.1)
    assert slow.sample_time == pytest.approx(0.1) and len(slow) == 600
    np.testing.assert_allclose(slow.t, run.t[::10])
    # the command is slow against 5 Hz: it passes the anti-aliasing filter
    # unchanged away from the ends (to 1 % of its range)
    inner = slice(20, -20)
    span = np.ptp(run.r)
    assert np.max(np.abs(slow.r[inner] - run.r[::10][inner])) < 0.01 * span
    for bad in (0.015, float("nan"), float("inf"), -0.1):
        with pytest.raises(hsa.ParameterError, match="whole multiple"):
            hsa.resample(log, bad)
    with pytest.raises(hsa.ParameterError, match="a number of seconds, not 'x'"):
        hsa.resample(log, "x")
    with pytest.raises(hsa.ParameterError, match="takes a Log"):
        hsa.resample(run, 0.1)


def test_a_resampled_logs_gaps_and_jitter_are_in_its_own_sample_times():
    # 10 s missing from a 0.1-s log: 100 of its samples, 20 of 0.5 s (it
    # kept the 100); the jitter, in sample times, shrinks with them
    t = np.arange(3000) * 0.1
    kept = (t < 100) | (t >= 110)
    wobble = np.where(np.arange(kept.sum()) % 10 == 5, 0.002, 0.0)
    t = t[kept] + wobble
    log = hsa.read_log({"t": t, "r": np.sin(t / 6.28), "y": np.sin(t / 6.28)})
    slow = hsa.resample(log, 0.5)
    assert [(g.missing, g.duration) for g in log.gaps] == [(100, pytest.approx(10.0))]
    assert [(g.missing, g.duration) for g in slow.gaps] == [(20, pytest.approx(10.0))]
    assert log.jitter == pytest.approx(0.02, abs=1e-3) and slow.jitter == pytest.approx(log.jitter / 5)


def test_spot_seconds_must_be_whole_samples(run):
    log = hsa.read_log({"t": run.t, "r": run.r, "y": run.y})
    with pytest.raises(hsa.ParameterError, match="spot_seconds"):
        hsa.Assessor(spot_seconds=1.005).fit(log)


def test_a_partial_last_spot_is_reported(fitted, run):
    assessor, _ = fitted
    result = assessor.assess(run.r[:1023], run.y[:1023])
    assert len(result) == 10 and result.tail_samples == 23
    assert "last 23 samples" in repr(result)
    assert assessor.assess(run.r[:1000], run.y[:1000]).tail_samples == 0


def test_a_gap_makes_its_spots_invalid_and_keeps_later_times(fitted, run):
    assessor, _ = fitted
    t, r, y = with_gap(run, 2050, 120)  # spots 20 and 21 lose samples
    result = assessor.assess(hsa.read_log({"t": t, "r": r, "y": y}))
    assert list(result.status[19:23]) == ["assessed", "invalid", "invalid", "assessed"]
    assert result.bad_samples[20] == 50 and result.bad_samples[21] == 70
    np.testing.assert_allclose(result.spot_time, np.arange(60) * 1.0, atol=1e-9)


def test_a_training_log_with_a_gap_is_an_error_naming_it(run):
    t, r, y = with_gap(run, 2050, 120)
    with pytest.raises(hsa.DataError, match=r"training log has 1 gap\(s\), the first 1.2 s missing after t = 20.49 s"):
        hsa.Assessor(spot_seconds=1.0).fit(hsa.read_log({"t": t, "r": r, "y": y}))


def test_too_short_a_training_run_warns_with_the_number(run):
    log = hsa.read_log({"t": run.t[:2000], "r": run.r[:2000], "y": run.y[:2000]})
    with pytest.warns(hsa.ShortTrainingWarning, match="has 20 spots"):
        hsa.Assessor(spot_seconds=1.0).fit(log)


def test_fit_and_assess_take_r_and_y_or_a_log(fitted, run):
    assessor, log = fitted
    with pytest.raises(hsa.ParameterError, match="r and y, or a hsa.Log"):
        assessor.assess(run.r)
    with pytest.raises(hsa.ParameterError, match="alone"):
        assessor.assess(log, run.y)


def test_to_frame_has_one_row_per_spot(fitted, run):
    import pandas as pd
    assessor, log = fitted
    result = assessor.assess(log)
    table = result.to_frame()
    assert isinstance(table, pd.DataFrame) and len(table) == len(result) == 60
    assert list(table.columns[:10]) == ["spot", "cycle", "time_s", "status", "md", "cv", "severity_db",
                                        "health", "alarm", "bad_samples"]
    assert (table["cycle"] == 0).all()
    np.testing.assert_array_equal(table["cv"], result.cv)
    np.testing.assert_array_equal(table["health"], result.health)
    # the MD's per-feature terms, one column each, summing to the MD
    terms = table[[f"contribution_{j}" for j in (1, 2, 3)]].to_numpy()
    np.testing.assert_allclose(terms.sum(axis=1), result.md, rtol=1e-12)


def test_plot_draws_cv_health_and_severity(fitted, tmp_path):
    assessor, log = fitted
    fig = assessor.assess(log).plot(title="axis", path=tmp_path / "a.png")
    top, bottom = fig.axes
    assert {line.get_label() for line in top.get_lines()} == {"CV (paper, Eq. 17)", "health"}
    assert bottom.get_ylabel() == "severity, dB"
    assert (tmp_path / "a.png").read_bytes()[:4] == b"\x89PNG"
    # a file type matplotlib cannot write is an hsa error, before any figure
    with pytest.raises(hsa.ParameterError, match=r"\.txt is not a figure format \(one of .*png"):
        assessor.assess(log).plot(path=tmp_path / "a.txt")
    assert not (tmp_path / "a.txt").exists()


def test_repr_summarises_the_spots(fitted, run):
    assessor, _ = fitted
    r, y = run.r[:2050].copy(), run.y[:2050].copy()
    y[500] = np.nan
    text = repr(assessor.assess(r, y))
    assert text.startswith("Assessment(20 spots, CV mean ") and "1 not assessed" in text
    assert "last 50 samples less than a spot" in text and "in alarm" in text


def test_fit_shows_progress_per_neuron(run, capsys, monkeypatch):
    from hsa import _extras

    monkeypatch.setitem(sys.modules, "tqdm", None)  # the plain-line fallback: countable
    monkeypatch.setattr(_extras._Lines, "update", _count_updates)
    _Counted.calls = []
    log = hsa.read_log({"t": run.t, "r": run.r, "y": run.y})
    assessor = hsa.Assessor(spot_seconds=1.0).fit(log, progress=True)
    picked = len(assessor.observer_.selected_) + len(assessor.threshold_net_.selected_)
    # the bar moves forward only, and ends at the neurons of both networks
    assert all(n >= 0 for n in _Counted.calls) and sum(_Counted.calls) == picked


class _Counted:
    calls: list = []


def _count_updates(self, n=1):
    self.n += n
    _Counted.calls.append(n)


def test_semicolons_tabs_a_bom_and_windows_line_ends_are_read(run, tmp_path):
    expected = hsa.read_log({"t": run.t[:300], "r": run.r[:300], "y": run.y[:300]})
    for name, sep, end, bom in (("semi", ";", "\n", ""), ("tab", "\t", "\r\n", ""), ("bom", ",", "\r\n", "\ufeff")):
        path = tmp_path / f"{name}.csv"
        lines = [sep.join(("t", "r", "y"))] + [
            sep.join(repr(float(v)) for v in row) for row in zip(run.t[:300], run.r[:300], run.y[:300])
        ]
        path.write_text(bom + end.join(lines) + end, encoding="utf-8", newline="")
        log = hsa.read_log(path)
        np.testing.assert_array_equal(log.y, expected.y, err_msg=name)


def test_header_only_and_duplicates_name_the_file(run, tmp_path):
    header_only = tmp_path / "hdr.csv"
    header_only.write_text("t,r,y\n")
    with pytest.raises(hsa.DataError, match=r"hdr.csv: no samples"):
        hsa.read_log(header_only)
    t = run.t[:200].copy()
    t[100] = t[99]
    path = write_csv(tmp_path / "dup.csv", t, run.r[:200], run.y[:200])
    with pytest.raises(hsa.DataError, match=r"dup.csv: .*sample 100.*duplicate time stamp \(sample 99 has the same\)"):
        hsa.read_log(path)


def test_the_sample_time_has_no_rounding_noise(run):
    # stamps k * 0.01 computed in floating point: the sample time is 0.01
    log = hsa.read_log({"t": np.arange(3000) * 0.01, "r": run.r[:3000], "y": run.y[:3000]})
    assert log.sample_time == 0.01


def test_spot_times_count_from_the_logs_first_stamp(fitted, run):
    assessor, _ = fitted
    start = 1.7e9  # an epoch time stamp
    log = hsa.read_log({"t": start + np.arange(2000) * DT, "r": run.r[:2000], "y": run.y[:2000]})
    result = assessor.assess(log)
    np.testing.assert_allclose(result.spot_time, start + np.arange(20) * 1.0, rtol=0, atol=1e-6)
    assert "t = 1700000000 to 1700000019.99 s" in repr(log)


def test_spot_seconds_must_be_positive_finite_and_within_a_spot(run):
    log = hsa.read_log({"t": run.t, "r": run.r, "y": run.y})
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(hsa.ParameterError, match="spot_seconds must be a finite number of seconds > 0"):
            hsa.Assessor(spot_seconds=bad).fit(log)
    # more samples than a spot may hold: named in spot_seconds' terms
    with pytest.raises(hsa.ParameterError, match=r"spot_seconds = 1e\+300 s is 1e\+30[0-9] samples of .* at most 1048576$"):
        hsa.Assessor(spot_seconds=1e300).fit(log)


# ------------------------------------------------------- date-time stamps

T0 = 1734429600.0  # 2024-12-17 10:00:00 UTC


@pytest.fixture(scope="module")
def dated_run():
    return hsa.simulate("normal", duration=30.0, noise_std=2e-4, seed=31)


def _check_epoch(log, run):
    assert log.epoch and abs(log.sample_time - 0.1) < 1e-9
    np.testing.assert_allclose(log.t, T0 + run.t, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(log.y, run.y)


def test_datetime64_stamps_are_epoch_seconds(dated_run):
    pd = pytest.importorskip("pandas")
    stamps = pd.to_datetime(T0 + dated_run.t, unit="s")
    frame = pd.DataFrame({"t": stamps, "r": dated_run.r, "y": dated_run.y})
    _check_epoch(hsa.read_log(frame), dated_run)
    # a zone-aware column is the same instants
    zoned = frame.assign(t=stamps.tz_localize("UTC").tz_convert("Europe/Berlin"))
    _check_epoch(hsa.read_log(zoned), dated_run)
    assert "2024-12-17 10:00:00 UTC" in repr(hsa.read_log(frame))


def test_timedelta64_stamps_are_seconds(dated_run):
    pd = pytest.importorskip("pandas")
    frame = pd.DataFrame({"t": pd.to_timedelta(dated_run.t, unit="s"), "r": dated_run.r, "y": dated_run.y})
    log = hsa.read_log(frame)
    assert not log.epoch
    np.testing.assert_allclose(log.t, dated_run.t, rtol=0, atol=1e-9)


def test_parquet_timestamps_are_epoch_seconds(dated_run, tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    path = tmp_path / "dated.parquet"
    pd.DataFrame({"t": pd.to_datetime(T0 + dated_run.t, unit="s"), "r": dated_run.r, "y": dated_run.y}).to_parquet(path)
    _check_epoch(hsa.read_log(path), dated_run)


def test_iso_8601_text_stamps_are_epoch_seconds(dated_run, tmp_path):
    import datetime

    start = datetime.datetime(2024, 12, 17, 10, 0, 0, tzinfo=datetime.timezone.utc)
    lines = ["t,r,y"] + [
        f"{(start + datetime.timedelta(seconds=round(float(t), 6))).isoformat().replace('+00:00', 'Z')},{r!r},{y!r}"
        for t, r, y in zip(dated_run.t, dated_run.r.tolist(), dated_run.y.tolist())
    ]
    path = tmp_path / "iso.csv"
    path.write_text("\n".join(lines) + "\n")
    _check_epoch(hsa.read_log(path), dated_run)
    # a date-time without a zone is UTC; numbers and date-times do not mix
    naive = tmp_path / "naive.csv"
    naive.write_text("\n".join(line.replace("Z", "") for line in lines) + "\n")
    _check_epoch(hsa.read_log(naive), dated_run)
    mixed = tmp_path / "mixed.csv"
    mixed.write_text("\n".join(lines[:5] + ["0.4,0,0"] + lines[6:]) + "\n")
    with pytest.raises(hsa.DataError, match="mixes numbers and date-times"):
        hsa.read_log(mixed)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines[:5] + ["yesterday,0,0"] + lines[6:]) + "\n")
    with pytest.raises(hsa.DataError, match="'yesterday' is neither a number of seconds nor an ISO-8601"):
        hsa.read_log(bad)


def test_the_report_shows_date_times(dated_run, tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("matplotlib")
    from hsa.report import write_report

    train = hsa.simulate("normal", duration=120.0, noise_std=2e-4, seed=32)
    model = hsa.Assessor().fit(train.r, train.y)
    log = hsa.read_log(pd.DataFrame({"t": pd.to_datetime(T0 + dated_run.t, unit="s"), "r": dated_run.r,
                                     "y": dated_run.y}))
    result = model.assess(log)
    assert result.spot_time[0] == pytest.approx(T0, abs=1e-6)
    path = tmp_path / "report.html"
    write_report(path, result, log=log, model=model)
    page = path.read_text()
    assert "2024-12-17 10:00:" in page and "1.73443e+09" not in page


def test_a_log_whose_stamps_jitter_fits_with_spots_of_whole_seconds(run):
    # stamps off by up to 2 % of a sample time: the measured sample time is
    # off by a few 1e-6, within what the jitter allows; 5-s spots are 50
    # samples of it (it was "not a whole number of sample times")
    wobble = np.random.default_rng(1).uniform(-0.02, 0.02, len(run.t)) * 0.01
    wobble[[0, -1]] = -0.0002, 0.0002  # the span 0.04 sample times long
    log = hsa.read_log({"t": run.t + wobble, "r": run.r, "y": run.y})
    assert 2e-6 < log.sample_time / 0.01 - 1 < 1e-5
    model = hsa.Assessor(spot_seconds=0.5).fit(log)
    assert model.window_ == 50 and model.sample_time_ == log.sample_time
    with pytest.raises(hsa.ParameterError, match="not a whole number"):
        hsa.Assessor(spot_seconds=0.505).fit(log)
