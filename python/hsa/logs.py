"""Logged runs of your own axis: read from CSV or Parquet files or from
pandas / polars DataFrames, checked, and brought to SI units.

A log may be cyclic: a column naming the cycle (a move, a machine cycle),
time restarting at each (``cycle=``), and several files are several runs
(``read_log([a, b])``); extra measured channels (a motor current, chamber
pressures) come with ``aux=``.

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
from dataclasses import dataclass, field, replace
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
    #: The id of the cycle it is in (None for a log without cycles).
    cycle: Any = None


@dataclass(frozen=True)
class Cycle:
    """One cycle of a cyclic log: a move, a machine cycle, or one run of
    several. The observer's lags restart at its first sample."""

    #: Its id: the cycle column's value; a file's name (and the id) for
    #: several files.
    id: Any
    #: Its first sample's index in the log.
    start: int
    #: Its length, samples (gaps filled in).
    samples: int
    #: Its first time stamp, s (time may restart at each cycle).
    start_time: float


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
    #: Extra channels by name (``aux=``), one value per sample, as logged.
    aux: dict = field(default_factory=dict)
    #: The cycles, in order; empty for a plain run (one cycle).
    cycles: tuple[Cycle, ...] = ()
    #: The column that named the cycles (None: each file is one cycle).
    cycle_column: str | None = None

    def __len__(self) -> int:
        return len(self.t)

    def cycle_lengths(self) -> list[int] | None:
        """The cycles' lengths for the core, None for a plain run."""
        return [c.samples for c in self.cycles] if self.cycles else None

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
        extra = f", {len(self.cycles)} cycles" if self.cycles else ""
        extra += f", channels {', '.join(self.aux)}" if self.aux else ""
        return (
            f"Log({source}{len(self)} samples of {self.sample_time:g} s, "
            f"t = {float(np.min(self.t)):.12g} to {float(np.max(self.t)):.12g} s{extra}{gaps})"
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
    cycle: str | None = None,
    aux: Any = (),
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
    cycle
        A column naming the cycle of each row (a move, a machine cycle):
        time may restart at each cycle, the stamps are checked within each,
        and the observer's lags restart at each. By default each cycle is
        then one spot (``Assessor(spot="auto")``).
    aux
        Extra channels to read (a column name or a list of them: a motor
        current, chamber pressures), kept as logged (no unit conversion).
        Each gets an observer of its own in ``Assessor.fit``.

    A list of sources is several runs: each file is one cycle (or its
    cycles, with ``cycle``), their ids prefixed with the file's name.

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
    aux = _aux_names(aux)
    options = dict(t=t, r=r, y=y, units=units, time_units=time_units, jitter=jitter, cycle=cycle, aux=aux)
    if isinstance(source, (list, tuple)):
        if not source:
            raise _core.ParameterError("read_log takes a source or a non-empty list of them, got an empty list")
        return _join([read_log(part, **options) for part in source])
    roles = {"t": t, "r": r, "y": y, **{f"aux {name!r}": name for name in aux}}
    if cycle is not None:
        roles["cycle"] = cycle
    _distinct(roles)
    numeric = [t, r, y, *aux]
    columns, description = _columns(source, numeric, labels=cycle)
    tt = columns[t] * TIME_UNITS[time_units]
    rr, yy = columns[r] * UNITS[units], columns[y] * UNITS[units]
    if len(tt) == 0:
        raise _core.DataError(f"{description}: no samples (only a header?)")
    signals = [rr, yy, *(columns[name] for name in aux)]
    parts = _cycle_rows(columns[cycle], description, cycle) if cycle is not None else [(None, np.arange(len(tt)))]
    pieces, cycles, gaps, sample_time, start = [], [], [], None, 0
    for ident, rows in parts:
        where = description if ident is None else f"{description}, cycle {ident!r}"
        if len(rows) < 2 and ident is not None:
            raise _core.DataError(f"{where}: one sample; a cycle needs at least 2 time stamps (and enough "
                                  "samples for an AR model)")
        try:
            filled = _core.fill_gaps(tt[rows], [s[rows] for s in signals], jitter)
        except _core.HsaError as err:
            raise type(err)(f"{where}: {err}") from None
        step = float(filled["sample_time"])
        if sample_time is None:
            sample_time = step
        elif not math.isclose(step, sample_time, rel_tol=1e-6):
            raise _core.DataError(f"{where}: sampled every {step:g} s, the log's earlier cycles every "
                                  f"{sample_time:g} s")
        gaps.extend(Gap(after=float(a), missing=int(m), duration=m * step, cycle=ident) for _, a, m in filled["gaps"])
        pieces.append((filled["t"], filled["signals"]))
        n = len(filled["t"])
        cycles.append(Cycle(id=ident, start=start, samples=n, start_time=float(filled["t"][0])))
        start += n
    t_all = np.concatenate([p[0] for p in pieces])
    merged = [np.concatenate([p[1][i] for p in pieces]) for i in range(len(signals))]
    r_si, y_si = merged[0], merged[1]
    _check_units(r_si, y_si, units, description)
    channels = dict(zip(aux, merged[2:]))
    for name, values in channels.items():
        finite = values[np.isfinite(values)]
        if finite.size and float(finite.max()) == float(finite.min()):
            raise _core.DataError(f"{description}: the extra channel {name!r} is constant ({float(finite[0]):g}): "
                                  "it says nothing about the axis (leave it out of aux)")
    return Log(
        t=t_all, r=r_si, y=y_si, sample_time=sample_time, gaps=tuple(gaps), source=description, aux=channels,
        cycles=tuple(cycles) if cycle is not None else (), cycle_column=cycle,
    )


def _aux_names(aux: Any) -> tuple[str, ...]:
    """``aux=`` as a tuple of column names (one name, or a list)."""
    names = (aux,) if isinstance(aux, str) else tuple(aux or ())
    for name in names:
        if not isinstance(name, str) or not name:
            raise _core.ParameterError(f"aux names the extra channels' columns (str), got {name!r}")
    return names


def _distinct(roles: dict[str, str]) -> None:
    """One column for one role: ``r="y"`` is an error, not two copies."""
    seen: dict[str, str] = {}
    for role, name in roles.items():
        if name in seen:
            raise _core.ParameterError(f"column {name!r} is given as both {seen[name]} and {role}: "
                                       "each signal needs its own column")
        seen[name] = role


def _cycle_rows(labels: np.ndarray, description: str, column: str) -> list[tuple[Any, np.ndarray]]:
    """(cycle id, its rows in order) per cycle, in order of first
    appearance; a missing id is an error."""
    missing = [i for i, v in enumerate(labels) if v is None or (isinstance(v, float) and math.isnan(v)) or v == ""]
    if missing:
        raise _core.DataError(f"{description}: {len(missing)} rows have no cycle id in column {column!r} "
                              f"(the first is row {missing[0] + 1}); label or drop them")
    order: dict[Any, list[int]] = {}
    for i, v in enumerate(labels):
        order.setdefault(_plain_label(v), []).append(i)
    return [(ident, np.asarray(rows)) for ident, rows in order.items()]


def _plain_label(value: Any) -> Any:
    """A cycle id as a plain Python value: an integral float as an int."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _join(logs: list[Log]) -> Log:
    """Several logs as one of several runs: each log's cycles (or the log as
    one cycle), their ids prefixed with the log's name."""
    first = logs[0]
    for log in logs[1:]:
        if not math.isclose(log.sample_time, first.sample_time, rel_tol=1e-6):
            raise _core.DataError(f"{log.source}: sampled every {log.sample_time:g} s, {first.source} every "
                                  f"{first.sample_time:g} s: the runs of one log share a sample time")
    names = [os.path.basename(log.source) or f"run {i}" for i, log in enumerate(logs)]
    if len(set(names)) < len(names):
        names = [f"run {i}" for i in range(len(logs))]
    cycles, gaps, start = [], [], 0
    for name, log in zip(names, logs):
        own = log.cycles or (Cycle(id=None, start=0, samples=len(log), start_time=float(log.t[0])),)
        for c in own:
            ident = name if c.id is None else f"{name}/{c.id}"
            cycles.append(Cycle(id=ident, start=start + c.start, samples=c.samples, start_time=c.start_time))
        gaps.extend(replace(g, cycle=name if g.cycle is None else f"{name}/{g.cycle}") for g in log.gaps)
        start += len(log)
    return Log(
        t=np.concatenate([log.t for log in logs]),
        r=np.concatenate([log.r for log in logs]),
        y=np.concatenate([log.y for log in logs]),
        sample_time=first.sample_time,
        gaps=tuple(gaps),
        source=", ".join(log.source for log in logs),
        aux={name: np.concatenate([log.aux[name] for log in logs]) for name in first.aux},
        cycles=tuple(cycles),
        cycle_column=first.cycle_column,
    )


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


def _columns(source: Any, wanted: list[str], labels: str | None = None) -> tuple[dict[str, np.ndarray], str]:
    """The wanted columns of the source as float64 arrays (and the
    ``labels`` column as it is), and a name for it."""
    if isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        if not os.path.isfile(path):
            raise _core.FileError(f"no log file {path!r}")
        if path.lower().endswith((".parquet", ".pq")):
            return _from_frame(_read_parquet(path), wanted, path, labels), path
        return _read_csv(path, wanted, labels), path
    if isinstance(source, dict) or hasattr(source, "columns"):
        return _from_frame(source, wanted, type(source).__name__, labels), type(source).__name__
    raise _core.ParameterError(
        f"a log is a path to a CSV or Parquet file, a DataFrame or a dict of arrays, got {type(source).__name__}"
    )


def _read_csv(path: str, wanted: list[str], labels: str | None = None) -> dict[str, np.ndarray]:
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f, delimiter=_delimiter(f))
            header = next(reader, None)
            if header is None:
                raise _core.DataError(f"{path}: the file is empty")
            header = [h.strip() for h in header]
            index = _indices(header, wanted + ([labels] if labels is not None else []), path)
            values: dict[str, list[float]] = {name: [] for name in wanted}
            names: list[str] = []
            for number, row in enumerate(reader, start=2):
                if not row:
                    continue
                if len(row) != len(header):
                    raise _core.DataError(f"{path}, line {number}: {len(row)} fields, the header has {len(header)}")
                if labels is not None:
                    names.append(row[index[labels]].strip())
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
    columns = {name: np.array(v, dtype=np.float64) for name, v in values.items()}
    if labels is not None:
        columns[labels] = _label_values(names)
    return columns


def _label_values(names: list[str]) -> np.ndarray:
    """CSV cycle ids: ints where every id is one, else the text."""
    try:
        return np.array([int(n) if n else None for n in names], dtype=object)
    except ValueError:
        return np.array(names, dtype=object)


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


def _from_frame(frame: Any, wanted: list[str], description: str, labels: str | None = None) -> dict[str, np.ndarray]:
    available = [str(c) for c in (frame.keys() if isinstance(frame, dict) else frame.columns)]
    _indices(available, wanted + ([labels] if labels is not None else []), description)
    out = {}
    if labels is not None:
        column = frame[labels]
        values = column.to_numpy() if hasattr(column, "to_numpy") else column
        out[labels] = np.asarray(values, dtype=object).reshape(-1)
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
