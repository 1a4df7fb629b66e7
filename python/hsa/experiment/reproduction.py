"""The reproduction: train on a normal run, assess the four tests of Table
12 (and the sweeps), per seed pair, and write the files."""

from __future__ import annotations

import io
import math
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import hsa
from hsa import _extras
from hsa._paths import writable_folder, write_file
from hsa.experiment.design import DURATION, FAULT_SPOTS, PHASES, TESTS
from hsa.experiment.figures import write_figure, write_health_figure
from hsa.experiment.report import markdown_report
from hsa.experiment.sweeps import Sweep, run_sweeps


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
    sweeps = run_sweeps(assessor, noise, seed=base + 10)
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
    if isinstance(noise, bool) or not isinstance(noise, (int, float)) or not (math.isfinite(noise) and noise >= 0):
        # before the folder is made: a bad request leaves nothing behind
        raise hsa.ParameterError(f"noise must be a standard deviation >= 0, m, got {noise!r}")
    out = writable_folder(out)
    result = Reproduction()
    bar = _extras.progress(seeds, "seed pairs", "pair", progress)
    for i in range(seeds):
        result.pairs.append(_run_pair(i, noise))
        bar.update(1)
    bar.close()
    _write_csv(result, out / "cv.csv")
    result.written.append("cv.csv")
    for name, write in (("fig6.png", write_figure), ("health.png", write_health_figure)):
        try:
            write(result, out / name)
        except _extras.MissingExtraError:
            note = f"{name} not written: install hsa[plot]"
            result.notes.append(note)
            warnings.warn(note, stacklevel=2)
        else:
            result.written.append(name)
    report = markdown_report(result, noise)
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


def format_table(result: Reproduction) -> str:
    """The phase table as printed by ``hsa reproduce``."""
    lines = [f"{'test':<10} {'phase':<30} {'spots':<7} {'mean CV':>8}  paper"]
    for row in result.phase_table():
        mean = f"{row['mean']:.3f}" + (f"±{row['spread']:.3f}" if row["spread"] is not None else "")
        lines.append(f"{row['test']:<10} {row['phase']:<30} {row['spots']:<7} {mean:>8}  {row['paper_text']}")
    return "\n".join(lines)
