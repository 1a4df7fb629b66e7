"""The result of assessing a run: one frozen dataclass of NumPy arrays.

The Rust core computes every field; ``hsa._core`` hands them over as a dict
(the one place in the binding that lists them) and this class only names
them, so a new output is one line here and one there. It pickles as a
dataclass.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from hsa import _extras


#: The per-spot outputs as columns, in order (``Assessment.spot_columns``).
SPOT_COLUMNS = ("spot", "cycle", "time_s", "status", "md", "cv", "severity_db", "health", "alarm", "bad_samples")


@dataclass(frozen=True, eq=False)
class Assessment:
    """The assessment of one run: per sample (``residual``, ``threshold``)
    and per spot of ``window`` samples (everything else).

    Spots whose ``status`` is not ``"assessed"`` have NaN features, ``md``,
    ``cv``, ``contributions``, ``severity`` and ``health`` and no alarm: ``"invalid"`` spots held non-finite samples
    (counted in ``bad_samples``; their residual and threshold are NaN too)
    and the spot after one starts clean, as at the start of a run;
    ``"degenerate"`` spots had a window where Burg's recursion breaks down;
    ``"standing"`` spots are where the axis stood still (the command
    constant, the position only noise: nothing to assess); ``"unmatched"``
    spots are cycles that are not the training move of a model with a
    synchronous average (another length or command; their residuals stay
    the observer's).
    """

    #: y(k) - yhat(k), the observer's residual (Eq. 6), in output units
    #: (mm with the default ``output_scale``), one per sample.
    residual: np.ndarray
    #: The adaptive threshold (Eq. 7), output units, one per sample.
    threshold: np.ndarray
    #: Per spot, phi(residual window) - phi(threshold window): the AR
    #: coefficient differences (spots x order).
    features: np.ndarray
    #: Per spot, the scaled Mahalanobis distance to the training spots (Eq. 14).
    md: np.ndarray
    #: Per spot, the paper's confidence value in [0, 1] (Eq. 17).
    cv: np.ndarray
    #: Per spot, the time of its first sample, s.
    spot_time: np.ndarray
    #: Per spot and feature, the feature's term of the MD; a row sums to md.
    contributions: np.ndarray
    #: Per spot, "assessed", "invalid", "degenerate", "standing" or "unmatched".
    status: np.ndarray
    #: Per spot, the number of non-finite samples.
    bad_samples: np.ndarray
    #: Per spot, the severity in dB: 10 log10 of the residual's power over
    #: the threshold's in the spot's window (0 dB: the residual's RMS is the
    #: threshold's; a healthy axis sits near -4 dB). Grows with the size of
    #: a fault, where the CV (Eq. 17) only tells normal from not.
    severity: np.ndarray
    #: Per spot, the health index in [0, 1] (the median training spot 0.9,
    #: 1/2 nine times as far from the training spots), from the paper's
    #: features and the severity. None for a model file of version 1.
    health: np.ndarray | None
    #: Per spot, True when the health is below its limit or the severity
    #: outside its range, the limits set for the model's
    #: ``false_alarm_rate`` (docs/health.md; a version-2 model: the severity
    #: above its limit alone). None for a model file of version 1.
    alarm: np.ndarray | None
    #: Per spot, the deviation of its health input from the training spots
    #: (spots x health features: the paper's, the severity, each channel's),
    #: standardised and whitened (docs/diagnosis.md): its length is the
    #: distance behind the health index, its direction names the fault
    #: (``hsa.Diagnoser``). NaN for a spot without health; None for a model
    #: file of version 1.
    deviation: np.ndarray | None
    #: Samples after the last whole spot, too few for a spot and not
    #: assessed (a log that is not a multiple of ``window`` samples).
    tail_samples: int
    #: Per spot, the id of its cycle (a cyclic log's cycle column; 0 for a
    #: plain run).
    cycle: np.ndarray
    #: Each extra channel's residual by name, one per sample (in units of
    #: the channel's training standard deviation).
    channel_residuals: dict
    #: The names of the columns of ``features`` and ``contributions``.
    feature_names: tuple
    #: The names of the columns of ``deviation``, the health features: z1 ..
    #: zp (Fisher's z of the reflection coefficients; phi1 .. phip for a
    #: model file before version 5), severity, each channel's.
    health_feature_names: tuple = ()

    def __len__(self) -> int:
        return len(self.cv)

    @property
    def cyclic(self) -> bool:
        """Whether the spots come from several cycles (time restarts at
        each, so a spot is placed by its cycle and its time)."""
        return len(np.unique(self.cycle)) > 1

    def __repr__(self) -> str:
        assessed = self.status == "assessed"
        summary = f"{len(self)} spot{'' if len(self) == 1 else 's'}"
        if assessed.any():
            cv = self.cv[assessed]
            summary += f", CV mean {float(cv.mean()):.3f} min {float(cv.min()):.3f}"
            if self.health is not None:
                health = self.health[np.isfinite(self.health)]
                if health.size:
                    summary += f", health min {float(health.min()):.3f}"
            if self.alarm is not None:
                summary += f", {int(self.alarm.sum())} in alarm"
        other = len(self) - int(assessed.sum())
        if other:
            summary += f", {other} not assessed ({self.not_assessed_text()})"
        if self.tail_samples:
            summary += f", {self.tail_text()}"
        return f"Assessment({summary})"

    def tail_text(self) -> str:
        """The samples too few for a spot, in words: after the last whole
        spot of the log, or of each cycle when spots are windows within
        cycles."""
        if self.cyclic:
            return f"{self.tail_samples} samples at cycles' ends less than a spot, not assessed"
        return f"the last {self.tail_samples} samples less than a spot, not assessed"

    def not_assessed_text(self) -> str:
        """The spots not assessed, counted by status ("2 invalid, 1
        unmatched"), in the order of the statuses' first appearance."""
        statuses, first, counts = np.unique(self.status[self.status != "assessed"], return_index=True,
                                            return_counts=True)
        return ", ".join(f"{counts[i]} {statuses[i]}" for i in np.argsort(first))

    def spot_columns(self) -> dict[str, np.ndarray]:
        """One array per spot output, by name: the ``SPOT_COLUMNS``, then
        the MD's per-feature terms contribution_1 .. contribution_p (health
        NaN and alarm False without a health calibration). What
        ``to_frame``, ``hsa assess -o`` and ``Fleet.assess`` are made of."""
        n = len(self)
        columns: dict[str, np.ndarray] = {
            "spot": np.arange(n),
            "cycle": self.cycle,
            "time_s": self.spot_time,
            "status": self.status,
            "md": self.md,
            "cv": self.cv,
            "severity_db": self.severity,
            "health": self.health if self.health is not None else np.full(n, np.nan),
            "alarm": self.alarm if self.alarm is not None else np.zeros(n, dtype=bool),
            "bad_samples": self.bad_samples,
        }
        for j, name in enumerate(self.feature_names):
            # the paper's features by number, as before; a channel's by name
            key = f"contribution_{j + 1}" if name.startswith("phi") else f"contribution_{name}"
            columns[key] = self.contributions[:, j]
        return columns

    def to_frame(self) -> Any:
        """One row per spot as a pandas DataFrame of ``spot_columns()``:
        spot, time_s, status, md, cv, severity_db, health, alarm,
        bad_samples and contribution_1 .. contribution_p. Needs pandas
        (``hsa.MissingExtraError`` without it)."""
        pandas = _extras.require("pandas", "Assessment.to_frame()")
        return pandas.DataFrame(self.spot_columns())

    def plot(self, title: str = "", path: Any = None) -> Any:
        """A figure of the spots over time: the paper's CV and the health
        index (top), the severity with the spots in alarm marked (bottom);
        invalid spots are shaded. Returns the matplotlib Figure (written to
        ``path`` too if given). Needs matplotlib (``hsa[plot]``)."""
        if path is not None:
            _extras.check_figure_path(path)
        plt = _extras.pyplot()
        # a cyclic log's spot times restart at each cycle: spots in order
        cyclic = self.cyclic
        time = np.arange(len(self), dtype=float) if cyclic else self.spot_time
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        top.plot(time, self.cv, "o-", ms=3, lw=1, color="tab:blue", label="CV (paper, Eq. 17)")
        if self.health is not None:
            top.plot(time, self.health, "s-", ms=3, lw=1, color="tab:green", label="health")
        top.set_ylim(0, 1.02)
        top.set_ylabel("CV, health")
        bottom.plot(time, self.severity, "-", lw=1, color="tab:purple", label="severity")
        if self.alarm is not None and self.alarm.any():
            bottom.plot(time[self.alarm], self.severity[self.alarm], "v", color="tab:red", ms=5, label="alarm")
        bottom.set_ylabel("severity, dB")
        bottom.set_xlabel("spot (one per cycle, in order)" if cyclic else "time, s")
        spot = float(time[1] - time[0]) if len(time) > 1 else 1.0
        for ax in (top, bottom):
            for t in time[self.status != "assessed"]:
                ax.axvspan(t, t + spot, color="0.85", lw=0)
            ax.grid(alpha=0.3)
            ax.legend(loc="best", fontsize=8)
        if title:
            fig.suptitle(title.replace("$", r"\$"))  # a file name, not math text
        fig.tight_layout()
        if path is not None:
            from hsa._paths import save_figure

            save_figure(fig, path, dpi=110)
        return fig

    @classmethod
    def _from_core(cls, values: dict) -> "Assessment":
        return cls(**{f.name: values[f.name] for f in fields(cls)})
