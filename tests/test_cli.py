"""The command line on your own logs (issue 11): hsa fit, hsa assess (CSV,
figure, HTML report checked in headless Chromium), hsa info, python -m hsa,
and user mistakes as `hsa: error:` with exit status 2, never a traceback."""

import csv
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import hsa

DT = 0.01


def hsa_command(*args, timeout=300):
    return subprocess.run(
        [sys.executable, "-m", "hsa", *map(str, args)], capture_output=True, text=True, timeout=timeout
    )


def write_log(path, run, drop=()):
    """t,r,y at the run's sample time, without the samples in `drop`."""
    keep = np.setdiff1d(np.arange(len(run.t)), np.asarray(drop, dtype=int))
    with open(path, "w") as f:
        f.write("t,r,y\n")
        for k in keep:
            f.write(f"{float(run.t[k])!r},{float(run.r[k])!r},{float(run.y[k])!r}\n")
    return path


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """A healthy log and a leaking one, t,r,y at 0.01 s made by hand; the
    second has a 0.8 s gap and a partial last spot (60.37 s)."""
    folder = tmp_path_factory.mktemp("logs")
    normal = hsa.simulate("normal", duration=60.0, sample_time=DT, noise_std=2e-4, seed=11)
    leak = hsa.simulate(
        None, duration=60.37, sample_time=DT, noise_std=2e-4, seed=12,
        faults=[hsa.Fault(time=30.0, clearance=1.2e-3)],
    )
    return (
        write_log(folder / "normal.csv", normal),
        write_log(folder / "leak.csv", leak, drop=range(1510, 1590)),
        folder,
    )


@pytest.fixture(scope="module")
def assessed(logs):
    train, test, folder = logs
    model = folder / "model.json"
    fit = hsa_command("fit", train, "-o", model, "--spot-seconds", "1")
    assert fit.returncode == 0, fit.stderr
    out = [folder / "spots.csv", folder / "spots.png", folder / "report.html"]
    assess = hsa_command("assess", model, test, "-o", out[0], "--plot", out[1], "--report", out[2])
    assert assess.returncode == 0, assess.stderr
    return fit, assess, model, out


def test_fit_writes_a_model_of_the_logs_sample_time(assessed):
    fit, _, model, _ = assessed
    loaded = hsa.Assessor.load(model)
    assert loaded.sample_time_ == pytest.approx(DT) and loaded.window_ == 100
    assert "6000 samples of 0.01 s" in fit.stdout
    assert "spots of 100 samples (1 s)" in fit.stdout
    assert "Traceback" not in fit.stderr


def test_assess_gives_spot_times_the_gap_and_the_partial_spot(assessed):
    _, assess, _, (spots, _, _) = assessed
    assert "gap: 0.8 s (80 samples) missing after t = 15.09 s" in assess.stdout
    assert "the last 37 samples less than a spot, not assessed" in assess.stdout
    with open(spots) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 60
    np.testing.assert_allclose([float(r["time_s"]) for r in rows], np.arange(60.0), atol=1e-9)
    status = [r["status"] for r in rows]
    # samples 1510-1589 are missing: spot 15 (samples 1500-1599) is invalid,
    # the next one starts clean
    assert status[14:17] == ["assessed", "invalid", "assessed"]
    assert int(rows[15]["bad_samples"]) == 80 and int(rows[16]["bad_samples"]) == 0
    # the leak from 30 s: in alarm after it, and far less healthy
    alarm = np.array([int(r["alarm"]) for r in rows])
    health = np.array([float(r["health"]) for r in rows])
    assert alarm[:15].sum() == 0 and alarm[31:].mean() > 0.9 and "ALARM" in assess.stdout
    assert np.nanmean(health[31:]) < np.nanmean(health[:15]) - 0.3


def test_the_figure_is_a_png(assessed):
    _, _, _, (_, png, _) = assessed
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_info_describes_the_model(assessed):
    _, _, model, _ = assessed
    info = hsa_command("info", model)
    assert info.returncode == 0, info.stderr
    assert "sample time 0.01 s" in info.stdout and "observer" in info.stdout and "alarm below health" in info.stdout and "severity outside" in info.stdout


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def chromium(*args, timeout=120):
    return subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--enable-logging=stderr", "--v=0", *args],
        capture_output=True, text=True, timeout=timeout,
    )


def test_the_report_renders_in_a_real_browser(assessed, tmp_path):
    # CI installs Debian's chromium and sets HSA_REQUIRE_BROWSER (.ci/run),
    # so there this test runs or fails; elsewhere it is skipped, named
    if not CHROMIUM:
        message = "headless Chromium is not installed (apt-get install chromium)"
        if os.environ.get("HSA_REQUIRE_BROWSER"):
            pytest.fail(message)
        pytest.skip(message)
    _, _, _, (_, _, report) = assessed
    page = report.read_text()
    assert "<script" not in page and "http" not in page.split("<body>")[1]  # nothing to fetch
    # the page as a user opens it: a screenshot, and no console error
    shot = tmp_path / "report.png"
    opened = chromium(f"--screenshot={shot}", "--window-size=1200,1800", report.as_uri())
    assert shot.exists() and shot.stat().st_size > 30_000, opened.stderr[-2000:]
    console = [line for line in opened.stderr.splitlines() if "CONSOLE" in line or "Failed to load" in line]
    assert console == []
    # the embedded figure decodes: a copy of the page with a probe script
    probe = tmp_path / "probe.html"
    probe.write_text(page.replace(
        "</body>",
        "<script>window.addEventListener('load', () => { const i = document.getElementById('figure');"
        " document.body.setAttribute('data-figure', i.complete ? String(i.naturalWidth) : 'broken'); });"
        "</script></body>",
    ))
    dom = chromium("--dump-dom", "--virtual-time-budget=5000", probe.as_uri()).stdout
    assert 'data-figure="900"' in dom
    assert "FAULT:" in dom and "Spots to look at" in dom and "0.8 s missing after t = 15.09 s" in dom


def test_python_dash_m_hsa_is_the_command():
    done = hsa_command("--help")
    assert done.returncode == 0 and "fit" in done.stdout and "assess" in done.stdout and "info" in done.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (["fit", "missing.csv", "-o", "m.json"], "no log file"),
        (["fit", "{bad}", "-o", "m.json"], 'column "y": not in the header'),
        (["fit", "{train}", "-o", "m.json", "--y", "nope"], 'column "nope": not in the header'),
        (["fit", "{train}", "-o", "{bad}/m.json"], "folder of -o"),
        (["assess", "missing.json", "{train}"], "missing.json"),
        (["assess", "{train}", "{train}"], "model file"),
        (["info", "{train}"], "model file"),
        (["fit", "{train}", "-o", "{train}"], "is the log: it would be overwritten"),
        (["assess", "{model}", "{train}", "-o", "{model}"], "is the model file: it would be overwritten"),
        (["assess", "{model}", "{train}", "-o", "{folder}/s.csv", "--plot", "{folder}/s.csv"],
         "is the file of -o"),
        (["assess", "{model}", "{train}", "-o", "{folder}/s.csv", "--plot", "{folder}/s.txt"],
         ".txt is not a figure format"),
        (["assess", "{model}", "{train}", "-o", "{folder}/s.parquet"], "the spots are written as CSV"),
        (["diagnose", "{model}", "{model}", "{train}", "-o", "{folder}/s.xlsx"], "the spots are written as CSV"),
        (["assess", "{model}", "{train}", "--report", "{folder}/s.png"], "the report is an HTML page"),
        (["assess", "{model}", "{train}", "--history", "{train}/h.db", "--axis", "A"], "is a file, not a folder"),
    ],
    ids=["no-log", "no-column", "named-column", "bad-output", "no-model", "log-as-model", "info-not-model",
         "fit-over-its-log", "assess-over-the-model", "plot-over-the-csv", "plot-not-a-figure", "parquet-output",
         "xlsx-output", "report-not-html", "history-under-a-file"],
)
def test_user_mistakes_are_one_line_and_exit_2(logs, tmp_path, args, message):
    train, _, folder = logs
    bad = tmp_path / "bad.csv"
    bad.write_text("t,r,x\n0,0,0\n0.01,0,0\n")
    model = tmp_path / "model.json"  # never read: these mistakes are found before the model is loaded
    model.write_text("{}")
    train_copy = tmp_path / "train.csv"
    shutil.copy(train, train_copy)
    before = {p: p.read_bytes() for p in (model, train_copy)}
    args = [a.format(train=train_copy, bad=bad, folder=tmp_path, model=model) for a in args]
    done = subprocess.run([sys.executable, "-m", "hsa", *args], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path)
    assert done.returncode == 2, (done.stdout, done.stderr)
    assert done.stderr.startswith("hsa: error:") and message in done.stderr, done.stderr
    assert "Traceback" not in done.stderr
    # found before any work: no input overwritten, no output written
    assert {p: p.read_bytes() for p in (model, train_copy)} == before
    assert not any((tmp_path / f"s.{kind}").exists() for kind in ("csv", "parquet", "xlsx"))


def test_a_log_at_another_rate_is_a_clear_error(assessed, tmp_path):
    _, _, model, _ = assessed
    slow = hsa.simulate("normal", duration=20.0, noise_std=2e-4, seed=5)  # 0.1 s
    done = hsa_command("assess", model, write_log(tmp_path / "slow.csv", slow))
    assert done.returncode == 2 and "hsa.resample" in done.stderr and "Traceback" not in done.stderr


def test_simulate_csv_is_read_by_fit_as_it_is(tmp_path):
    done = hsa_command("simulate", "normal", "--duration", "300", "--noise", "2e-4", "--seed", "1",
                       "--csv", tmp_path / "sim-")
    assert done.returncode == 0, done.stderr
    fit = hsa_command("fit", tmp_path / "sim-normal.csv", "-o", tmp_path / "m.json", "--quiet")
    assert fit.returncode == 0 and fit.stdout == "", fit.stderr
    assert hsa.Assessor.load(tmp_path / "m.json").window_ == 50


def test_fit_reads_time_stamps_in_milliseconds(tmp_path):
    run = hsa.simulate("normal", duration=160.0, noise_std=2e-4, seed=6)
    path = tmp_path / "ms.csv"
    with open(path, "w") as f:
        f.write("t,r,y\n")
        for t, r, y in zip(run.t, run.r, run.y):
            f.write(f"{float(t) * 1e3!r},{float(r)!r},{float(y)!r}\n")
    done = hsa_command("fit", path, "-o", tmp_path / "m.json", "--time-units", "ms", "--quiet")
    assert done.returncode == 0, done.stderr
    assert hsa.Assessor.load(tmp_path / "m.json").sample_time_ == 0.1


@pytest.mark.parametrize("option", ["-o", "--plot", "--report"])
def test_a_failed_write_leaves_the_previous_output_whole(assessed, logs, tmp_path, monkeypatch, capsys, option):
    # every output goes through one atomic write (hsa._paths.write_file):
    # when it fails (a full disk), the previous file is as it was and no
    # partial file is left beside it
    from hsa import _paths, cli

    _, test, _ = logs
    _, _, model, _ = assessed
    target = tmp_path / {"-o": "spots.csv", "--plot": "spots.png", "--report": "report.html"}[option]
    target.write_bytes(b"the previous result")

    def full_disk(path, data):
        raise hsa.FileError(f"cannot access {path}: No space left on device")

    monkeypatch.setattr(_paths._core, "write_atomically", full_disk)
    status = cli.main(["assess", str(model), str(test), option, str(target), "--quiet"])
    assert status == 2 and "No space left on device" in capsys.readouterr().err
    assert target.read_bytes() == b"the previous result"
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]


def test_simulate_csv_writes_through_the_atomic_write(tmp_path, monkeypatch, capsys):
    from hsa import _paths, cli

    written = {}
    monkeypatch.setattr(_paths._core, "write_atomically", lambda path, data: written.update({path: data}))
    assert cli.main(["simulate", "normal", "--duration", "2", "--csv", str(tmp_path / "s-")]) == 0
    assert list(written) == [str(tmp_path / "s-normal.csv")] and not any(tmp_path.iterdir())
    assert written[str(tmp_path / "s-normal.csv")].startswith("t,r,y,x,force,current,pa,pb\n")


def test_a_file_of_another_kind_given_as_a_model_or_diagnoser_says_what_it_is(tmp_path):
    binary = tmp_path / "plant.db"
    binary.write_bytes(b"SQLite format 3\x00\xff\xfe\x00")
    done = hsa_command("info", binary)
    assert done.returncode == 2 and "not a text file (not UTF-8)" in done.stderr, done.stderr
    model = tmp_path / "model.json"
    model.write_text('{"format": "hsa-assessor", "version": 5}')
    with pytest.raises(hsa.DataError, match='format is "hsa-assessor", expected "hsa-diagnoser"'):
        hsa.Diagnoser.load(model)
    model.write_text('{"version": 1}')
    with pytest.raises(hsa.DataError, match='no "format" field') as error:
        hsa.Diagnoser.load(model)
    assert "Some(" not in str(error.value) and "None" not in str(error.value)


def test_a_failed_assess_leaves_no_history_and_a_bad_option_no_traceback(assessed, logs, tmp_path):
    model = logs[2] / "model.json"
    done = hsa_command("assess", model, tmp_path / "nope.csv", "--history", tmp_path / "h.db", "--axis", "A")
    assert done.returncode == 2 and "no log file" in done.stderr, done.stderr
    assert not (tmp_path / "h.db").exists()  # hsa trend then listed an empty history
    done = hsa_command("signatures", model, "-o", tmp_path / "d.json", "--severities", "1,x")
    assert done.returncode == 2 and "severities are of 1, 2, 3" in done.stderr, done.stderr
    assert "Traceback" not in done.stderr
    done = hsa_command("simulate", "foo")
    assert done.returncode == 2 and "'foo' is not a scenario" in done.stderr and "[]" not in done.stderr


def _cyclic_days(folder, scale=1.0):
    """Two logs of one load (20 kg), each of six 10-s moves numbered from 1,
    the time restarting at each (as the Cranfield logs are)."""
    paths = []
    for day in (1, 2):
        rows = []
        for move in range(1, 7):
            run = hsa.simulate("normal", duration=10.0, noise_std=2e-4, seed=10 * day + move)
            rows += [(20, move, t, r * scale, y * scale) for t, r, y in zip(run.t, run.r, run.y)]
        path = folder / f"day{day}.csv"
        with open(path, "w", newline="") as f:
            csv.writer(f).writerows([("load", "group", "t", "r", "y"), *rows])
        paths.append(path)
    return paths


def test_a_fleet_of_several_cyclic_logs_and_todays_log_in_other_units(tmp_path):
    # several logs are several runs: their moves 1-6 are not each other's
    # (they were merged into cycles of duplicate time stamps); assess reads
    # today's log with the options given (--units was silently ignored)
    days = _cyclic_days(tmp_path)
    fleet = tmp_path / "fleet.json"
    done = hsa_command("fit", *days, "--cycle", "group", "--by", "load", "-o", fleet, "--quiet")
    assert done.returncode == 0, done.stderr
    (tmp_path / "mm").mkdir()
    in_mm = _cyclic_days(tmp_path / "mm", scale=1000.0)
    done = hsa_command("assess", fleet, in_mm[0], "--units", "mm", "-o", tmp_path / "s.csv")
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "s.csv") as f:
        spots = list(csv.DictReader(f))
    assert len(spots) == 6 and all(s["status"] == "assessed" for s in spots)
    done = hsa_command("assess", fleet, in_mm[0], "-o", tmp_path / "s.csv")  # read in m: 1000 times too wide
    assert done.returncode == 2 and "in the unit the model was fitted in" in done.stderr, done.stderr
