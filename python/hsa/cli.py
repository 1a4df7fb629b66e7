"""The ``hsa`` console command."""

from __future__ import annotations

import argparse
import csv
import io
import os
import sys
import time
import warnings
from typing import Any

import numpy as np

import hsa
from hsa import _core
from hsa.history import check_target, forecast_or_none, forecast_text, trend_figure
from hsa._extras import check_figure_path, pyplot
from hsa._paths import writable_folder, write_file
from hsa.assessment import SPOT_COLUMNS
from hsa.logs import DEFAULT_JITTER, TIME_UNITS, UNITS, aux_columns
from hsa.report import place, write_report


def _scenario(name: str) -> str:
    """A scenario's name (argparse's choices with nargs="*" list an empty one)."""
    if name not in hsa.SCENARIOS:
        raise argparse.ArgumentTypeError(f"{name!r} is not a scenario: one of {', '.join(hsa.SCENARIOS)}")
    return name


def _simulate(args: argparse.Namespace) -> int:
    scenarios = args.scenario or list(hsa.SCENARIOS)
    if args.csv:
        writable_folder(os.path.dirname(args.csv) or ".", "folder of --csv")
        for name in scenarios:
            path = f"{args.csv}{name}.csv"
            if os.path.exists(path) and not os.path.isfile(path):
                raise hsa.FileError(f"--csv would write {path!r}, which exists and is not a file")
    print(f"{'scenario':<10} {'samples':>7} {'peak |r-y| mm':>14} {'peak |x| mm':>12} {'wall s':>7}")
    for name in scenarios:
        start = time.perf_counter()
        run = hsa.simulate(
            name,
            duration=args.duration,
            dt=args.dt,
            noise_std=args.noise,
            seed=args.seed,
            progress=args.progress,
        )
        wall = time.perf_counter() - start
        peak_error = 1e3 * np.max(np.abs(run.r - run.y))
        peak_x = 1e3 * np.max(np.abs(run.x))
        print(f"{name:<10} {len(run):>7} {peak_error:>14.4f} {peak_x:>12.3f} {wall:>7.2f}")
        if args.csv:
            path = f"{args.csv}{name}.csv"
            columns = np.column_stack([run.t, run.r, run.y, run.x, run.force, run.current, run.pa, run.pb])
            text = io.StringIO()
            np.savetxt(text, columns, delimiter=",", header="t,r,y,x,force,current,pa,pb", comments="")
            write_file(path, text.getvalue())
            print(f"  wrote {path}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from hsa.experiment import format_table, reproduce

    start = time.perf_counter()
    with warnings.catch_warnings():
        # the notes are printed below, once
        warnings.simplefilter("ignore", UserWarning)
        result = reproduce(args.out, seeds=args.seeds, noise=args.noise, progress=not args.quiet)
    print(format_table(result))
    for note in result.notes:
        print(note)
    print(f"wrote {args.out}/{', '.join(result.written)} in {time.perf_counter() - start:.1f} s")
    return 0


#: The exit status of ``hsa assess --fail-on-alarm`` when a spot is in
#: alarm (1 is a closed output pipe, 2 an error).
ALARM_STATUS = 3
#: ... and when no spot of the log could be assessed (all invalid,
#: degenerate, unmatched: the log cannot say the axis is healthy).
NOT_ASSESSED_STATUS = 4


def _log_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", nargs="+", help="CSV or Parquet log(s) with a header (default columns t,r,y); "
                        "several logs are several runs")
    parser.add_argument("--t", metavar="NAME", help="time column, s (default t)")
    parser.add_argument("--r", metavar="NAME", help="command column (default r)")
    parser.add_argument("--y", metavar="NAME", help="measured position column (default y)")
    parser.add_argument("--error", metavar="NAME", help="tracking error column (r - y, a drive's following error), "
                        "for a log that has it in place of the position")
    parser.add_argument("--units", choices=sorted(UNITS), help="unit of r and y (default m)")
    parser.add_argument("--time-units", choices=sorted(TIME_UNITS), help="unit of t (default s)")
    parser.add_argument("--jitter", type=float, metavar="SAMPLES",
                        help=f"tolerated deviation of a stamp from the sample grid, in sample times "
                        f"(default {DEFAULT_JITTER:g}); the largest found is printed when above "
                        f"{_core.REPORTED_JITTER:g}")
    parser.add_argument("--cycle", metavar="NAME", help="column naming each row's cycle (a move): time may "
                        "restart at each, and each cycle is one spot")
    _aux_argument(parser, "", fitting=parser.prog.endswith(" fit"))
    parser.add_argument("--quiet", action="store_true", help="no progress bar, only warnings and errors")


def _aux_argument(parser: argparse.ArgumentParser, logs: str, fitting: bool) -> None:
    what = ("the channels to fit" if fitting else "the column of a model's channel where it has another name "
            "(default: the channel's own name)")
    parser.add_argument("--aux", action="append", metavar="CHANNEL[=COLUMN]",
                        help=f"an extra channel (a motor current, a chamber pressure) of the{logs} log(s), read from "
                        f"its column or from COLUMN; repeat or comma-separate: {what}")


#: The log options' defaults (None in the parsers: a fleet file applies only those given).
LOG_DEFAULTS = {"t": "t", "r": "r", "units": "m", "time_units": "s", "jitter": DEFAULT_JITTER}


def _option(args: argparse.Namespace, name: str) -> Any:
    """A log option as given, else its default."""
    value = getattr(args, name, None)
    return LOG_DEFAULTS.get(name) if value is None else value


def _read(args: argparse.Namespace, aux: dict[str, str]) -> "hsa.Log":
    source = args.log if len(args.log) > 1 else args.log[0]
    jitter = _option(args, "jitter")
    try:
        log = hsa.read_log(source, t=_option(args, "t"), r=_option(args, "r"), y=args.y, error=args.error,
                           units=_option(args, "units"), time_units=_option(args, "time_units"), jitter=jitter,
                           cycle=args.cycle, aux=aux)
    except hsa.DataError as err:
        if args.cycle is not None or "runs backwards" not in str(err):
            raise
        raise type(err)(f"{err} (a log of many moves whose time restarts at each: name its cycle column "
                        "with --cycle)") from None
    if not args.quiet:
        print(repr(log))
        if log.jitter > _core.REPORTED_JITTER:
            print(f"  jitter: time steps up to {log.jitter:.3g} sample times off the grid (accepted up to "
                  f"{jitter:g}, --jitter)")
        for gap in log.gaps:
            print(f"  gap: {gap.duration:g} s ({gap.missing} samples) missing after {gap.place(log.epoch)}")
    return log


def _check_outputs(args: argparse.Namespace, inputs: dict[str, str]) -> None:
    """Before any work: each output's folder writable, and no output the
    same file as an input (``inputs``: what each is, its path) or as
    another output."""
    taken = dict(inputs)
    for option, flag in (("output", "-o"), ("plot", "--plot"), ("report", "--report")):
        path = getattr(args, option, None)
        if not path:
            continue
        writable_folder(os.path.dirname(os.path.abspath(path)), f"folder of {flag}")
        for what, other in taken.items():
            if _same_file(path, other):
                raise hsa.FileError(f"{flag} {path!r} is {what}: it would be overwritten")
        taken[f"the file of {flag}"] = path


# names of files of another format than the CSV that -o writes
_NOT_CSV = (".parquet", ".pq", ".feather", ".arrow", ".xlsx", ".xls", ".json", ".h5", ".hdf5")


def _check_report_output(path: str | None) -> None:
    """``--report`` writes HTML: a name that says another format is refused."""
    if path and os.path.splitext(path)[1].lower() not in ("", ".html", ".htm"):
        raise hsa.FileError(f"--report {path!r}: the report is an HTML page; name the file .html")


def _check_csv_output(path: str | None) -> None:
    """``-o`` of the spots is CSV: a name that says another format is refused
    (a CSV in a file named .parquet is read by nothing that expects one)."""
    if path and path.lower().endswith(_NOT_CSV):
        raise hsa.FileError(f"-o {path!r}: the spots are written as CSV; name the file .csv "
                            "(pandas.read_csv(...).to_parquet(...) makes Parquet of it)")


def _same_file(a: str, b: str) -> bool:
    if os.path.exists(a) and os.path.exists(b):
        return os.path.samefile(a, b)
    return os.path.realpath(a) == os.path.realpath(b)


def _logs(args: argparse.Namespace) -> dict[str, str]:
    """The input logs, by what an error calls them."""
    if len(args.log) == 1:
        return {"the log": args.log[0]}
    return {f"the log {path!r}": path for path in args.log}


def _aux(values: list[str] | None) -> dict[str, str]:
    """--aux a --aux b, or --aux a,b; CHANNEL=COLUMN reads a channel from a
    column of another name: {channel: column}."""
    pairs = {}
    for item in (item for value in values or [] for item in value.split(",") if item):
        name, sep, column = item.partition("=")
        if not name or (sep and not column):
            raise hsa.ParameterError(f"--aux takes CHANNEL or CHANNEL=COLUMN, got {item!r}")
        pairs[name] = column or name
    return pairs


def _channels(args: argparse.Namespace, fitted: Any) -> dict[str, str]:
    """A model's channels (their names, or {channel: the column it was
    fitted from}), each read from that column or from the one --aux
    CHANNEL=COLUMN names."""
    columns, given = aux_columns(fitted), _aux(getattr(args, "aux", None))
    unknown = [name for name in given if name not in columns]
    if unknown:
        has = f"its channels are {', '.join(map(repr, columns))}" if columns else "it has none"
        raise hsa.ParameterError(f"--aux {unknown[0]}: the model has no extra channel {unknown[0]!r} ({has})")
    return {name: given.get(name, column) for name, column in columns.items()}


def _frame(args: argparse.Namespace, cycle: str | None) -> object:
    """The logs as one long frame (pandas), for a fleet (``--by``); with a
    ``cycle`` column and several logs, each cycle id led by its log's name
    (as ``hsa.read_log`` of several files: several logs are several runs,
    and their cycles are not one another's)."""
    from hsa import _extras
    from hsa.logs import _run_names

    pandas = _extras.require("pandas", "hsa fit/assess with a fleet (--by)")
    for option, flag in (("time_units", "--time-units"), ("jitter", "--jitter")):
        if getattr(args, option, None) is not None:
            raise hsa.ParameterError(f"{flag} is for a single model's log; with --by the time column is in s "
                                     "and its stamps are checked with the default jitter")
    parts = []
    for path in args.log:
        try:
            parts.append(pandas.read_parquet(path) if path.lower().endswith((".parquet", ".pq"))
                         else pandas.read_csv(path, sep=None, engine="python"))
        except (OSError, ValueError) as err:
            raise hsa.FileError(f"cannot read {path!r}: {err}") from None
    if cycle is not None and len(parts) > 1:
        for name, part in zip(_run_names(args.log), parts):
            if cycle in part.columns:
                part[cycle] = [None if pandas.isna(c) else f"{name}/{c}" for c in part[cycle]]
    return pandas.concat(parts, ignore_index=True)


def _fit(args: argparse.Namespace) -> int:
    _check_outputs(args, _logs(args))
    aux = _aux(args.aux)
    if args.by:
        fleet = hsa.Fleet(by=args.by, t=_option(args, "t"), r=_option(args, "r"), y=args.y, error=args.error,
                          units=_option(args, "units"), cycle=args.cycle, aux=aux,
                          settings={"spot_seconds": args.spot_seconds, "synchronous": not args.no_synchronous})
        fleet.fit(_frame(args, args.cycle))
        fleet.save(args.output)
        if not args.quiet:
            for group in fleet:
                print(f"{args.by} {group!r}: {_summary(fleet[group]).splitlines()[-1]}")
            print(f"wrote {args.output} ({len(fleet)} models, one per {args.by})")
        return 0
    log = _read(args, aux)
    assessor = hsa.Assessor(spot_seconds=args.spot_seconds, synchronous=not args.no_synchronous)
    assessor.fit(log, progress=not args.quiet)
    assessor.save(args.output)
    if not args.quiet:
        print(_summary(assessor))
        print(f"wrote {args.output}")
    return 0


def _summary(assessor: "hsa.Assessor") -> str:
    spots = ("one spot per cycle" if assessor.spot_ == "cycle" else
             f"spots of {assessor.window_} samples ({assessor.window_ * assessor.sample_time_:g} s)")
    if assessor.synchronous_:
        spots += f", each against the synchronous average of {assessor.model_.synchronous_cycles} training cycles"
    elif assessor.spot_ == "cycle" and assessor.synchronous:
        spots += ", no synchronous average (the training cycles were not all one move)"
    lines = [
        f"sample time {assessor.sample_time_:g} s, {spots}"
        + (f", extra channels {', '.join(assessor.channels_)}" if assessor.channels_ else ""),
        f"observer {len(assessor.observer_.selected_)} neurons, "
        f"threshold network {len(assessor.threshold_net_.selected_)} neurons, CV shape a = {assessor.shape_:.4g}",
    ]
    try:
        training = assessor.training_
    except AttributeError:
        pass  # a loaded model file keeps the model, not its training run
    else:
        lines.append(f"training run: {training!r}")
    if assessor.health_limit_ is not None:
        lines.append(
            f"alarm below health {assessor.health_limit_:.3f} or severity outside "
            f"[{assessor.severity_low_limit_:.2f}, {assessor.alarm_limit_:.2f}] dB "
            f"(false-alarm rate {assessor.false_alarm_rate:g} per spot)"
        )
    elif assessor.alarm_limit_ is not None:
        lines.append(
            f"alarm above {assessor.alarm_limit_:.2f} dB severity "
            f"(false-alarm rate {assessor.false_alarm_rate:g} per spot; a version-2 model)"
        )
    else:
        lines.append("no health calibration (a version-1 model or too short a training run)")
    return "\n".join(lines)


def _is_fleet_file(path: str) -> bool:
    import json

    try:
        with open(path, encoding="utf-8") as f:
            head = json.load(f)
    except (OSError, ValueError):
        return False  # Assessor.load says what is wrong
    return isinstance(head, dict) and head.get("format") == "hsa-fleet"


def _assess_fleet(args: argparse.Namespace) -> int:
    if args.plot or args.report:
        raise hsa.ParameterError("--plot and --report take a single model's file, not a fleet's")
    fleet = hsa.Fleet.load(args.model)
    if args.axis is not None:
        raise hsa.ParameterError(f"a fleet records each run under its {fleet.by} value: leave out --axis")
    # today's log is read with the options given, else as the fleet's training logs were
    for option in ("t", "r", "units", "cycle"):
        if getattr(args, option) is not None:
            setattr(fleet, option, getattr(args, option))
    if args.y is not None or args.error is not None:  # the position, or the tracking error in its place
        fleet.y, fleet.error = args.y, args.error
    fleet.aux = _channels(args, fleet.aux)
    diagnoser = hsa.Diagnoser.load(args.diagnoser) if args.diagnoser else None
    table = fleet.assess(_frame(args, fleet.cycle), unknown=args.unknown, history=args.history, at=args.at,
                         diagnoser=diagnoser)
    skipped = table.attrs.get("unknown_axes") or []
    if skipped and not args.quiet:
        print(f"hsa: warning: skipped {fleet.by} {', '.join(map(repr, skipped))}: no model in the fleet "
              "(--unknown skip)", file=sys.stderr)
    if args.output:
        _write_spots(args.output, {name: table[name].to_numpy() for name in table.columns}, tuple(table.columns),
                     len(table))
    if not args.quiet:
        for group, rows in table.groupby(fleet.by, sort=True):
            assessed = rows[rows.status == "assessed"]
            if len(assessed):
                print(f"{fleet.by} {group!r}: {len(rows)} spots, {len(assessed)} assessed, health median "
                      f"{assessed.health.median():.3f}, {int(rows.alarm.sum())} in alarm")
            else:
                counts = rows.status.value_counts(sort=False)
                print(f"{fleet.by} {group!r}: {len(rows)} spots, none assessed ("
                      + ", ".join(f"{n} {status}" for status, n in counts.items()) + ")")
        if args.output:
            print(f"wrote {args.output}")
        if args.history:
            print(f"recorded {table[fleet.by].nunique()} runs in {args.history}")
    return _status(args, bool(table.alarm.any()), bool((table.status == "assessed").any()))


def _status(args: argparse.Namespace, alarmed: bool, assessed: bool) -> int:
    """The exit status of ``hsa assess``: with --fail-on-alarm,
    ALARM_STATUS when a spot is in alarm and NOT_ASSESSED_STATUS when no
    spot could be assessed (nothing says the axis is healthy); else 0."""
    if not args.fail_on_alarm:
        return 0
    return ALARM_STATUS if alarmed else NOT_ASSESSED_STATUS if not assessed else 0


def _assess(args: argparse.Namespace) -> int:
    _check_outputs(args, {**_logs(args), "the model file": args.model})
    _check_csv_output(args.output)
    _check_report_output(args.report)
    if args.at is not None and args.history is None:
        raise hsa.ParameterError("--at is the time of the run recorded with --history")
    if args.history:
        check_target(args.history)  # before any work; the history is opened once there is a run to record
    if _is_fleet_file(args.model):
        return _assess_fleet(args)
    if args.unknown != "error":
        raise hsa.ParameterError("--unknown takes a fleet file (hsa fit --by): a single model has no conditions")
    if args.plot:
        check_figure_path(args.plot)
    if args.report:
        pyplot()  # the report's figure: a missing extra is found before any work
    if (args.history is None) != (args.axis is None):
        raise hsa.ParameterError("--history and --axis go together: the file to record into and the axis's name")
    assessor = hsa.Assessor.load(args.model)
    diagnoser = hsa.Diagnoser.load(args.diagnoser) if args.diagnoser else None
    try:
        log = _read(args, _channels(args, assessor.channels_))
    except hsa.DataError as err:
        restarts = "runs backwards" in str(err) or "duplicate time stamp" in str(err)  # time restarts at each cycle
        if assessor.spot_ != "cycle" or args.cycle is not None or "--cycle" in str(err) or not restarts:
            raise
        raise type(err)(f"{err} (the model was fitted on a cyclic log, one spot per cycle: "
                        "name the log's cycle column with --cycle)") from None
    if assessor.spot_ == "cycle" and not log.cycles and not args.quiet:
        print("note: the model was fitted on a cyclic log, one spot per cycle; without --cycle this log is one "
              "cycle, one spot", file=sys.stderr)
    result = assessor.assess(log)
    faults, fault = diagnoser.named(result) if diagnoser is not None else (None, None)
    # opened once there is a run to record: a log that cannot be read leaves no empty history
    history = hsa.History(args.history) if args.history else None
    if history is not None:
        at = args.at if args.at is not None else (log if log.epoch else None)
        if at is None and not args.quiet:  # a back-filled log would all be recorded at one moment
            print("note: the log's stamps are not date-times: the run is recorded at the time now (give the "
                  "run's time with --at)", file=sys.stderr)
        history.record(args.axis, result, at=at, diagnosis=fault)
    if args.output:
        _write_results(result, args.output, faults)
    if args.plot:
        result.plot(title=", ".join(map(os.path.basename, args.log)), path=args.plot)
    if args.report:
        title = f"hsa: {', '.join(map(os.path.basename, args.log))}"
        write_report(args.report, result, title=title, log=log, model=assessor, history=history, axis=args.axis,
                     diagnoser=diagnoser)
    if not args.quiet:
        print(repr(result))
        if result.tail_samples:
            print(f"  {result.tail_text()}")
        unmatched = int((result.status == "unmatched").sum())
        if unmatched:
            print(f"  {unmatched} cycles are not the training move (another length or command): not assessed; "
                  "a model fitted with --no-synchronous assesses cycles of different moves")
        if result.alarm is not None and result.alarm.any():
            where = place(result, int(np.argmax(result.alarm)), log.epoch)
            print(f"  ALARM: {int(result.alarm.sum())} spots, the first at {where}"
                  + (f"; named {fault}" if fault else ""))
        for option in ("output", "plot", "report"):
            if getattr(args, option):
                print(f"wrote {getattr(args, option)}")
        if history is not None:
            print(f"recorded axis {args.axis!r} in {args.history}")
    return _status(args, result.alarm is not None and bool(result.alarm.any()),
                   bool((result.status == "assessed").any()))


def _trend(args: argparse.Namespace) -> int:
    if args.plot:
        check_figure_path(args.plot)
    file = _sqlite_file(args.history)
    if file is not None and not os.path.exists(file):
        # reading a history: a mistyped path is not a new, empty one
        raise hsa.FileError(f"no history at {args.history!r} (hsa assess --history writes one)")
    history = hsa.History(args.history)
    if args.axis is None:
        if args.plot:
            raise hsa.ParameterError("--plot draws one axis: name it (hsa trend DB AXIS --plot PNG)")
        if args.since is not None:
            raise hsa.ParameterError("--since is one axis's last service: name the axis (hsa trend DB AXIS --since T)")
        rows = []
        # one calibration for every axis (an axis past the limit has its own past in it)
        calibration = _calibration(history, None, args)
        for axis in history.axes():
            trend = history.trend(axis)
            forecast = _forecast(history, axis, args, calibration)
            values = trend[f"{args.on}_median"].dropna()  # the last run with an assessed spot
            last = float(values.iloc[-1]) if len(values) else float("nan")
            past = last <= _limit(args) if args.on == "health" else last >= _limit(args)
            rows.append((axis, len(trend), last, forecast, past))
        # those past the limit first, then the soonest; an axis without a forecast time last
        rows.sort(key=lambda r: float("-inf") if r[4] else _soonest(r[3]))
        print(f"{'axis':<12} {'runs':>5} {args.on:>8}  reaches {args.on} {_limit(args):g} at")
        for axis, runs, last, forecast, past in rows:
            text = forecast_text(forecast)
            if forecast is None and past:  # too few runs to forecast, but there already
                text = "reached: the last run is at or past the limit (too few runs for a forecast)"
            print(f"{axis:<12} {runs:>5} {last:>8.3f}  {text}")
        return 0
    trend = history.trend(args.axis)
    # the forecast first: a bad --limit or --confidence is an error before any output
    forecast = _forecast(history, args.axis, args, _calibration(history, args.axis, args))
    print(trend.drop(columns=["at"]).to_string(index=False))
    print(f"forecast ({args.on}): {forecast_text(forecast)}")
    if args.plot:
        trend_figure(trend, forecast, on=args.on, limit=_limit(args), title=args.axis, path=args.plot)
        print(f"wrote {args.plot}")
    return 0


def _soonest(forecast: "hsa.Forecast | None") -> float:
    if forecast is not None and forecast.reached:
        return float("-inf")  # past the limit already: first
    return forecast.time if forecast is not None and forecast.time is not None else float("inf")


def _sqlite_file(target: str) -> str | None:
    """The file of a history given as a path or an SQLite URL; None for a
    server's URL or an in-memory database."""
    if "://" not in target:
        return target
    if not target.startswith("sqlite"):
        return None
    from sqlalchemy.engine import make_url

    database = make_url(target).database
    return database if database and database != ":memory:" else None


def _limit(args: argparse.Namespace) -> float:
    return args.limit if args.limit is not None else hsa.history.DEFAULT_LIMIT


def _calibration(history: "hsa.History", axis: str | None, args: argparse.Namespace) -> "hsa.Calibration | None":
    """With --calibrate, the levels from the history's axes (but ``axis``) that reached the limit."""
    if not getattr(args, "calibrate", False):
        return None
    return history.calibration(limit=args.limit, on=args.on, confidence=args.confidence, excluding=axis)


def _forecast(history: "hsa.History", axis: str, args: argparse.Namespace,
              calibration: "hsa.Calibration | None" = None) -> "hsa.Forecast | None":
    return forecast_or_none(history, axis, limit=args.limit, on=args.on, confidence=args.confidence,
                            calibrate=False if calibration is None else calibration, since=args.since)


def _write_results(result: "hsa.Assessment", path: str, faults: Any = None) -> None:
    """One line per spot (SPOT_COLUMNS, and ``fault`` given a label per spot)."""
    columns = result.spot_columns()
    names = SPOT_COLUMNS
    if faults is not None:
        columns["fault"] = faults
        names = (*SPOT_COLUMNS, "fault")
    _write_spots(path, columns, names, len(result))


def _write_spots(path: str, columns: dict, names: tuple, rows: int) -> None:
    """The CSV of ``hsa assess -o``, a single model's or a fleet's: the
    columns ``names``, an alarm as 1 or 0, numbers as Python writes them."""
    # spot times to the nanosecond: 15.0, not 15.000000000000002
    columns = {**columns, "time_s": np.round(np.asarray(columns["time_s"], dtype=float), 9)}

    def text(value: object) -> str:
        if isinstance(value, (bool, np.bool_)):
            return str(int(value))
        if isinstance(value, (int, np.integer, str, np.str_)):
            return str(value)
        return repr(float(value))

    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")  # a label with a comma is quoted
    writer.writerow(names)
    writer.writerows([text(columns[name][i]) for name in names] for i in range(rows))
    write_file(path, out.getvalue())


def _learned_examples(args: argparse.Namespace, assessor: "hsa.Assessor") -> tuple[list, list[str]]:
    """The Assessments of --learn LABEL=LOG logs (read with the log options)."""
    assessments, labels, seen = [], [], set()
    for item in args.learn:
        label, sep, path = item.partition("=")
        if not sep or not label or not path:
            raise hsa.ParameterError(f"--learn takes LABEL=LOG, got {item!r}")
        if os.path.realpath(path) in seen:  # its spots would count twice
            raise hsa.ParameterError(f"--learn {item}: the log {path!r} is given twice")
        seen.add(os.path.realpath(path))
        args.log = [path]
        assessments.append(assessor.assess(_read(args, _channels(args, assessor.channels_))))
        labels.append(label)
    return assessments, labels


def _severities(text: str) -> list[int]:
    """--severities 1,3: of 1, 2, 3."""
    try:
        severities = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        severities = []
    if not severities or any(s not in (1, 2, 3) for s in severities):
        raise argparse.ArgumentTypeError(f"severities are of 1, 2, 3, comma-separated, not {text!r}")
    return severities


def _signatures(args: argparse.Namespace) -> int:
    _check_outputs(args, {"the model file": args.model})
    assessor = hsa.Assessor.load(args.model)
    if args.learn:
        given = [flag for flag, value in (("--faults", args.faults), ("--seed", args.seed != 1),
                                          ("--severities", args.severities != [1, 2, 3])) if value]
        if given:
            raise hsa.ParameterError(f"{given[0]} is for the simulator's faults; --learn learns from the logs given")
        assessments, labels = _learned_examples(args, assessor)
    else:
        faults = args.faults.split(",") if args.faults else None
        assessments, labels = hsa.signatures(assessor, faults=faults, severities=args.severities, seed=args.seed)
    diagnoser = hsa.Diagnoser(unknown_rate=args.unknown_rate, all_spots=args.all_spots).fit(assessments, labels)
    diagnoser.save(args.output)
    if not args.quiet:
        table = diagnoser.signatures_
        for label in diagnoser.labels_:
            mine = table["label"] == label
            print(f"{label}: {int(table['spots'][mine].sum())} spots in {int(mine.sum())} component(s), "
                  f"median size {float(np.median(table['median_size'][mine])):.3g}")
        print(f"wrote {args.output}")
    return 0


def _diagnose(args: argparse.Namespace) -> int:
    _check_outputs(args, {**_logs(args), "the model file": args.model, "the diagnoser file": args.diagnoser})
    _check_csv_output(args.output)
    assessor = hsa.Assessor.load(args.model)
    diagnoser = hsa.Diagnoser.load(args.diagnoser)
    channels = _channels(args, assessor.channels_)
    all_spots = True if args.all_spots else None
    log = _read(args, channels)
    result = assessor.assess(log)
    faults, fault = diagnoser.named(result, all_spots=all_spots)
    # several logs are several runs: each its own fault, not one for them all
    verdicts = [(None, fault)] if len(args.log) == 1 else [
        (path, diagnoser.diagnose(assessor.assess(_read(argparse.Namespace(**{**vars(args), "log": [path],
                                                                               "quiet": True}), channels)),
                                  all_spots=all_spots))
        for path in args.log]
    if args.output:
        _write_results(result, args.output, faults)
    if not args.quiet:
        print(repr(result))
        for label in [*diagnoser.labels_, "unknown"]:
            n = int((faults == label).sum())
            if n:
                print(f"  {label}: {n} spots")
        for path, verdict in verdicts:
            print(("" if path is None else f"{path}: ")
                  + (f"fault: {verdict}" if verdict else "fault: none named (no spot in alarm)"))
        if args.output:
            print(f"wrote {args.output}")
    named = any(verdict is not None for _, verdict in verdicts)
    return _status(args, named, bool((result.status == "assessed").any()))


def _info(args: argparse.Namespace) -> int:
    if _is_fleet_file(args.model):
        fleet = hsa.Fleet.load(args.model)
        print(f"{args.model}: hsa fleet file, one model per {fleet.by} ({len(fleet)})")
        for axis in fleet:
            print(f"{fleet.by} {axis!r}: " + _summary(fleet[axis]).replace("\n", "\n  "))
        return 0
    assessor = hsa.Assessor.load(args.model)
    print(f"{args.model}: hsa model file")
    settings = assessor.get_params()
    print("settings: " + ", ".join(f"{k}={v!r}" for k, v in settings.items() if k != "spot_seconds"))
    print(_summary(assessor))
    return 0


def _show_warning(message: Warning | str, category: type, filename: str, lineno: int, file: object = None,
                  line: str | None = None) -> None:
    print(f"hsa: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="hsa", description=hsa.__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"hsa {hsa.__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="simulate the paper's tests and print a summary")
    sim.add_argument("scenario", nargs="*", type=_scenario, metavar="SCENARIO",
                     help=f"one or more of {', '.join(hsa.SCENARIOS)} (default: all four)")
    sim.add_argument("--duration", type=float, default=600.0, help="seconds (default 600)")
    sim.add_argument("--dt", type=float, default=5e-5, help="integration step, s (default 5e-5)")
    sim.add_argument("--noise", type=float, default=2e-4,
                     help="measurement noise std on y, m (default 2e-4, the paper's; 0: none, which no model fits)")
    sim.add_argument("--seed", type=int, default=None, help="noise seed (default: a new one each run)")
    sim.add_argument("--csv", metavar="PREFIX", help="write PREFIX<scenario>.csv per run")
    sim.add_argument("--progress", action="store_true", help="show a progress bar")
    sim.set_defaults(func=_simulate)

    rep = sub.add_parser("reproduce", help="reproduce the paper's experiment (Fig. 6) into a folder")
    rep.add_argument("--out", required=True, help="output folder for cv.csv, fig6.png, health.png, report.md")
    rep.add_argument("--seeds", type=int, default=1, help="number of seed pairs (default 1)")
    rep.add_argument("--noise", type=float, default=2e-4, help="measurement noise std, m (default 2e-4)")
    rep.add_argument("--quiet", action="store_true", help="no progress bar")
    rep.set_defaults(func=_reproduce)

    fit = sub.add_parser("fit", help="fit a model on a log of the healthy axis")
    _log_arguments(fit)
    fit.add_argument("-o", "--output", required=True, metavar="MODEL", help="model file to write (JSON)")
    fit.add_argument("--spot-seconds", type=float, default=5.0,
                     help="spot length, s (default 5, the paper's; with --cycle each cycle is one spot)")
    fit.add_argument("--no-synchronous", action="store_true",
                     help="with --cycle: do not measure cycles of one move against their healthy average")
    fit.add_argument("--by", metavar="NAME",
                     help="fit one model per value of this column (an operating condition, an axis): "
                          "a fleet file; hsa assess sends each row to its model")
    fit.set_defaults(func=_fit)

    assess = sub.add_parser("assess", help="assess a log with a model file")
    assess.add_argument("model", help="model file written by hsa fit")
    _log_arguments(assess)
    assess.add_argument("-o", "--output", metavar="CSV", help="write one line per spot")
    assess.add_argument("--plot", metavar="PNG", help="write a figure (needs hsa[plot])")
    assess.add_argument("--report", metavar="HTML", help="write a self-contained HTML report (needs hsa[plot])")
    assess.add_argument("--fail-on-alarm", action="store_true",
                        help=f"exit status {ALARM_STATUS} when a spot is in alarm, {NOT_ASSESSED_STATUS} when no spot "
                        "could be assessed (0: assessed, none in alarm; 2: an error, a log shorter than one spot too), "
                        "for monitoring scripts")
    assess.add_argument("--unknown", choices=["error", "skip"], default="error",
                        help="with a fleet file: a condition (or axis) without a model is an error (default) "
                             "or is skipped")
    assess.set_defaults(func=_assess)

    assess.add_argument("--history", metavar="DB", help="record the run in this history (SQLite file or SQLAlchemy URL)")
    assess.add_argument("--axis", help="the axis's name in the history")
    assess.add_argument("--at", help="the run's time, ISO 8601 (default: the log's first date-time stamp, else now)")
    assess.add_argument("--diagnoser", metavar="FILE",
                        help="name the fault of the spots in alarm (a file of hsa signatures): a fault column in "
                             "-o, in the report and in the history")

    sig = sub.add_parser("signatures", help="learn fault signatures for hsa diagnose, from the simulator or labelled logs")
    sig.add_argument("model", help="model file written by hsa fit")
    sig.add_argument("-o", "--output", required=True, metavar="FILE", help="diagnoser file to write (JSON)")
    sig.add_argument("--learn", action="append", metavar="LABEL=LOG",
                     help="a log of a known fault (repeat); without it the simulator's hydraulic faults")
    sig.add_argument("--faults", help=f"the simulator's faults, comma-separated (default all: {', '.join(hsa.diagnosis.FAULTS)})")
    sig.add_argument("--severities", default=[1, 2, 3], type=_severities,
                     help="the simulated severities, of 1,2,3 (default all)")
    sig.add_argument("--seed", type=int, default=1, help="the simulation's noise seed (default 1)")
    sig.add_argument("--unknown-rate", type=float, default=0.01,
                     help="probability that a known fault's spot is named unknown (default 0.01)")
    sig.add_argument("--all-spots", action="store_true", help="learn from every spot, not only those in alarm")
    for option in ("--t", "--r"):
        sig.add_argument(option, default=option[2:], metavar="NAME", help=f"{option[2:]} column of the --learn logs")
    sig.add_argument("--y", metavar="NAME", help="y column of the --learn logs (default y)")
    sig.add_argument("--error", metavar="NAME", help="tracking error column (r - y) of the --learn logs, in place of y")
    sig.add_argument("--units", default="m", choices=sorted(UNITS), help="unit of r and y of the --learn logs")
    sig.add_argument("--time-units", default="s", choices=sorted(TIME_UNITS), help="unit of t of the --learn logs")
    sig.add_argument("--jitter", type=float, default=DEFAULT_JITTER, help=argparse.SUPPRESS)
    sig.add_argument("--cycle", metavar="NAME", help="cycle column of the --learn logs")
    _aux_argument(sig, " --learn", fitting=False)
    sig.add_argument("--quiet", action="store_true", help="only warnings and errors")
    sig.set_defaults(func=_signatures)

    diag = sub.add_parser("diagnose", help="name the fault of a log's spots in alarm")
    diag.add_argument("model", help="model file written by hsa fit")
    diag.add_argument("diagnoser", help="diagnoser file written by hsa signatures")
    _log_arguments(diag)
    diag.add_argument("-o", "--output", metavar="CSV", help="write one line per spot, with its fault")
    diag.add_argument("--all-spots", action="store_true", help="name every assessed spot, not only those in alarm")
    diag.add_argument("--fail-on-alarm", action="store_true",
                      help=f"exit status {ALARM_STATUS} when a fault is named, {NOT_ASSESSED_STATUS} when no spot "
                           "could be assessed")
    diag.set_defaults(func=_diagnose)

    trend = sub.add_parser("trend", help="an axis's recorded runs and the forecast of when it reaches a limit")
    trend.add_argument("history", help="history file (SQLite) or SQLAlchemy URL")
    trend.add_argument("axis", nargs="?", help="the axis (default: every axis, the soonest first)")
    trend.add_argument("--on", choices=("health", "severity"), default="health", help="the index to forecast")
    trend.add_argument("--limit", type=float, help="the limit (default health 0.35; a severity limit in dB)")
    trend.add_argument("--confidence", type=float, default=0.9, help="the interval's probability (default 0.9)")
    trend.add_argument("--plot", metavar="PNG", help="write the trend, the forecast and the limit (needs hsa[plot])")
    trend.add_argument("--calibrate", action="store_true",
                       help="take the interval at the levels learned from the axes that reached the limit")
    trend.add_argument("--since", metavar="TIME",
                       help="forecast from the runs at or after TIME (ISO date-time or epoch s): the axis's last "
                            "service")
    trend.set_defaults(func=_trend)

    info = sub.add_parser("info", help="describe a model file (or a fleet file's models)")
    info.add_argument("model")
    info.set_defaults(func=_info)

    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return args.func(args)
    except BrokenPipeError:
        return 1
    except (hsa.HsaError, OSError) as err:
        print(f"hsa: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hsa: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
