"""The streaming assessor from Python, and the Rust `stream` example on a
small model file and CSV (built without the `train` feature)."""

import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import hsa

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def model():
    train = hsa.simulate("normal", noise_std=2e-4, seed=1)
    return hsa.Assessor().fit(train.r, train.y)


@pytest.mark.parametrize("scenario, seed", [("normal", 2), ("amplifier", 3), ("sensor", 4), ("leakage", 5)])
def test_stream_equals_batch(model, scenario, seed):
    run = hsa.simulate(scenario, noise_std=2e-4, seed=seed)
    batch = model.assess(run.r, run.y)
    spots = model.stream().push_many(run.r, run.y)
    assert [s.index for s in spots] == list(range(120))
    assert all(s.status == "assessed" and s.bad_samples == 0 for s in spots)
    np.testing.assert_array_equal([s.md for s in spots], batch.md)
    np.testing.assert_array_equal([s.cv for s in spots], batch.cv)
    np.testing.assert_array_equal([s.time for s in spots], batch.spot_time)


def test_push_one_by_one_equals_push_many(model):
    run = hsa.simulate("sensor", duration=60.0, noise_std=2e-4, seed=7)
    stream = model.stream()
    single = [s for r, y in zip(run.r, run.y) if (s := stream.push(r, y)) is not None]
    many = model.stream().push_many(run.r, run.y)
    assert [(s.index, s.md, s.cv) for s in single] == [(s.index, s.md, s.cv) for s in many]
    assert single == many and single[0] != many[1]  # spots compare by their values
    assert stream.push(0.0, 0.0) is None  # first sample of the next spot


def test_non_finite_samples_invalidate_their_spot_and_the_stream_goes_on(model):
    run = hsa.simulate("normal", duration=100.0, noise_std=2e-4, seed=8)
    r = run.r.copy()
    r[520] = np.nan
    spots = model.stream().push_many(r, run.y)
    assert len(spots) == 20
    assert spots[10].status == "invalid" and spots[10].bad_samples == 1
    assert math.isnan(spots[10].cv)
    clean = model.assess(run.r[550:], run.y[550:])
    np.testing.assert_array_equal([s.cv for s in spots[11:]], clean.cv)
    np.testing.assert_array_equal([s.cv for s in spots[:10]], model.assess(run.r, run.y).cv[:10])


def test_a_glitch_the_batch_would_refuse_its_run_for_invalidates_its_spot_of_the_stream(model):
    run = hsa.simulate("normal", duration=30.0, noise_std=2e-4, seed=8)
    y = run.y.copy()
    y[7] = 1e300  # finite, as a bus glitch can be
    with pytest.raises(hsa.DataError, match="position y"):
        model.assess(run.r, y)
    spots = model.stream().push_many(run.r, y)
    assert [s.status for s in spots] == ["invalid"] + ["assessed"] * 5
    assert spots[0].bad_samples == 1 and math.isnan(spots[0].health)
    np.testing.assert_array_equal([s.cv for s in spots[1:]], model.assess(run.r[50:], run.y[50:]).cv)


def test_a_stamped_stream_is_the_batch_of_the_log_gaps_and_times_included(model):
    run = hsa.simulate("leakage", duration=300.0, noise_std=2e-4, seed=9)
    kept = np.r_[0:1234, 1300:len(run)]  # a 6.6 s gap: its samples never logged
    t = 1000.0 + run.t[kept]
    batch = model.assess(hsa.read_log({"t": t, "r": run.r[kept], "y": run.y[kept]}))
    stream = model.stream()
    # in two calls, split where a spot is half done
    spots = stream.push_many(run.r[kept[:777]], run.y[kept[:777]], t=t[:777])
    spots += stream.push_many(run.r[kept[777:]], run.y[kept[777:]], t=t[777:])
    assert [s.status for s in spots] == list(batch.status) and "invalid" in batch.status
    np.testing.assert_array_equal([s.time for s in spots], batch.spot_time)
    assert spots[0].time == 1000.0
    np.testing.assert_array_equal([s.health for s in spots], batch.health)
    np.testing.assert_array_equal([s.bad_samples for s in spots], batch.bad_samples)


def test_a_stamp_the_stream_refuses_takes_none_of_the_samples(model):
    run = hsa.simulate("normal", duration=60.0, noise_std=2e-4, seed=10)
    stream = model.stream()
    with pytest.raises(hsa.DataError, match=r"t\[1\]: .*another rate"):
        stream.push_many(run.r, run.y, t=np.arange(len(run)) * 0.2)  # a logger at 0.2 s for a 0.1 s model
    with pytest.raises(hsa.DataError, match=r"t\[5\]: .*duplicate time stamp"):
        stream.push_many(run.r[:10], run.y[:10], t=np.r_[0:5, 4:9] * 0.1)
    with pytest.raises(hsa.DataError, match="t has 9"):
        stream.push_many(run.r[:10], run.y[:10], t=run.t[:9])
    # none taken: the first spot is the run's
    spots = stream.push_many(run.r, run.y, t=run.t)
    assert spots[0].index == 0
    np.testing.assert_array_equal([s.md for s in spots], model.assess(run.r, run.y).md)
    # a stream's samples are all stamped or none is
    with pytest.raises(hsa.DataError, match="samples are stamped"):
        stream.push_many(run.r, run.y)
    with pytest.raises(hsa.DataError, match="samples are stamped"):
        stream.push(0.0, 0.0)
    plain = model.stream()
    plain.push(0.0, 0.0)
    with pytest.raises(hsa.DataError, match="took samples without time stamps"):
        plain.push_many(run.r, run.y, t=run.t)


def test_push_many_rejects_unequal_lengths(model):
    with pytest.raises(hsa.DataError):
        model.stream().push_many([0.0, 0.1], [0.0])


def test_stream_before_fit_is_not_fitted_error():
    with pytest.raises(hsa.NotFittedError):
        hsa.Assessor().stream()


def test_stream_example_on_a_small_model(model, stream_exe, tmp_path):
    run = hsa.simulate("leakage", duration=30.0, start_time=140.0, noise_std=2e-4, seed=9,
                       initial_state=hsa.simulate("leakage", duration=140.1).final_state)
    path = tmp_path / "model.json"
    model.save(path)
    lines = ["r,y"] + [f"{float(r)!r},{float(y)!r}" for r, y in zip(run.r, run.y)]
    lines.insert(76, "0.1,not-a-number")  # line 77 of the file: malformed, skipped
    samples = "\n".join(lines) + "\n"
    proc = subprocess.run([stream_exe, str(path)], input=samples, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "line 77" in proc.stderr
    out = proc.stdout.strip().splitlines()
    assert out[0] == "spot,time_s,md,cv,severity_db,health,alarm"
    rows = np.array([line.split(",") for line in out[1:]], dtype=float)
    expected = model.assess(run.r, run.y)
    assert rows.shape == (6, 7)
    np.testing.assert_array_equal(rows[:, 4], expected.severity)
    np.testing.assert_array_equal(rows[:, 5], expected.health)
    np.testing.assert_array_equal(rows[:, 6], expected.alarm.astype(float))
    np.testing.assert_array_equal(rows[:, 0], np.arange(6))
    np.testing.assert_array_equal(rows[:, 2], expected.md)  # shortest round-trip text, exact
    np.testing.assert_array_equal(rows[:, 3], expected.cv)


@pytest.fixture(scope="module")
def stream_exe():
    """The stream example, lean (no training code) as the README builds it,
    optimised in cargo's test profile: the README's test command has built
    the dependencies in it already, where a release build (LTO, criterion)
    took 80 s of CI."""
    subprocess.run(
        ["cargo", "build", "--profile", "test", "-q", "-p", "hsa-assess", "--no-default-features",
         "--example", "stream"],
        cwd=ROOT, check=True, timeout=900,
    )
    return os.path.join(ROOT, "target", "debug", "examples", "stream")


def test_stream_example_reads_the_packages_own_csv(model, stream_exe, tmp_path):
    # hsa simulate --csv writes t,r,y,x,force,current,pa,pb: read as it is
    path = tmp_path / "model.json"
    model.save(path)
    done = subprocess.run([sys.executable, "-m", "hsa", "simulate", "leakage", "--duration", "20",
                           "--noise", "2e-4", "--seed", "4", "--csv", str(tmp_path / "sim-")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    csv_text = (tmp_path / "sim-leakage.csv").read_text()
    assert csv_text.startswith("t,r,y,x,force,current,pa,pb\n")
    proc = subprocess.run([stream_exe, str(path)], input=csv_text, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    rows = np.array([line.split(",") for line in proc.stdout.strip().splitlines()[1:]], dtype=float)
    run = hsa.simulate("leakage", duration=20.0, noise_std=2e-4, seed=4)
    np.testing.assert_array_equal(rows[:, 3], model.assess(run.r, run.y).cv)
    # t,r,y with the columns in another order, and the times of the file
    reordered = "y,t,r\n" + "".join(f"{float(y)!r},{float(t)!r},{float(r)!r}\n" for t, r, y in zip(run.t, run.r, run.y))
    again = subprocess.run([stream_exe, str(path)], input=reordered, capture_output=True, text=True, timeout=60)
    assert again.returncode == 0 and again.stdout == proc.stdout


def test_stream_example_names_faults_with_a_diagnoser(model, stream_exe, tmp_path):
    """--diagnoser: a fault column, as Diagnoser.predict names the spots
    (empty where the stream names none)."""
    path, library = tmp_path / "model.json", tmp_path / "faults.json"
    model.save(path)
    diagnoser = hsa.Diagnoser().fit(*hsa.signatures(model, faults=["amplifier", "leakage"], severities=(2,),
                                                     duration=200.0))
    diagnoser.save(library)
    run = hsa.simulate(None, duration=60.0, noise_std=2e-4, seed=8, faults=[hsa.Fault(time=20.0, clearance=1.1e-3)])
    text = "r,y\n" + "".join(f"{float(r)!r},{float(y)!r}\n" for r, y in zip(run.r, run.y))
    proc = subprocess.run([stream_exe, str(path), "--diagnoser", str(library)], input=text, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[0] == "spot,time_s,md,cv,severity_db,health,alarm,fault"
    faults = [line.split(",")[-1] for line in lines[1:]]
    expected = diagnoser.predict(model.assess(run.r, run.y))
    assert faults == ["" if f == "normal" else f for f in expected]
    assert faults[4:].count("leakage") >= 6
    bad = subprocess.run([stream_exe, str(path), "--diagnoser", str(path)], input=text, capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2 and "hsa-diagnoser" in bad.stderr


def test_stream_example_help_and_all_malformed_input(model, stream_exe, tmp_path):
    help_ = subprocess.run([stream_exe, "--help"], capture_output=True, text=True, timeout=60)
    assert help_.returncode == 0 and help_.stdout.startswith("usage: stream [OPTIONS] MODEL.json")
    path = tmp_path / "model.json"
    model.save(path)
    bad = subprocess.run([stream_exe, str(path)], input="r,y\nfoo,bar\n1,2,3\n",
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "line 2" in bad.stderr and "line 3" in bad.stderr
    missing = subprocess.run([stream_exe, str(tmp_path / "none.json")], capture_output=True, text=True, timeout=60)
    assert missing.returncode == 2 and "none.json" in missing.stderr


def test_stream_example_ignores_a_closed_stderr(model, stream_exe, tmp_path):
    path = tmp_path / "model.json"
    model.save(path)
    # malformed lines make it write to stderr, which is closed (2>&-)
    samples = tmp_path / "in.csv"
    samples.write_text("r,y\n" + "0.0,0.0\n" * 60 + "x,y\n" + "0.001,0.0009\n" * 40)
    proc = subprocess.run(f"'{stream_exe}' '{path}' < '{samples}' 2>&-", shell=True,
                          capture_output=False, stdout=subprocess.PIPE, text=True, timeout=60)
    assert proc.returncode == 0
    assert proc.stdout.splitlines()[0] == "spot,time_s,md,cv,severity_db,health,alarm"
    assert len(proc.stdout.splitlines()) == 3  # header and two spots


def test_stream_example_checks_the_time_stamps(model, stream_exe, tmp_path):
    path = tmp_path / "model.json"
    model.save(path)
    run = hsa.simulate("normal", duration=30.0, noise_std=2e-4, seed=10)
    rows = [f"{float(t)!r},{float(r)!r},{float(y)!r}\n" for t, r, y in zip(run.t, run.r, run.y)]

    def stream(lines):
        return subprocess.run([stream_exe, str(path)], input="t,r,y\n" + "".join(lines),
                              capture_output=True, text=True, timeout=60)

    # a gap of 2 samples in spot 3: that spot invalid, the others as the
    # batch assessment of the same log (read_log fills the gap with NaN)
    gap = stream(rows[:170] + rows[172:])
    assert gap.returncode == 0, gap.stderr
    assert "line 172: a gap, 2 samples missing before t = 17.2 s" in gap.stderr
    out = np.array([line.split(",") for line in gap.stdout.strip().splitlines()[1:]], dtype=object)
    kept = np.r_[0:170, 172:300]
    expected = model.assess(hsa.read_log({"t": run.t[kept], "r": run.r[kept], "y": run.y[kept]}))
    assert list(expected.status) == ["assessed"] * 3 + ["invalid"] + ["assessed"] * 2
    assert out.shape == (6, 7) and list(out[3, 2:]) == [""] * 5
    np.testing.assert_array_equal(out[:, 1].astype(float), expected.spot_time)
    ok = expected.status == "assessed"
    np.testing.assert_array_equal(out[ok, 3].astype(float), expected.cv[ok])
    # stamps at another rate, or running backwards, stop the stream
    halved = [f"{float(t) / 2!r},{float(r)!r},{float(y)!r}\n" for t, r, y in zip(run.t, run.r, run.y)]
    fast = stream(halved)
    assert fast.returncode == 1 and "line 3: time step = 0.05" in fast.stderr, fast.stderr
    assert "not a whole number" in fast.stderr and "(0.1 s) apart" in fast.stderr
    backwards = stream(rows[:80] + rows[60:70])
    assert backwards.returncode == 1 and "line 82: time stamp" in backwards.stderr and "backwards" in backwards.stderr
    assert backwards.stdout.strip().splitlines()[1].startswith("0,")  # the spot before is written


def _log_text(run, names=("t", "r", "y"), sep=",", t0=0.0, t_scale=1.0, jitter=None):
    """The run as a log file's text: header ``names``, fields by ``sep``,
    stamps ``t0 + t`` in units of ``t_scale`` s, optionally jittered by
    ``jitter`` sample times (a fixed pattern)."""
    t = run.t + t0
    if jitter is not None:
        t = t + jitter * 0.1 * np.sin(np.arange(len(t)) * 1.7)
    lines = [sep.join(names)]
    lines += [sep.join((repr(float(a / t_scale)), repr(float(b)), repr(float(c)))) for a, b, c in zip(t, run.r, run.y)]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    "names, sep, t0, time_units, options",
    [
        (("time", "cmd", "pos"), ",", 0.0, "s", ["--t", "time", "--r", "cmd", "--y", "pos"]),
        (("t", "r", "y"), "\t", 0.0, "s", []),
        (("T", "R", "Y"), ",", 0.0, "s", []),
        (("t", "r", "y"), ";", 1234.5, "s", []),
        (("t", "r", "y"), ",", 60.0, "ms", ["--time-units", "ms"]),
    ],
    ids=["renamed", "tabs", "upper case", "first stamp 1234.5 s", "ms stamps"],
)
def test_stream_example_and_hsa_assess_agree_on_the_same_file(model, stream_exe, tmp_path, names, sep, t0,
                                                                 time_units, options):
    path = tmp_path / "model.json"
    model.save(path)
    run = hsa.simulate("amplifier", duration=30.0, noise_std=2e-4, seed=13)
    log = tmp_path / "log.csv"
    log.write_text(_log_text(run, names, sep, t0, 1e-3 if time_units == "ms" else 1.0))
    proc = subprocess.run([stream_exe, *options, str(path)], stdin=open(log), capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    streamed = np.array([line.split(",") for line in proc.stdout.strip().splitlines()[1:]], dtype=float)
    done = subprocess.run([sys.executable, "-m", "hsa", "assess", str(path), str(log), "-o", str(tmp_path / "s.csv"),
                           "--quiet", *options], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    batch = np.genfromtxt(tmp_path / "s.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert streamed.shape == (6, 7) and len(batch) == 6
    np.testing.assert_allclose(streamed[:, 1], batch["time_s"], rtol=0, atol=1e-9)
    assert abs(batch["time_s"][0] - t0) < 1e-9
    np.testing.assert_array_equal(streamed[:, 2], batch["md"])
    np.testing.assert_array_equal(streamed[:, 3], batch["cv"])
    np.testing.assert_array_equal(streamed[:, 5], batch["health"])


def test_stream_example_and_hsa_assess_take_logger_jitter_and_stop_on_a_wrong_time_unit(model, stream_exe, tmp_path):
    path = tmp_path / "model.json"
    model.save(path)
    run = hsa.simulate("normal", duration=30.0, noise_std=2e-4, seed=14)
    # stamps 2 % of the sample time off their grid, steps up to 3 %:
    # accepted by default, and reported
    jittery = tmp_path / "jitter.csv"
    jittery.write_text(_log_text(run, jitter=0.02))
    proc = subprocess.run([stream_exe, str(path)], stdin=open(jittery), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    found = re.search(r"jitter by up to ([0-9.]+) %", proc.stderr)
    assert found and 2.5 < float(found.group(1)) <= 3.0, proc.stderr
    assert len(proc.stdout.strip().splitlines()) == 7
    done = subprocess.run([sys.executable, "-m", "hsa", "assess", str(path), str(jittery)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    found = re.search(r"jitter: time steps up to ([0-9.]+) sample times", done.stdout)
    assert found and 0.025 < float(found.group(1)) <= 0.031, done.stdout  # against the measured sample time
    # --jitter below the logger's: both refuse
    strict = subprocess.run([stream_exe, "--jitter", "0.01", str(path)], stdin=open(jittery), capture_output=True,
                            text=True, timeout=60)
    assert strict.returncode == 1 and "not a whole number" in strict.stderr, strict.stderr
    done = subprocess.run([sys.executable, "-m", "hsa", "assess", str(path), str(jittery), "--jitter", "0.01"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and "not uniformly sampled" in done.stderr, done.stderr
    # stamps in ms read as s: both stop at once and suggest --time-units ms
    ms = tmp_path / "ms.csv"
    ms.write_text(_log_text(run, t_scale=1e-3))
    proc = subprocess.run([stream_exe, str(path)], stdin=open(ms), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and "--time-units ms" in proc.stderr, proc.stderr
    assert proc.stdout.strip().splitlines() == ["spot,time_s,md,cv,severity_db,health,alarm"]
    done = subprocess.run([sys.executable, "-m", "hsa", "assess", str(path), str(ms)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 2 and "--time-units ms" in done.stderr, done.stderr
