"""Fleets on a local Dask cluster (issue 12): two worker processes give
the in-process results exactly, for fitting and assessing, and a worker
killed mid-run changes nothing."""

import os
import signal
import time

import pytest

import hsa
import hsa.dask

import dask.dataframe as dd  # noqa: E402
import distributed  # noqa: E402
import pandas as pd  # noqa: E402

from test_fleet import AXES, fleet, long_frame, runs, today  # noqa: E402,F401  (fixtures)


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(processes=True, n_workers=2, threads_per_worker=1,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        yield client


def test_dask_assess_equals_in_process_on_two_worker_processes(cluster, fleet, today):
    client = cluster
    ddf = dd.from_pandas(today, npartitions=4)
    with distributed.get_task_stream(client) as stream:
        result = hsa.dask.assess(ddf, fleet).compute()
    result = result.sort_values(["axis", "spot"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(result, fleet.assess(today), check_dtype=False)
    # the work was spread over both worker processes
    assert len({task["worker"] for task in stream.data}) == 2


def test_dask_fit_equals_in_process(cluster, runs, fleet):
    ddf = dd.from_pandas(long_frame(runs, range(AXES), seed=1), npartitions=3)
    fitted = hsa.dask.fit(ddf, client=cluster)
    assert list(fitted) == list(fleet)
    for axis in fleet:
        assert fitted[axis].model_.to_json() == fleet[axis].model_.to_json()


def test_dask_assess_survives_a_worker_killed_mid_run(cluster, fleet, today):
    client = cluster
    ddf = dd.from_pandas(today, npartitions=8)
    pids = client.run(os.getpid)
    future = client.compute(hsa.dask.assess(ddf, fleet))
    # kill a worker process as soon as it is running a task of this graph;
    # its nanny starts a new one and the scheduler reruns what was lost
    killed = False
    deadline = time.monotonic() + 30.0
    while not killed and not future.done() and time.monotonic() < deadline:
        busy = [worker for worker, tasks in client.processing().items() if tasks]
        if busy:
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed = True
        else:
            time.sleep(0.005)
    assert killed, "the graph finished before a worker could be killed"
    result = future.result(timeout=240).sort_values(["axis", "spot"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(result, fleet.assess(today), check_dtype=False)


def test_the_fleet_example_runs_quick():
    import subprocess
    import sys
    from pathlib import Path

    example = Path(__file__).resolve().parent.parent / "examples" / "fleet.py"
    done = subprocess.run([sys.executable, str(example), "--quick"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "same result as in process: True" in done.stdout
    assert "maintenance list:" in done.stdout and "0 healthy listed" in done.stdout


def test_the_workers_record_into_a_postgresql_history(cluster, fleet, today):
    from postgres import Server

    server = Server()
    try:
        url = server.new_database()
        ddf = dd.from_pandas(today, npartitions=4)
        with distributed.get_task_stream(cluster) as stream:
            result = hsa.dask.assess(ddf, fleet, history=url, at="2026-12-21T08:00:00Z").compute()
        assert len({task["worker"] for task in stream.data}) == 2
        history = hsa.History(url)
        assert sorted(history.axes()) == sorted(str(a) for a in range(AXES))
        for axis, rows in result.groupby("axis"):
            trend = history.trend(str(axis))
            assert list(trend["at"]) == [1797840000.0]
            assert trend.spots.iloc[0] == len(rows)
            assert trend.alarms.iloc[0] == int(rows.alarm.sum())
    finally:
        server.stop()
