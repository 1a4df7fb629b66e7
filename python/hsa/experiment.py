"""The paper's experiment (section 4): train on a normal run, assess the four
tests of Table 12, and write ``cv.csv``, ``fig6.png`` and ``report.md``.

Everything computed here is a call into the library; this module only
orchestrates runs, averages phases and writes files.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import hsa
from hsa._paths import writable_folder

DURATION = 600.0
TESTS = ("normal", "amplifier", "sensor", "leakage")

# Phases of each test as spot ranges [start, stop), with what the paper's
# section 4.3 reports for them (None: the paper gives no number).
PHASES: dict[str, list[tuple[str, int, int, float | None, str]]] = {
    "normal": [("whole run", 0, 120, 0.9, "about 0.9 throughout")],
    "amplifier": [
        ("before the fault", 0, 40, 0.9, "fluctuates around 0.9"),
        ("after Ka = 30 at 200 s", 40, 120, None, "abrupt drop at spot 40"),
    ],
    "sensor": [
        ("before the fault", 0, 40, 0.9, "about 0.9"),
        ("after Ks = 0.75 at 200 s", 40, 120, 0.7, "drops to 0.7"),
    ],
    "leakage": [
        ("before the first fault", 0, 30, 0.9, "about 0.9"),
        ("clearance 1.0 mm from 150 s", 30, 60, 0.6, "0.6"),
        ("clearance 1.1 mm from 300 s", 60, 90, 0.55, "about 0.55"),
        ("clearance 1.2 mm from 450 s", 90, 120, 0.4, "about 0.4"),
    ],
}
FAULT_SPOTS = {"normal": [], "amplifier": [40], "sensor": [40], "leakage": [30, 60, 90]}


@dataclass
class SeedPair:
    """One training run and the four assessed tests."""

    train_seed: int
    assessor: hsa.Assessor
    cv: dict[str, np.ndarray]
    md: dict[str, np.ndarray]
    residual_aic_order: int
    window_aic_orders: np.ndarray
    residual_rms: dict[str, np.ndarray]


@dataclass
class Reproduction:
    pairs: list[SeedPair] = field(default_factory=list)

    def cv(self, test: str) -> np.ndarray:
        """CV per spot, one row per seed pair."""
        return np.array([p.cv[test] for p in self.pairs])

    def phase_table(self) -> list[dict[str, Any]]:
        rows = []
        for test in TESTS:
            cv = self.cv(test)
            for name, start, stop, paper, paper_text in PHASES[test]:
                means = cv[:, start:stop].mean(axis=1)
                rms = np.array([p.residual_rms[test][start:stop].mean() for p in self.pairs])
                rows.append(
                    dict(
                        test=test,
                        phase=name,
                        spots=f"{start}-{stop - 1}",
                        mean=float(means.mean()),
                        spread=float(means.std(ddof=1)) if len(means) > 1 else None,
                        paper=paper,
                        paper_text=paper_text,
                        residual_rms=float(rms.mean()),
                    )
                )
        return rows


def _run_pair(index: int, noise: float) -> SeedPair:
    base = 100 * index + 1
    seeds = {"train": base, **{test: base + 1 + i for i, test in enumerate(TESTS)}}
    specs = [dict(scenario="normal" if name == "train" else name, duration=DURATION,
                  noise_std=noise, seed=seed) for name, seed in seeds.items()]
    # the five runs in parallel, the GIL released once
    runs = dict(zip(seeds, hsa.simulate_many(specs)))
    train = runs["train"]
    assessor = hsa.Assessor().fit(train.r, train.y)
    results = dict(zip(TESTS, assessor.assess_many([runs[test] for test in TESTS])))
    residual = assessor.training_.residual
    window = assessor.window
    orders = np.array(
        [
            hsa.aic_order(residual[i : i + window], max_order=10)
            for i in range(0, len(residual) - window + 1, window)
        ]
    )
    return SeedPair(
        train_seed=base,
        assessor=assessor,
        cv={t: results[t].cv for t in TESTS},
        md={t: results[t].md for t in TESTS},
        residual_aic_order=hsa.aic_order(residual, max_order=10),
        window_aic_orders=orders,
        residual_rms={t: _window_rms(results[t].residual, window) for t in TESTS},
    )


def _window_rms(signal: np.ndarray, window: int) -> np.ndarray:
    spots = len(signal) // window
    return np.sqrt(np.mean(signal[: spots * window].reshape(spots, window) ** 2, axis=1))


def reproduce(out: str | os.PathLike[str], seeds: int = 1, noise: float = 2e-4, progress: bool = True) -> Reproduction:
    """Runs the experiment for ``seeds`` seed pairs and writes the files into ``out``."""
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise hsa.ParameterError(f"seeds must be an integer of at least 1, got {seeds!r}")
    out = writable_folder(out)
    result = Reproduction()
    bar = _progress(seeds, progress)
    for i in range(seeds):
        result.pairs.append(_run_pair(i, noise))
        bar.update(1)
    bar.close()
    _write_csv(result, out / "cv.csv")
    _write_figure(result, out / "fig6.png")
    report = _report(result, noise)
    (out / "report.md").write_text(report, encoding="utf-8")
    return result


def _progress(total: int, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc="seed pairs", unit="pair", disable=not enabled)


def _write_csv(result: Reproduction, path: Path) -> None:
    spots = len(result.pairs[0].cv["normal"])
    window = result.pairs[0].assessor.window
    sample_time = result.pairs[0].assessor.sample_time
    columns = [np.arange(spots), np.arange(spots) * window * sample_time]
    columns += [result.cv(test).mean(axis=0) for test in TESTS]
    np.savetxt(
        path,
        np.column_stack(columns),
        delimiter=",",
        header="spot,time_s," + ",".join(TESTS),
        comments="",
        fmt=["%d", "%.1f"] + ["%.6f"] * len(TESTS),
    )


def _write_figure(result: Reproduction, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    titles = {
        "normal": "Test 1: normal",
        "amplifier": "Test 2: amplifier fault (Ka 50 -> 30 at 200 s)",
        "sensor": "Test 3: sensor fault (Ks 1 -> 0.75 at 200 s)",
        "leakage": "Test 4: leakage 1.0 / 1.1 / 1.2 mm at 150 / 300 / 450 s",
    }
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for ax, test in zip(axes, TESTS):
        cv = result.cv(test)
        spots = np.arange(cv.shape[1])
        ax.plot(spots, cv.mean(axis=0), "o-", ms=3, lw=1, color="tab:blue", label="CV")
        if len(cv) > 1:
            ax.fill_between(spots, cv.min(axis=0), cv.max(axis=0), color="tab:blue", alpha=0.2, label="seed range")
        for spot in FAULT_SPOTS[test]:
            ax.axvline(spot, color="tab:red", ls="--", lw=1)
        for _, start, stop, paper, _ in PHASES[test]:
            if paper is not None:
                ax.hlines(paper, start, stop - 1, color="gray", ls=":", lw=1.5)
        ax.set_ylim(0, 1.02)
        ax.set_ylabel("CV")
        ax.set_title(titles[test], fontsize=10, loc="left")
        ax.grid(alpha=0.3)
    axes[0].plot([], [], color="gray", ls=":", label="paper's reported level")
    axes[0].plot([], [], color="tab:red", ls="--", label="fault injected")
    axes[0].legend(loc="lower left", fontsize=8, ncol=4)
    axes[-1].set_xlabel("spot (5 s each)")
    fig.suptitle("Confidence value per spot (cf. the paper's Fig. 6)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(value: float | None) -> str:
    return "—" if value is None else f"{value:.3f}"


def _report(result: Reproduction, noise: float) -> str:
    rows = result.phase_table()
    n = len(result.pairs)
    spread_note = f" ± std over {n} seed pairs" if n > 1 else ""
    lines = [
        "# Reproduction of the paper's section 4",
        "",
        f"Training: a normal 600 s run, measurement noise {noise * 1e3:g} mm; tests: the four runs of"
        f" Table 12 with other noise seeds; {n} seed pair(s). Defaults of spec method.md, not tuned.",
        "",
        f"| test | phase | spots | mean CV{spread_note} | paper | residual RMS (mm) |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        mean = f"{row['mean']:.3f}" + (f" ± {row['spread']:.3f}" if row["spread"] is not None else "")
        lines.append(
            f"| {row['test']} | {row['phase']} | {row['spots']} | {mean} | {row['paper_text']} |"
            f" {row['residual_rms']:.3f} |"
        )
    lines += ["", "## The fitted models", ""]
    lines += [
        "| seed pair | observer neurons | observer final MSE (mm²) | threshold neurons |"
        " threshold final MSE (mm²) | shape a | AIC order, training residual | most common AIC order per window |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for p in result.pairs:
        obs, thr = p.assessor.observer_, p.assessor.threshold_net_
        counts = np.bincount(p.window_aic_orders)
        lines.append(
            f"| train seed {p.train_seed} | {len(obs.selected_)} | {obs.mse_history_[-1]:.4f} |"
            f" {len(thr.selected_)} | {thr.mse_history_[-1]:.5f} | {p.assessor.shape_:.4f} |"
            f" {p.residual_aic_order} | {int(np.argmax(counts))} ({counts.max()} of {len(p.window_aic_orders)}) |"
        )
    lines += ["", "## Where the result differs from the paper", ""]
    lines += _verdicts(rows)
    return "\n".join(lines) + "\n"


def _verdicts(rows: list[dict[str, Any]]) -> list[str]:
    out = []
    for row in rows:
        if row["paper"] is None:
            continue
        gap = row["mean"] - row["paper"]
        verdict = "agrees" if abs(gap) <= 0.1 else "differs"
        out.append(
            f"- {row['test']}, {row['phase']}: mean CV {row['mean']:.3f} against the paper's"
            f" {row['paper']:.2f} ({verdict}, {gap:+.3f})."
        )
    amp = [r for r in rows if r["test"] == "amplifier"]
    out.append(
        f"- amplifier: the CV goes from {amp[0]['mean']:.3f} before spot 40 to {amp[1]['mean']:.3f} after;"
        " the paper reports an abrupt drop without a level."
    )
    leak_rows = [r for r in rows if r["test"] == "leakage"][1:]
    leak = [r["mean"] for r in leak_rows]
    rms = [r["residual_rms"] for r in leak_rows]
    graded = leak[0] > leak[1] > leak[2]
    out.append(
        f"- leakage grading: phase means {leak[0]:.3f}, {leak[1]:.3f}, {leak[2]:.3f} for 1.0, 1.1, 1.2 mm; the"
        f" paper's 0.6 > 0.55 > 0.4 ordering {'holds' if graded else 'does not hold'} here."
    )
    if not graded:
        out.append(
            "  Why: the features are AR coefficients of each 5 s window, and AR coefficients describe a"
            " window's normalised autocorrelation, not its size. Scaling a window by any factor leaves"
            " phi unchanged. The larger clearances make the residual larger (mean window RMS"
            f" {rms[0]:.3f}, {rms[1]:.3f}, {rms[2]:.3f} mm for 1.0, 1.1, 1.2 mm) but barely change its"
            " shape, so the Mahalanobis distance, and with it the CV, cannot grade them. A feature that"
            " keeps the amplitude (the window's residual energy, or Burg's noise variance E_p, beside"
            " phi) would."
        )
    return out


def format_table(result: Reproduction) -> str:
    """The phase table as printed by ``hsa reproduce``."""
    lines = [f"{'test':<10} {'phase':<30} {'spots':<7} {'mean CV':>8}  paper"]
    for row in result.phase_table():
        mean = f"{row['mean']:.3f}" + (f"±{row['spread']:.3f}" if row["spread"] is not None else "")
        lines.append(f"{row['test']:<10} {row['phase']:<30} {row['spots']:<7} {mean:>8}  {row['paper_text']}")
    return "\n".join(lines)
