"""The paper's experiment (section 4): train on a normal run, assess the four
tests of Table 12, and write ``cv.csv``, ``fig6.png`` and ``report.md``;
beyond the paper, ``health.png`` (severity, health and alarms of the four
tests) and a severity sweep of each fault type in the report.

Everything computed here is a call into the library; this module only
orchestrates runs, averages phases and writes files.
"""

from __future__ import annotations

import io
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import hsa
from hsa import _extras
from hsa._paths import save_figure, writable_folder, write_file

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

# The severity sweeps: for each fault type, eight sizes from none to beyond
# the paper's, each a run of SWEEP_DURATION s with the fault from the start.
# The first clearance is the plant's normal one.
SWEEP_DURATION = 300.0
SWEEPS: dict[str, tuple[str, list[float], float]] = {
    "clearance": ("clearance (mm)", [float(hsa.PlantParams().clearance)]
                  + [c * 1e-3 for c in (0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4)], 1e3),
    "amplifier_gain": ("Ka (mA/m)", list(np.linspace(50.0, 25.0, 8)), 1.0),
    "sensor_gain": ("Ks", list(np.linspace(1.0, 0.75, 8)), 1.0),
}


@dataclass
class Sweep:
    """One fault type's sweep under one assessor: per size, the mean
    severity, mean health, fraction of spots in alarm and first alarmed
    spot (None: no alarm)."""

    severity: np.ndarray
    health: np.ndarray
    alarm_fraction: np.ndarray
    first_alarm: list[int | None]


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
    severity: dict[str, np.ndarray]
    health: dict[str, np.ndarray]
    alarm: dict[str, np.ndarray]
    sweeps: dict[str, Sweep]


@dataclass
class Reproduction:
    pairs: list[SeedPair] = field(default_factory=list)
    # the files written into the output folder, and a line for each one
    # left out (a figure without matplotlib)
    written: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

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
                phase = slice(start, stop)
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
                        severity=[_mean_se(p.severity[test][phase]) for p in self.pairs],
                        health=[_mean_se(p.health[test][phase]) for p in self.pairs],
                        alarms=sum(int(p.alarm[test][phase].sum()) for p in self.pairs),
                        spots_total=(stop - start) * len(self.pairs),
                    )
                )
        return rows

    def detection_delays(self, test: str) -> list[int | None]:
        """Per seed pair, spots from the test's first fault to its first
        alarm at or after it (None: never in alarm)."""
        onset = FAULT_SPOTS[test][0]
        delays: list[int | None] = []
        for p in self.pairs:
            alarmed = np.flatnonzero(p.alarm[test][onset:])
            delays.append(int(alarmed[0]) if alarmed.size else None)
        return delays

    def healthy_alarms(self) -> tuple[int, int]:
        """Alarms and spots over every healthy stretch: the normal test and
        the faulty tests before their first fault, first spots included."""
        alarms = spots = 0
        for p in self.pairs:
            for test in TESTS:
                healthy = p.alarm[test][: (FAULT_SPOTS[test] or [len(p.alarm[test])])[0]]
                alarms += int(healthy.sum())
                spots += len(healthy)
        return alarms, spots


def _mean_se(values: np.ndarray) -> tuple[float, float]:
    """Mean and standard error of a phase's spot values."""
    return float(values.mean()), float(values.std(ddof=1) / np.sqrt(len(values)))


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
    sweeps = _run_sweeps(assessor, noise, seed=base + 10)
    residual = assessor.training_.residual
    window = assessor.window_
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
        severity={t: results[t].severity for t in TESTS},
        health={t: results[t].health for t in TESTS},
        alarm={t: results[t].alarm for t in TESTS},
        sweeps=sweeps,
    )


def _run_sweeps(assessor: hsa.Assessor, noise: float, seed: int) -> dict[str, Sweep]:
    """Every sweep under one assessor; one noise seed for all sizes, so that
    a sweep's steps are the fault's and not the noise's."""
    specs = [
        dict(duration=SWEEP_DURATION, noise_std=noise, seed=seed, faults=[hsa.Fault(time=0.0, **{name: size})])
        for name, (_, sizes, _) in SWEEPS.items()
        for size in sizes
    ]
    results = iter(assessor.assess_many(hsa.simulate_many(specs)))
    sweeps = {}
    for name, (_, sizes, _) in SWEEPS.items():
        runs = [next(results) for _ in sizes]
        first = [np.flatnonzero(a.alarm) for a in runs]
        sweeps[name] = Sweep(
            severity=np.array([a.severity.mean() for a in runs]),
            health=np.array([a.health.mean() for a in runs]),
            alarm_fraction=np.array([a.alarm.mean() for a in runs]),
            first_alarm=[int(f[0]) if f.size else None for f in first],
        )
    return sweeps


def _window_rms(signal: np.ndarray, window: int) -> np.ndarray:
    spots = len(signal) // window
    return np.sqrt(np.mean(signal[: spots * window].reshape(spots, window) ** 2, axis=1))


def reproduce(out: str | os.PathLike[str], seeds: int = 1, noise: float = 2e-4, progress: bool = True) -> Reproduction:
    """Runs the paper's experiment and writes its files into ``out``.

    Parameters
    ----------
    out
        Output folder (made if needed; checked writable before any work).
    seeds
        Number of seed pairs (training and test noise seeds), default 1.
    noise
        Measurement noise standard deviation on y, m (default 2e-4).
    progress
        A progress bar on stderr (tqdm's if installed, else plain lines).

    Returns
    -------
    Reproduction
        The per-pair results; ``written`` lists the files written
        (``cv.csv``, ``fig6.png``, ``health.png``, ``report.md``) and
        ``notes`` the ones left out (the figures without matplotlib, each
        also a UserWarning).

    Raises
    ------
    hsa.ParameterError
        A bad ``seeds``.
    hsa.FileError
        ``out`` cannot be written.

    Example
    -------
    >>> hsa.reproduce("results")          # doctest: +SKIP  (about a minute)
    """
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise hsa.ParameterError(f"seeds must be an integer of at least 1, got {seeds!r}")
    out = writable_folder(out)
    result = Reproduction()
    bar = _extras.progress(seeds, "seed pairs", "pair", progress)
    for i in range(seeds):
        result.pairs.append(_run_pair(i, noise))
        bar.update(1)
    bar.close()
    _write_csv(result, out / "cv.csv")
    result.written.append("cv.csv")
    for name, write in (("fig6.png", _write_figure), ("health.png", _write_health_figure)):
        try:
            write(result, out / name)
        except _extras.MissingExtraError:
            note = f"{name} not written: install hsa[plot]"
            result.notes.append(note)
            warnings.warn(note, stacklevel=2)
        else:
            result.written.append(name)
    report = _report(result, noise)
    write_file(out / "report.md", report)
    result.written.append("report.md")
    return result


def _write_csv(result: Reproduction, path: Path) -> None:
    spots = len(result.pairs[0].cv["normal"])
    window = result.pairs[0].assessor.window_
    sample_time = result.pairs[0].assessor.sample_time_
    columns = [np.arange(spots), np.arange(spots) * window * sample_time]
    columns += [result.cv(test).mean(axis=0) for test in TESTS]
    text = io.StringIO()
    np.savetxt(
        text,
        np.column_stack(columns),
        delimiter=",",
        header="spot,time_s," + ",".join(TESTS),
        comments="",
        fmt=["%d", "%.1f"] + ["%.6f"] * len(TESTS),
    )
    write_file(path, text.getvalue())


def _write_figure(result: Reproduction, path: Path) -> None:
    plt = _extras.pyplot()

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
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def _write_health_figure(result: Reproduction, path: Path) -> None:
    plt = _extras.pyplot()

    pair = result.pairs[0]
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    legend: tuple[list[Any], list[str]] = ([], [])
    for ax, test in zip(axes, TESTS):
        severity, health, alarm = pair.severity[test], pair.health[test], pair.alarm[test]
        spots = np.arange(len(severity))
        ax.plot(spots, severity, "-", lw=1, color="tab:purple", label="severity (dB)")
        ax.plot(spots[alarm], severity[alarm], "v", ms=4, color="tab:red", label="alarm")
        ax.axhline(pair.assessor.alarm_limit_, color="tab:red", ls=":", lw=1, label="severity alarm limits")
        ax.axhline(pair.assessor.severity_low_limit_, color="tab:red", ls=":", lw=1)
        for spot in FAULT_SPOTS[test]:
            ax.axvline(spot, color="tab:red", ls="--", lw=1)
        ax.set_ylabel("severity (dB)")
        ax.set_ylim(-12, 32)
        ax.set_title(f"{test}: train seed {pair.train_seed}", fontsize=10, loc="left")
        ax.grid(alpha=0.3)
        twin = ax.twinx()
        twin.plot(spots, health, "-", lw=1, color="tab:green", label="health")
        twin.set_ylim(0, 1.02)
        twin.set_ylabel("health")
        if not legend[0]:
            for handles_labels in (ax.get_legend_handles_labels(), twin.get_legend_handles_labels()):
                legend[0].extend(handles_labels[0])
                legend[1].extend(handles_labels[1])
    axes[0].legend(*legend, loc="center left", fontsize=8, ncol=4)
    axes[-1].set_xlabel("spot (5 s each)")
    fig.suptitle("Severity, health and alarms per spot (beyond the paper)")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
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
        f" Table 12 with other noise seeds; {n} seed pair(s). Defaults of docs/method.md, not tuned.",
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
    lines += _health_report(result, rows)
    return "\n".join(lines) + "\n"


def _health_report(result: Reproduction, rows: list[dict[str, Any]]) -> list[str]:
    """The section on severity, health and alarms (beyond the paper)."""
    n = len(result.pairs)
    over = f", mean over {n} seed pairs" if n > 1 else ""
    lines = [
        "",
        "## Beyond the paper: severity, health and alarms",
        "",
        "Severity: 10 log10 of the residual's power over the adaptive threshold's in a spot's window"
        " (dB; 0 dB: the residual's RMS is the threshold's). Health: the Mahalanobis distance of the"
        " paper's features and the severity to the training spots, mapped into [0, 1] so that the"
        " median training spot has 0.9. Alarm: health below, or severity outside, the limits set from"
        " the training spots (the distance's out of sample, by leave-one-out) for a false-alarm"
        " probability per spot of at most the `false_alarm_rate` setting (1e-3)."
        + (" Figure: `health.png`." if "health.png" in result.written else ""),
        "",
        f"| test | phase | spots | mean severity (dB) ± SE{over} | mean health ± SE{over} | spots in alarm |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        severity = np.mean(row["severity"], axis=0)
        health = np.mean(row["health"], axis=0)
        lines.append(
            f"| {row['test']} | {row['phase']} | {row['spots']} | {severity[0]:.2f} ± {severity[1]:.2f} |"
            f" {health[0]:.3f} ± {health[1]:.4f} | {row['alarms']} of {row['spots_total']} |"
        )
    leakage = [row for row in rows if row["test"] == "leakage"][1:]
    lines += ["", "Leakage grading, per seed pair (each step of 1.0 → 1.1 → 1.2 mm in standard errors of"
              " the phase means, the smaller of the two steps):", ""]
    for i, pair in enumerate(result.pairs):
        notes = []
        for what in ("severity", "health"):
            (m1, s1), (m2, s2), (m3, s3) = (row[what][i] for row in leakage)
            sign = 1 if what == "severity" else -1
            steps = [sign * (m2 - m1) / np.hypot(s1, s2), sign * (m3 - m2) / np.hypot(s2, s3)]
            notes.append(f"{what} {m1:.3g} → {m2:.3g} → {m3:.3g} (smallest step {min(steps):.1f} SE)")
        lines.append(f"- train seed {pair.train_seed}: " + "; ".join(notes) + ".")
    alarms, spots = result.healthy_alarms()
    lines += [
        "",
        f"False alarms: {alarms} in {spots} healthy spots ({1000 * alarms / spots:.2f} per 1000; the normal"
        " test and the faulty tests before their fault, first spots included).",
        "",
        "Detection delay, spots from the fault's onset to the first alarm, per seed pair:",
        "",
    ]
    for test in TESTS[1:]:
        delays = ", ".join("never" if d is None else str(d) for d in result.detection_delays(test))
        lines.append(f"- {test}: {delays}")
    lines += [
        "",
        f"### Severity sweeps ({SWEEP_DURATION:g} s runs, the fault from the start{over})",
        "",
        "Monotonicity is |#increases − #decreases| / (n − 1) over the eight sizes (1: strictly"
        " monotone), the lowest over the seed pairs.",
    ]
    for name, (label, sizes, unit) in SWEEPS.items():
        sweeps = [pair.sweeps[name] for pair in result.pairs]
        severity = np.mean([s.severity for s in sweeps], axis=0)
        health = np.mean([s.health for s in sweeps], axis=0)
        fraction = np.mean([s.alarm_fraction for s in sweeps], axis=0)
        mono_severity = min(hsa.monotonicity(s.severity) for s in sweeps)
        mono_health = min(hsa.monotonicity(s.health) for s in sweeps)
        lines += [
            "",
            f"| {label} | mean severity (dB) | mean health | fraction of spots in alarm | first alarmed spot |",
            "|---|---|---|---|---|",
        ]
        for k, size in enumerate(sizes):
            first = [s.first_alarm[k] for s in sweeps]
            first_text = "none" if all(f is None for f in first) else ", ".join(
                "–" if f is None else str(f) for f in first)
            lines.append(
                f"| {size * unit:.4g} | {severity[k]:.2f} | {health[k]:.3f} | {fraction[k]:.3f} | {first_text} |"
            )
        lines += ["", f"Monotonicity: severity {mono_severity:.2f}, health {mono_health:.2f}."]
    return lines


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
