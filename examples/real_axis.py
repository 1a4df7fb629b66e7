"""hsa on a real axis: the Cranfield electro-mechanical actuator, 20 kg.

The data (``../shared/data/cranfield-ema-20kg``, see its README) are
trapezoidal moves of 12.96 s at 25 Hz: per condition 10 runs x 5 moves,
normal and 12 faulty conditions, with the set point, the position error and
the motor current. The protocol: fit on the normal moves of runs 1-5 (one
spot per move, time restarting at each), assess the normal moves of runs
6-10 and every faulty move of runs 6-10, then swap the halves. Per
condition: the share of its moves in alarm (detection), and the AUC of the
health index between the held-out normal moves and the condition's.

    python examples/real_axis.py [DATA_DIR] [--aux current | --aux none] [--false-alarm-rate A]

Cite C. Ruiz-Carcel and A. Starr, "Data-Based Detection and Diagnosis of
Faults in Linear Actuators", IEEE Trans. Instrum. Meas., 2018, and the
data set (Cranfield University, DOI 10.17862/cranfield.rd.5097649).
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import numpy as np

import hsa

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "..", "shared", "data", "cranfield-ema-20kg")
FAULTS = ["backlash1", "backlash2", "lackLubrication1", "lackLubrication2"] + [f"spalling{i}" for i in range(1, 9)]
HALVES = ((1, 2, 3, 4, 5), (6, 7, 8, 9, 10))


def read(data_dir: str, condition: str, runs: tuple[int, ...], aux: list[str]) -> hsa.Log:
    """The moves of ``runs`` of one condition as a cyclic log (position =
    set point - position error, mm)."""
    import pandas

    frame = pandas.read_csv(os.path.join(data_dir, f"{condition}.csv"))
    frame = frame[frame["run"].isin(runs)].assign(y=frame["set_point"] - frame["position_error"])
    return hsa.read_log(frame, t="time", r="set_point", y="y", units="mm", cycle="group", aux=aux)


def auc(healthy: np.ndarray, faulty: np.ndarray) -> float:
    """P(a faulty move's health < a healthy move's), ties counted half."""
    less = (faulty[:, None] < healthy[None, :]).mean()
    ties = (faulty[:, None] == healthy[None, :]).mean()
    return float(less + 0.5 * ties)


def protocol(data_dir: str = DATA, aux: list[str] | None = None, false_alarm_rate: float = 1e-3) -> dict:
    """Both halves of the protocol: per condition the detection and the
    health AUC (each the mean over the two halves), and the false alarms
    on the held-out normal moves (over both halves)."""
    aux = ["current"] if aux is None else aux
    detection = {c: [] for c in FAULTS}
    area = {c: [] for c in FAULTS}
    false_alarms, normal_moves, fit_seconds = 0, 0, []
    for train, test in (HALVES, HALVES[::-1]):
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", hsa.ShortTrainingWarning)  # 25 moves: as the protocol says
            model = hsa.Assessor(false_alarm_rate=false_alarm_rate).fit(read(data_dir, "normal", train, aux))
        fit_seconds.append(time.perf_counter() - start)
        normal = model.assess(read(data_dir, "normal", test, aux))
        false_alarms += int(normal.alarm.sum())
        normal_moves += len(normal)
        for condition in FAULTS:
            result = model.assess(read(data_dir, condition, test, aux))
            detection[condition].append(float(result.alarm.mean()))
            area[condition].append(auc(normal.health, result.health))
    return {
        "detection": {c: float(np.mean(v)) for c, v in detection.items()},
        "auc": {c: float(np.mean(v)) for c, v in area.items()},
        "false_alarms": false_alarms,
        "normal_moves": normal_moves,
        "fit_seconds": fit_seconds,
    }


def table(result: dict) -> str:
    lines = [f"{'condition':<18} {'detection':>9} {'health AUC':>10}"]
    for c in FAULTS:
        lines.append(f"{c:<18} {result['detection'][c]:>9.2f} {result['auc'][c]:>10.3f}")
    lines.append(f"{'mean':<18} {np.mean(list(result['detection'].values())):>9.2f} "
                 f"{np.mean(list(result['auc'].values())):>10.3f}")
    lines.append(f"false alarms on held-out normal moves: {result['false_alarms']} of {result['normal_moves']}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", nargs="?", default=DATA, help="the cranfield-ema-20kg folder")
    parser.add_argument("--aux", default="current", help="extra channels, comma-separated, or 'none'")
    parser.add_argument("--false-alarm-rate", type=float, default=1e-3)
    args = parser.parse_args()
    aux = [] if args.aux == "none" else args.aux.split(",")
    result = protocol(args.data, aux, args.false_alarm_rate)
    print(f"extra channels: {', '.join(aux) or 'none'}; false_alarm_rate {args.false_alarm_rate:g}; "
          f"fit {', '.join(f'{s:.2f}' for s in result['fit_seconds'])} s")
    print(table(result))


if __name__ == "__main__":
    main()
