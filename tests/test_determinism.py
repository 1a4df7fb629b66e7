"""The same model on every machine (spec method.md, "Reproducibility").

A fit, an assessment, a simulation and a forecast must give the same bits at every
vector level the CPU offers (``HSA_SIMD``), at any thread count
(``RAYON_NUM_THREADS``), and whichever variants of its math functions the
C library picks for the CPU. The last is checked by hiding AVX2 and FMA
from glibc (``GLIBC_TUNABLES``), which changes glibc's own exp, sin, atan
and log in the last bit (guarded below): hsa calls none of them.

Each configuration runs in a fresh process (the level and the thread pool
are fixed at start-up) and prints a digest of everything it computed.
"""

import json
import os
import subprocess
import sys

import pytest

import hsa

SCRIPT = r"""
import hashlib, json
import numpy as np
import hsa

train = hsa.simulate("normal", duration=150.0, noise_std=2e-4, seed=3)
test = hsa.simulate(None, duration=100.0, noise_std=2e-4, seed=4,
                    faults=[hsa.Fault(time=50.0, clearance=1.0e-3)])
assessor = hsa.Assessor().fit(train.r, train.y)
result = assessor.assess(test.r, test.y)
rng = np.random.default_rng(0)
X = rng.uniform(-1.0, 1.0, (1200, 4))
t = np.sin(X @ np.array([1.0, -2.0, 0.5, 1.5]))
net = hsa.RBFNetwork(spread=2.0, max_neurons=25).fit(X, t)
# no kernel cache: the products after each pick from ranking entries where
# the level has fused multiply-adds, from exact ones at the baseline
uncached = hsa.RBFNetwork(spread=2.0, max_neurons=25, kernel_cache_mb=0).fit(X, t)
# a forecast from a scattered history (its interval solved on Student's t)
scatter = np.array([0.05, -0.12, 0.03, 0.2, -0.07, 0.1, -0.02, 0.0, 0.15, -0.1, 0.06, -0.04])
days = np.arange(12.0) * 86400.0
health = 1 / (1 + np.exp(-2 + 0.12 * np.arange(12) + scatter))
forecast = hsa.forecast(days, health, limit=0.35)
parts = {
    "forecast": [np.array([forecast.time, forecast.low, forecast.high, forecast.power, forecast.logarithmic])],
    "simulation": [train.y, test.y, train.x],
    "model file": [assessor.model_.to_json()],
    "assessment": [result.residual, result.threshold, result.features, result.md, result.cv,
                   result.severity, result.health, result.alarm],
    "rbf": [net.model_.to_json(), net.predict(X)],
    "rbf without the kernel cache": [uncached.model_.to_json()],
}
digests = {}
for name, values in parts.items():
    h = hashlib.sha256()
    for v in values:
        h.update(v.encode() if isinstance(v, str) else np.ascontiguousarray(v).tobytes())
    digests[name] = h.hexdigest()
print(json.dumps({"level": hsa.simd_level(), "digests": digests,
                  "picks": [list(assessor.observer_.selected_), list(assessor.threshold_net_.selected_),
                            list(net.selected_)]}))
"""

# glibc's names for the CPU features its ifuncs look at
NO_FMA = "glibc.cpu.hwcaps=-AVX2,-FMA"

GLIBC_PROBE = r"""
import hashlib, math, random, struct
random.seed(1)
h = hashlib.sha256()
for _ in range(100000):
    x = random.uniform(-20.0, 5.0)
    for v in (math.exp(x), math.sin(x), math.atan(x), math.log(abs(x) + 1e-3)):
        h.update(struct.pack("<d", v))
print(h.hexdigest())
"""


def run(code, **env):
    environment = {k: v for k, v in os.environ.items()
                   if k not in ("HSA_SIMD", "RAYON_NUM_THREADS", "GLIBC_TUNABLES")}
    environment.update(env)
    done = subprocess.run([sys.executable, "-c", code], env=environment, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


@pytest.fixture(scope="module")
def configurations():
    """Every available level at 1 and 2 threads, and the best level with the
    C library's FMA variants hidden."""
    levels = hsa.simd_levels()
    runs = {}
    for level in levels:
        for threads in ("1", "2"):
            runs[(level, threads, "")] = json.loads(run(SCRIPT, HSA_SIMD=level, RAYON_NUM_THREADS=threads))
    runs[(levels[-1], "2", NO_FMA)] = json.loads(
        run(SCRIPT, HSA_SIMD=levels[-1], RAYON_NUM_THREADS="2", GLIBC_TUNABLES=NO_FMA))
    return runs


def test_the_levels_are_the_ones_asked_for(configurations):
    assert hsa.simd_levels()[0] == "baseline"
    for (level, _, _), result in configurations.items():
        assert result["level"] == level


def test_every_level_and_thread_count_gives_the_same_bits(configurations):
    reference = configurations[("baseline", "1", "")]
    for key, result in configurations.items():
        assert result["picks"] == reference["picks"], key
        for part, digest in result["digests"].items():
            assert digest == reference["digests"][part], f"{part} differs at {key}"


def cpu_has_fma():
    with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
        return any(line.startswith("flags") and " fma" in line for line in f)


def test_hiding_fma_from_glibc_changes_its_math_but_not_hsa(configurations):
    # guard: on a CPU with FMA the tunable does change the C library's own
    # results, so the comparison above with it tests something
    changed = run(GLIBC_PROBE) != run(GLIBC_PROBE, GLIBC_TUNABLES=NO_FMA)
    assert changed or not cpu_has_fma()
    assert any(key[2] == NO_FMA for key in configurations)


def test_an_unknown_or_unavailable_level_falls_back_to_one_that_runs():
    assert json.loads(run("import hsa, json; print(json.dumps(hsa.simd_level()))",
                          HSA_SIMD="no-such-level")) == hsa.simd_levels()[-1]
    capped = json.loads(run("import hsa, json; print(json.dumps(hsa.simd_level()))", HSA_SIMD="avx512"))
    assert capped in hsa.simd_levels()
