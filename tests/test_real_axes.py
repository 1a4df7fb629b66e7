"""Real axes (docs/health.md, "Extra channels and cycles"; the alarm):
cyclic logs whose cycles each start at rest, extra measured channels with
observers of their own, one model per operating condition, and the alarm
on the distance and on both sides of the severity.

The channel features are checked against the NumPy reference's Burg on
hsa's own channel residual (the networks are checked in test_method.py),
and a cyclic log against the same cycles assessed as separate runs.
"""

import math
import warnings

import numpy as np
import pytest

import hsa
from reference import health as ref_health
from reference import method as ref

NOISE = 2e-4


def _run(scenario, seed, duration=120.0, **kw):
    return hsa.simulate(scenario, duration=duration, noise_std=NOISE, seed=seed, **kw)


def _frame(runs, cycle_ids, **extra):
    """A cyclic log as a dict: the runs one after another, time restarting."""
    columns = {"t": np.concatenate([run.t - run.t[0] for run in runs]),
               "r": np.concatenate([run.r for run in runs]),
               "y": np.concatenate([run.y for run in runs]),
               "cycle": np.concatenate([[c] * len(run) for c, run in zip(cycle_ids, runs)])}
    for name in ("pa", "pb"):
        columns[name] = np.concatenate([getattr(run, name) for run in runs])
    columns.update(extra)
    return columns


@pytest.fixture(scope="module")
def training_runs():
    return hsa.simulate_many([dict(scenario="normal", duration=120.0, noise_std=NOISE, seed=s) for s in (31, 32, 33)])


@pytest.fixture(scope="module")
def cyclic_model(training_runs):
    log = hsa.read_log(_frame(training_runs, [1, 2, 3]), cycle="cycle")
    return hsa.Assessor(spot="window").fit(log), log


def test_a_cyclic_log_is_its_cycles_each_assessed_as_a_run(cyclic_model, training_runs):
    model, log = cyclic_model
    assert [c.id for c in log.cycles] == [1, 2, 3] and [c.samples for c in log.cycles] == [1200] * 3
    tests = [_run("normal", 41), _run("leakage", 42), _run("amplifier", 43)]
    cyclic = model.assess(hsa.read_log(_frame(tests, ["a", "b", "c"]), cycle="cycle"))
    assert len(cyclic) == 72 and list(cyclic.cycle[[0, 24, 48]]) == ["a", "b", "c"]
    # the lags restart at each cycle: each cycle's spots are the spots of
    # that cycle assessed alone (same bits)
    for i, run in enumerate(tests):
        alone = model.assess(run.r, run.y)
        part = slice(24 * i, 24 * (i + 1))
        for name in ("md", "cv", "severity", "health", "alarm", "spot_time"):
            np.testing.assert_array_equal(getattr(cyclic, name)[part], getattr(alone, name), err_msg=name)
    # glued end to end without cycles, the joints are transients
    glued = model.assess(np.concatenate([t.r for t in tests]), np.concatenate([t.y for t in tests]))
    assert not np.array_equal(glued.cv[24:], cyclic.cv[24:])


def test_each_cycle_is_one_spot_by_default(training_runs):
    # 12 cycles of 300 samples (30 s): spot="auto" makes each one spot
    runs = [hsa.simulate("normal", duration=30.0, noise_std=NOISE, seed=50 + i) for i in range(12)]
    log = hsa.read_log(_frame(runs, list(range(12))), cycle="cycle")
    with pytest.warns(hsa.ShortTrainingWarning, match="one per cycle"):
        model = hsa.Assessor(synchronous=False).fit(log)
    assert model.spot_ == "cycle" and len(model.training_) == 12
    # the stream takes a plain run's samples: refused in the user's terms
    with pytest.raises(hsa.ParameterError, match=r"`spot` = cycle \(one spot per cycle\).*in batch \(assess\)"):
        model.stream()
    # cycles of other lengths (without the synchronous average of one move,
    # test below), one too short for an AR model after settling
    parts = [hsa.simulate("leakage", duration=d, noise_std=NOISE, seed=70) for d in (30.0, 17.3, 0.6)]
    result = model.assess(hsa.read_log(_frame(parts, ["x", "y", "z"]), cycle="cycle"))
    assert list(result.status) == ["assessed", "assessed", "degenerate"]
    assert list(result.cycle) == ["x", "y", "z"] and result.tail_samples == 0
    # 5-s windows within cycles: each cycle's own tail, said as such
    windows = hsa.Assessor(spot="window", synchronous=False).fit(log)
    result = windows.assess(hsa.read_log(_frame(parts[:2], ["x", "y"]), cycle="cycle"))
    tails = sum(len(p.t) % windows.window_ for p in parts[:2])
    assert tails > 0 and result.tail_samples == tails
    assert f"{tails} samples at cycles' ends less than a spot, not assessed" in repr(result), repr(result)
    # in training, a cycle too short is an error naming it and what is needed
    short = hsa.read_log(_frame(runs[:11] + parts[2:], [f"move{i}" for i in range(12)]), cycle="cycle")
    with pytest.raises(hsa.DataError, match="training cycle 'move11' has 6 samples, too few for an AR model after "
                                            "settling \\(order \\+ settle_samples \\+ 1 = "):
        hsa.Assessor().fit(short)


def test_several_files_are_several_runs(tmp_path, training_runs):
    paths = []
    for i, run in enumerate(training_runs):
        path = tmp_path / f"day{i}.csv"
        np.savetxt(path, np.column_stack([run.t, run.r, run.y]), delimiter=",", header="t,r,y", comments="")
        paths.append(str(path))
    log = hsa.read_log(paths)
    assert [c.id for c in log.cycles] == ["day0.csv", "day1.csv", "day2.csv"]
    model = hsa.Assessor().fit(log)
    # windows within each run (no cycle column): 3 x 24 spots, each run's
    # lags from rest
    assert model.spot_ == "window" and len(model.training_) == 72
    alone = model.assess(training_runs[1].r, training_runs[1].y)
    np.testing.assert_array_equal(model.training_.md[24:48], alone.md)


def test_several_files_keep_apart_by_name_and_share_a_kind_of_stamp(tmp_path, training_runs):
    run = training_runs[0]
    rows = np.column_stack([run.t, run.r, run.y])[:500]
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        np.savetxt(tmp_path / folder / "day.csv", rows, delimiter=",", header="t,r,y", comments="")
    a, b = str(tmp_path / "a" / "day.csv"), str(tmp_path / "b" / "day.csv")
    np.savetxt(tmp_path / "other.csv", rows, delimiter=",", header="t,r,y", comments="")
    other = str(tmp_path / "other.csv")
    ids = lambda sources: [c.id for c in hsa.read_log(sources).cycles]  # noqa: E731
    assert ids([a, b, other]) == [a, b, "other.csv"]
    assert ids([a, a, other]) == ["day.csv #1", "day.csv #2", "other.csv"]
    assert ids([a, b, a]) == [f"{a} #1", b, f"{a} #2"]
    frame = {"t": rows[:, 0], "r": rows[:, 1], "y": rows[:, 2]}
    assert ids([frame, frame]) == ["run 0", "run 1"]
    # a file of date-times beside one of plain seconds: no common clock
    start = np.datetime64("2026-01-01T00:00:00", "ms")
    stamps = [str(start + np.timedelta64(int(round(t * 1000)), "ms")) for t in rows[:, 0]]
    dated = tmp_path / "dated.csv"
    lines = [f"{s},{float(r)!r},{float(y)!r}\n" for s, r, y in zip(stamps, rows[:, 1], rows[:, 2])]
    dated.write_text("t,r,y\n" + "".join(lines))
    assert hsa.read_log(str(dated)).epoch
    for order in ([str(dated), a], [a, str(dated)]):
        with pytest.raises(hsa.DataError, match="dated.csv is stamped with date-times, .*day.csv in plain seconds"):
            hsa.read_log(order)


def test_a_csv_cycle_id_that_reads_as_nan_is_missing(tmp_path):
    rows = ["t,r,y,cycle"] + [f"{0.1 * (i % 5):.1f},0.0,{0.001 * i},{i // 5}" for i in range(10)]
    rows[7] = rows[7].rsplit(",", 1)[0] + ",nan"
    (tmp_path / "log.csv").write_text("\n".join(rows) + "\n")
    with pytest.raises(hsa.DataError, match=r"1 rows have no cycle id in column 'cycle' \(the first is row 7\)"):
        hsa.read_log(str(tmp_path / "log.csv"), cycle="cycle")


def test_bad_cyclic_logs_are_clear_errors(training_runs):
    good = _frame(training_runs[:2], [1, 2])
    with pytest.raises(hsa.DataError, match="no cycle id"):
        hsa.read_log({**good, "cycle": np.where(np.arange(2400) == 5, np.nan, good["cycle"])}, cycle="cycle")
    one = {k: np.append(v, v[-1]) for k, v in good.items()}
    one["cycle"][-1] = 9
    with pytest.raises(hsa.DataError, match="cycle 9.*one sample"):
        hsa.read_log(one, cycle="cycle")
    with pytest.raises(hsa.DataError, match=r'column "current": not in the header \(columns: t, r, y, cycle, pa, pb\); '
                                            r"it is named with aux= \(hsa fit --aux; a model reads its channels by the names it was fitted with: "
                                            r"aux=\{channel: column\} \(--aux CHANNEL=COLUMN\) reads one from another column\)$"):
        hsa.read_log(good, cycle="cycle", aux=["current"])
    with pytest.raises(hsa.DataError, match=r'column "move": not in .*; it is named with cycle= \(--cycle\)$'):
        hsa.read_log(good, cycle="move")
    with pytest.raises(hsa.DataError, match=r"\(columns: t, r, y, cycle, pa, pb, current \(A\)\); it is named with aux="):
        hsa.read_log({**good, "current (A)": good["pa"]}, cycle="cycle", aux=["current"])
    with pytest.raises(hsa.DataError, match="'pa' is constant"):
        hsa.read_log({**good, "pa": np.full(2400, 3.0)}, aux=["pa"], cycle="cycle")
    with pytest.raises(hsa.ParameterError, match="both r and y"):
        hsa.read_log(good, r="y")
    with pytest.raises(hsa.ParameterError, match="both t and cycle"):
        hsa.read_log(good, cycle="t")
    # time restarts at each cycle: a gap is placed in its cycle
    gapped = hsa.read_log({k: np.delete(v, np.arange(1500, 1505)) for k, v in good.items()}, cycle="cycle")
    assert [(g.cycle, g.missing) for g in gapped.gaps] == [(2, 5)]
    with pytest.raises(hsa.DataError, match=r"missing after t = 29.9 s of cycle 2: fit on a stretch"):
        hsa.Assessor(spot="window").fit(gapped)


@pytest.fixture(scope="module")
def channel_model(training_runs):
    run = hsa.simulate("normal", duration=300.0, noise_std=NOISE, seed=61)
    return hsa.Assessor().fit(run.r, run.y, aux={"pa": run.pa, "pb": run.pb})


def test_extra_channels_get_features_in_both_spaces(channel_model):
    model = channel_model
    assert model.channels_ == ["pa", "pb"]
    names = model.feature_names_
    assert names[:3] == ["phi1", "phi2", "phi3"] and names[3:8] == [f"pa:{n}" for n in
                                                                    ("phi1", "phi2", "phi3", "power", "level")]
    assert len(names) == 13 and model.space_.n_features_in_ == 13
    leak = hsa.simulate("leakage", duration=300.0, noise_std=NOISE, seed=62)
    result = model.assess(leak.r, leak.y, aux={"pa": leak.pa, "pb": leak.pb})
    assert result.features.shape == (60, 13) and result.contributions.shape == (60, 13)
    np.testing.assert_allclose(result.contributions.sum(axis=1), result.md, rtol=1e-9)
    # each channel's features: the reference Burg of hsa's channel residual,
    # its power against the training residual's and its level
    train = model.training_
    for c, name in enumerate(("pa", "pb")):
        p0 = float(np.mean(train.channel_residuals[name] ** 2))
        e = result.channel_residuals[name]
        for i in (0, 17, 59):
            w = e[50 * i:50 * (i + 1)]
            want = np.concatenate([ref.burg(w, 3)[0], [10 * math.log10(np.mean(w * w) / p0),
                                                       np.mean(w) / math.sqrt(p0)]])
            np.testing.assert_allclose(result.features[i, 3 + 5 * c:8 + 5 * c], want, rtol=1e-7, atol=1e-9)
    # the leak shows in the pressures: beyond the healthy range after it
    assert result.alarm[30:].mean() > 0.9 and not result.alarm[:15].any()
    columns = result.spot_columns()
    assert "contribution_pa:power" in columns and "contribution_1" in columns


def test_a_model_with_channels_needs_them(channel_model, tmp_path):
    run = _run("normal", 63, duration=60.0)
    with pytest.raises(hsa.DataError, match="'pa', 'pb'"):
        channel_model.assess(run.r, run.y)
    with pytest.raises(hsa.DataError, match="no channel 'force'"):
        channel_model.assess(run.r, run.y, aux={"pa": run.pa, "pb": run.pb, "force": run.force})
    with pytest.raises(hsa.HsaError, match="stream"):
        channel_model.stream()
    # the model file keeps the channels, version 5
    path = tmp_path / "m.json"
    channel_model.save(path)
    back = hsa.Assessor.load(path)
    assert back.channels_ == ["pa", "pb"] and back.model_.file_version == 6
    aux = {"pa": run.pa, "pb": run.pb}
    np.testing.assert_array_equal(back.assess(run.r, run.y, aux=aux).health,
                                  channel_model.assess(run.r, run.y, aux=aux).health)


def test_a_log_reads_a_channel_from_a_column_of_another_name(channel_model):
    run = _run("normal", 65, duration=60.0)
    log = hsa.read_log({"t": run.t, "r": run.r, "y": run.y, "P_a": run.pa, "pb": run.pb}, aux={"pa": "P_a", "pb": "pb"})
    assert list(log.aux) == ["pa", "pb"]
    np.testing.assert_array_equal(log.aux["pa"], run.pa)
    np.testing.assert_array_equal(channel_model.assess(log).health,
                                  channel_model.assess(run.r, run.y, aux={"pa": run.pa, "pb": run.pb}).health)
    with pytest.raises(hsa.ParameterError, match="got the column 3"):
        hsa.read_log({"t": run.t, "r": run.r, "y": run.y}, aux={"pa": 3})
    with pytest.raises(hsa.DataError, match="the extra channel 'pa' \\(column 'P_a'\\) is constant"):
        hsa.read_log({"t": run.t, "r": run.r, "y": run.y, "P_a": np.ones(len(run))}, aux={"pa": "P_a"})


def test_a_constant_channel_is_an_error():
    run = _run("normal", 64, duration=60.0)
    with pytest.raises(hsa.DataError, match="constant"):
        hsa.Assessor().fit(run.r, run.y, aux={"pa": np.full(len(run), 5e6)})


def test_one_model_per_condition(tmp_path):
    pd = pytest.importorskip("pandas")
    frames = []
    for load, pressure in ((1, 50e5), (2, 70e5)):
        for cycle in range(3):
            run = hsa.simulate("normal", duration=120.0, noise_std=NOISE, seed=80 + 10 * load + cycle,
                               params=hsa.PlantParams(supply_pressure=pressure))
            frames.append(pd.DataFrame({"load": load, "move": f"{load}-{cycle}", "time": run.t, "r": run.r,
                                        "y": run.y, "pa": run.pa}))
    healthy = pd.concat(frames, ignore_index=True)
    fleet = hsa.Fleet(by="load", t="time", cycle="move", aux=["pa"], settings={"spot": "window"}).fit(healthy)
    assert sorted(fleet) == [1, 2] and fleet[1].channels_ == ["pa"]
    spots = fleet.assess(healthy)
    assert set(spots["cycle"]) == {f"{load}-{c}" for load in (1, 2) for c in range(3)}
    assert len(spots) == 6 * 24
    # an unseen condition is an error naming it, or left out
    other = healthy.assign(load=healthy["load"] + 10)
    with pytest.raises(hsa.DataError, match="no model for load 11, 12"):
        fleet.assess(other)
    assert fleet.assess(other, unknown="skip").attrs["unknown_axes"] == [11, 12]
    # a channel read from a column of another name, kept so by the fleet file
    renamed = hsa.Fleet(by="load", t="time", cycle="move", aux={"pa": "P_a"}, settings={"spot": "window"})
    renamed.fit(healthy.rename(columns={"pa": "P_a"})).save(tmp_path / "fleet.json")
    back = hsa.Fleet.load(tmp_path / "fleet.json")
    assert back.aux == {"pa": "P_a"} and back[1].channels_ == ["pa"]
    again = back.assess(healthy.rename(columns={"pa": "P_a"}))
    np.testing.assert_array_equal(again["health"], spots["health"])
    # too few cycles to calibrate a condition: an error naming it
    few = healthy[healthy["move"] == "1-0"].iloc[:400]
    with pytest.raises(hsa.DataError, match="load 1: "):
        hsa.Fleet(by="load", t="time", cycle="move", aux=["pa"]).fit(few)


def _cli(*args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "hsa", *args], capture_output=True, text=True, timeout=300)


def _moves(runs, first):
    """Runs cut into moves of 20 s (200 samples), time restarting at each."""
    frame = _frame(runs, range(len(runs)))
    k = np.arange(len(frame["t"]))
    frame["cycle"] = first + k // 200
    frame["t"] = (k % 200) * 0.1
    return frame


def test_the_command_line_takes_cyclic_logs_channels_and_conditions(tmp_path, training_runs):
    pd = pytest.importorskip("pandas")
    more = hsa.simulate_many([dict(scenario="normal", duration=120.0, noise_std=NOISE, seed=s) for s in (34, 35, 36)])
    healthy = pd.DataFrame(_moves(training_runs, 0)).assign(load=20)
    other = pd.DataFrame(_moves(more, 100)).assign(load=40)
    healthy.to_csv(tmp_path / "a.csv", index=False)
    other.to_csv(tmp_path / "b.csv", index=False)
    model = tmp_path / "m.json"
    done = _cli("fit", str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "--cycle", "cycle", "--aux", "pa,pb",
                "-o", str(model), "--quiet")
    assert done.returncode == 0, done.stderr
    info = _cli("info", str(model))
    # moves of the runs' different stretches: not one move, no average
    assert "fitted without the synchronous average" in done.stderr, done.stderr
    assert ("one spot per cycle, no synchronous average (the training cycles were not all one move), "
            "extra channels pa, pb") in info.stdout, info.stdout
    leak = hsa.simulate("leakage", duration=200.0, noise_std=NOISE, seed=90)
    pd.DataFrame(_moves([leak], 7)).to_csv(tmp_path / "leak.csv", index=False)
    done = _cli("assess", str(model), str(tmp_path / "leak.csv"), "--cycle", "cycle", "-o", str(tmp_path / "s.csv"),
                "--report", str(tmp_path / "r.html"))
    assert done.returncode == 0, done.stderr
    spots = pd.read_csv(tmp_path / "s.csv")
    assert list(spots["cycle"]) == list(range(7, 17)) and list(spots["time_s"]) == [0.0] * 10
    # the leak starts at 150 s: in alarm from the move that holds it on
    assert list(spots["alarm"]) == [0] * 7 + [1] * 3
    assert "the first at cycle 14, t = 0 s" in done.stdout, done.stdout
    # the report says which moves: the cycle of the first alarm, a cycle column
    page = (tmp_path / "r.html").read_text()
    assert "10 in 10 cycles" in page and "the first at cycle 14, t = 0 s" in page
    assert "<th>cycle</th>" in page and "<td>14</td>" in page
    # a later log that names a channel otherwise: --aux CHANNEL=COLUMN reads it, to the same spots
    pd.read_csv(tmp_path / "leak.csv").rename(columns={"pa": "P_a"}).to_csv(tmp_path / "renamed.csv", index=False)
    done = _cli("assess", str(model), str(tmp_path / "renamed.csv"), "--cycle", "cycle", "--aux", "pa=P_a",
                "-o", str(tmp_path / "s2.csv"))
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "s2.csv").read_text() == (tmp_path / "s.csv").read_text()
    done = _cli("assess", str(model), str(tmp_path / "renamed.csv"), "--cycle", "cycle")
    assert done.returncode == 2 and 'column "pa": not in the header' in done.stderr, done.stderr
    done = _cli("assess", str(model), str(tmp_path / "renamed.csv"), "--cycle", "cycle", "--aux", "current=P_a")
    assert done.returncode == 2, done.stderr
    assert "--aux current: the model has no extra channel 'current' (its channels are 'pa', 'pb')" in done.stderr
    # without --cycle the restarting time is an error that says what to do
    done = _cli("assess", str(model), str(tmp_path / "leak.csv"))
    assert done.returncode == 2 and "time runs backwards" in done.stderr and "--cycle" in done.stderr, done.stderr
    # one move without a cycle column is one cycle, and the command says so
    one = pd.read_csv(tmp_path / "leak.csv").query("cycle == 7").drop(columns="cycle")
    one.to_csv(tmp_path / "one.csv", index=False)
    done = _cli("assess", str(model), str(tmp_path / "one.csv"))
    assert done.returncode == 0 and "Assessment(1 spot, " in done.stdout, (done.stdout, done.stderr)
    assert "without --cycle this log is one cycle, one spot" in done.stderr, done.stderr
    # one model per condition: a fleet file, each row to its condition's
    fleet = tmp_path / "fleet.json"
    done = _cli("fit", str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "--cycle", "cycle", "--aux", "pa",
                "--by", "load", "-o", str(fleet), "--quiet")
    assert done.returncode == 0, done.stderr
    info = _cli("info", str(fleet))
    assert info.returncode == 0, info.stderr
    assert "hsa fleet file, one model per load (2)" in info.stdout, info.stdout
    assert "load 20: sample time 0.1 s, one spot per cycle, no synchronous average" in info.stdout, info.stdout
    assert "load 40: " in info.stdout, info.stdout
    done = _cli("assess", str(fleet), str(tmp_path / "b.csv"), "-o", str(tmp_path / "f.csv"))
    assert done.returncode == 0, done.stderr
    rows = pd.read_csv(tmp_path / "f.csv")
    assert set(rows["load"]) == {40} and sorted(set(rows["cycle"])) == list(range(100, 118))
    assert "load 40: 18 spots, 18 assessed, health median" in done.stdout, done.stdout
    other.rename(columns={"pa": "P_a"}).to_csv(tmp_path / "b2.csv", index=False)
    done = _cli("assess", str(fleet), str(tmp_path / "b2.csv"), "--aux", "pa=P_a", "-o", str(tmp_path / "f2.csv"))
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "f2.csv").read_text() == (tmp_path / "f.csv").read_text()
    # a condition none of whose spots can be assessed has its line too, and
    # --fail-on-alarm says that nothing could be judged (status 4)
    other.assign(pa=np.nan).to_csv(tmp_path / "nan.csv", index=False)
    done = _cli("assess", str(fleet), str(tmp_path / "nan.csv"), "--fail-on-alarm")
    assert done.returncode == 4, (done.stdout, done.stderr)
    assert "load 40: 18 spots, none assessed (18 invalid)" in done.stdout, done.stdout
    # a condition without a model: the error names the fleet's, --unknown skip leaves it out
    pd.concat([other, other.assign(load=60)]).to_csv(tmp_path / "c.csv", index=False)
    done = _cli("assess", str(fleet), str(tmp_path / "c.csv"))
    assert done.returncode == 2 and "no model for load 60 (the fleet has 20, 40;" in done.stderr, done.stderr
    assert "hsa assess --unknown skip" in done.stderr, done.stderr
    done = _cli("assess", str(fleet), str(tmp_path / "c.csv"), "--unknown", "skip")
    assert done.returncode == 0 and "load 40: 18 spots" in done.stdout and "load 60" not in done.stdout, done.stdout
    done = _cli("assess", str(model), str(tmp_path / "b.csv"), "--cycle", "cycle", "--unknown", "skip")
    assert done.returncode == 2 and "--unknown takes a fleet file" in done.stderr, done.stderr
    # fit: a cyclic log without --cycle, an extra channel that is not there
    done = _cli("fit", str(tmp_path / "a.csv"), "-o", str(tmp_path / "x.json"))
    assert done.returncode == 2 and "time runs backwards" in done.stderr and "--cycle" in done.stderr, done.stderr
    done = _cli("fit", str(tmp_path / "a.csv"), "--cycle", "cycle", "--aux", "current", "-o", str(tmp_path / "x.json"))
    assert done.returncode == 2, done.stderr
    assert 'column "current": not in the header (columns: ' in done.stderr
    assert "; it is named with aux= (hsa fit --aux; a model reads its channels by the names it was fitted with: " \
        "aux={channel: column} (--aux CHANNEL=COLUMN) reads one from another column)\n" in done.stderr
    done = _cli("fit", str(tmp_path / "a.csv"), "--cycle", "cycle", "--aux", "pa=", "-o", str(tmp_path / "x.json"))
    assert done.returncode == 2 and "--aux takes CHANNEL or CHANNEL=COLUMN, got 'pa='" in done.stderr, done.stderr


def test_assess_many_treats_a_log_as_assess_does(cyclic_model):
    model, _ = cyclic_model
    run = _run("normal", 44, duration=60.0)
    log = hsa.read_log({"t": run.t + 100.0, "r": run.r, "y": run.y})
    many = model.assess_many([log, (run.r, run.y)])
    np.testing.assert_array_equal(many[0].spot_time, model.assess(log).spot_time)
    assert many[0].spot_time[0] == 100.0 and many[1].spot_time[0] == 0.0
    fast = hsa.read_log({"t": np.arange(len(run)) * 0.01, "r": run.r, "y": run.y})
    with pytest.raises(hsa.DataError, match="run 0: the log is sampled every 0.01 s, the model every 0.1 s"):
        model.assess_many([fast])


def test_an_exact_grid_passes_with_no_jitter():
    t = np.arange(100) * 0.1
    log = hsa.read_log({"t": t, "r": np.sin(t), "y": np.sin(t)}, jitter=0)
    assert log.sample_time == pytest.approx(0.1) and not log.gaps
    with pytest.raises(hsa.DataError, match="not uniformly sampled"):
        hsa.read_log({"t": t + np.where(np.arange(100) == 50, 0.001, 0.0), "r": t, "y": t}, jitter=0)


def test_a_command_shorter_than_the_run_is_an_error():
    with pytest.raises(hsa.ParameterError, match="the command has 10 samples, the run 50"):
        hsa.simulate(None, command=np.zeros(10), duration=5.0)
    assert len(hsa.simulate(None, command=np.zeros(50), duration=5.0)) == 50


def test_the_simulators_default_csv_can_be_fitted(tmp_path):
    # hsa simulate --csv writes the paper's measurement noise by default: a
    # log that hsa fit takes as it is (noise-free samples make a degenerate
    # space)
    done = _cli("simulate", "normal", "--duration", "300", "--seed", "3", "--csv", str(tmp_path / "s-"))
    assert done.returncode == 0, done.stderr
    done = _cli("fit", str(tmp_path / "s-normal.csv"), "-o", str(tmp_path / "m.json"), "--quiet")
    assert done.returncode == 0, done.stderr


def test_a_model_too_short_for_health_keeps_its_channel_through_save_and_pickle(tmp_path):
    """Ten spots: the paper's space with pa's features fits, the health
    calibration does not; the file and the pickle still hold the channel
    (they were written as version 1, which has no channels, and refused)."""
    import pickle
    import warnings

    run = _run("normal", 41, duration=100.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", hsa.ShortTrainingWarning)
        model = hsa.Assessor(window=len(run.r) // 10).fit(run.r, run.y, aux={"pa": run.pa})
    assert model.health_limit_ is None and len(model.training_.md) == 10
    model.save(tmp_path / "short.json")
    test = _run("leakage", 42, duration=50.0)
    expected = model.assess(test.r, test.y, aux={"pa": test.pa})
    for again in (hsa.Assessor.load(tmp_path / "short.json"), pickle.loads(pickle.dumps(model))):
        np.testing.assert_array_equal(again.assess(test.r, test.y, aux={"pa": test.pa}).cv, expected.cv)


def test_a_nearly_singular_space_that_fits_saves_loads_pickles_and_streams(tmp_path):
    """Twelve spots of a 60 s run with the current: the paper's space of
    8 features has a condition number near 1e12, which the fit accepts; its
    inverse's rounding (C C^-1 - I about 1e-4) is not a corrupt file
    (the loader refused it, and so the pickle and the stream)."""
    import pickle

    run = hsa.simulate("normal", duration=60.0, seed=1)
    log = hsa.read_log({"t": run.t, "r": run.r, "y": run.y, "current": run.current}, aux="current")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", hsa.ShortTrainingWarning)
        model = hsa.Assessor().fit(log)
    model.save(tmp_path / "m.json")
    test = hsa.simulate("leakage", duration=60.0, seed=2)
    test_log = hsa.read_log({"t": test.t, "r": test.r, "y": test.y, "current": test.current}, aux="current")
    expected = model.assess(test_log)
    for again in (hsa.Assessor.load(tmp_path / "m.json"), pickle.loads(pickle.dumps(model))):
        np.testing.assert_array_equal(again.assess(test_log).cv, expected.cv)
    with pytest.raises(hsa.HsaError, match="extra channels"):
        model.stream()


def test_resample_takes_every_channel_and_each_cycle_on_its_own(training_runs):
    log = hsa.read_log(_frame(training_runs[:2], [1, 2]), cycle="cycle", aux=["pa"])
    slow = hsa.resample(log, 0.2)
    assert [c.samples for c in slow.cycles] == [600, 600] and [c.start for c in slow.cycles] == [0, 600]
    assert len(slow.aux["pa"]) == len(slow.r) == len(slow.t) == 1200
    # time restarts at the second cycle, as in the log
    assert slow.t[600] == 0.0 and slow.t[599] == pytest.approx(119.8)
    # each cycle is the cycle resampled alone: nothing of the first runs into the second
    alone = hsa.resample(hsa.read_log({"t": training_runs[1].t - training_runs[1].t[0], "r": training_runs[1].r,
                                       "y": training_runs[1].y, "pa": training_runs[1].pa}, aux=["pa"]), 0.2)
    np.testing.assert_array_equal(slow.y[600:], alone.y)
    np.testing.assert_array_equal(slow.aux["pa"][600:], alone.aux["pa"])
    # and the resampled log can be fitted at its rate
    assert hsa.Assessor(sample_time=0.2, spot="window", window=50).fit(slow).training_.md.size > 0


def test_cycles_of_one_move_are_measured_against_their_synchronous_average():
    """docs/health.md, "Synchronous average of cycles of one move", from
    hsa's own raw residuals (a model with ``synchronous=False`` has the
    same networks): a training cycle against the average of the other
    cycles, a new one against the average of all; every feature on that."""
    runs = [hsa.simulate("normal", duration=30.0, noise_std=NOISE, seed=80 + i) for i in range(14)]
    log = hsa.read_log(_frame(runs, list(range(14))), cycle="cycle", aux=["pa"])
    with pytest.warns(hsa.ShortTrainingWarning):
        plain = hsa.Assessor(synchronous=False).fit(log)
    with pytest.warns(hsa.ShortTrainingWarning):
        model = hsa.Assessor().fit(log)
    assert model.synchronous_ and not plain.synchronous_ and model.model_.file_version == 6
    raw = {"y": plain.training_.residual.reshape(14, 300), "pa": plain.training_.channel_residuals["pa"].reshape(14, 300)}
    average = {k: ref_health.synchronous_average(v) for k, v in raw.items()}
    np.testing.assert_allclose(model.training_.residual.reshape(14, 300),
                               ref_health.synchronous_training_residuals(raw["y"]), atol=1e-12)
    np.testing.assert_allclose(model.training_.channel_residuals["pa"].reshape(14, 300),
                               ref_health.synchronous_training_residuals(raw["pa"]), atol=1e-12)
    tests = [_run("normal", 95, duration=30.0), _run("amplifier", 96, duration=30.0)]
    new = hsa.read_log(_frame(tests, ["n", "amp"]), cycle="cycle", aux=["pa"])
    result, base = model.assess(new), plain.assess(new)
    e = base.residual.reshape(2, 300) - average["y"]
    c = base.channel_residuals["pa"].reshape(2, 300) - average["pa"]
    np.testing.assert_array_equal(result.threshold, base.threshold)
    thr = base.threshold.reshape(2, 300)
    p0 = float(np.mean(plain.training_.channel_residuals["pa"] ** 2))
    for i in range(2):
        want = np.concatenate([ref.burg(e[i], 3)[0] - ref.burg(thr[i], 3)[0], ref.burg(c[i], 3)[0],
                               [10 * math.log10(np.mean(c[i] ** 2) / p0), np.mean(c[i]) / math.sqrt(p0)]])
        np.testing.assert_allclose(result.features[i], want, rtol=1e-7, atol=1e-9)
        settled = slice(3, None)  # each cycle's one spot settles
        severity = 10 * math.log10(np.mean(e[i, settled] ** 2) / np.mean(thr[i, settled] ** 2))
        assert result.severity[i] == pytest.approx(severity, rel=1e-9)
    # the health: z of the position's and the channel's reflection
    # coefficients, the severity, the channel's power and level, on each
    # cycle's settled window, in the space of the training cycles' (each
    # against the average of the others)
    def health_input(e, thr, c):
        e, thr, c = e[3:], thr[3:], c[3:]
        return np.concatenate([ref_health.fisher_z(e, 3) - ref_health.fisher_z(thr, 3),
                               [ref_health.severity(e, thr)], ref_health.channel_health_features(c, p0)])

    loo = {k: ref_health.synchronous_training_residuals(v) for k, v in raw.items()}
    train_thr = plain.training_.threshold.reshape(14, 300)
    reference = ref_health.fit_with_severity(
        np.array([health_input(loo["y"][j], train_thr[j], loo["pa"][j]) for j in range(14)]), severity_column=3)
    want = ref_health.health(reference, np.array([health_input(e[i], thr[i], c[i]) for i in range(2)]))
    np.testing.assert_allclose(result.health, want, rtol=1e-6)
    assert model.health_feature_names_ == ["z1", "z2", "z3", "severity", "pa:z1", "pa:z2", "pa:z3", "pa:power",
                                           "pa:level"]
    # a cycle of another move is not measured against the average
    parts = [_run("normal", 97, duration=30.0), _run("normal", 98, duration=17.3)]
    other = model.assess(hsa.read_log(_frame(parts, ["a", "b"]), cycle="cycle", aux=["pa"]))
    assert list(other.status) == ["assessed", "unmatched"] and np.isnan(other.health[1])
    assert "1 not assessed (1 unmatched)" in repr(other)
    with pytest.raises(hsa.DataError, match=r"cycle 'b' is not the training move: it has 173 "
                                            r"samples, the training move 300.*synchronous=False"):
        model.assess(hsa.read_log(_frame(parts, ["a", "b"]), cycle="cycle", aux=["pa"]), strict=True)
    # training cycles that are not all one move: a model without the average,
    # and a warning naming the cycle by its id
    short = hsa.read_log(_frame(runs[:13] + parts[1:], list(range(100, 114))), cycle="cycle", aux=["pa"])
    with pytest.warns(hsa.NotSynchronousWarning, match=r"training cycle 113 has 173 samples, cycle 100 300"):
        without = hsa.Assessor().fit(short)
    assert not without.synchronous_ and without.model_.file_version == 6
    with warnings.catch_warnings():
        warnings.simplefilter("error", hsa.NotSynchronousWarning)
        warnings.simplefilter("ignore", hsa.ShortTrainingWarning)
        assert not hsa.Assessor(synchronous=False).fit(short).synchronous_
    # saved, loaded and pickled, the same model
    import pickle
    back = pickle.loads(pickle.dumps(model))
    assert back.synchronous_ and np.array_equal(back.assess(new).md, result.md)


def test_the_command_line_says_when_cycles_are_measured_against_their_average(tmp_path):
    pd = pytest.importorskip("pandas")
    runs = [hsa.simulate("normal", duration=30.0, noise_std=NOISE, seed=120 + i) for i in range(12)]
    pd.DataFrame(_frame(runs, list(range(12)))).to_csv(tmp_path / "moves.csv", index=False)
    for flags, said in (((), True), (("--no-synchronous",), False)):
        done = _cli("fit", str(tmp_path / "moves.csv"), "--cycle", "cycle", "-o", str(tmp_path / "m.json"), *flags)
        assert done.returncode == 0, done.stderr
        assert ("each against the synchronous average of 12 training cycles" in done.stdout) == said, done.stdout
        assert hsa.Assessor.load(tmp_path / "m.json").synchronous_ == said
    # a move cut short in training: fitted without the average, and said so
    frame = pd.read_csv(tmp_path / "moves.csv")
    frame.iloc[:-20].to_csv(tmp_path / "cut.csv", index=False)
    done = _cli("fit", str(tmp_path / "cut.csv"), "--cycle", "cycle", "-o", str(tmp_path / "m.json"))
    assert done.returncode == 0, done.stderr
    assert "training cycle 11 has 280 samples, cycle 0 300" in done.stderr, done.stderr
    info = _cli("info", str(tmp_path / "m.json"))
    assert "no synchronous average (the training cycles were not all one move)" in info.stdout, info.stdout
    # the whole moves fit one with the average: the cut move is unmatched
    done = _cli("fit", str(tmp_path / "moves.csv"), "--cycle", "cycle", "-o", str(tmp_path / "m.json"))
    assert done.returncode == 0, done.stderr
    done = _cli("assess", str(tmp_path / "m.json"), str(tmp_path / "cut.csv"), "--cycle", "cycle")
    assert done.returncode == 0, done.stderr
    assert "1 not assessed (1 unmatched)" in done.stdout, done.stdout
    assert "1 cycles are not the training move" in done.stdout, done.stdout
