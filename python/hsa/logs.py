"""Logged runs of your own axis: read from CSV or Parquet files or from
pandas / polars DataFrames, checked, and brought to SI units.

The method needs uniformly sampled command ``r`` and position ``y``.
``read_log`` takes the sample time from the time column, finds the gaps
(filled with NaN samples, so that their spots are reported invalid and the
spots after them keep their times) and refuses irregular sampling;
``resample`` brings a log to a model's sample time. The checks and filters
are in the Rust core (``hsa_assess::sampling``); this module reads files
and converts units.
"""

from __future__ import annotations

import csv
import math
import os
import warnings
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from hsa import _core
from hsa._extras import MissingExtraError

#: Length units of r and y, in metres.
UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6}
#: Time units of t, in seconds.
TIME_UNITS = {"s": 1.0, "ms": 1e-3}


class UnitsWarning(UserWarning):
    """The numbers of a log look like another unit than the one given."""


@dataclass(frozen=True)
class Gap:
    """Missing samples in a log."""

    #: Time of the last sample before the gap, s.
    after: float
    #: Number of samples missing.
    missing: int
    #: Length of the gap, s (``missing`` sample times).
    duration: float


@dataclass(frozen=True, eq=False)
class Log:
    """A logged run, checked and in SI units, uniformly sampled.

    ``t`` (s), command ``r`` and position ``y`` (m) have one value per
    sample time; where the log had a gap, ``t`` is filled in and ``r``,
    ``y`` are NaN (those spots are reported invalid). ``Assessor.fit`` and
    ``Assessor.assess`` take a Log in place of ``r, y`` and check its
    ``sample_time`` against the model's.
    """

    t: np.ndarray
    r: np.ndarray
    y: np.ndarray
    #: Sample time, s (the median step of the time column).
    sample_time: float
    #: The gaps, in time order.
    gaps: tuple[Gap, ...] = ()
    #: Where the log came from (a path, or a description).
    source: str = ""

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        """Samples times the sample time, s."""
        return len(self) * self.sample_time

    def __repr__(self) -> str:
        gaps = ""
        if self.gaps:
            missing = sum(g.duration for g in self.gaps)
            gaps = f", {len(self.gaps)} gap{'s' if len(self.gaps) > 1 else ''} ({missing:g} s missing)"
        source = f"{self.source!r}, " if self.source else ""
        return (
            f"Log({source}{len(self)} samples of {self.sample_time:g} s, "
            f"t = {float(self.t[0]):.12g} to {float(self.t[-1]):.12g} s{gaps})"
        )


def read_log(
    source: Any,
    *,
    t: str = "t",
    r: str = "r",
    y: str = "y",
    units: str = "m",
    time_units: str = "s",
    jitter: float = 0.01,
) -> Log:
    """Reads a logged run and checks its sampling.

    Parameters
    ----------
    source
        A path to a CSV file (a header line naming the columns, then one
        sample per line; fields separated by commas, or by semicolons or
        tabs; an empty field is a missing sample) or a Parquet
        file (``.parquet``, needs pandas or polars with pyarrow), or a
        pandas or polars DataFrame, or a dict of arrays.
    t, r, y
        Column names of the time stamps, the command and the measured
        position. ``hsa simulate --csv`` writes ``t,r,y,...``.
    units
        Unit of r and y: ``"m"`` (default), ``"mm"`` or ``"um"``.
    time_units
        Unit of t: ``"s"`` (default) or ``"ms"``.
    jitter
        Tolerated deviation of a time step from a whole number of sample
        times, in sample times (default 0.01).

    Returns
    -------
    Log
        t, r, y in SI with every gap filled (NaN samples), the sample time
        and the gaps.

    Raises
    ------
    hsa.FileError
        The file cannot be read.
    hsa.DataError
        A column is missing, a field is not a number, or the time stamps
        are not uniform (duplicates, backwards, off the sample grid).
    hsa.MissingExtraError
        A Parquet file without pandas or polars.

    Example
    -------
    >>> log = hsa.read_log("axis3.csv", units="mm")          # doctest: +SKIP
    >>> hsa.Assessor(spot_seconds=5.0).fit(log)               # doctest: +SKIP
    """
    if units not in UNITS:
        raise _core.ParameterError(f"units must be one of {', '.join(UNITS)}, got {units!r}")
    if time_units not in TIME_UNITS:
        raise _core.ParameterError(f"time_units must be one of {', '.join(TIME_UNITS)}, got {time_units!r}")
    names = {"t": t, "r": r, "y": y}
    columns, description = _columns(source, list(names.values()))
    tt = columns[t] * TIME_UNITS[time_units]
    rr, yy = columns[r] * UNITS[units], columns[y] * UNITS[units]
    if len(tt) == 0:
        raise _core.DataError(f"{description}: no samples (only a header?)")
    try:
        filled = _core.fill_gaps(tt, [rr, yy], jitter)
    except _core.HsaError as err:
        raise type(err)(f"{description}: {err}") from None
    sample_time = float(filled["sample_time"])
    gaps = tuple(Gap(after=float(a), missing=int(m), duration=m * sample_time) for _, a, m in filled["gaps"])
    r_si, y_si = filled["signals"]
    _check_units(r_si, y_si, units, description)
    return Log(t=filled["t"], r=r_si, y=y_si, sample_time=sample_time, gaps=gaps, source=description)


def resample(log: Log, sample_time: float) -> Log:
    """The log at a slower ``sample_time`` (s), a whole multiple of its own:
    low-pass filtered (anti-aliased) and decimated. A gap spreads over the
    filter's length (8 new samples either side).

    The filter also lowers the measurement noise, which the method's
    features see: assess a resampled log only with a model fitted on a log
    resampled the same way (a model fitted on data logged at the slow rate
    scores a resampled healthy log low). Better still, fit a model at the
    rate you log."""
    if not isinstance(log, Log):
        raise _core.ParameterError(f"resample takes a Log (hsa.read_log), got {type(log).__name__}")
    ratio = float(sample_time) / log.sample_time
    factor = round(ratio)
    if not (math.isfinite(ratio) and factor >= 1 and abs(ratio - factor) <= 1e-6 * ratio):
        raise _core.ParameterError(
            f"sample_time {sample_time} s is not a whole multiple of the log's {log.sample_time} s"
        )
    t = log.t[::factor].copy()
    return replace(
        log,
        t=t,
        r=_core.decimate(log.r, factor),
        y=_core.decimate(log.y, factor),
        sample_time=log.sample_time * factor,
    )


def _columns(source: Any, wanted: list[str]) -> tuple[dict[str, np.ndarray], str]:
    """The wanted columns of the source as float64 arrays, and a name for it."""
    if isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        if not os.path.isfile(path):
            raise _core.FileError(f"no log file {path!r}")
        if path.lower().endswith((".parquet", ".pq")):
            return _from_frame(_read_parquet(path), wanted, path), path
        return _read_csv(path, wanted), path
    if isinstance(source, dict) or hasattr(source, "columns"):
        return _from_frame(source, wanted, type(source).__name__), type(source).__name__
    raise _core.ParameterError(
        f"a log is a path to a CSV or Parquet file, a DataFrame or a dict of arrays, got {type(source).__name__}"
    )


def _read_csv(path: str, wanted: list[str]) -> dict[str, np.ndarray]:
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f, delimiter=_delimiter(f))
            header = next(reader, None)
            if header is None:
                raise _core.DataError(f"{path}: the file is empty")
            header = [h.strip() for h in header]
            index = _indices(header, wanted, path)
            values: dict[str, list[float]] = {name: [] for name in wanted}
            for number, row in enumerate(reader, start=2):
                if not row:
                    continue
                if len(row) != len(header):
                    raise _core.DataError(f"{path}, line {number}: {len(row)} fields, the header has {len(header)}")
                for name in wanted:
                    field = row[index[name]].strip()
                    try:
                        values[name].append(float(field) if field else math.nan)
                    except ValueError:
                        raise _core.DataError(
                            f"{path}, line {number}: {name} = {field!r} is not a number"
                        ) from None
    except UnicodeDecodeError as err:
        raise _core.DataError(f"{path}: not a text file ({err.reason})") from None
    except OSError as err:
        raise _core.FileError(f"cannot read {path}: {err.strerror or err}") from None
    return {name: np.array(v, dtype=np.float64) for name, v in values.items()}


def _delimiter(f: Any) -> str:
    """The field separator of the header line: a comma, unless the header
    has none and a semicolon or a tab instead; the file is rewound."""
    header = f.readline()
    f.seek(0)
    if "," not in header:
        for candidate in (";", "\t"):
            if candidate in header:
                return candidate
    return ","


def _read_parquet(path: str) -> Any:
    try:
        import pandas
    except ImportError:
        pandas = None
    if pandas is not None:
        try:
            return pandas.read_parquet(path)
        except ImportError:
            pass
    try:
        import polars
    except ImportError:
        raise MissingExtraError(
            f"reading the Parquet file {path} needs pandas with pyarrow, or polars: pip install pandas pyarrow"
        ) from None
    return polars.read_parquet(path)


def _from_frame(frame: Any, wanted: list[str], description: str) -> dict[str, np.ndarray]:
    available = [str(c) for c in (frame.keys() if isinstance(frame, dict) else frame.columns)]
    _indices(available, wanted, description)
    out = {}
    for name in wanted:
        column = frame[name]
        values = column.to_numpy() if hasattr(column, "to_numpy") else column
        try:
            array = np.asarray(values, dtype=np.float64)
        except (TypeError, ValueError):
            raise _core.DataError(f"{description}: column {name!r} is not numeric") from None
        if array.ndim != 1:
            raise _core.DataError(f"{description}: column {name!r} is not one-dimensional")
        out[name] = array
    return out


def _indices(header: list[str], wanted: list[str], description: str) -> dict[str, int]:
    missing = [name for name in wanted if name not in header]
    if missing:
        raise _core.DataError(
            f"{description}: no column {', '.join(map(repr, missing))} (columns: {', '.join(header)}); "
            "name them with t=, r=, y= (hsa fit/assess: --t, --r, --y)"
        )
    repeated = [name for name in dict.fromkeys(wanted) if header.count(name) > 1]
    if repeated:
        raise _core.DataError(
            f"{description}: column {', '.join(map(repr, repeated))} appears more than once in the header "
            "(which one is meant is not clear: rename the others)"
        )
    return {name: header.index(name) for name in wanted}


# A hydraulic servo axis moves micrometres to about a metre.
_MAX_SPAN_M = 2.0
_MIN_SPAN_M = 1e-7


def _check_units(r: np.ndarray, y: np.ndarray, units: str, description: str) -> None:
    spans = {name: float(np.nanmax(x) - np.nanmin(x)) if np.isfinite(x).any() else 0.0
             for name, x in (("r", r), ("y", y))}
    for name, span in spans.items():
        if span > _MAX_SPAN_M:
            warnings.warn(
                f"{description}: {name} spans {span:g} m, more than an axis moves; "
                f"if the log is in millimetres, read it with units='mm' (hsa fit/assess: --units mm; given: {units!r})",
                UnitsWarning,
                stacklevel=3,
            )
        elif 0.0 < span < _MIN_SPAN_M:
            warnings.warn(
                f"{description}: {name} spans only {span:g} m; check units= (given: {units!r})",
                UnitsWarning,
                stacklevel=3,
            )
    if spans["r"] > 0.0 and spans["y"] > 0.0:
        ratio = spans["y"] / spans["r"]
        if ratio > 100.0 or ratio < 0.01:
            warnings.warn(
                f"{description}: y spans {ratio:g} times what r spans; are r and y in the same unit?",
                UnitsWarning,
                stacklevel=3,
            )
