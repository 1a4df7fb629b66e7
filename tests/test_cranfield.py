"""The real-axis protocol on the Cranfield actuator data (20 kg), read from
``../shared/data/cranfield-ema-20kg`` at run time (never copied into the
project): examples/real_axis.py's protocol, both halves.

What is asserted is what the method gives on these files, with margin
(README, "A real axis"): no more than 1 false alarm on the 50 held-out
normal moves, the faults that change the motor current (backlash 2, lack of
lubrication) separated from the normal moves and in alarm on many, the
current channel and the synchronous average of the moves each lifting the
health index's separation (to the issue's AUC target, 0.97 on average).
The issue's detection targets are not met (the README's table says so).
"""

import importlib.util
import os

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("real_axis", os.path.join(HERE, "..", "examples", "real_axis.py"))
real_axis = importlib.util.module_from_spec(spec)
spec.loader.exec_module(real_axis)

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
    # measured: detection 0.96, 0.50, 0.74; AUC 1.000 each
    assert with_current["detection"]["backlash2"] >= 0.9
    for condition in ("backlash2", "lackLubrication1", "lackLubrication2"):
        assert with_current["detection"][condition] >= 0.4, condition
        assert with_current["auc"][condition] >= 0.99, condition


def test_the_synchronous_average_lifts_health(with_current, without_average):
    # measured: AUC 0.977 against 0.947, the most a limit could detect at
    # 1 false alarm in 50 0.91 against 0.74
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
    # the alarm sees more than the position alone gives it (measured: 0.42
    # against 0.23)
    detection = {k: np.mean(list(r["detection"].values())) for k, r in (("c", with_current), ("y", position_only))}
    assert detection["c"] > detection["y"] + 0.1, detection


def test_faulty_moves_are_named_by_kind():
    """The diagnoser (examples/diagnosis.py): signatures from the faulty
    moves of runs 1-5, one per condition labelled by kind, name the moves of
    runs 6-10. Measured: balanced accuracy 0.84 (backlash 0.60, lack of
    lubrication 0.98, spalling 0.93); the issue's 0.95 is not met."""
    path = os.path.join(HERE, "..", "examples", "diagnosis.py")
    spec = importlib.util.spec_from_file_location("diagnosis_example", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    result = example.cranfield(real_axis.DATA)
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
