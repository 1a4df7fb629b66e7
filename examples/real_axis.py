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
                                 [--no-synchronous] [--plot FILE]

Every move is the same trapezoid, so the model measures each move's
residuals against the healthy moves' synchronous average (docs/health.md);
``--no-synchronous`` fits without it.

``--plot`` draws what limits the detection: per condition, the detection
at the model's limit, and the best any limit on the health index could
give at 1 false alarm in the 50 held-out normal moves (set with
hindsight, on those moves), beside the same for the plain current RMS
per move; and the health of the held-out normal moves against the two
faults closest to them.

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
    """The moves of ``runs`` of one condition as a cyclic log (the position
    is the set point less the logged position error, mm)."""
    import pandas

    frame = pandas.read_csv(os.path.join(data_dir, f"{condition}.csv"))
    return hsa.read_log(frame[frame["run"].isin(runs)], t="time", r="set_point", error="position_error",
                        units="mm", cycle="group", aux=aux)


def auc(healthy: np.ndarray, faulty: np.ndarray) -> float:
    """P(a faulty move's health < a healthy move's), ties counted half."""
    less = (faulty[:, None] < healthy[None, :]).mean()
    ties = (faulty[:, None] == healthy[None, :]).mean()
    return float(less + 0.5 * ties)


def protocol(data_dir: str = DATA, aux: list[str] | None = None, false_alarm_rate: float = 1e-3,
             synchronous: bool = True) -> dict:
    """Both halves of the protocol: per condition the detection and the
    health AUC (each the mean over the two halves), and the false alarms
    on the held-out normal moves (over both halves)."""
    aux = ["current"] if aux is None else aux
    detection = {c: [] for c in FAULTS}
    area = {c: [] for c in FAULTS}
    health = {c: [] for c in ["normal"] + FAULTS}
    false_alarms, normal_moves, fit_seconds = 0, 0, []
    for train, test in (HALVES, HALVES[::-1]):
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", hsa.ShortTrainingWarning)  # 25 moves: as the protocol says
            model = hsa.Assessor(false_alarm_rate=false_alarm_rate, synchronous=synchronous).fit(
                read(data_dir, "normal", train, aux))
        fit_seconds.append(time.perf_counter() - start)
        normal = model.assess(read(data_dir, "normal", test, aux))
        false_alarms += int(normal.alarm.sum())
        normal_moves += len(normal)
        health["normal"].append(normal.health)
        for condition in FAULTS:
            result = model.assess(read(data_dir, condition, test, aux))
            detection[condition].append(float(result.alarm.mean()))
            area[condition].append(auc(normal.health, result.health))
            health[condition].append(result.health)
    return {
        "detection": {c: float(np.mean(v)) for c, v in detection.items()},
        "auc": {c: float(np.mean(v)) for c, v in area.items()},
        "false_alarms": false_alarms,
        "normal_moves": normal_moves,
        "fit_seconds": fit_seconds,
        "health": {c: np.concatenate(v) for c, v in health.items()},
        "health_limit": model.health_limit_,
    }


def best_detection(normal: np.ndarray, faulty: np.ndarray, false_alarms: int = 1) -> float:
    """The detection of the best limit with at most ``false_alarms`` of the
    ``normal`` values beyond it (faults low): an upper bound for any limit
    set from training data alone."""
    limit = np.sort(normal)[false_alarms]
    return float((faulty < limit).mean())


def current_rms(data_dir: str, condition: str) -> np.ndarray:
    """The motor current's RMS per move, runs 1-10 (a plain statistic)."""
    import pandas

    frame = pandas.read_csv(os.path.join(data_dir, f"{condition}.csv"))
    return frame.groupby("group", sort=True)["current"].apply(lambda c: float(np.sqrt(np.mean(c**2)))).to_numpy()


def plot(result: dict, data_dir: str, path: str) -> None:
    """What limits the detection (the module's docstring), written to ``path``."""
    from hsa import _extras

    plt = _extras.pyplot()
    normal_rms = current_rms(data_dir, "normal")
    centre, spread = np.median(normal_rms), np.std(normal_rms, ddof=1)
    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [2.2, 1]})
    x = np.arange(len(FAULTS))
    at_limit = [result["detection"][c] for c in FAULTS]
    best = [best_detection(result["health"]["normal"], result["health"][c]) for c in FAULTS]
    plain = [best_detection(-np.abs(normal_rms - centre) / spread,
                            -np.abs(current_rms(data_dir, c) - centre) / spread) for c in FAULTS]
    left.bar(x - 0.27, at_limit, 0.27, label="hsa alarm (false_alarm_rate 1e-3)")
    left.bar(x, best, 0.27, label="best limit on health, 1 false alarm in 50 (hindsight)")
    left.bar(x + 0.27, plain, 0.27, label="best limit on current RMS, 1 in 50 (hindsight)")
    left.axhline(0.9, color="k", ls="--", lw=1)
    left.axhline(0.5, color="k", ls=":", lw=1)
    left.set_xticks(x, [c.replace("lackLubrication", "lackLub") for c in FAULTS], rotation=45, ha="right")
    left.set_ylabel("share of the condition's moves detected")
    left.set_ylim(0, 1.32)
    left.legend(loc="upper center", fontsize=8, ncol=2)
    left.set_title("Cranfield 20 kg: detection, and the most any limit could give")
    bins = np.linspace(0.55, 1.0, 31)
    for condition, colour in (("normal", "tab:green"), ("spalling1", "tab:red"), ("spalling5", "tab:purple")):
        right.hist(result["health"][condition], bins=bins, alpha=0.5, color=colour,
                   label=f"{condition} (runs of the held-out halves)")
    right.axvline(result["health_limit"], color="k", ls="--", lw=1, label="alarm limit (second half's model)")
    right.set_xlabel("health")
    right.set_ylabel("moves")
    right.legend(fontsize=8)
    right.set_title("held-out normal moves, closest faults")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def table(result: dict) -> str:
    # the most any limit on health could detect at 1 false alarm in the 50
    # held-out normal moves, set with hindsight on them (an upper bound)
    best = {c: best_detection(result["health"]["normal"], result["health"][c]) for c in FAULTS}
    lines = [f"{'condition':<18} {'detection':>9} {'health AUC':>10} {'best at 1/50':>12}"]
    for c in FAULTS:
        lines.append(f"{c:<18} {result['detection'][c]:>9.2f} {result['auc'][c]:>10.3f} {best[c]:>12.2f}")
    lines.append(f"{'mean':<18} {np.mean(list(result['detection'].values())):>9.2f} "
                 f"{np.mean(list(result['auc'].values())):>10.3f} {np.mean(list(best.values())):>12.2f}")
    lines.append(f"false alarms on held-out normal moves: {result['false_alarms']} of {result['normal_moves']}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", nargs="?", default=DATA, help="the cranfield-ema-20kg folder")
    parser.add_argument("--aux", default="current", help="extra channels, comma-separated, or 'none'")
    parser.add_argument("--false-alarm-rate", type=float, default=1e-3)
    parser.add_argument("--no-synchronous", action="store_true",
                        help="fit without the synchronous average of the moves")
    parser.add_argument("--plot", metavar="FILE", help="draw what limits the detection (needs hsa[plot])")
    args = parser.parse_args()
    aux = [] if args.aux == "none" else args.aux.split(",")
    result = protocol(args.data, aux, args.false_alarm_rate, synchronous=not args.no_synchronous)
    print(f"extra channels: {', '.join(aux) or 'none'}; false_alarm_rate {args.false_alarm_rate:g}; "
          f"synchronous average {'off' if args.no_synchronous else 'on'}; "
          f"fit {', '.join(f'{s:.2f}' for s in result['fit_seconds'])} s")
    print(table(result))
    if args.plot:
        plot(result, args.data, args.plot)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
