"""The history of an axis: every assessment kept, its trend, and when it
must be serviced (docs/prognosis.md).

``History("plant.db")`` is an SQLite file; ``History("postgresql://...")``
any SQLAlchemy URL, such as a PostgreSQL server shared by many gateways.
The schema (version ``SCHEMA_VERSION``, upgraded in place by
``MIGRATIONS``) is plain SQL that any client reads:

- ``hsa_schema(version)``: one row;
- ``axes(id, name)``: one row per axis, ``name`` unique;
- ``runs(id, axis_id, at, recorded_at, spots, assessed, health_median,
  health_min, severity_median, alarms, diagnosis)``: one row per recorded
  run, ``at`` and ``recorded_at`` in epoch seconds (UTC);
- ``spots(run_id, spot, cycle, time_s, status, md, cv, severity_db, health,
  alarm)``: the run's spots, as ``Assessment.to_frame()`` has them.

A run is recorded in one transaction: whole or not at all. The forecast
itself is computed in Rust (``hsa._core.forecast``), where an edge
device has it too.
"""

from __future__ import annotations

import contextlib
import os
import statistics
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from hsa import _core, _extras
from hsa._paths import save_figure
from hsa.assessment import Assessment

SCHEMA_VERSION = 1
# health: a distance 1.86 times the half-health distance (docs/prognosis.md)
DEFAULT_LIMIT = 0.35


def _tables(sqlalchemy: Any) -> Any:
    """The schema of version 1 as SQLAlchemy tables."""
    sa = sqlalchemy
    meta = sa.MetaData()
    sa.Table("hsa_schema", meta, sa.Column("version", sa.Integer, nullable=False))
    sa.Table(
        "axes", meta,
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("name", sa.Text, nullable=False, unique=True),
    )
    sa.Table(
        "runs", meta,
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("axis_id", sa.Integer, sa.ForeignKey("axes.id"), nullable=False),
        sa.Column("at", sa.Float, nullable=False),
        sa.Column("recorded_at", sa.Float, nullable=False),
        sa.Column("spots", sa.Integer, nullable=False),
        sa.Column("assessed", sa.Integer, nullable=False),
        sa.Column("health_median", sa.Float),
        sa.Column("health_min", sa.Float),
        sa.Column("severity_median", sa.Float),
        sa.Column("alarms", sa.Integer),
        sa.Column("diagnosis", sa.Text),
        sa.Index("runs_axis_at", "axis_id", "at"),
    )
    sa.Table(
        "spots", meta,
        sa.Column("run_id", sa.Integer, sa.ForeignKey("runs.id"), primary_key=True),
        sa.Column("spot", sa.Integer, primary_key=True),
        sa.Column("cycle", sa.Integer),
        sa.Column("time_s", sa.Float),
        sa.Column("status", sa.Text, nullable=False),
        sa.Column("md", sa.Float),
        sa.Column("cv", sa.Float),
        sa.Column("severity_db", sa.Float),
        sa.Column("health", sa.Float),
        sa.Column("alarm", sa.Boolean),
    )
    return meta


def _create_v1(connection: Any, sqlalchemy: Any) -> None:
    _tables(sqlalchemy).create_all(connection)


# version -> the step that brings a history of the version before to it
MIGRATIONS: dict[int, Callable[[Any, Any], None]] = {1: _create_v1}


def _epoch(at: Any, name: str = "at") -> float:
    """Epoch seconds of ``at``: a datetime (naive = UTC), numpy datetime64,
    ISO-8601 text or a number of seconds, read as a log's time stamps are."""
    from hsa.logs import _seconds

    if isinstance(at, (bool, np.bool_)) or isinstance(at, np.floating) and np.finfo(at.dtype).nmant < 52:
        # True is 1 s after 1970; a float32 of epoch seconds is a minute off
        raise _core.ParameterError(f"{name} = {at!r} is not a time: give a date-time or float64 epoch seconds")
    try:
        (seconds,), _ = _seconds(np.asarray([at]), name, "the run's time")
    except (_core.DataError, ValueError, TypeError):
        raise _core.ParameterError(f"{name} = {at!r} is neither a date-time nor a number of epoch seconds") from None
    if not np.isfinite(seconds):
        raise _core.ParameterError(f"{name} = {at!r} is not a time")
    if not _EARLIEST <= seconds <= _LATEST:
        raise _core.ParameterError(
            f"{name} = {at!r} is outside the dates a history holds (1677-09-22 to 2262-04-11: "
            "pandas' time stamps, in which trend gives them)"
        )
    return float(seconds)


# the epoch seconds of pandas' nanosecond time stamps (int64 ns)
_EARLIEST, _LATEST = -9223372036.0, 9223372036.0


# a run row's and a spot row's columns, in the order of their inserts
_RUN_INSERT_FIELDS = ("axis_id", "at", "recorded_at", "spots", "assessed", "health_median", "health_min",
                      "severity_median", "alarms", "diagnosis")
_SPOT_FIELDS = ("run_id", "spot", "cycle", "time_s", "status", "md", "cv", "severity_db", "health", "alarm")
# rows per INSERT: 96 x 10 values stay under the 999 variables older
# SQLite builds allow in one statement
_SPOTS_PER_STATEMENT = 96


def _spot_rows(runs: list[tuple[int, dict[str, np.ndarray]]]) -> list:
    """The spot rows of runs, each ``(run id, spot columns)``, as Python
    values one row after another in the order of _SPOT_FIELDS, NaN as NULL
    (None); built column by column over the whole batch at once."""
    counts = [len(spots["status"]) for _, spots in runs]
    rows = np.empty((sum(counts), len(_SPOT_FIELDS)), dtype=object)
    rows[:, 0] = np.repeat(np.array([run_id for run_id, _ in runs], dtype=np.int64), counts)
    for j, name in enumerate(_SPOT_FIELDS[1:], start=1):
        column = np.concatenate([np.asarray(spots[name]) for _, spots in runs])
        if column.dtype.kind == "f":
            values = column.astype(object)  # Python floats, then NULL where NaN
            values[np.isnan(column)] = None
            rows[:, j] = values
        else:
            rows[:, j] = column  # Python ints, bools and texts
    return rows.ravel().tolist()


def check_target(target: Any) -> str:
    """``target`` of ``History(target)`` as a string, else the error it
    would raise: not a path or URL, or a file in a folder that is not there
    (nothing is made: a history is opened where it can be)."""
    if not isinstance(target, (str, os.PathLike)):
        raise _core.ParameterError(f"a history is a file path or an SQLAlchemy URL, got {type(target).__name__}")
    target = os.fspath(target)
    if target.startswith("sqlite") and target.split("?")[0] in ("sqlite://", "sqlite:///", "sqlite:///:memory:"):
        raise _core.ParameterError(f"history {target!r}: an in-memory SQLite database is not a history (each "
                                   "connection would see its own, and nothing is kept): give a file")
    folder = os.path.dirname(os.path.abspath(target))
    if "://" not in target and not os.path.isdir(folder):
        above = next((p for p in (folder, *map(str, Path(folder).parents)) if os.path.exists(p)), None)
        why = f"{above!r} is a file, not a folder" if above and not os.path.isdir(above) else \
            f"the folder {folder!r} does not exist"
        raise _core.FileError(f"cannot open history {target!r}: {why}")
    return target


class History:
    """Every recorded assessment of every axis, in an SQL database.

    Parameters
    ----------
    target : str or os.PathLike
        A file path (SQLite, created if missing) or an SQLAlchemy URL
        (``postgresql://user@/db?host=/run/postgresql``).
    """

    def __init__(self, target: Any) -> None:
        sa = _extras.require("sqlalchemy", "hsa.History")
        self._sa = sa
        target = check_target(target)
        self.url = target if "://" in target else f"sqlite:///{os.path.abspath(target)}"
        # what messages show of the URL: never its password
        self._shown = _without_password(sa, self.url)
        shown = _without_password(sa, target)
        sqlite = self.url.startswith("sqlite")

        def engine(begin: str) -> Any:
            try:
                made = sa.create_engine(
                    self.url,
                    # SQLite: wait for another writer instead of failing at once
                    connect_args={"timeout": 60} if sqlite else {},
                )
            except ImportError as error:  # the URL's driver is not installed
                raise _extras.MissingExtraError(
                    f"history {shown!r} needs its database driver ({error.name}): for PostgreSQL "
                    "pip install 'hsa[postgresql]'"
                ) from None
            except Exception as error:  # an unknown dialect, a bad URL
                raise _core.ParameterError(f"cannot open history {shown!r}: {_one_line(error)}") from None
            if sqlite:
                sa.event.listen(made, "connect", _sqlite_pragmas)
                sa.event.listen(made, "begin", lambda connection: connection.exec_driver_sql(begin))
            return made

        # SQLite: a write takes the file's write lock when it begins (BEGIN
        # IMMEDIATE), so two writers queue instead of deadlocking; reads
        # take none (WAL: they see the last commit)
        self._writer = engine("BEGIN IMMEDIATE")
        self._reader = engine("BEGIN") if sqlite else self._writer
        self._meta = _tables(sa)
        self._axis_ids: dict[str, int] = {}
        self._runs_query: Any = None
        # the driver's own placeholders (sqlite3: qmark; psycopg: format)
        self._paramstyle = self._writer.dialect.paramstyle
        self._driver_error = self._writer.dialect.dbapi.Error
        self._inserts: dict[tuple[str, int], str] = {}
        self._migrate()

    def __repr__(self) -> str:
        return f"History({self._shown!r})"

    def __reduce__(self) -> tuple:
        # the connections stay behind: a copy opens the same database
        return History, (self.url,)

    def _table(self, name: str) -> Any:
        return self._meta.tables[name]

    def _migrate(self) -> None:
        """Creates or upgrades the schema. A history already of this
        version is only read (no write lock: a reader does not wait for a
        writer, and a read-only copy opens)."""
        with self._connect() as connection:
            if self._schema_of(connection) == SCHEMA_VERSION:
                return
        with self._connect(write=True) as connection:
            version = self._schema_of(connection)
            for step in range(version + 1, SCHEMA_VERSION + 1):
                MIGRATIONS[step](connection, self._sa)
            if version < SCHEMA_VERSION:
                schema = self._table("hsa_schema")
                connection.execute(schema.delete())
                connection.execute(schema.insert().values(version=SCHEMA_VERSION))

    def _schema_of(self, connection: Any) -> int:
        """The schema version of the database (0: empty); an error for one
        that is not a history or is newer than this hsa reads."""
        sa = self._sa
        inspector = sa.inspect(connection)
        version = 0
        if inspector.has_table("hsa_schema"):
            row = connection.execute(sa.select(self._table("hsa_schema").c.version)).first()
            version = row[0] if row else 0
        elif inspector.get_table_names():
            raise _core.FileError(f"{self._shown} holds tables but no hsa_schema: not an hsa history")
        if version > SCHEMA_VERSION:
            raise _core.FileError(
                f"{self._shown} is a history of schema version {version}; this hsa reads up to "
                f"{SCHEMA_VERSION}: upgrade hsa"
            )
        return int(version)

    @contextlib.contextmanager
    def _connect(self, write: bool = False) -> Any:
        """A connection in a transaction, committed on leaving without an
        error and rolled back otherwise; a database error is a FileError."""
        try:
            with (self._writer if write else self._reader).begin() as connection:
                yield connection
        except (self._sa.exc.SQLAlchemyError, self._driver_error) as error:
            # the driver's own error: from a statement on its cursor
            reason = getattr(error, "orig", None) or error
            raise _core.FileError(f"history {self._shown}: {_one_line(reason)}") from None

    @property
    def schema_version(self) -> int:
        with self._connect() as connection:
            return int(connection.execute(self._sa.select(self._table("hsa_schema").c.version)).scalar_one())

    def record(self, axis: str, assessment: Assessment, at: Any = None, diagnosis: str | None = None) -> int:
        """Records one run of ``axis``: its spots and their outputs, at the
        time ``at`` (a datetime, naive = UTC; an ISO-8601 text; epoch
        seconds; or the hsa.Log it was assessed from, whose first stamp is
        used when it holds date-times; default: now). The run is written in
        one transaction, whole or not at all. Returns the run's id."""
        return self.record_many([(axis, assessment, at, diagnosis)])[0]

    def record_many(self, runs: Any) -> list[int]:
        """Records many runs, each ``(axis, assessment)``, ``(axis,
        assessment, at)`` or ``(axis, assessment, at, diagnosis)`` as in
        ``record``, in one transaction: all of them or none. Returns their
        ids. (One transaction per batch, not per run: the fast way to
        record a fleet's day.)"""
        prepared = [_prepared(*_unpacked(item)) for item in runs]
        if not prepared:
            return []
        sa = self._sa
        axes = self._table("axes")
        known = {}
        with self._connect(write=True) as connection:
            for axis, _, _ in prepared:
                # an axis's id never changes once written: known ones are kept
                if axis in known:
                    continue
                axis_id = self._axis_ids.get(axis)
                if axis_id is None:
                    axis_id = connection.execute(sa.select(axes.c.id).where(axes.c.name == axis)).scalar()
                if axis_id is None:
                    axis_id = connection.execute(axes.insert(), {"name": axis}).inserted_primary_key[0]
                known[axis] = axis_id
            # each run's row, its id back; then every spot of every run, many
            # rows to an INSERT: on the driver's own cursor, inside the
            # transaction SQLAlchemy began (its statement layer costs as much
            # again as the database's work)
            cursor = connection.connection.cursor()
            try:
                ids = []
                insert = self._insert_sql("runs", _RUN_INSERT_FIELDS, 1) + " RETURNING id"
                for axis, run, _ in prepared:
                    cursor.execute(insert, (known[axis], *(run[f] for f in _RUN_INSERT_FIELDS[1:])))
                    ids.append(int(cursor.fetchone()[0]))
                self._insert_spots(cursor, _spot_rows(list(zip(ids, (spots for _, _, spots in prepared)))))
            finally:
                cursor.close()
        self._axis_ids.update(known)
        return ids

    def _insert_spots(self, cursor: Any, values: list) -> None:
        """Inserts spot rows, given as their values one row after another,
        _SPOTS_PER_STATEMENT rows to a statement: the driver binds a
        multi-row VALUES at a third less cost than one row at a time."""
        width = len(_SPOT_FIELDS)
        step = _SPOTS_PER_STATEMENT * width
        whole = len(values) // step * step
        if whole:
            chunks = [tuple(values[i:i + step]) for i in range(0, whole, step)]
            cursor.executemany(self._insert_sql("spots", _SPOT_FIELDS, _SPOTS_PER_STATEMENT), chunks)
        if whole < len(values):
            rows = (len(values) - whole) // width
            cursor.execute(self._insert_sql("spots", _SPOT_FIELDS, rows), tuple(values[whole:]))

    def _insert_sql(self, table: str, fields: tuple[str, ...], rows: int) -> str:
        """The driver's INSERT of ``rows`` rows of ``fields``, in its own
        placeholders."""
        key = (table, rows)
        if key not in self._inserts:
            width, style = len(fields), self._paramstyle
            marks = ["?" if style == "qmark" else f":{i + 1}" if style == "numeric" else "%s"
                     for i in range(rows * width)]
            tuples = ", ".join(f"({', '.join(marks[r * width:(r + 1) * width])})" for r in range(rows))
            self._inserts[key] = f"INSERT INTO {table} ({', '.join(fields)}) VALUES {tuples}"
        return self._inserts[key]

    def axes(self) -> list[str]:
        """The recorded axes, by name."""
        axes = self._table("axes")
        with self._connect() as connection:
            return [r[0] for r in connection.execute(self._sa.select(axes.c.name).order_by(axes.c.name))]

    def trend(self, axis: str) -> Any:
        """One row per recorded run of ``axis``, in time order, as a pandas
        DataFrame: run, at (epoch s), time (UTC date-time), spots, assessed,
        health_median, health_min, severity_median, alarms, diagnosis."""
        pandas = _extras.require("pandas", "History.trend()")
        rows = self._runs(axis)
        frame = pandas.DataFrame(rows, columns=_TREND_COLUMNS)
        # one dtype whatever the values: NaN for a run without an assessed spot
        for column in ("at", "health_median", "health_min", "severity_median"):
            frame[column] = frame[column].astype("float64")
        frame.insert(2, "time", pandas.to_datetime(frame["at"], unit="s", utc=True).astype("datetime64[ns, UTC]"))
        return frame

    def spots(self, axis: str) -> Any:
        """Every recorded spot of ``axis`` with its run's id and time, as a
        pandas DataFrame."""
        pandas = _extras.require("pandas", "History.spots()")
        sa = self._sa
        axes, runs, spots = self._table("axes"), self._table("runs"), self._table("spots")
        query = (
            sa.select(runs.c.id.label("run"), runs.c.at, *[c for c in spots.c if c.name != "run_id"])
            .join(axes, axes.c.id == runs.c.axis_id)
            .join(spots, spots.c.run_id == runs.c.id)
            .where(axes.c.name == axis)
            .order_by(runs.c.at, runs.c.id, spots.c.spot)
        )
        with self._connect() as connection:
            self._axis_id(connection, axis)
            result = connection.execute(query)
            return pandas.DataFrame(result.fetchall(), columns=list(result.keys()))

    def forecast(self, axis: str, limit: float | None = None, on: str = "health", confidence: float = 0.9,
                 calibrate: Any = False, since: Any = None) -> Any:
        """When ``axis`` reaches ``limit`` (default: health 0.35; a severity
        limit in dB must be given), from the medians of its recorded runs:
        an ``hsa.Forecast`` (docs/prognosis.md). ``calibrate=True`` takes
        the interval at the levels learned from the history's other axes
        that have reached the limit (``calibration``); or pass a
        ``Calibration``. ``since`` (a date-time or epoch seconds): only the
        runs at or after it, the axis's trend since its last service."""
        limit = _limit(on, limit)
        times, values = self._series(axis, on)
        if since is not None:
            start = _epoch(since, "since")
            times, values = times[times >= start], values[times >= start]
        if calibrate is False:
            return _core.forecast(times, values, limit=limit, on=on, confidence=confidence)
        if calibrate is True:
            calibrate = self.calibration(limit, on, confidence, excluding=axis)
        elif not isinstance(calibrate, _core.Calibration):
            raise _core.ParameterError(f"calibrate is True, False or a Calibration, not {calibrate!r}")
        elif confidence != 0.9 and confidence != calibrate.confidence:
            raise _core.ParameterError(f"confidence = {confidence}: a calibrated forecast's confidence is its "
                                       f"calibration's ({calibrate.confidence}); give one or the other")
        return _core.forecast(times, values, limit=limit, on=on, calibration=calibrate)

    def calibration(self, limit: float | None = None, on: str = "health", confidence: float = 0.9,
                    excluding: str | None = None) -> Any:
        """The interval's levels learned from every recorded axis (but
        ``excluding``) that has reached ``limit``: the forecasts each made
        before it got there, and the probability they gave the true time
        (an ``hsa.Calibration``; docs/prognosis.md). A DataError with
        fewer than 2/(1 - confidence) such forecasts (20 at 0.9)."""
        limit = _limit(on, limit)
        series = [self._series(name, on) for name in self.axes() if name != excluding]
        return _core.calibrate(series, limit=limit, on=on, confidence=confidence)

    def _series(self, axis: str, on: str) -> tuple[np.ndarray, np.ndarray]:
        """The times and medians of ``on`` of the recorded runs of ``axis``."""
        column = _RUN_FIELDS.index(f"{on}_median")
        rows = [r for r in self._runs(axis) if r[column] is not None]
        times = np.array([r[1] for r in rows], dtype=float)
        values = np.array([r[column] for r in rows], dtype=float)
        # runs recorded at one time (rows come in time order) are one point
        distinct, start = np.unique(times, return_index=True)
        if len(distinct) < len(times):
            times, values = distinct, np.array([np.median(part) for part in np.split(values, start[1:])])
        return times, values

    def _axis_id(self, connection: Any, axis: str) -> int:
        _check_axis(axis)
        axes = self._table("axes")
        found = connection.execute(self._sa.select(axes.c.id).where(axes.c.name == axis)).scalar()
        if found is None:
            names = list(connection.execute(self._sa.select(axes.c.name).order_by(axes.c.name)).scalars())
            known = ", ".join(map(repr, names[:10])) or "none"
            more = f" and {len(names) - 10} more" if len(names) > 10 else ""
            raise _core.ParameterError(f"no axis {axis!r} in {self._shown} (recorded: {known}{more})")
        return int(found)

    def _runs(self, axis: str) -> list[tuple]:
        _check_axis(axis)
        if self._runs_query is None:  # built once: one query per call, joined on the axis's name
            sa, axes, runs = self._sa, self._table("axes"), self._table("runs")
            self._runs_query = (
                sa.select(*[runs.c[n] for n in _RUN_FIELDS])
                .select_from(runs.join(axes, runs.c.axis_id == axes.c.id))
                .where(axes.c.name == sa.bindparam("axis"))
                .order_by(runs.c.at, runs.c.id)
            )
        with self._connect() as connection:
            rows = [tuple(r) for r in connection.execute(self._runs_query, {"axis": axis})]
            if not rows:
                self._axis_id(connection, axis)  # an unknown axis is an error naming those known
            return rows


_RUN_FIELDS = ("id", "at", "spots", "assessed", "alarms", "health_median", "health_min", "severity_median", "diagnosis")
_TREND_COLUMNS = ["run", *_RUN_FIELDS[1:]]


def _unpacked(item: Any) -> tuple:
    if not isinstance(item, (tuple, list)) or not 2 <= len(item) <= 4:
        raise _core.ParameterError("each run is (axis, assessment[, at[, diagnosis]])")
    axis, assessment, at, diagnosis = (*item, None, None)[:4]
    return axis, assessment, at, diagnosis


def _check_axis(axis: Any) -> None:
    """An axis is a non-empty name that a database can store (UTF-8)."""
    if not isinstance(axis, str) or not axis:
        raise _core.ParameterError(f"an axis is a non-empty name, not {axis!r}")
    try:
        axis.encode("utf-8")
    except UnicodeEncodeError:
        raise _core.ParameterError(f"the axis name {axis!r} is not valid text (UTF-8): a name from bytes "
                                   "that are not text?") from None


def _prepared(axis: Any, assessment: Any, at: Any, diagnosis: Any) -> tuple[str, dict, dict[str, np.ndarray]]:
    """A run's row of ``runs`` and its spot columns, checked."""
    _check_axis(axis)
    if not isinstance(assessment, Assessment):
        raise _core.ParameterError(f"a run is an hsa.Assessment, not {type(assessment).__name__}")
    if diagnosis is not None and not isinstance(diagnosis, str):
        raise _core.ParameterError(f"diagnosis is a label (str), not {type(diagnosis).__name__}")
    spots = assessment.spot_columns()
    assessed = spots["status"] == "assessed"
    # statistics.median of a list: a run's few hundred spots in microseconds
    health, severity = (spots[name][assessed] for name in ("health", "severity_db"))
    health, severity = health[np.isfinite(health)].tolist(), severity[np.isfinite(severity)].tolist()
    run = {
        "at": _run_time(at),
        "recorded_at": time.time(),
        "spots": len(assessment),
        "assessed": int(assessed.sum()),
        "health_median": statistics.median(health) if health else None,
        "health_min": min(health) if health else None,
        "severity_median": statistics.median(severity) if severity else None,
        "alarms": int(spots["alarm"].sum()),
        "diagnosis": diagnosis,
    }
    return axis, run, spots


def _run_time(at: Any) -> float:
    from hsa.logs import Log

    if at is None:
        return time.time()
    if isinstance(at, Log):
        if not at.epoch:
            raise _core.ParameterError(
                "the log's stamps are not date-times: give the run's time with at=..."
            )
        return float(at.t[0])
    return _epoch(at)


def _without_password(sa: Any, url: str) -> str:
    """The URL as messages show it: its password, if any, as ***."""
    try:
        return sa.engine.make_url(url).render_as_string(hide_password=True)
    except Exception:  # not a URL (create_engine says what is wrong with it)
        return url


def _one_line(error: Any) -> str:
    """A driver's message on one line (psycopg's span several)."""
    return " ".join(str(error).split())


def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
    """WAL: readers never block the writer, and a commit survives a killed
    process; NORMAL sync is safe in WAL mode."""
    # the driver's own transaction handling off: SQLAlchemy's "begin" event
    # issues BEGIN IMMEDIATE
    dbapi_connection.isolation_level = None
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.close()


def trend_figure(trend: Any, forecast: Any, on: str, limit: float, title: str = "", path: Any = None) -> Any:
    """A figure of an axis's recorded runs (``History.trend``): the median
    (and lowest) health or the median severity per run, the limit, and
    the forecast's time with its interval. Returns the matplotlib Figure,
    written to ``path`` too if given. Needs matplotlib (``hsa[plot]``)."""
    if path is not None:
        _extras.check_figure_path(path)
    plt = _extras.pyplot()
    pandas = _extras.require("pandas", "trend_figure")
    fig, ax = plt.subplots(figsize=(9, 4))
    when = pandas.to_datetime(trend["at"], unit="s", utc=True)
    if on == "health":
        ax.plot(when, trend["health_median"], "o-", ms=3, lw=1, color="tab:green", label="median health")
        ax.plot(when, trend["health_min"], ".", ms=3, color="tab:olive", label="lowest health")
        ax.set_ylim(0, 1.02)
        ax.set_ylabel("health")
    else:
        ax.plot(when, trend["severity_median"], "o-", ms=3, lw=1, color="tab:purple", label="median severity")
        ax.set_ylabel("severity, dB")
    ax.axhline(limit, color="tab:red", lw=1, ls="--", label=f"limit {limit:g}")
    if forecast is not None and forecast.time is not None:
        at = pandas.to_datetime(forecast.time, unit="s", utc=True)
        ax.axvline(at, color="tab:red", lw=1, label="forecast")
        if forecast.low is not None:
            high = forecast.high if forecast.high is not None else forecast.time + (forecast.time - forecast.low)
            ax.axvspan(pandas.to_datetime(forecast.low, unit="s", utc=True),
                       pandas.to_datetime(high, unit="s", utc=True), color="tab:red", alpha=0.1,
                       label=f"{forecast.confidence:.0%} interval" + ("" if forecast.high is not None else " (open)"))
    ax.set_title(title.replace("$", r"\$"))  # an axis name, not math text
    ax.legend(loc="best", fontsize=8)
    fig.autofmt_xdate()
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=100)
    return fig


def _when(seconds: float | None) -> str:
    """A forecast's time to the minute, UTC."""
    if seconds is None:
        return "-"
    import datetime

    return datetime.datetime.fromtimestamp(seconds, datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")


def _limit(on: str, limit: float | None) -> float:
    """The limit of a forecast on ``on``: health 0.35 unless given; a
    severity limit must be given."""
    if on not in ("health", "severity"):
        raise _core.ParameterError(f'on must be "health" or "severity", not {on!r}')
    if limit is None:
        if on == "severity":
            raise _core.ParameterError("a severity forecast needs its limit in dB (limit=..., hsa trend --limit)")
        return DEFAULT_LIMIT
    return limit


def forecast_or_none(history: History, axis: str, **settings: Any) -> Any:
    """``history.forecast(axis, **settings)``, or None while the axis has
    fewer runs than a forecast needs."""
    try:
        return history.forecast(axis, **settings)
    except _core.DataError:
        return None


def forecast_text(forecast: Any) -> str:
    """A Forecast in words (None: too few runs for one)."""
    if forecast is None:
        return "too few runs for a forecast"
    if forecast.reached:
        return "reached: the last run is at or past the limit"
    if forecast.time is None:
        tail = (1 - forecast.confidence) / 2
        if not np.allclose(forecast.levels, (tail, 1 - tail), rtol=0, atol=1e-12):
            return ("no time at the calibration's levels: the axes it learned from reached the limit far from "
                    "where their forecasts said")
        return "not heading there"
    low = _when(forecast.low) if forecast.low is not None else "unbounded"
    high = _when(forecast.high) if forecast.high is not None else "open (may never get there)"
    days = forecast.remaining / 86400
    when = (f"{days:.1f} days after the last run" if days >= 0 else
            f"{-days:.1f} days before the last run: the trend is past the limit already")
    return f"{_when(forecast.time)} ({forecast.confidence:.0%} interval: {low} to {high}; {when})"
