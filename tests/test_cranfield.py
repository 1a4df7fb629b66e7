"""The real-axis protocol on the Cranfield actuator data (20 kg), read from
``../shared/data/cranfield-ema-20kg`` at run time (never copied into the
project): examples/real_axis.py's protocol, both halves.

What is asserted is what the method gives on these files, with margin
(README, "A real axis"): no more than 1 false alarm on the 50 held-out
normal moves, the faults that change the motor current (backlash 2, lack of
lubrication) separated from the normal moves and in alarm on nearly all,
two thirds of the faulty moves in alarm, the current channel and the
synchronous average of the moves each lifting the health index's
separation (to the issue's AUC target, 0.97 on average). The issue's
detection targets are not met (the README's table says so). And the
command line reads the data set's CSV files as they come.
"""

import os

import numpy as np
import pytest

import example_scripts

real_axis = example_scripts.load("real_axis")

if not os.path.isdir(real_axis.DATA):
    pytest.skip(f"the Cranfield data is not at {real_axis.DATA} (CI has ../shared)", allow_module_level=True)


@pytest.fixture(scope="module")
def with_current():
    return real_axis.protocol(aux=["current"])


@pytest.fixture(scope="module")
def position_only():
    return real_axis.protocol(aux=[])


@pytest.fixture(scope="module")
def without_average():
    return real_axis.protocol(aux=["current"], synchronous=False)


def test_held_out_normal_moves_are_not_in_alarm(with_current, position_only):
    for result in (with_current, position_only):
        assert result["normal_moves"] == 50
        assert result["false_alarms"] <= 1


def test_faults_of_the_current_are_in_alarm(with_current):
    # measured: detection 1.00 and AUC 1.000 each
    for condition in ("backlash2", "lackLubrication1", "lackLubrication2"):
        assert with_current["detection"][condition] >= 0.9, condition
        assert with_current["auc"][condition] >= 0.99, condition


def test_the_alarm_finds_most_faulty_moves(with_current):
    """The health inputs' AR part as Fisher's z of the reflection
    coefficients (docs/health.md): measured detection 0.66 on average at
    the default limit (0.42 with the coefficients), 0.82 with 1 false
    alarm in 50 at false_alarm_rate 0.02; the bound on spalling 1 0.56."""
    assert np.mean(list(with_current["detection"].values())) >= 0.6
    normal = with_current["health"]["normal"]
    assert real_axis.best_detection(normal, with_current["health"]["spalling1"]) >= 0.5


def test_the_synchronous_average_lifts_health(with_current, without_average):
    # measured: AUC 0.987 against 0.955, the most a limit could detect at
    # 1 false alarm in 50 0.93 against 0.74
    auc = np.mean(list(with_current["auc"].values()))
    assert auc >= 0.97 and auc > np.mean(list(without_average["auc"].values())) + 0.02

    def bound(result):
        normal = result["health"]["normal"]
        return np.mean([real_axis.best_detection(normal, result["health"][c]) for c in real_axis.FAULTS])

    assert bound(with_current) >= 0.85 and bound(with_current) > bound(without_average) + 0.1


def test_the_current_channel_lifts_health(with_current, position_only):
    current = np.mean(list(with_current["auc"].values()))
    position = np.mean(list(position_only["auc"].values()))
    assert current >= 0.93 and current > position + 0.03, (current, position)
    # the alarm sees more than the position alone gives it (measured: 0.66
    # against 0.27; AUC 0.987 against 0.953)
    detection = {k: np.mean(list(r["detection"].values())) for k, r in (("c", with_current), ("y", position_only))}
    assert detection["c"] > detection["y"] + 0.1, detection


def test_faulty_moves_are_named_by_kind():
    """The diagnoser (examples/diagnosis.py): signatures from the faulty
    moves of runs 1-5, one per condition labelled by kind, name the moves of
    runs 6-10. Measured: balanced accuracy 0.80 (backlash 0.58, lack of
    lubrication 0.96, spalling 0.87); the issue's 0.95 is not met."""
    result = example_scripts.load("diagnosis").cranfield(real_axis.DATA)
    assert result["balanced"] >= 0.8, result["right"]
    assert result["right"]["lackLubrication"] >= 0.9 and result["right"]["spalling"] >= 0.85, result["right"]


def test_the_hindsight_bound_bounds_the_alarm(with_current):
    """The example's "best at 1/50" column: no limit with at most one of the
    50 held-out normal moves beyond it detects more. The alarm (at most one
    false alarm, asserted above; its severity limit can add moves of high
    health) stays within it on these moves, and the bound is 1 exactly for
    the faults whose every move lies below all normal moves but one."""
    normal = with_current["health"]["normal"]
    assert len(normal) == 50
    for condition in real_axis.FAULTS:
        faulty = with_current["health"][condition]
        best = real_axis.best_detection(normal, faulty)
        assert with_current["detection"][condition] <= best + 1e-12, condition
        assert (best == 1.0) == (np.sort(faulty)[-1] < np.sort(normal)[1]), condition
    # a fault below every normal move is found whole; one among them is not
    assert real_axis.best_detection(np.arange(50.0), np.full(10, -1.0)) == 1.0
    assert real_axis.best_detection(np.arange(50.0), np.arange(50.0)) == 0.02


def test_the_cli_fits_and_assesses_the_logs_as_they_come(tmp_path):
    """The data set's own CSV columns from the command line: the cycle
    column, the motor current, and the position error r - y in place of y
    (``--error``); the model is the one Python fits, and ``-o`` writes its
    alarms as 1 and 0 for a single model and for a fleet (``--by``)."""
    import subprocess
    import sys
    import warnings

    import pandas

    import hsa

    frame = pandas.read_csv(os.path.join(real_axis.DATA, "normal.csv"))
    frame[frame["run"] <= 5].to_csv(tmp_path / "train.csv", index=False)
    test = pandas.read_csv(os.path.join(real_axis.DATA, "backlash2.csv"))
    test[test["run"] >= 9].to_csv(tmp_path / "test.csv", index=False)
    columns = ["--t", "time", "--r", "set_point", "--error", "position_error", "--units", "mm",
               "--cycle", "group", "--aux", "current"]

    def cli(*args):
        done = subprocess.run([sys.executable, "-m", "hsa", *args], capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        return done

    cli("fit", str(tmp_path / "train.csv"), *columns, "-o", str(tmp_path / "m.json"), "--quiet")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", hsa.ShortTrainingWarning)
        python = hsa.Assessor(spot_seconds=5.0).fit(  # the CLI's default (a cycle is one spot either way)
            real_axis.read(real_axis.DATA, "normal", (1, 2, 3, 4, 5), ["current"]))
    model = hsa.Assessor.load(tmp_path / "m.json")
    assert model.model_.to_json() == python.model_.to_json()
    cli("assess", str(tmp_path / "m.json"), str(tmp_path / "test.csv"), *columns[:-2], "-o", str(tmp_path / "s.csv"))
    spots = pandas.read_csv(tmp_path / "s.csv")
    expected = python.assess(real_axis.read(real_axis.DATA, "backlash2", (9, 10), ["current"]))
    assert spots["alarm"].dtype.kind == "i" and list(spots["alarm"]) == [int(a) for a in expected.alarm]
    assert list(spots["cycle"]) == list(expected.cycle) and expected.alarm.sum() >= 5
    # a fleet by load (one load here): the same columns, the same alarms
    by = [*columns, "--by", "load"]
    cli("fit", str(tmp_path / "train.csv"), *by, "-o", str(tmp_path / "fleet.json"), "--quiet")
    cli("assess", str(tmp_path / "fleet.json"), str(tmp_path / "test.csv"), "-o", str(tmp_path / "f.csv"))
    rows = pandas.read_csv(tmp_path / "f.csv")
    assert list(rows.columns) == ["load", *spots.columns]
    assert rows["alarm"].dtype.kind == "i" and list(rows["alarm"]) == list(spots["alarm"])
    # a log without y: the error says how to give the tracking error
    done = subprocess.run([sys.executable, "-m", "hsa", "fit", str(tmp_path / "train.csv"), *columns[:4],
                           "--cycle", "group", "-o", str(tmp_path / "x.json")], capture_output=True, text=True)
    assert done.returncode == 2 and "error=" in done.stderr and "--error" in done.stderr, done.stderr
