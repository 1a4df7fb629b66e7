"""A fleet of axes: one fitted Assessor per axis id, fitted from and
applied to long-format frames (one row per axis and sample).

``Fleet.fit(frame)`` groups the rows by the axis column, reads each
group as a log (``hsa.read_log``: sample time, gaps, units) and fits one
Assessor per axis, in parallel threads (each fit releases the GIL).
``Fleet.assess(frame)`` gives one row per axis and spot. An axis of the
frame without a model is an error by default (``unknown="error"``), or is
left out and listed in the result's ``attrs["unknown_axes"]``
(``unknown="skip"``); any other problem of an axis's rows (a time step
different from its model's, duplicate time stamps) is an error naming
the axis; a column missing from the frame is one naming the column. Rows
without an axis id (NaN, None) are an error, not left out. On a cluster, ``hsa.dask`` runs the same per partition.

The groups need not be axes: ``Fleet(by="load", cycle="group",
aux=["current"])`` fits one model per operating condition of a cyclic log
with extra channels, and ``assess`` sends each cycle to its condition's
model.
"""

from __future__ import annotations

import inspect
import json
import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Iterator, Mapping

import numpy as np

from hsa import _core, _extras
from hsa._estimators import Assessor, NotFittedError, _Estimator
from hsa._paths import write_file
from hsa.assessment import SPOT_COLUMNS
from hsa.logs import aux_columns, read_log

#: The columns of ``Fleet.assess``'s result, in order (after the axis).
RESULT_COLUMNS = SPOT_COLUMNS
#: Fleet files: the format name and the version this code writes.
FORMAT, VERSION = "hsa-fleet", 1


class Fleet(_Estimator):
    """One fitted ``hsa.Assessor`` per axis.

    Parameters
    ----------
    by : str
        The axis-id column of the frames (default ``"axis"``).
    t, r, y, units, cycle, aux, error
        The log columns and unit, as for ``hsa.read_log`` (``cycle``: the
        column naming each row's cycle; ``aux``: extra channels;
        ``error``: a tracking error r - y in place of y).
    settings : dict
        ``hsa.Assessor`` settings for every axis (default: the Assessor's,
        with ``spot_seconds=5.0``, the paper's spot length at any rate,
        unless ``window`` or ``spot_seconds`` is given).
    n_jobs : int or None
        Threads for fitting and assessing (default None: the CPU count; as
        in scikit-learn, -1 is every CPU, -2 all but one).

    After ``fit``: ``models_`` (axis -> Assessor), ``fleet[axis]``,
    ``len(fleet)``, ``list(fleet)`` (the axes). A fleet pickles, and
    ``save`` / ``load`` keep it in one versioned JSON file.

    Example
    -------
    >>> fleet = hsa.Fleet().fit(healthy)       # columns axis, t, r, y  # doctest: +SKIP
    >>> spots = fleet.assess(today)             # axis, spot, time_s, cv, ... # doctest: +SKIP
    """

    def __init__(
        self,
        by: str = "axis",
        t: str = "t",
        r: str = "r",
        y: str | None = None,
        units: str = "m",
        settings: dict[str, Any] | None = None,
        n_jobs: int | None = None,
        cycle: str | None = None,
        aux: Any = (),
        error: str | None = None,
    ) -> None:
        self.by, self.t, self.r, self.y, self.units = by, t, r, y, units
        self.settings = settings
        self.n_jobs = n_jobs
        self.cycle = cycle
        self.aux = aux
        self.error = error

    # -- fitting -----------------------------------------------------------

    def fit(self, frame: Any) -> "Fleet":
        """Fits one Assessor per axis of ``frame`` (a pandas DataFrame, long
        format: the axis column, t, r, y); returns self."""
        groups = self._groups(frame)
        if not groups:
            raise _core.DataError("the frame has no rows: no axis to fit")
        # a history (and a CSV) knows an axis by its name as text
        named: dict[str, Any] = {}
        for axis, _ in groups:
            if str(axis) in named:
                raise _core.DataError(f"{self.by} {named[str(axis)]!r} and {axis!r} are both {str(axis)!r} as text "
                                      "(the name a history records and a CSV log reads): give them distinct names")
            named[str(axis)] = axis
        given = self.settings or {}
        if not isinstance(given, Mapping):
            raise _core.ParameterError(f"settings is a dict of Assessor settings, not {given!r}")
        # the paper's 5 s spots at any rate, unless the spot is set
        settings = given if {"window", "spot_seconds"} & set(given) else {"spot_seconds": 5.0, **given}
        unknown = sorted(set(settings) - set(inspect.signature(Assessor).parameters))
        if unknown:
            raise _core.ParameterError(f"settings: {', '.join(map(repr, unknown))} "
                                       f"{'is not an Assessor setting' if len(unknown) == 1 else 'are not Assessor settings'}")
        Assessor(**settings)  # bad values fail here, before any work

        def fit_one(item: tuple[Any, Any]) -> tuple[Any, Assessor]:
            axis, rows = item
            of = f"{self.by} {axis!r}: "
            return axis, _for_axis(axis, lambda: Assessor(**settings)._fit(self._log(rows), None, False, None, of),
                                   self.by)

        self.models_ = dict(self._map(fit_one, groups))
        return self

    # -- assessing ---------------------------------------------------------

    def assess(self, frame: Any, unknown: str = "error", history: Any = None, at: Any = None,
               diagnoser: Any = None) -> Any:
        """One row per axis and spot of ``frame`` (pandas DataFrame):
        ``axis, spot, cycle, time_s, status, md, cv, severity_db, health, alarm,
        bad_samples``; axes in sorted order, spots in time order.

        ``unknown``: ``"error"`` (default) raises ``DataError`` naming the
        axes of the frame without a model; ``"skip"`` leaves them out and
        lists them in the result's ``attrs["unknown_axes"]``.

        ``history``: an ``hsa.History`` (or its file or URL) that records
        every axis's run, in one transaction, under the axis's name as text,
        at ``at`` (as ``History.record``; default: each axis's first
        date-time stamp, else now).

        ``diagnoser``: a fitted ``hsa.Diagnoser`` adds a ``fault`` column
        (its label per spot: "normal" where not in alarm) and records each
        run's fault in the history."""
        from hsa.history import History

        models = self._models()
        if unknown not in ("error", "skip"):
            raise _core.ParameterError(f"unknown must be 'error' or 'skip', got {unknown!r}")
        groups = self._groups(frame)
        missing = [axis for axis, _ in groups if axis not in models]
        if missing and unknown == "error":
            raise _core.DataError(
                f"no model for {self.by} {', '.join(map(repr, missing[:10]))}"
                + (f" and {len(missing) - 10} more" if len(missing) > 10 else "")
                + f" (the fleet has {', '.join(map(repr, sorted(models, key=str)[:10]))}"
                + (" ..." if len(models) > 10 else "")
                + "; fit them, or assess with unknown='skip', hsa assess --unknown skip)"
            )

        def assess_log(axis: Any, rows: Any) -> tuple[Any, Any]:
            log = self._log(rows)
            return models[axis].assess(log), at if at is not None else (float(log.t[0]) if log.epoch else None)

        def assess_one(item: tuple[Any, Any]) -> tuple[Any, Any, Any]:
            axis, rows = item
            return (axis, *_for_axis(axis, lambda: assess_log(axis, rows), self.by))

        assessed = self._map(assess_one, [(a, rows) for a, rows in groups if a in models])
        named = [
            _for_axis(axis, lambda: diagnoser.named(result), self.by) if diagnoser is not None else (None, None)
            for axis, result, _ in assessed
        ]
        if history is not None:
            # opened once there is something to record: a log that cannot
            # be read leaves no empty history behind
            history = history if isinstance(history, History) else History(history)
            history.record_many(
                [(str(axis), result, when, verdict) for (axis, result, when), (_, verdict) in zip(assessed, named)]
            )
        faults = [labels for labels, _ in named] if diagnoser is not None else None
        table = result_frame([(axis, result) for axis, result, _ in assessed], self.by, faults)
        table.attrs["unknown_axes"] = missing
        return table

    # -- access, persistence ---------------------------------------------

    def __getitem__(self, axis: Any) -> Assessor:
        models = self._models()
        try:
            return models[axis]
        except KeyError:
            raise KeyError(f"no model for axis {axis!r}") from None

    def __len__(self) -> int:
        return len(self._models())

    def __iter__(self) -> Iterator[Any]:
        return iter(self._models())

    def __contains__(self, axis: Any) -> bool:
        return axis in self._models()

    def __repr__(self) -> str:
        # the settings given (those not at their defaults), as scikit-learn shows them
        defaults = {name: p.default for name, p in inspect.signature(Fleet.__init__).parameters.items()}
        shown = [f"{name}={value!r}" for name, value in self.get_params().items()
                 if name == "by" or not _same(value, defaults.get(name))]
        fitted = f", {len(self.models_)} models" if "models_" in self.__dict__ else ""
        return f"Fleet({', '.join(shown)}{fitted})"

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the fleet as one versioned JSON file (each axis's model
        file inside), atomically as ``Assessor.save`` does."""
        models = self._models()
        document = {
            "format": FORMAT,
            "version": VERSION,
            "columns": {"by": self.by, "t": self.t, "r": self.r, "y": self.y, "units": self.units,
                        "cycle": self.cycle, "aux": _aux_json(self.aux), "error": self.error},
            "settings": self.settings,
            "axes": [[_axis_json(axis), json.loads(m.model_.to_json())] for axis, m in models.items()],
        }
        write_file(path, json.dumps(document))

    @classmethod
    def load(cls, path: str | os.PathLike[str], n_jobs: int | None = None) -> "Fleet":
        """Reads a file written by ``save`` (``FileError`` if it cannot be
        read, ``DataError`` if it does not hold a fleet, as for a model
        file); ``n_jobs`` as in the constructor (not kept in the file)."""
        try:
            with open(path, encoding="utf-8") as f:
                document = json.load(f)
        except OSError as err:
            raise _core.FileError(f"cannot read {os.fspath(path)!r}: {err.strerror or err}") from None
        except (UnicodeDecodeError, json.JSONDecodeError) as err:
            raise _core.DataError(f"{os.fspath(path)!r} is not a fleet file: {err}") from None
        if not isinstance(document, dict) or document.get("format") != FORMAT:
            found = document.get("format") if isinstance(document, dict) else None
            raise _core.DataError(
                f"{os.fspath(path)!r} is not a fleet file: its format is {found!r}, a fleet file's {FORMAT!r}"
                + (" (a single axis's model file: read it with hsa.Assessor.load)" if found == "hsa-assessor" else "")
            )
        if document.get("version") != VERSION:
            raise _core.DataError(
                f"fleet file version {document.get('version')!r} is not supported (this hsa reads {VERSION})"
            )
        try:
            fleet = cls(**document["columns"], settings=document["settings"], n_jobs=n_jobs)
            axes = [(axis, model) for axis, model in document["axes"]]
        except (KeyError, TypeError, ValueError) as err:
            raise _core.DataError(f"{os.fspath(path)!r}: invalid fleet file: {err}") from None
        fleet.models_ = {}
        for axis, model in axes:
            try:
                fleet.models_[axis] = Assessor._from_model(_core.Assessor(json.dumps(model)))
            except (TypeError, ValueError) as err:
                raise _core.DataError(f"{os.fspath(path)!r}: the model of {fleet.by} {axis!r}: {err}") from None
        return fleet

    # -- helpers -----------------------------------------------------------

    def _unfitted(self, n_jobs: int | None = None) -> "Fleet":
        """A new unfitted fleet with these settings (``n_jobs`` if given)."""
        return Fleet(self.by, self.t, self.r, self.y, self.units, self.settings,
                     self.n_jobs if n_jobs is None else n_jobs, self.cycle, self.aux, self.error)

    def _models(self) -> dict[Any, Assessor]:
        try:
            return self.__dict__["models_"]
        except KeyError:
            raise NotFittedError("this Fleet is not fitted yet: call fit() first") from None

    def _groups(self, frame: Any) -> list[tuple[Any, Any]]:
        """(axis, rows) per axis, axes sorted, rows in time order."""
        if not hasattr(frame, "groupby") or not hasattr(frame, "columns"):
            raise _core.ParameterError(f"a fleet frame is a pandas DataFrame, got {type(frame).__name__}")
        measured = self.error if self.error is not None else (self.y or "y")
        wanted = (self.by, self.t, self.r, measured, *([self.cycle] if self.cycle else []), *aux_columns(self.aux).values())
        missing = [c for c in wanted if c not in frame.columns]
        if missing:
            raise _core.DataError(
                f"the frame has no column {', '.join(map(repr, missing))} (columns: "
                f"{', '.join(map(str, frame.columns))}); name them with by=, t=, r=, y= (or error=), cycle=, aux="
            )
        unlabelled = int(frame[self.by].isna().sum())
        if unlabelled:
            raise _core.DataError(
                f"{unlabelled} rows have no {'axis id' if self.by == 'axis' else repr(self.by) + ' value'} "
                f"(NaN or None in column {self.by!r}); "
                "label or drop them"
            )
        return [(_plain(axis), self._in_time_order(rows)) for axis, rows in frame.groupby(self.by, sort=True)]

    def _in_time_order(self, rows: Any) -> Any:
        """An axis's rows sorted by time; left as they are when already in
        order, or when a stamp is missing (sorting would move it to the end;
        read_log names it where it is)."""
        t = rows[self.t]
        if t.is_monotonic_increasing or t.isna().any():
            return rows
        return rows.sort_values(self.t, kind="stable")

    def _log(self, rows: Any) -> Any:
        return read_log(rows, t=self.t, r=self.r, y=self.y, units=self.units, cycle=self.cycle, aux=self.aux,
                        error=self.error)

    def _map(self, work: Any, items: list[Any]) -> list[Any]:
        jobs = _jobs(self.n_jobs)
        if jobs == 1 or len(items) < 2:
            return [work(item) for item in items]
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            return list(pool.map(work, items))


def _aux_json(aux: Any) -> list[str] | dict[str, str]:
    """``aux`` as a fleet file keeps it: the list of columns, or the dict
    ``{channel: column}`` when a channel is read from another column."""
    columns = aux_columns(aux)
    return list(columns) if all(name == column for name, column in columns.items()) else columns


def _same(value: Any, default: Any) -> bool:
    """Whether a setting is its default (``aux`` given as a list or a tuple alike)."""
    if isinstance(value, (list, tuple)) and isinstance(default, (list, tuple)):
        return list(value) == list(default)
    return value is default or (isinstance(value, (str, int, float)) and value == default)


def _jobs(n_jobs: Any) -> int:
    """Threads for ``n_jobs``: None for every CPU, a positive count, or
    scikit-learn's negative counts (-1 every CPU, -2 all but one)."""
    cpus = os.cpu_count() or 1
    if n_jobs is None:
        return cpus
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, (int, np.integer)) or n_jobs == 0:
        raise _core.ParameterError(f"n_jobs is None, a positive number of threads or a negative one as in "
                                   f"scikit-learn (-1 every CPU, -2 all but one), got {n_jobs!r}")
    return int(n_jobs) if n_jobs > 0 else max(1, cpus + 1 + int(n_jobs))


def result_frame(results: list[tuple[Any, Any]], by: str = "axis", faults: list[Any] | None = None) -> Any:
    """The long result frame of (axis, Assessment) pairs; ``faults``, one
    label array per pair, adds the ``fault`` column."""
    pandas = _extras.require("pandas", "a fleet's result frame")
    parts = []
    for axis, a in results:
        columns = a.spot_columns()
        parts.append({by: np.asarray([axis] * len(a)), **{name: columns[name] for name in RESULT_COLUMNS}})
    names = (by, *RESULT_COLUMNS)
    if faults is not None:
        for part, labels in zip(parts, faults):
            part["fault"] = labels
        names = (*names, "fault")
    if not parts:
        table = empty_result(by)
        return table.assign(fault=pandas.Series(dtype=object)) if faults is not None else table
    return pandas.DataFrame({name: np.concatenate([p[name] for p in parts]) for name in names})


def empty_result(by: str = "axis", axis_dtype: Any = object) -> Any:
    """A result frame with no rows and the result's dtypes (Dask's ``meta``)."""
    pandas = _extras.require("pandas", "a fleet's result frame")
    dtypes = {
        by: axis_dtype, "spot": np.int64, "cycle": object, "time_s": np.float64, "status": object, "md": np.float64,
        "cv": np.float64, "severity_db": np.float64, "health": np.float64, "alarm": bool,
        "bad_samples": np.int64,
    }
    return pandas.DataFrame({name: pandas.Series(dtype=dtype) for name, dtype in dtypes.items()})


def _for_axis(axis: Any, work: Any, by: str = "axis") -> Any:
    """``work()``, an hsa error re-raised as the same class naming the group
    (``by`` = its value)."""
    try:
        return work()
    except _core.HsaError as err:
        raise type(err)(f"{by} {axis!r}: {err}") from None


def _plain(axis: Any) -> Any:
    """A NumPy scalar axis id as the Python int / str / float it holds."""
    return axis.item() if isinstance(axis, np.generic) else axis


def _axis_json(axis: Any) -> Any:
    if isinstance(axis, (str, int, float)) and not isinstance(axis, bool):
        return axis
    raise _core.ParameterError(f"a saved fleet's axis ids are str, int or float, got {axis!r}")
