"""``report.md``: the reproduction's phase table against the paper's levels,
the fitted models, where the result differs, and the health section."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

import hsa
from hsa.experiment.design import TESTS
from hsa.experiment.sweeps import SWEEP_DURATION, SWEEPS

if TYPE_CHECKING:
    from hsa.experiment.reproduction import Reproduction


def markdown_report(result: "Reproduction", noise: float) -> str:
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


def _health_report(result: "Reproduction", rows: list[dict[str, Any]]) -> list[str]:
    """The section on severity, health and alarms (beyond the paper)."""
    n = len(result.pairs)
    over = f", mean over {n} seed pairs" if n > 1 else ""
    lines = [
        "",
        "## Beyond the paper: severity, health and alarms",
        "",
        "Severity: 10 log10 of the residual's power over the adaptive threshold's in a spot's window"
        " (dB; 0 dB: the residual's RMS is the threshold's). Health: the Mahalanobis distance of the"
        " residual's AR model (Fisher's z of its reflection coefficients, less the threshold's) and the"
        " severity to the training spots, mapped into [0, 1] so that the"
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
