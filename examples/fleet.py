"""A fleet of simulated hydraulic axes: fit one model per axis on its
healthy run, assess today's runs, and print a maintenance list, worst
first, with when each axis's health dropped. Done twice: in process
(``hsa.Fleet``) and on a local Dask cluster of two worker processes
(``hsa.dask``), which must agree exactly.

    python examples/fleet.py            # 200 axes x 600 s (several minutes on 2 cores)
    python examples/fleet.py --quick    # 10 axes x 150 s (seconds)

Each axis gets its own measurement noise; about 60 % of them develop a
fault today (amplifier gain, sensor gain or leakage, of random size, from
a random time: the plant's fault schedule). Needs ``hsa[dask,pandas]``.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

try:
    import dask.dataframe as dd
    import pandas as pd
except ImportError as missing:
    raise SystemExit(f"examples/fleet.py needs {missing.name}: pip install 'hsa[dask]'") from None

import hsa
import hsa.dask

NOISE = 2e-4  # m, as in the paper's experiment


def faults_of_today(axes: int, duration: float, rng: np.random.Generator) -> list[dict]:
    """Per axis: no fault (40 %) or one fault of random kind, size and onset."""
    plan = []
    for axis in range(axes):
        kind = rng.choice(["none", "amplifier", "sensor", "leakage"], p=[0.4, 0.2, 0.2, 0.2])
        onset = float(np.round(rng.uniform(0.1, 0.9) * duration, 1))
        if kind == "amplifier":
            size, fault = float(rng.uniform(25.0, 45.0)), {"amplifier_gain": None}
        elif kind == "sensor":
            size, fault = float(rng.uniform(0.75, 0.95)), {"sensor_gain": None}
        elif kind == "leakage":
            size, fault = float(rng.uniform(0.3e-3, 1.4e-3)), {"clearance": None}
        else:
            plan.append(dict(axis=axis, kind="none", size=None, onset=None))
            continue
        plan.append(dict(axis=axis, kind=kind, size=size, onset=onset, fault={k: size for k in fault}))
    return plan


def frame(axis_runs: list[tuple[int, hsa.Run]], noise_seed: int) -> pd.DataFrame:
    """The long-format frame (axis, t, r, y) of (axis, run) pairs, each axis
    with its own measurement noise on y."""
    parts = []
    for axis, run in axis_runs:
        noise = np.random.default_rng([noise_seed, axis]).normal(0.0, NOISE, len(run.t))
        parts.append(pd.DataFrame({"axis": axis, "t": run.t, "r": run.r, "y": run.y + noise}))
    return pd.concat(parts, ignore_index=True)


def make_data(axes: int, duration: float, seed: int) -> tuple[pd.DataFrame, pd.DataFrame, list[dict]]:
    rng = np.random.default_rng(seed)
    plan = faults_of_today(axes, duration, rng)
    # the same plant everywhere: one clean healthy run, each axis its noise;
    # a run per faulty axis (simulate_many: all cores, the GIL released)
    healthy = hsa.simulate(None, duration=duration)
    faulty = [p for p in plan if p["kind"] != "none"]
    specs = [dict(scenario=None, duration=duration, faults=[hsa.Fault(time=p["onset"], **p["fault"])]) for p in faulty]
    runs = dict(zip((p["axis"] for p in faulty), hsa.simulate_many(specs)))
    train = frame([(axis, healthy) for axis in range(axes)], noise_seed=seed + 1)
    today = frame([(axis, runs.get(axis, healthy)) for axis in range(axes)], noise_seed=seed + 2)
    return train, today, plan


def maintenance_list(result: pd.DataFrame, plan: list[dict]) -> pd.DataFrame:
    """One row per axis in alarm, worst first: health over the last 10 spots,
    when the health dropped (the first of 3 alarms in a row), and the truth."""
    rows = []
    truth = {p["axis"]: p for p in plan}
    for axis, spots in result.groupby("axis"):
        alarm = spots["alarm"].to_numpy()
        run3 = np.flatnonzero(alarm[:-2] & alarm[1:-1] & alarm[2:]) if len(alarm) > 2 else []
        if len(run3) == 0:
            continue
        p = truth[axis]
        size = "" if p["size"] is None else (f"{p['size'] * 1e3:.2f} mm" if p["kind"] == "leakage" else f"{p['size']:.3g}")
        rows.append(dict(
            axis=axis,
            health_now=float(np.nanmean(spots["health"].to_numpy()[-10:])),
            severity_now_db=float(np.nanmean(spots["severity_db"].to_numpy()[-10:])),
            dropped_at_s=float(spots["time_s"].to_numpy()[run3[0]]),
            truth=f"{p['kind']} {size}".strip() + (f" from {p['onset']:g} s" if p["onset"] is not None else ""),
        ))
    columns = ["axis", "health_now", "severity_now_db", "dropped_at_s", "truth"]
    return pd.DataFrame(rows, columns=columns).sort_values("health_now", kind="stable").reset_index(drop=True)


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="10 axes x 150 s")
    parser.add_argument("--axes", type=int, help="number of axes (default 200, --quick 10)")
    parser.add_argument("--duration", type=float, help="s per run (default 600, --quick 150)")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    axes = args.axes or (10 if args.quick else 200)
    duration = args.duration or (150.0 if args.quick else 600.0)

    start = time.perf_counter()
    train, today, plan = make_data(axes, duration, args.seed)
    print(f"data: {axes} axes x {duration:g} s ({len(train) + len(today)} rows) in {time.perf_counter() - start:.1f} s")

    start = time.perf_counter()
    fleet = hsa.Fleet().fit(train)
    result = fleet.assess(today)
    in_process = time.perf_counter() - start
    print(f"in process: fit + assess {in_process:.1f} s, peak memory of the process {peak_mb():.0f} MB")

    from distributed import Client, LocalCluster

    with LocalCluster(processes=True, n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        start = time.perf_counter()
        partitions = max(2, min(axes, 16))
        dfleet = hsa.dask.fit(dd.from_pandas(train, npartitions=partitions), client=client)
        dresult = hsa.dask.assess(dd.from_pandas(today, npartitions=partitions), dfleet).compute()
        on_cluster = time.perf_counter() - start
        workers = client.run(lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
    dresult = dresult.sort_values(["axis", "spot"]).reset_index(drop=True)
    same = dresult.astype(result.dtypes.to_dict()).equals(result)
    print(f"on a local cluster (2 worker processes): fit + assess {on_cluster:.1f} s, peak memory per "
          f"worker {', '.join(f'{m:.0f}' for m in workers.values())} MB; same result as in process: {same}")

    listed = maintenance_list(result, plan)
    faulty = {p["axis"] for p in plan if p["kind"] != "none"}
    flagged = set(listed["axis"])
    print(f"\nmaintenance list: {len(listed)} of {axes} axes, worst first "
          f"({len(flagged & faulty)} of {len(faulty)} faulty axes found, {len(flagged - faulty)} healthy listed)\n")
    with pd.option_context("display.max_rows", 40, "display.width", 120):
        print(listed.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    if not same:
        raise SystemExit("the cluster's result differs from the in-process one")


if __name__ == "__main__":
    main()
