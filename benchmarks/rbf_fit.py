"""Time of an RBF fit (Rust) beside the full Q x Q NumPy reference, measured
in the same run, and the peak memory of a Rust fit on many rows.

    python3 benchmarks/rbf_fit.py [--rows 6000] [--neurons 50] [--memory-rows 40000]

The problem: 4 inputs uniform in [-1, 1], a smooth target with noise, spread
1, goal 0, so that training runs to the neuron limit.
"""

import argparse
import os
import resource
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))


def problem(rows, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (rows, 4))
    t = np.sin(2 * X[:, 0]) * np.cos(X[:, 1]) + X[:, 2] * X[:, 3] + 0.05 * rng.standard_normal(rows)
    return X, t


def peak_rss_mib():
    """This process's peak resident set (VmHWM; unlike ru_maxrss it is not
    inherited from the parent across exec)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def memory_child(rows, neurons):
    import hsa

    X, t = problem(rows)
    before = peak_rss_mib()
    start = time.perf_counter()
    net = hsa.RBFNetwork(goal=0.0, spread=1.0, max_neurons=neurons).fit(X, t)
    wall = time.perf_counter() - start
    peak = peak_rss_mib()
    print(f"{rows} rows, {len(net.selected_)} neurons: {wall:.1f} s, peak RSS {peak:.0f} MiB "
          f"(whole process; {before:.0f} MiB before the fit, newrb's Q x Q would be "
          f"{rows * rows * 8 / 2**20:.0f} MiB)")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--rows", type=int, default=6000)
    parser.add_argument("--neurons", type=int, default=50)
    parser.add_argument("--memory-rows", type=int, default=40000)
    parser.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return memory_child(args.child, args.neurons)

    import hsa
    from reference import method as ref

    X, t = problem(args.rows)
    start = time.perf_counter()
    net = hsa.RBFNetwork(goal=0.0, spread=1.0, max_neurons=args.neurons).fit(X, t)
    rust = time.perf_counter() - start
    start = time.perf_counter()
    expected = ref.newrb(X, t, goal=0.0, spread=1.0, max_neurons=args.neurons)
    numpy_time = time.perf_counter() - start
    same = list(net.selected_) == expected["selected"]
    print(f"fit {args.rows} rows x 4 inputs, {len(net.selected_)} neurons: hsa {rust:.2f} s, "
          f"NumPy reference {numpy_time:.2f} s, ratio {numpy_time / rust:.1f}x; same centres: {same}")
    print(f"(this process, holding the Q x Q reference, peaked at {peak_rss_mib():.0f} MiB)")
    if args.memory_rows:
        child = [sys.executable, __file__, "--child", str(args.memory_rows), "--neurons", str(args.neurons)]
        subprocess.run(child, check=True)


if __name__ == "__main__":
    main()
