"""The ``hsa`` console command."""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

import hsa
from hsa._paths import writable_folder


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
            columns = np.column_stack([run.t, run.r, run.y, run.x, run.force, run.current])
            np.savetxt(path, columns, delimiter=",", header="t,r,y,x,force,current", comments="")
            print(f"  wrote {path}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from hsa.experiment import format_table, reproduce

    start = time.perf_counter()
    result = reproduce(args.out, seeds=args.seeds, noise=args.noise, progress=not args.quiet)
    print(format_table(result))
    print(f"wrote {args.out}/cv.csv, fig6.png, health.png, report.md in {time.perf_counter() - start:.1f} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="hsa", description=hsa.__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"hsa {hsa.__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="simulate the paper's tests and print a summary")
    sim.add_argument("scenario", nargs="*", choices=[*hsa.SCENARIOS, []], help="default: all four")
    sim.add_argument("--duration", type=float, default=600.0, help="seconds (default 600)")
    sim.add_argument("--dt", type=float, default=5e-5, help="integration step, s")
    sim.add_argument("--noise", type=float, default=0.0, help="measurement noise std on y, m")
    sim.add_argument("--seed", type=int, default=None)
    sim.add_argument("--csv", metavar="PREFIX", help="write PREFIX<scenario>.csv per run")
    sim.add_argument("--progress", action="store_true", help="show a progress bar")
    sim.set_defaults(func=_simulate)

    rep = sub.add_parser("reproduce", help="reproduce the paper's experiment (Fig. 6) into a folder")
    rep.add_argument("--out", required=True, help="output folder for cv.csv, fig6.png, report.md")
    rep.add_argument("--seeds", type=int, default=1, help="number of seed pairs (default 1)")
    rep.add_argument("--noise", type=float, default=2e-4, help="measurement noise std, m (default 2e-4)")
    rep.add_argument("--quiet", action="store_true", help="no progress bar")
    rep.set_defaults(func=_reproduce)

    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (hsa.HsaError, OSError) as err:
        print(f"hsa: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hsa: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
