"""Beyond the paper: a severity sweep of each fault type under one assessor
(eight sizes, from none to beyond the paper's)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import hsa

# For each fault type, eight sizes from none to beyond
# the paper's, each a run of SWEEP_DURATION s with the fault from the start.
# The first clearance is the plant's normal one.
SWEEP_DURATION = 300.0
SWEEPS: dict[str, tuple[str, list[float], float]] = {
    "clearance": ("clearance (mm)", [float(hsa.PlantParams().clearance)]
                  + [c * 1e-3 for c in (0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4)], 1e3),
    "amplifier_gain": ("Ka (mA/m)", list(np.linspace(50.0, 25.0, 8)), 1.0),
    "sensor_gain": ("Ks", list(np.linspace(1.0, 0.75, 8)), 1.0),
}


@dataclass
class Sweep:
    """One fault type's sweep under one assessor: per size, the mean
    severity, mean health, fraction of spots in alarm and first alarmed
    spot (None: no alarm)."""

    severity: np.ndarray
    health: np.ndarray
    alarm_fraction: np.ndarray
    first_alarm: list[int | None]


def run_sweeps(assessor: hsa.Assessor, noise: float, seed: int) -> dict[str, Sweep]:
    """Every sweep under one assessor; one noise seed for all sizes, so that
    a sweep's steps are the fault's and not the noise's."""
    specs = [
        dict(duration=SWEEP_DURATION, noise_std=noise, seed=seed, faults=[hsa.Fault(time=0.0, **{name: size})])
        for name, (_, sizes, _) in SWEEPS.items()
        for size in sizes
    ]
    results = iter(assessor.assess_many(hsa.simulate_many(specs)))
    sweeps = {}
    for name, (_, sizes, _) in SWEEPS.items():
        runs = [next(results) for _ in sizes]
        first = [np.flatnonzero(a.alarm) for a in runs]
        sweeps[name] = Sweep(
            severity=np.array([a.severity.mean() for a in runs]),
            health=np.array([a.health.mean() for a in runs]),
            alarm_fraction=np.array([a.alarm.mean() for a in runs]),
            first_alarm=[int(f[0]) if f.size else None for f in first],
        )
    return sweeps
