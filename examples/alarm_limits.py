"""Which distance limit: the model's, against the exact normal-theory one.

The alarm's distance limit (docs/health.md, "Distance limit, out of
sample") is a one-sided normal tolerance bound on the log of the training
spots' leave-one-out squared distances. Were the health inputs
multivariate normal, the squared distance of a new healthy spot to n
training spots of k features would follow Hotelling's predictive law
exactly (no estimate of a tail, no confidence over training runs):

    D2 ~ k (n + 1)(n - 1) / (n (n - k)) F(k, n - k)

This script puts both limits, each for a probability alpha/2 on the
distance (the severity's limits as the model has them), to the two tests
the alarm must pass:

- **simulator**: a model fitted on each of 24 healthy runs (seeds 1-24),
  its false alarms over the 2400 spots of 20 healthy runs of other seeds
  (the target: at most alpha of them, for every training seed);
- **cranfield**: the protocol of ``examples/real_axis.py`` (fit on the
  normal moves of one half of the runs, the other half assessed), its
  false alarms on the 50 held-out normal moves and its detection.

    python examples/alarm_limits.py [simulator|cranfield ...] [--false-alarm-rate A ...] [--data DIR]

It needs SciPy (for the F quantile; ``pip install scipy``).
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

import numpy as np

import hsa

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from real_axis import DATA, FAULTS, HALVES, read  # noqa: E402

NOISE = 2e-4


def hotelling_limit(n: int, k: int, alpha: float) -> float:
    """The distance a new healthy spot exceeds with probability ``alpha``
    under normality (n training spots, k health features)."""
    from scipy import stats

    return float(np.sqrt(k * (n + 1) * (n - 1) / (n * (n - k)) * stats.f.ppf(1 - alpha, k, n - k)))


def distance(assessment: hsa.Assessment) -> np.ndarray:
    """Per spot, the distance D behind the health index (NaN without one)."""
    return np.linalg.norm(assessment.deviation, axis=1)


def alarms(model: hsa.Assessor, assessment: hsa.Assessment, limit: float | None) -> np.ndarray:
    """The model's alarm (``limit`` None), or its severity rules with the
    distance against ``limit``."""
    if limit is None:
        return assessment.alarm
    severity = assessment.severity
    outside = (severity > model.alarm_limit_) | (severity < model.severity_low_limit_)
    return outside | (distance(assessment) > limit)


def limits(training: hsa.Assessment, alpha: float) -> dict:
    """The model's distance limit (None: its own alarm) and Hotelling's for
    a model fitted on ``training`` (its own spots assessed, for n and k)."""
    n = int(np.isfinite(training.health).sum())
    k = training.deviation.shape[1]
    return {"model": None, "hotelling": hotelling_limit(n, k, alpha / 2.0)}


def simulator(alpha: float) -> None:
    healthy = hsa.simulate_many([dict(scenario="normal", noise_std=NOISE, seed=300 + i) for i in range(20)])
    counts = {"model": [], "hotelling": []}
    for seed in range(1, 25):
        run = hsa.simulate("normal", noise_std=NOISE, seed=seed)
        model = hsa.Assessor(false_alarm_rate=alpha).fit(run.r, run.y)
        limit = limits(model.assess(run.r, run.y), alpha)
        results = model.assess_many(healthy)
        for name, value in limit.items():
            counts[name].append(sum(int(alarms(model, r, value).sum()) for r in results))
    print(f"simulator, false_alarm_rate {alpha:g}: false alarms in 2400 healthy spots per training seed (1-24)")
    for name, c in counts.items():
        print(f"  {name:<10} total {sum(c):>3} of 57600 ({sum(c) / 57600:.2g}), most {max(c)}, "
              f"seeds above {alpha:g}: {sum(x > alpha * 2400 for x in c)}   {' '.join(map(str, c))}")


def cranfield(alpha: float, data: str) -> None:
    detected = {"model": {c: [] for c in FAULTS}, "hotelling": {c: [] for c in FAULTS}}
    false = {"model": 0, "hotelling": 0}
    for train, test in (HALVES, HALVES[::-1]):
        log = read(data, "normal", train, ["current"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", hsa.ShortTrainingWarning)
            model = hsa.Assessor(false_alarm_rate=alpha).fit(log)
        limit = limits(model.assess(log), alpha)
        normal = model.assess(read(data, "normal", test, ["current"]))
        for name, value in limit.items():
            false[name] += int(alarms(model, normal, value).sum())
        for condition in FAULTS:
            result = model.assess(read(data, condition, test, ["current"]))
            for name, value in limit.items():
                detected[name][condition].append(float(alarms(model, result, value).mean()))
    print(f"cranfield 20 kg, false_alarm_rate {alpha:g}: detection per condition")
    print(f"  {'limit':<10} {'false':>5} {'mean':>5}  " + " ".join(f"{c[:4] + c[-1]:>5}" for c in FAULTS))
    for name, per in detected.items():
        d = [float(np.mean(per[c])) for c in FAULTS]
        print(f"  {name:<10} {false[name]:>2}/50 {np.mean(d):>5.2f}  " + " ".join(f"{x:>5.2f}" for x in d))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("protocols", nargs="*", help="simulator, cranfield (default: both)")
    parser.add_argument("--false-alarm-rate", type=float, nargs="+", default=[1e-3])
    parser.add_argument("--data", default=DATA, help="the cranfield-ema-20kg folder")
    args = parser.parse_args()
    protocols = args.protocols or ["simulator", "cranfield"]
    if set(protocols) - {"simulator", "cranfield"}:
        parser.error(f"unknown protocol: {', '.join(sorted(set(protocols) - {'simulator', 'cranfield'}))}")
    for alpha in args.false_alarm_rate:
        if "simulator" in protocols:
            simulator(alpha)
        if "cranfield" in protocols:
            cranfield(alpha, args.data)


if __name__ == "__main__":
    main()
