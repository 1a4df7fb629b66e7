"""Naming the fault: the diagnoser on the simulator and on the Cranfield actuator.

Three protocols (docs/diagnosis.md), each printing its confusion matrix
(rows: the true fault, columns: the name given, over the spots in alarm):

- **simulator**: a model fitted on a healthy run with the chamber
  pressures and the valve current as extra channels; the fault library of
  ``hsa.signatures`` at severities 1, 2, 3 (seed 2) names the five faults
  at the severities between them (seed 3); each fault left out of the
  library in turn should be "unknown". ``--one-severity`` learns at
  severity 2 alone and names severities 1 and 3; ``--channels none``
  fits the model on r and y alone (what the stream takes).
- **load**: the library learnt through the model of a 10 kg load names the
  faults of a 40 kg load through that load's own model (signatures that
  carry over from one operating condition to another).
- **cranfield**: the electro-mechanical actuator (20 kg): model on the
  normal moves of runs 1-5, signatures from the faulty moves of runs 1-5
  (one per condition, labelled by kind), every faulty move of runs 6-10
  named by kind (backlash, lack of lubrication, spalling).

    python examples/diagnosis.py [simulator|load|cranfield ...] [--one-severity] [--channels C,..|none] [--data DIR]
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

import numpy as np

import hsa
from hsa.diagnosis import FAULTS

HERE = os.path.dirname(os.path.abspath(__file__))
CHANNELS = ["current", "pa", "pb"]


def _channels(run: "hsa.Run", channels: list[str]) -> dict:
    return {c: getattr(run, c) for c in channels}


def healthy_model(params: "hsa.PlantParams | None" = None, seed: int = 1,
                  channels: list[str] = CHANNELS) -> hsa.Assessor:
    """The model of a healthy 600 s run, the channels beside y."""
    run = hsa.simulate("normal", duration=600.0, noise_std=2e-4, seed=seed, params=params)
    return hsa.Assessor().fit(run.r, run.y, aux=_channels(run, channels))


def between_severities(model: hsa.Assessor, seed: int, params: "hsa.PlantParams | None" = None) -> tuple[list, list]:
    """Each fault at the two severities halfway between FAULTS' three."""
    specs, labels = [], []
    for name, (parameter, values) in FAULTS.items():
        for value in ((values[0] + values[1]) / 2, (values[1] + values[2]) / 2):
            fault = hsa.Fault(time=0.0, **{parameter: value})
            specs.append({"duration": 600.0, "noise_std": 2e-4, "seed": seed, "faults": [fault], "params": params})
            labels.append(name)
    return [model.assess(run.r, run.y, aux=_channels(run, model.channels_)) for run in hsa.simulate_many(specs)], labels


def confusion(diagnoser: hsa.Diagnoser, assessments: list, labels: list[str], all_spots: bool = False) -> dict:
    """Per true label, the count of each name over the named spots (in
    alarm, or all with ``all_spots``); and each true label's share named
    right."""
    names = [*diagnoser.labels_, "unknown"]
    counts = {label: dict.fromkeys(names, 0) for label in dict.fromkeys(labels)}
    for assessment, label in zip(assessments, labels):
        named = diagnoser.predict(assessment, all_spots=all_spots or None)
        for name in names:
            counts[label][name] += int((named == name).sum())
    right = {label: row.get(label, 0) / max(sum(row.values()), 1) for label, row in counts.items()}
    return {"counts": counts, "right": right, "balanced": float(np.mean(list(right.values())))}


def left_out_unknown(library: tuple[list, list], named: tuple[list, list]) -> dict:
    """Per fault: the share of its spots in alarm named "unknown" by the
    diagnoser learnt without it."""
    share = {}
    for fault in dict.fromkeys(library[1]):
        keep = [i for i, label in enumerate(library[1]) if label != fault]
        diagnoser = hsa.Diagnoser().fit([library[0][i] for i in keep], [library[1][i] for i in keep])
        spots = [diagnoser.predict(a)[a.alarm] for a, label in zip(*named) if label == fault]
        share[fault] = float(np.mean(np.concatenate(spots) == "unknown"))
    return share


def simulator(one_severity: bool = False, channels: list[str] = CHANNELS) -> dict:
    model = healthy_model(channels=channels)
    library = hsa.signatures(model, severities=(2,) if one_severity else (1, 2, 3), seed=2)
    named = hsa.signatures(model, severities=(1, 3), seed=3) if one_severity else between_severities(model, 3)
    diagnoser = hsa.Diagnoser().fit(*library)
    return {**confusion(diagnoser, *named), "left_out_unknown": left_out_unknown(library, named)}


def load(learn_mass: float = 10.0, name_mass: float = 40.0, duration: float = 600.0) -> dict:
    """Signatures learnt through the model of one load mass name the faults
    of another through its own model (runs of ``duration`` s)."""
    learn_params, name_params = hsa.PlantParams(mass=learn_mass), hsa.PlantParams(mass=name_mass)
    learn_model, name_model = healthy_model(learn_params), healthy_model(name_params)
    library = hsa.signatures(learn_model, severities=(1, 2, 3), seed=2, params=learn_params, duration=duration)
    named = hsa.signatures(name_model, severities=(1, 2, 3), seed=3, params=name_params, duration=duration)
    return confusion(hsa.Diagnoser().fit(*library), *named)


def cranfield(data: str | None = None) -> dict:
    sys.path.insert(0, HERE)
    import real_axis

    data = data or real_axis.DATA
    kind = lambda condition: condition.rstrip("0123456789")  # noqa: E731
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", hsa.ShortTrainingWarning)  # 25 moves, as the protocol says
        model = hsa.Assessor().fit(real_axis.read(data, "normal", real_axis.HALVES[0], ["current"]))
    learn = [model.assess(real_axis.read(data, c, real_axis.HALVES[0], ["current"])) for c in real_axis.FAULTS]
    name = [model.assess(real_axis.read(data, c, real_axis.HALVES[1], ["current"])) for c in real_axis.FAULTS]
    kinds = [kind(c) for c in real_axis.FAULTS]
    # most faulty moves are not in alarm (issue 22): learn from and name every move
    diagnoser = hsa.Diagnoser(all_spots=True).fit(learn, kinds)
    return confusion(diagnoser, name, kinds, all_spots=True)


def table(result: dict, title: str) -> str:
    counts = result["counts"]
    names = list(next(iter(counts.values())))
    width = max(len(n) for n in [*names, *counts]) + 1
    lines = [title, " " * width + "".join(f"{n[:width - 1]:>{width}}" for n in names) + f"{'right':>{width}}"]
    for label, row in counts.items():
        lines.append(f"{label:<{width}}" + "".join(f"{row[n]:>{width}}" for n in names)
                     + f"{result['right'][label]:>{width}.2f}")
    lines.append(f"balanced accuracy {result['balanced']:.3f}")
    if "left_out_unknown" in result:
        shares = ", ".join(f"{k} {v:.2f}" for k, v in result["left_out_unknown"].items())
        lines.append(f"left out of the library, named unknown: {shares}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("protocol", nargs="*", choices=["simulator", "load", "cranfield", []],
                        help="default: all three")
    parser.add_argument("--one-severity", action="store_true", help="simulator: learn at severity 2 alone")
    parser.add_argument("--channels", default=",".join(CHANNELS),
                        help=f"simulator: the model's extra channels (default {','.join(CHANNELS)}; none: r and y alone)")
    parser.add_argument("--data", help="the cranfield-ema-20kg folder (default ../shared/data/...)")
    args = parser.parse_args()
    channels = [] if args.channels == "none" else [c for c in args.channels.split(",") if c]
    for protocol in args.protocol or ["simulator", "load", "cranfield"]:
        if protocol == "simulator":
            print(table(simulator(args.one_severity, channels), "simulator, spots in alarm"
                        + (" (learnt at severity 2)" if args.one_severity else " (learnt at severities 1-3)")
                        + f", channels {', '.join(channels) or 'none'}"))
        elif protocol == "load":
            print(table(load(), "simulator, learnt through the 10 kg model, named through the 40 kg model"))
        else:
            print(table(cranfield(args.data), "Cranfield 20 kg, faulty moves of runs 6-10 by kind"))
        print()


if __name__ == "__main__":
    main()
