"""A leak that grows every day, recorded in a history, and the forecast of
when its median health reaches 0.35, made each day from the runs so far.

The model is fitted on a healthy run; then one short run a day (60 s) with
the piston's clearance rising steadily from 0.2 mm (0.005 mm a day: the
median health reaches 0.35 near 0.83 mm, about day 127). The truth is the
first day whose median health is at or below the limit. From the middle of
the life on, each day's forecast is scored by the alpha-lambda rule
(alpha = 0.3, at least one day: the runs' spacing) and by whether its
interval holds the true day.

With ``--calibrate N``, N more leaks (other seeds) are recorded in the same
history first, and the interval is taken at the levels learned from their
forecasts (``History.forecast(..., calibrate=True)``).

    python examples/prognosis.py [--plot prognosis.png] [--days 150] [--rate 0.005] [--seed 1] [--calibrate 4]
"""

from __future__ import annotations

import argparse
import os
import tempfile

import numpy as np

import hsa

DAY = 86400.0
START = 1.8e9  # the first run's time, epoch s


def growing_leak(days: int, rate_mm: float = 0.005, seed: int = 1, history: hsa.History | None = None,
                 axis: str = "leak") -> tuple[hsa.History, np.ndarray]:
    """A history (new unless given) with one axis that has one 60 s run a
    day, the clearance rising from 0.2 mm by ``rate_mm`` a day, and the
    median health of each day (the model fitted on a healthy run of
    ``seed``, the days' noise seeded from it)."""
    train = hsa.simulate("normal", duration=600, noise_std=1e-5, seed=seed)
    model = hsa.Assessor().fit(train.r, train.y)
    specs = [dict(duration=60, noise_std=1e-5, seed=1000 * seed + d,
                  params=hsa.PlantParams(clearance=(0.2 + rate_mm * d) * 1e-3)) for d in range(days)]
    runs = hsa.simulate_many(specs)
    if history is None:
        history = hsa.History(os.path.join(tempfile.mkdtemp(), "leak.db"))
    assessments = [model.assess(run.r, run.y) for run in runs]
    history.record_many([(axis, a, START + d * DAY) for d, a in enumerate(assessments)])
    return history, np.array([np.median(a.health) for a in assessments])


def score(history: hsa.History, health: np.ndarray, alpha: float = 0.3, limit: float = 0.35,
          calibrate: bool = False) -> dict:
    """Each day's forecast of the axis "leak" from the middle of life on,
    against the truth; with ``calibrate``, the interval at the levels
    learned from the history's other axes."""
    if not (health <= limit).any():
        raise SystemExit(f"the median health stays above {limit} for the {len(health)} days simulated "
                         f"(lowest {health.min():.3f}): simulate more days (--days) or a faster leak (--rate)")
    true_day = int(np.argmax(health <= limit))
    trend = history.trend("leak")
    interval = {"calibration": history.calibration(limit, excluding="leak")} if calibrate else {}
    rows = []
    for day in range(true_day // 2, true_day):
        f = hsa.forecast(trend["at"].to_numpy()[: day + 1], trend["health_median"].to_numpy()[: day + 1],
                         limit=limit, **interval)
        remaining = true_day - day
        # the forecast and its interval in days from today (None: not heading there, or open)
        predicted, low, high = (None if v is None else (v - START) / DAY - day for v in (f.time, f.low, f.high))
        hit = predicted is not None and abs(predicted - remaining) <= max(alpha * remaining, 1.0)
        inside = low is not None and low <= remaining and (high is None or remaining <= high)
        rows.append((day, remaining, predicted, hit, inside, low, high))
    levels = interval["calibration"].levels if calibrate else (0.05, 0.95)
    return {"true_day": true_day, "rows": rows, "levels": levels,
            "accuracy": float(np.mean([r[3] for r in rows])), "coverage": float(np.mean([r[4] for r in rows]))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--days", type=int, default=150, help="days simulated (past the limit)")
    parser.add_argument("--rate", type=float, default=0.005, help="clearance growth, mm a day")
    parser.add_argument("--seed", type=int, default=1, help="the healthy training run's seed")
    parser.add_argument("--plot", metavar="PNG")
    parser.add_argument("--calibrate", type=int, default=0, metavar="N",
                        help="first record N more leaks (seeds after --seed) and calibrate the interval on them")
    args = parser.parse_args()
    history = None
    for other in range(args.calibrate):
        history, _ = growing_leak(args.days, args.rate, args.seed + 1 + other, history, axis=f"leak {other + 2}")
    history, health = growing_leak(args.days, args.rate, args.seed, history)
    result = score(history, health, calibrate=args.calibrate > 0)
    print(f"median health reaches 0.35 on day {result['true_day']}")
    print(f"{'day':>4} {'true RUL':>8} {'forecast':>8} {'90 % interval':>15}  within 30 %  interval holds")
    for day, remaining, predicted, hit, inside, low, high in result["rows"]:
        shown, low_shown, high_shown = ("-" if v is None else f"{v:.1f}" for v in (predicted, low, high))
        print(f"{day:>4} {remaining:>8} {shown:>8} {low_shown + '..' + high_shown:>15}  {'yes' if hit else 'no':>11}  "
              f"{'yes' if inside else 'no':>14}")
    low, high = result["levels"]
    print(f"alpha-lambda accuracy (alpha 0.3) from mid-life: {result['accuracy']:.2f}; "
          f"90 % interval (at P = {low:.3f} and {high:.3f}) holds the truth on {result['coverage']:.2f} of the days")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4))
        rows = result["rows"]
        ax.plot([r[0] for r in rows], [r[1] for r in rows], "k-", label="true remaining life")
        ax.fill_between([r[0] for r in rows], [0.7 * r[1] for r in rows], [1.3 * r[1] for r in rows],
                        color="k", alpha=0.1, label="alpha = 0.3")
        days = [r[0] for r in rows]
        ax.fill_between(days, [np.nan if r[5] is None else r[5] for r in rows],
                        [np.nan if r[6] is None else r[6] for r in rows], color="tab:red", alpha=0.15,
                        label="90 % interval")
        ax.plot(days, [np.nan if r[2] is None else r[2] for r in rows], "o", color="tab:red", ms=4, label="forecast")
        ax.set_xlabel("day")
        ax.set_ylabel("remaining days to health 0.35")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=100)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
