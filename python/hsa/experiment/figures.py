"""The reproduction's figures: ``fig6.png`` (the CV per spot, cf. the
paper's Fig. 6) and ``health.png`` (severity, health and alarms)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hsa import _extras
from hsa._paths import save_figure
from hsa.experiment.design import FAULT_SPOTS, PHASES, TESTS

if TYPE_CHECKING:
    from hsa.experiment.reproduction import Reproduction


def write_figure(result: "Reproduction", path: Path) -> None:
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


def write_health_figure(result: "Reproduction", path: Path) -> None:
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
