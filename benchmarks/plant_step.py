"""The plant's step: wall time of a 600 s run at the default step, and the
deviation of the recorded y between dt = 5e-5 s and dt = 1e-5 s per
scenario (no noise).

    python3 benchmarks/plant_step.py
"""

import time

import numpy as np

import hsa


def main():
    print(f"{'scenario':<10} {'peak |r-y| mm':>14} {'600 s wall s':>13} {'max |y(5e-5) - y(1e-5)| m':>27}")
    for name in hsa.SCENARIOS:
        start = time.perf_counter()
        coarse = hsa.simulate(name, dt=5e-5)
        wall = time.perf_counter() - start
        fine = hsa.simulate(name, dt=1e-5)
        peak = 1e3 * np.max(np.abs(coarse.r - coarse.y))
        deviation = np.max(np.abs(coarse.y - fine.y))
        print(f"{name:<10} {peak:>14.4f} {wall:>13.2f} {deviation:>27.3e}")


if __name__ == "__main__":
    main()
