"""A fleet on a Dask cluster: fit and assess long-format Dask DataFrames
(one row per axis and sample) partition by partition (``hsa[dask]``).

The frame is shuffled on the axis column, so that every axis's rows are
in one partition and its spots are assessed in time order; each partition
is then handled by ``hsa.Fleet`` as in process (``map_partitions`` with
an explicit ``meta``). For ``assess`` the fitted fleet is one task of the
graph: sent to each worker that needs it, and recomputed if its worker
dies (a scattered copy, whose spare replicas the scheduler may drop, can
be lost with its last worker, and the whole computation with it).
Results equal the in-process ``Fleet`` exactly: the same Rust code runs
on the same rows.
"""

from __future__ import annotations

from typing import Any

from hsa import _core, _extras
from hsa._estimators import Assessor
from hsa.fleet import Fleet, _plain, empty_result


def _dask() -> Any:
    """dask (with dask.dataframe imported), or MissingExtraError."""
    _extras.require("dask.dataframe", "hsa.dask")
    return _extras.require("dask", "hsa.dask")


def assess(ddf: Any, fleet: Fleet, *, unknown: str = "error", history: str | None = None, at: Any = None) -> Any:
    """``Fleet.assess`` on a Dask DataFrame: a Dask DataFrame of one row
    per axis and spot (the columns of ``Fleet.assess``), lazily; compute it
    with ``.compute()`` or ``client.compute(...)``. ``unknown`` as for
    ``Fleet.assess``.

    ``history``: the URL of a history the workers record their axes' runs
    into as they assess them (``Fleet.assess(..., history=)``, one
    transaction per partition), such as a PostgreSQL server all of them
    reach; ``at`` as there. A partition that Dask computes again (after a
    lost worker) records its runs again.
    """
    dask = _dask()
    fleet._models()  # NotFittedError before any work
    if history is not None:
        from hsa.history import History

        History(history)  # a bad target fails here, before any work
    shuffled = _by_axis(ddf, fleet.by)
    model = dask.delayed(fleet, pure=True)
    meta = empty_result(fleet.by, ddf[fleet.by].dtype)
    return shuffled.map_partitions(_assess_partition, model, fleet.by, unknown, history, at, meta=meta)


def fit(ddf: Any, fleet: Fleet | None = None, *, client: Any = None) -> Fleet:
    """``Fleet.fit`` on a Dask DataFrame: one Assessor per axis, fitted on
    the workers; returns the fitted Fleet (computed, in this process).
    ``fleet`` gives the columns and settings (default ``hsa.Fleet()``)."""
    _dask()
    fleet = fleet if fleet is not None else Fleet()
    pandas = _extras.require("pandas", "hsa.dask.fit")
    shuffled = _by_axis(ddf, fleet.by)
    meta = pandas.DataFrame(
        {"axis": pandas.Series(dtype=ddf[fleet.by].dtype), "model": pandas.Series(dtype=object)}
    )
    models = shuffled.map_partitions(_fit_partition, fleet._unfitted(n_jobs=1), meta=meta)
    table = models.compute() if client is None else client.compute(models).result()
    if len(table) == 0:
        raise _core.DataError("the frame has no rows: no axis to fit")
    fitted = fleet._unfitted()
    fitted.models_ = {
        _plain(axis): Assessor._from_model(_core.Assessor(text))
        for axis, text in sorted(zip(table["axis"], table["model"]), key=lambda p: p[0])
    }
    return fitted


def _by_axis(ddf: Any, by: str) -> Any:
    if by not in ddf.columns:
        raise _core.DataError(f"the frame has no column {by!r} (columns: {', '.join(map(str, ddf.columns))})")
    # the task-based shuffle: its tasks are recomputed from their inputs
    # when a worker dies (the P2P shuffle may cancel the whole computation)
    return ddf.shuffle(on=by, shuffle_method="tasks")


def _assess_partition(rows: Any, fleet: Fleet, by: str, unknown: str, history: str | None, at: Any) -> Any:
    if len(rows) == 0:
        return empty_result(by, rows[by].dtype)
    table = fleet.assess(rows, unknown=unknown, history=history, at=at)
    return table.astype({by: rows[by].dtype})


def _fit_partition(rows: Any, fleet: Fleet) -> Any:
    import pandas

    if len(rows) == 0:
        return pandas.DataFrame({"axis": pandas.Series(dtype=rows[fleet.by].dtype),
                                 "model": pandas.Series(dtype=object)})
    # a new fleet: a worker may share the argument between its tasks
    fleet = fleet._unfitted(n_jobs=1).fit(rows)
    axes = list(fleet)
    return pandas.DataFrame({"axis": pandas.Series(axes, dtype=rows[fleet.by].dtype),
                             "model": [fleet[a].model_.to_json() for a in axes]})

