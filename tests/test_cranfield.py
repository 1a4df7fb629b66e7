"""The real-axis protocol on the Cranfield actuator data (20 kg), read from
``../shared/data/cranfield-ema-20kg`` at run time (never copied into the
project): examples/real_axis.py's protocol, both halves.

What is asserted is what the method gives on these files, with margin
(README, "A real axis"): no more than 1 false alarm on the 50 held-out
normal moves, the faults that change the motor current (backlash 2, lack of
lubrication) in alarm on nearly every move, and the current channel
lifting the health index's separation. The issue's detection targets for
the spalling levels are not met (the README's table says so).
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


def test_held_out_normal_moves_are_not_in_alarm(with_current, position_only):
    for result in (with_current, position_only):
        assert result["normal_moves"] == 50
        assert result["false_alarms"] <= 1


def test_faults_of_the_current_are_in_alarm(with_current):
    for condition in ("backlash2", "lackLubrication1", "lackLubrication2"):
        assert with_current["detection"][condition] >= 0.9, condition
        assert with_current["auc"][condition] >= 0.99, condition


def test_the_current_channel_lifts_health(with_current, position_only):
    current = np.mean(list(with_current["auc"].values()))
    position = np.mean(list(position_only["auc"].values()))
    assert current >= 0.93 and current > position + 0.03, (current, position)
    # the alarm sees more than the position alone gives it
    assert np.mean(list(with_current["detection"].values())) > 2 * np.mean(list(position_only["detection"].values()))


def test_faulty_moves_are_named_by_kind():
    """The diagnoser (examples/diagnosis.py): signatures from the faulty
    moves of runs 1-5, one per condition labelled by kind, name the moves of
    runs 6-10. Measured: balanced accuracy 0.80 (backlash 0.68, lack of
    lubrication 0.90, spalling 0.81); the issue's 0.95 is not met."""
    path = os.path.join(HERE, "..", "examples", "diagnosis.py")
    spec = importlib.util.spec_from_file_location("diagnosis_example", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    result = example.cranfield(real_axis.DATA)
    assert result["balanced"] >= 0.75, result["right"]
    assert result["right"]["lackLubrication"] >= 0.85 and result["right"]["spalling"] >= 0.75, result["right"]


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
