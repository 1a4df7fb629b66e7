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
import datetime
import math
import os
import warnings
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hsa import _core
from hsa._extras import MissingExtraError

#: Length units of r and y, in metres (the core's, shared with the stream).
UNITS: dict[str, float] = dict(_core.LENGTH_UNITS)
#: Time units of t, in seconds.
TIME_UNITS: dict[str, float] = dict(_core.TIME_UNITS)
#: Tolerated deviation of a stamp from its grid by default, in sample times.
DEFAULT_JITTER: float = _core.DEFAULT_JITTER


class UnitsWarning(UserWarning):
    """The numbers of a log look like another unit than the one given."""


@dataclass(frozen=True)
class Gap:
    """Missing samples in a log."""

    #: Time of the last sample before the gap, s.
    after: float
    #: Number of samples missing.
    missing: int
    #: Length of the gap, s (``missing`` sample times; in a resampled log
    #: the length it had, and ``missing`` the new samples within it).
    duration: float
    #: The id of the cycle it is in (None for a log without cycles).
    cycle: Any = None

    def place(self, epoch: bool = False) -> str:
        """Where it is: ``t = 0.4 s`` (a log's stamps, ``Log.epoch``), and
        in a cyclic log, whose time may restart at each cycle, its cycle."""
        where = f"t = {format_time(self.after, epoch)}"
        return where if self.cycle is None else f"{where} of cycle {self.cycle!r}"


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
    #: The largest deviation of a time step from the sample grid, in
    #: sample times (the logger's jitter; 0 for a log made in memory).
    jitter: float = 0.0
    #: Whether ``t`` came from date-times (datetime64, Parquet timestamps,
    #: ISO-8601 text): then it is in seconds since 1970-01-01 UTC, and
    #: reports show it as date-times (:func:`format_time`).
    epoch: bool = False

    def __len__(self) -> int:
        return len(self.t)

    def sampled_every(self, sample_time: float) -> bool:
        """Whether the log's stamps are ``sample_time`` s apart, to what its
        jitter allows (:func:`same_rate`)."""
        return same_rate(self.sample_time, sample_time, self.jitter, len(self))

    def cycle_lengths(self) -> list[int] | None:
        """The cycles' lengths for the core, None for a plain run."""
        return [c.samples for c in self.cycles] if self.cycles else None

    def cycle_names(self) -> list[str] | None:
        """What the core's errors call the cycles (their ids, as the log's
        own errors write them), None for a plain run."""
        return [repr(c.id) for c in self.cycles] if self.cycles else None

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
            f"t = {_span_text(self.t, self.epoch)}{extra}{gaps})"
        )


def _span_text(t: np.ndarray, epoch: bool) -> str:
    low, high = float(np.min(t)), float(np.max(t))
    if epoch:
        return f"{format_time(low, True)} to {format_time(high, True)}"
    return f"{low:.12g} to {high:.12g} s"


def same_rate(measured: float, sample_time: float, jitter: float, samples: int) -> bool:
    """Whether a sample time ``measured`` over ``samples`` stamps that
    jitter by up to ``jitter`` sample times is ``sample_time``: the span of
    the stamps is off by up to twice the jitter, so the sample time by
    that over the samples (and by 1e-6 of rounding in any case)."""
    return math.isclose(measured, sample_time, rel_tol=rate_tolerance(jitter, samples))


def rate_tolerance(jitter: float, samples: int) -> float:
    """How far, relatively, a sample time measured over ``samples`` stamps
    that jitter by up to ``jitter`` sample times may be off (:func:`same_rate`)."""
    return max(1e-6, 2.0 * jitter / max(samples - 1, 1))


def read_log(
    source: Any,
    *,
    t: str = "t",
    r: str = "r",
    y: str | None = None,
    units: str = "m",
    time_units: str = "s",
    jitter: float = DEFAULT_JITTER,
    cycle: str | None = None,
    aux: Any = (),
    error: str | None = None,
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
        position (default ``t``, ``r``, ``y``). ``hsa simulate --csv``
        writes ``t,r,y,...``.
    units
        Unit of r and y: ``"m"`` (default), ``"mm"`` or ``"um"``.
    time_units
        Unit of t: ``"s"`` (default) or ``"ms"``.
    jitter
        Tolerated deviation of a time step from a whole number of sample
        times, in sample times (default 0.05: an ordinary logger's jitter
        of a few percent; the largest found is ``Log.jitter``).
    cycle
        A column naming the cycle of each row (a move, a machine cycle):
        time may restart at each cycle, the stamps are checked within each,
        and the observer's lags restart at each. By default each cycle is
        then one spot (``Assessor(spot="auto")``).
    aux
        Extra channels to read (a column name or a list of them: a motor
        current, chamber pressures), kept as logged (no unit conversion).
        Each gets an observer of its own in ``Assessor.fit``. A dict
        ``{channel: column}`` reads a channel from a column of another name
        (``aux={"current": "I_motor"}``: a later log of a model fitted with
        ``aux="current"``).
    error
        The column of the tracking error ``r - y`` (a drive's following
        error), for a log that has it in place of the position: then ``y``
        is ``r - error``, in the same units, and no ``y`` column is read.

    A list of sources is several runs: each file is one cycle (or its
    cycles, with ``cycle``), their ids prefixed with the file's name (its
    path where two files share a name, and ``#n`` for the n-th time one
    file is given; frames are ``run i``). The files share a sample time
    and a kind of time stamp (date-times or plain seconds).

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
    if y is not None and error is not None:
        raise _core.ParameterError(f"give the position's column (y={y!r}) or the tracking error's (error={error!r}: "
                                   "y = r - error), not both")
    measured = ("error", error) if error is not None else ("y", "y" if y is None else y)
    for role, name in (("t", t), ("r", r), measured, ("cycle", cycle)):
        if not (isinstance(name, str) and name) and not (role == "cycle" and name is None):
            raise _core.ParameterError(f"{role} names a column (a non-empty str; an integer name is written "
                                       f"as text, t='0'), got {name!r}")
    aux = aux_columns(aux)
    options = dict(t=t, r=r, y=y, units=units, time_units=time_units, jitter=jitter, cycle=cycle, aux=aux, error=error)
    if isinstance(source, (list, tuple)):
        if not source:
            raise _core.ParameterError("read_log takes a source or a non-empty list of them, got an empty list")
        return _join([read_log(part, **options) for part in source])
    role, column = measured
    roles = {"t": t, "r": r, role: column, **{f"aux {name!r}": col for name, col in aux.items()}}
    if cycle is not None:
        roles["cycle"] = cycle
    _distinct(roles)
    numeric = [t, r, column, *aux.values()]
    named_with = {col: "aux= (hsa fit --aux; a model reads its channels by the names it was fitted with: "
                  "aux={channel: column} (--aux CHANNEL=COLUMN) reads one from another column)" for col in aux.values()}
    if cycle is not None:
        named_with[cycle] = "cycle= (--cycle)"
    columns, description, epoch = _columns(source, numeric, labels=cycle, time=t, named_with=named_with)
    tt = columns[t] if epoch else columns[t] * TIME_UNITS[time_units]
    position = columns[r] - columns[column] if error is not None else columns[column]
    rr, yy = columns[r] * UNITS[units], position * UNITS[units]
    if len(tt) == 0:
        raise _core.DataError(f"{description}: no samples (only a header?)")
    signals = [rr, yy, *(columns[col] for col in aux.values())]
    parts = _cycle_rows(columns[cycle], description, cycle) if cycle is not None else [(None, np.arange(len(tt)))]
    pieces, cycles, gaps, sample_time, start, largest = [], [], [], None, 0, 0.0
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
        largest = max(largest, float(filled["jitter"]))
        if sample_time is None:
            sample_time = step
        elif not same_rate(step, sample_time, float(filled["jitter"]), len(filled["t"])):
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
            shown = repr(name) if aux[name] == name else f"{name!r} (column {aux[name]!r})"
            raise _core.DataError(f"{description}: the extra channel {shown} is constant ({float(finite[0]):g}): "
                                  "it says nothing about the axis (leave it out of aux)")
    return Log(
        t=t_all, r=r_si, y=y_si, sample_time=sample_time, gaps=tuple(gaps), source=description, aux=channels,
        cycles=tuple(cycles) if cycle is not None else (), cycle_column=cycle, jitter=largest, epoch=epoch,
    )


def aux_columns(aux: Any) -> dict[str, str]:
    """``aux=`` as {channel: column}: a column name or a list of them (each
    channel named as its column), or a mapping from a channel's name to the
    column that holds it (a later log's name for a model's channel)."""
    if isinstance(aux, Mapping):
        pairs = list(aux.items())
    else:
        pairs = [(name, name) for name in ((aux,) if isinstance(aux, str) else tuple(aux or ()))]
    for name, column in pairs:
        for what, value in (("channel", name), ("column", column)):
            if not isinstance(value, str) or not value:
                raise _core.ParameterError(f"aux names the extra channels' columns (str, or a dict from a "
                                           f"channel's name to its column), got the {what} {value!r}")
    return dict(pairs)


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


def _run_names(sources: list[str]) -> list[str]:
    """Each run's name: its file's name; where two files share a name, their
    paths (where the paths differ); a file given more than once, ``#n`` for
    its n-th time. Runs that are not files (frames) are ``run i``."""
    if not any(os.path.isfile(s) for s in sources):
        names = [os.path.basename(s) or f"run {i}" for i, s in enumerate(sources)]
        return names if len(set(names)) == len(names) else [f"run {i}" for i in range(len(sources))]
    base = [os.path.basename(s) for s in sources]
    paths: dict[str, set[str]] = {}
    for name, source in zip(base, sources):
        paths.setdefault(name, set()).add(source)
    given, seen = Counter(sources), Counter()
    names = []
    for name, source in zip(base, sources):
        label = name if len(paths[name]) == 1 else source
        if given[source] > 1:
            seen[source] += 1
            label = f"{label} #{seen[source]}"
        names.append(label)
    return names


def _join(logs: list[Log]) -> Log:
    """Several logs as one of several runs: each log's cycles (or the log as
    one cycle), their ids prefixed with the log's name."""
    first = logs[0]
    for log in logs[1:]:
        if not log.sampled_every(first.sample_time):
            raise _core.DataError(f"{log.source}: sampled every {log.sample_time:g} s, {first.source} every "
                                  f"{first.sample_time:g} s: the runs of one log share a sample time")
        if log.epoch != first.epoch:
            dated, plain = (log, first) if log.epoch else (first, log)
            raise _core.DataError(f"{dated.source} is stamped with date-times, {plain.source} in plain seconds: "
                                  "the runs of one log share one kind of time stamp")
    names = _run_names([log.source for log in logs])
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
        jitter=max(log.jitter for log in logs),
        epoch=first.epoch,
    )


def resample(log: Log, sample_time: float) -> Log:
    """The log at a slower ``sample_time`` (s), a whole multiple of its own:
    low-pass filtered (anti-aliased) and decimated: the command, the
    position and every extra channel, each cycle on its own (the filter
    does not run from one cycle into the next). A gap spreads over the
    filter's length (8 new samples either side).

    The filter also lowers the measurement noise, which the method's
    features see: assess a resampled log only with a model fitted on a log
    resampled the same way (a model fitted on data logged at the slow rate
    scores a resampled healthy log low). Better still, fit a model at the
    rate you log."""
    if not isinstance(log, Log):
        raise _core.ParameterError(f"resample takes a Log (hsa.read_log), got {type(log).__name__}")
    if isinstance(sample_time, (bool, np.bool_)) or not isinstance(sample_time, (int, float, np.number)):
        raise _core.ParameterError(f"sample_time is a number of seconds, not {sample_time!r}")
    ratio = float(sample_time) / log.sample_time
    factor = round(ratio) if math.isfinite(ratio) else 0
    if not (factor >= 1 and abs(ratio - factor) <= 1e-6 * ratio):
        raise _core.ParameterError(
            f"sample_time {sample_time} s is not a whole multiple of the log's {log.sample_time} s"
        )
    whole = (Cycle(id=None, start=0, samples=len(log), start_time=float(log.t[0])),)
    t, r, y, aux = [], [], [], {name: [] for name in log.aux}
    cycles, start = [], 0
    for cycle in log.cycles or whole:  # each cycle on its own: none runs into the next
        rows = slice(cycle.start, cycle.start + cycle.samples)
        t.append(log.t[rows][::factor])
        r.append(_core.decimate(log.r[rows], factor))
        y.append(_core.decimate(log.y[rows], factor))
        for name, values in log.aux.items():
            aux[name].append(_core.decimate(values[rows], factor))
        cycles.append(replace(cycle, start=start, samples=len(t[-1])))
        start += len(t[-1])
    t = np.concatenate(t)
    rows_of = {c.id: slice(c.start, c.start + c.samples) for c in cycles} if log.cycles else {}

    def inside(gap: Gap) -> int:
        """The gap's missing samples in the new sample times: those within it."""
        times = t[rows_of.get(gap.cycle, slice(None))]
        return int(np.sum((times > gap.after) & (times <= gap.after + gap.duration * (1 + 1e-9))))

    return replace(
        log,
        t=t,
        r=np.concatenate(r),
        y=np.concatenate(y),
        aux={name: np.concatenate(parts) for name, parts in aux.items()},
        cycles=tuple(cycles) if log.cycles else (),
        sample_time=log.sample_time * factor,
        gaps=tuple(replace(gap, missing=inside(gap)) for gap in log.gaps),
        jitter=log.jitter / factor,  # in sample times
    )


def _columns(
    source: Any,
    wanted: list[str],
    labels: str | None = None,
    time: str | None = None,
    named_with: dict[str, str] | None = None,
) -> tuple[dict[str, np.ndarray], str, bool]:
    """The wanted columns of the source as float64 arrays (and the
    ``labels`` column as it is), a name for it, and whether the ``time``
    column held date-times (then in epoch seconds, :func:`_seconds`).
    ``named_with`` gives the option that named a column other than t, r, y
    (for the message when it is missing)."""
    named_with = named_with or {}
    if isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        if not os.path.isfile(path):
            raise _core.FileError(f"no log file {path!r}")
        if path.lower().endswith((".parquet", ".pq")):
            columns, epoch = _from_frame(_read_parquet(path), wanted, path, labels, time, named_with)
            return columns, path, epoch
        columns, epoch = _read_csv(path, wanted, labels, time, named_with)
        return columns, path, epoch
    if type(source).__name__ == "LazyFrame" and hasattr(source, "collect"):
        source = source.collect()  # a polars query: its result is the log
    if isinstance(source, dict) or hasattr(source, "columns"):
        name = type(source).__name__
        columns, epoch = _from_frame(source, wanted, name, labels, time, named_with)
        return columns, name, epoch
    raise _core.ParameterError(
        f"a log is a path to a CSV or Parquet file, a DataFrame or a dict of arrays, got {type(source).__name__}"
    )


def _read_csv(
    path: str, wanted: list[str], labels: str | None, time: str | None, named_with: dict[str, str]
) -> tuple[dict[str, np.ndarray], bool]:
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f, delimiter=_delimiter(f))
            header = next(reader, None)
            if header is None:
                raise _core.DataError(f"{path}: the file is empty")
            header = [h.strip() for h in header]
            index = _indices(header, wanted + ([labels] if labels is not None else []), path, named_with)
            values: dict[str, list[float]] = {name: [] for name in wanted}
            names: list[str] = []
            stamps: list[str] = []
            for number, row in enumerate(reader, start=2):
                if not row:
                    continue
                if len(row) != len(header):
                    raise _core.DataError(f"{path}, line {number}: {len(row)} fields, the header has {len(header)}")
                if labels is not None:
                    names.append(row[index[labels]].strip())
                for name in wanted:
                    field = row[index[name]].strip()
                    if name == time:
                        stamps.append(field)  # seconds, or ISO-8601 date-times: read below
                        continue
                    try:
                        values[name].append(float(field) if field else math.nan)
                    except ValueError:
                        raise _core.DataError(
                            f"{path}, line {number}: {name} = {field!r} is not a number"
                        ) from None
    except UnicodeDecodeError as err:
        raise _core.DataError(f"{path}: not a text file ({err.reason})") from None
    except csv.Error as err:
        raise _core.DataError(f"{path}: not a CSV log ({err})") from None
    except OSError as err:
        raise _core.FileError(f"cannot read {path}: {err.strerror or err}") from None
    columns = {name: np.array(v, dtype=np.float64) for name, v in values.items() if name != time}
    epoch = False
    if time is not None:
        columns[time], epoch = _seconds(np.array(stamps, dtype=object), time, path)
    if labels is not None:
        columns[labels] = _label_values(names)
    return columns, epoch


_UNIX_EPOCH = datetime.datetime(1970, 1, 1)


def _seconds(values: Any, name: str, description: str) -> tuple[np.ndarray, bool]:
    """Time stamps as float64 seconds, and whether they were date-times:
    numbers as they are; ``timedelta64`` (and ``timedelta``) as seconds;
    ``datetime64``, ``datetime`` and ISO-8601 text as seconds since
    1970-01-01 UTC (a date-time without a time zone is taken as UTC).
    Missing stamps (empty, None, NaT) are NaN."""
    array = np.asarray(values)
    if array.ndim != 1:
        raise _core.DataError(f"{description}: column {name!r} is not one-dimensional")
    if array.dtype.kind == "M":
        nat = np.isnat(array)
        ns = array.astype("datetime64[ns]").astype(np.int64)
        return np.where(nat, math.nan, ns / 1e9), True
    if array.dtype.kind == "m":
        nat = np.isnat(array)
        ns = array.astype("timedelta64[ns]").astype(np.int64)
        return np.where(nat, math.nan, ns / 1e9), False
    if array.dtype.kind in "biuf":
        return array.astype(np.float64), False
    out = np.empty(len(array))
    kinds = set()
    for i, v in enumerate(array):
        stamp, kind = _stamp(v)
        if kind is None:
            raise _core.DataError(f"{description}, row {i + 1}: {name} = {v!r} is neither a number of seconds nor "
                                  "an ISO-8601 date-time")
        out[i] = stamp
        if kind != "missing":
            kinds.add(kind)
    if len(kinds) > 1:
        raise _core.DataError(f"{description}: column {name!r} mixes numbers and date-times")
    return out, kinds == {"date"}


def _stamp(value: Any) -> tuple[float, str | None]:
    """One stamp as (seconds, kind): kind "number", "date", "missing", or
    None if it is neither."""
    if value is None or (isinstance(value, float) and math.isnan(value)) or value == "":
        return math.nan, "missing"
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        return float(value), "number"
    if isinstance(value, datetime.timedelta):
        return value.total_seconds(), "number"
    if isinstance(value, str):
        try:
            return float(value), "number"
        except ValueError:
            pass
        try:
            value = datetime.datetime.fromisoformat(value.strip().replace("Z", "+00:00"))
        except ValueError:
            return math.nan, None
    if isinstance(value, datetime.datetime):
        if value.tzinfo is not None:
            return value.timestamp(), "date"
        return (value - _UNIX_EPOCH) / datetime.timedelta(seconds=1), "date"
    return math.nan, None


def format_time(t: float, epoch: bool) -> str:
    """A time stamp for a report: ``12.5 s``, or for a log of date-times
    (``Log.epoch``) ``2024-12-17 10:15:02.5 UTC``."""
    if not epoch or not math.isfinite(t):
        return f"{t:.12g} s"
    when = _UNIX_EPOCH + datetime.timedelta(seconds=t)
    text = when.isoformat(sep=" ", timespec="microseconds").rstrip("0").rstrip(".")
    return f"{text} UTC"


def _label_values(names: list[str]) -> np.ndarray:
    """CSV cycle ids: ints where every id is one, else the text; an empty
    field, or one that reads as a NaN (as in the number columns), is
    missing."""
    names = [None if not n or _reads_as_nan(n) else n for n in names]
    try:
        return np.array([None if n is None else int(n) for n in names], dtype=object)
    except ValueError:
        return np.array(names, dtype=object)


def _reads_as_nan(text: str) -> bool:
    try:
        return math.isnan(float(text))
    except ValueError:
        return False


def _delimiter(f: Any) -> str:
    """The field separator of the header line (the core's rule, as the
    stream's); the file is rewound."""
    header = f.readline()
    f.seek(0)
    return _core.delimiter(header)


def _read_parquet(path: str) -> Any:
    """The Parquet file as a frame (pandas with pyarrow, else polars); a
    file that is not Parquet is a DataError, not the reader's own."""
    reader = None
    try:
        import pandas
        import pyarrow  # noqa: F401  (pandas reads Parquet through it)

        reader = pandas.read_parquet
    except ImportError:
        try:
            import polars

            reader = polars.read_parquet
        except ImportError:
            raise MissingExtraError(
                f"reading the Parquet file {path} needs pandas with pyarrow, or polars: pip install 'hsa[parquet]'"
            ) from None
    try:
        return reader(path)
    except OSError as err:
        if not isinstance(err, (FileNotFoundError, PermissionError, IsADirectoryError)):
            raise _core.DataError(f"{path}: not a readable Parquet file ({err})") from None
        raise _core.FileError(f"cannot read {path}: {err.strerror or err}") from None
    except Exception as err:  # noqa: BLE001 - pyarrow and polars raise their own kinds
        raise _core.DataError(f"{path}: not a readable Parquet file ({type(err).__name__}: {err})") from None


def _from_frame(
    frame: Any, wanted: list[str], description: str, labels: str | None, time: str | None, named_with: dict[str, str]
) -> tuple[dict[str, np.ndarray], bool]:
    keys = list(frame.keys() if isinstance(frame, dict) else frame.columns)
    index = _indices([str(c) for c in keys], wanted + ([labels] if labels is not None else []), description, named_with)
    out, epoch = {}, False
    if labels is not None:
        column = frame[keys[index[labels]]]
        values = column.to_numpy() if hasattr(column, "to_numpy") else column
        out[labels] = np.asarray(values, dtype=object).reshape(-1)
    for name in wanted:
        column = frame[keys[index[name]]]
        if name == time and getattr(getattr(column, "dt", None), "tz", None) is not None:
            column = column.dt.tz_convert("UTC").dt.tz_localize(None)  # pandas, zone-aware: UTC datetime64
        values = column.to_numpy() if hasattr(column, "to_numpy") else column
        if name == time:
            out[name], epoch = _seconds(values, name, description)
            continue
        if np.asarray(values).dtype.kind == "b":  # as the arrays of assess: True is not a position
            raise _core.DataError(f"{description}: column {name!r} is boolean; pass numbers")
        try:
            array = np.asarray(values, dtype=np.float64)
        except (TypeError, ValueError):
            raise _core.DataError(f"{description}: column {name!r} is not numeric") from None
        if array.ndim != 1:
            raise _core.DataError(f"{description}: column {name!r} is not one-dimensional")
        out[name] = array
    lengths = {name: len(values) for name, values in out.items()}
    if len(set(lengths.values())) > 1:  # a dict's columns may differ
        shown = ", ".join(f"{name!r} has {n}" for name, n in lengths.items())
        raise _core.DataError(f"{description}: the columns differ in length ({shown} rows)")
    return out, epoch


def _indices(header: list[str], wanted: list[str], description: str, named_with: dict[str, str]) -> dict[str, int]:
    """The column of each wanted name (the core's rule, as the stream's:
    exact, else the one differing only in case)."""
    index = {}
    for name in wanted:
        try:
            index[name] = _core.find_column(header, name, named_with.get(name))
        except _core.HsaError as err:
            raise type(err)(f"{description}: {err}") from None
    found: dict[int, str] = {}
    for name, i in index.items():
        if i in found and found[i] != name:
            raise _core.DataError(f"{description}: {found[i]!r} and {name!r} are the same column {header[i]!r}: "
                                  "each signal needs its own column")
        found[i] = name
    return index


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
