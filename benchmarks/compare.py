"""hsa beside independent references, measured side by side in one process.

    python3 benchmarks/compare.py                 # full sizes (minutes; the Q = 40 000 fit took 45 min with hsa 0.1.0)
    python3 benchmarks/compare.py --quick         # small sizes, well under a minute (CI)
    python3 benchmarks/compare.py --only plant,rbf --repeat 5

Rows (``--only`` takes a comma-separated subset):

    plant     600 s "leakage" run, dt 5e-5: hsa.simulate vs a numba RK4 of
              shared/spec/plant.md written here, independently of the Rust
              plant and of tests/reference/plant.py (target ratio <= 0.5)
    rbf       RBF fit, Q = 6000 random rows, 4 inputs, spread 2, 50 neurons,
              goal 0: hsa.RBFNetwork vs the NumPy newrb port (full Q x Q)
              (target <= 0.05)
    observer  RBF fit on the paper's observer data (600 s normal run,
              noise 2e-4, seed 1): hsa vs the NumPy newrb port (target <= 0.05)
    big       RBF fit, Q = 40 000, 50 neurons, in a child process: its time
              and its own peak memory (VmHWM) (target <= 60 s, < 600 MB)
    many      8 runs at once: hsa.simulate_many vs a loop of hsa.simulate,
              Assessor.assess_many vs a loop of assess, if hsa has them
              (target speed-up >= 1.8x on 2 cores)
    channels  a fit with one extra channel (the chamber pressure pa) vs the
              plain fit of the same 600 s run (target <= 2x), and assessing
              that run with the channel, in samples per second (target
              >= 2e6 samples/s)
    diagnosis naming spots with a diagnoser of the simulator's five faults
              (one severity each; three extra channels, 19 deviations):
              Diagnoser.predict vs the NumPy reference of
              tests/reference/diagnosis.py, in spots per second (the Rust
              kernel's own rate: cargo bench, target >= 1e6 spots/s)

Times are the best of N repetitions (``--repeat``, 3 by default; 1 for the
big and many rows) with time.perf_counter. OPENBLAS_NUM_THREADS is set to 1
before NumPy is imported. ``--quick`` shrinks every row and asserts nothing
about speed; the correctness guards (numba plant equal to hsa within 1e-9 m
at every sample, the batch calls equal to their loops) hold at any size and
fail the script when broken.

The NumPy reference is imported from ``<repo>/tests`` (``from reference
import method as ref``), the repository root being the parent of this
file's folder; the environment variable HSA_REPO overrides the root.
Needs hsa and numpy; numba is optional (without it the plant row says so).
"""

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before NumPy: one BLAS thread for the reference

import argparse
import json
import math
import platform
import subprocess
import sys
import time
import warnings

import numpy as np

import hsa

try:
    import numba
    from numba import njit
except ImportError:  # the plant row then reports "numba not installed"
    numba = None

    def njit(*args, **kwargs):
        return (lambda f: f) if not (len(args) == 1 and callable(args[0])) else args[0]


REPO = os.environ.get("HSA_REPO") or os.path.join(os.path.dirname(__file__), "..")
ROWS = ("plant", "rbf", "observer", "big", "many", "channels", "history", "diagnosis")

FULL = dict(plant_duration=600.0, rbf_rows=6000, rbf_neurons=50, observer_duration=600.0,
            big_rows=40000, big_neurons=50, many_duration=600.0, history_runs=10000, history_axes=1000,
            diagnosis_spots=120000)
QUICK = dict(plant_duration=30.0, rbf_rows=800, rbf_neurons=20, observer_duration=100.0,
             big_rows=3000, big_neurons=20, many_duration=20.0, history_runs=300, history_axes=30,
             diagnosis_spots=2400)


# ---------------------------------------------------------------------------
# The plant of shared/spec/plant.md, written from the spec alone (SI units,
# currents in mA). Module-level constants are compile-time constants in numba.
# ---------------------------------------------------------------------------

SUPPLY = 100e5                 # ps, Pa
TANK = 0.0                     # pt, Pa
RHO = 850.0                    # kg/m^3
NU = 60e-6                     # m^2/s (60 cSt)
BETA = 17000e5                 # Pa (17 000 bar)
RATED_FLOW = 75.0 / 60000.0    # m^3/s (75 L/min) at one edge, xs = 1 ...
RATED_DP = 100e5               # ... and a drop of 100 bar
CQ_MAX = 0.7
LAMBDA_CRIT = 1000.0
OMEGA_V = 2.0 * math.pi * 500.0   # spool natural frequency, rad/s
ZETA_V = 0.8
I_RATED = 1.0                  # mA
AREA = math.pi / 4.0 * (0.09 ** 2 - 0.03 ** 2)   # both chambers, m^2
L0 = 0.15                      # m
V_DEAD = 5e-5                  # m^3 per chamber
D_LEAK = 0.09                  # piston diameter of the leakage gap, m
L_LEAK = 0.03                  # contact length, m
MU = RHO * NU                  # dynamic viscosity, Pa s
CLEARANCE_NORMAL = 1e-8        # 1e-5 mm on diameter
MASS = 10.0
VISCOUS = 5000.0               # N s/m
COULOMB = 1000.0               # N
STICTION = 1000.0              # N
V_STICK = 1e-4                 # m/s
TAU_STICK = 1e-3               # s
STROKE = 0.15                  # end stops at +-0.15 m
KA = 50.0                      # mA/m
KF = 0.0                       # mA/N
KS = 1.0
OFFSET = 0.0
KFS = 1.0
R_AMPLITUDE = 0.1              # r(t) = 0.1 sin(t / (2 pi))
R_OMEGA = 1.0 / (2.0 * math.pi)

# Scenario "leakage" (Table 12): clearance on diameter from the given times.
LEAKAGE_FAULTS = ((150.0, 1.0e-3), (300.0, 1.1e-3), (450.0, 1.2e-3))


def rated_area():
    """Amax such that one edge at xs = 1 and 100 bar passes 75 L/min, by
    fixed-point iteration on Cq(lambda(Dh(Amax)))."""
    speed = math.sqrt(2.0 * RATED_DP / RHO)
    area = RATED_FLOW / (CQ_MAX * speed)
    for _ in range(100):
        dh = math.sqrt(4.0 * area / math.pi)
        cq = CQ_MAX * math.tanh(2.0 * (dh * speed / NU) / LAMBDA_CRIT)
        new = RATED_FLOW / (cq * speed)
        if new == area:
            break
        area = new
    return area


AMAX = rated_area()
DH = math.sqrt(4.0 * AMAX / math.pi)


def leakage_coefficient(clearance):
    """qL = k (pA - pB), laminar annular gap with c = clearance / 2."""
    c = clearance / 2.0
    return math.pi * D_LEAK * c ** 3 / (12.0 * MU * L_LEAK)


@njit(error_model="numpy")
def edge_flow(opening, dp):
    """q = Cq(lambda) opening sqrt(2|dp|/rho) sign(dp), Cq = Cq_max tanh(2 lambda / lambda_crit)."""
    speed = math.sqrt(2.0 * abs(dp) / RHO)
    cq = CQ_MAX * math.tanh(2.0 * (DH * speed / NU) / LAMBDA_CRIT)
    q = cq * opening * speed
    return q if dp >= 0.0 else -q


@njit(error_model="numpy")
def derivatives(x, v, pa, pb, xs, vs, current, k_leak, stuck, direction):
    """The six state derivatives with the current and the friction mode held."""
    if xs >= 0.0:   # P->A and B->T open
        qa = edge_flow(xs * AMAX, SUPPLY - pa)
        qb = -edge_flow(xs * AMAX, pb - TANK)
    else:           # P->B and A->T open
        qa = -edge_flow(-xs * AMAX, pa - TANK)
        qb = edge_flow(-xs * AMAX, SUPPLY - pb)
    q_leak = k_leak * (pa - pb)
    va = AREA * (L0 + x) + V_DEAD
    vb = AREA * (L0 - x) + V_DEAD
    dpa = BETA / va * (qa - AREA * v - q_leak)
    dpb = BETA / vb * (qb + AREA * v + q_leak)
    if stuck:
        dv = -v / TAU_STICK
    else:
        dv = ((pa - pb) * AREA - VISCOUS * v - COULOMB * direction) / MASS
    dvs = OMEGA_V * OMEGA_V * (current / I_RATED - xs) - 2.0 * ZETA_V * OMEGA_V * vs
    return v, dv, dpa, dpb, vs, dvs


@njit(error_model="numpy")
def numba_plant(n_samples, steps_per_sample, dt, fault_times, fault_k_leak, k_leak):
    """Measured position y at t = k * sample_time, k = 0 .. n_samples - 1 (no noise)."""
    y = np.empty(n_samples)
    x, v, pa, pb, xs, vs = 0.0, 0.0, SUPPLY / 2.0, SUPPLY / 2.0, 0.0, 0.0
    y[0] = KS * x + OFFSET
    next_fault = 0
    n = 0
    for k in range(1, n_samples):
        for _ in range(steps_per_sample):
            t = n * dt
            while next_fault < fault_times.size and t >= fault_times[next_fault]:
                k_leak = fault_k_leak[next_fault]
                next_fault += 1
            # controller and sensors, held over the step
            measured = KS * x + OFFSET
            force = KFS * (pa - pb) * AREA
            current = KA * (R_AMPLITUDE * math.sin(t * R_OMEGA) - measured) - KF * force
            # Karnopp friction mode, decided once per step
            f_hyd = (pa - pb) * AREA - VISCOUS * v
            stuck = abs(v) < V_STICK and abs(f_hyd) <= STICTION
            if abs(v) >= V_STICK:
                direction = 1.0 if v > 0.0 else -1.0
            else:
                direction = 1.0 if f_hyd > 0.0 else -1.0
            # classic RK4
            h = dt
            k1 = derivatives(x, v, pa, pb, xs, vs, current, k_leak, stuck, direction)
            k2 = derivatives(x + 0.5 * h * k1[0], v + 0.5 * h * k1[1], pa + 0.5 * h * k1[2],
                             pb + 0.5 * h * k1[3], xs + 0.5 * h * k1[4], vs + 0.5 * h * k1[5],
                             current, k_leak, stuck, direction)
            k3 = derivatives(x + 0.5 * h * k2[0], v + 0.5 * h * k2[1], pa + 0.5 * h * k2[2],
                             pb + 0.5 * h * k2[3], xs + 0.5 * h * k2[4], vs + 0.5 * h * k2[5],
                             current, k_leak, stuck, direction)
            k4 = derivatives(x + h * k3[0], v + h * k3[1], pa + h * k3[2],
                             pb + h * k3[3], xs + h * k3[4], vs + h * k3[5],
                             current, k_leak, stuck, direction)
            x += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            v += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
            pa += h / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
            pb += h / 6.0 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])
            xs += h / 6.0 * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4])
            vs += h / 6.0 * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5])
            # spool and piston end stops
            if xs >= 1.0:
                xs = 1.0
                if vs > 0.0:
                    vs = 0.0
            elif xs <= -1.0:
                xs = -1.0
                if vs < 0.0:
                    vs = 0.0
            if x >= STROKE:
                x = STROKE
                if v > 0.0:
                    v = 0.0
            elif x <= -STROKE:
                x = -STROKE
                if v < 0.0:
                    v = 0.0
            n += 1
        y[k] = KS * x + OFFSET
    return y


def run_numba_plant(duration, faults, dt=5e-5, sample_time=0.1):
    n_samples = int(round(duration / sample_time))
    steps = int(round(sample_time / dt))
    times = np.array([f[0] for f in faults], dtype=np.float64)
    k_leak = np.array([leakage_coefficient(f[1]) for f in faults], dtype=np.float64)
    return numba_plant(n_samples, steps, dt, times, k_leak, leakage_coefficient(CLEARANCE_NORMAL))


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------

def best_of(repeat, fn):
    """(best wall time in s, result of the last call)."""
    best, result = math.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def best_of_interleaved(repeat, first, second):
    """best_of for two functions called in turn, so that both meet the
    same moments of a noisy machine: ((best, result) of first, of second)."""
    best, results = [math.inf, math.inf], [None, None]
    for _ in range(repeat):
        for k, fn in enumerate((first, second)):
            start = time.perf_counter()
            results[k] = fn()
            best[k] = min(best[k], time.perf_counter() - start)
    return (best[0], results[0]), (best[1], results[1])


def peak_rss_bytes():
    """This process's own peak resident set (VmHWM, not inherited across exec)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    return float("nan")


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def rbf_problem(rows, seed=0):
    """4 inputs uniform in [-1, 1], a smooth target with noise."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (rows, 4))
    t = np.sin(2 * X[:, 0]) * np.cos(X[:, 1]) + X[:, 2] * X[:, 3] + 0.05 * rng.standard_normal(rows)
    return X, t


def observer_data(duration):
    """The paper's observer regressors [r(k), r(k-1), y(k-1), y(k-2)] (first
    sample repeated before the start) and target 1000 y(k), from a normal
    run with noise 2e-4, seed 1."""
    run = hsa.simulate("normal", duration=duration, noise_std=2e-4, seed=1)
    r, y = np.asarray(run.r), np.asarray(run.y)
    k = np.arange(r.size)
    X = np.column_stack([r, r[np.maximum(k - 1, 0)], y[np.maximum(k - 1, 0)], y[np.maximum(k - 2, 0)]])
    return X, 1000.0 * y


def fmt_s(seconds):
    if seconds < 0.1:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.3f} s" if seconds < 10 else f"{seconds:.1f} s"


def ratio(a, b):
    return f"{a / b:.3f}"


# ---------------------------------------------------------------------------
# rows: each returns one or more table rows (work, hsa, reference, ratio, target)
# ---------------------------------------------------------------------------

def row_plant(size, repeat, quick):
    duration = size["plant_duration"]
    work = f'{duration:g} s plant run, dt 5e-5 (scenario "leakage", no noise)'
    hsa_time, run = best_of(repeat, lambda: hsa.simulate("leakage", duration=duration, dt=5e-5))
    if numba is None:
        print("plant: numba not installed")
        return [(work, fmt_s(hsa_time), "numba not installed", "—", "<= 0.5")]

    start = time.perf_counter()
    run_numba_plant(0.2, LEAKAGE_FAULTS)          # first call: JIT compile (+ a 0.2 s run)
    compile_time = time.perf_counter() - start
    numba_time, y = best_of(repeat, lambda: run_numba_plant(duration, LEAKAGE_FAULTS))

    deviation = float(np.max(np.abs(y - np.asarray(run.y))))
    print(f"plant: numba JIT compile (first call) {compile_time:.2f} s, not in the timing; "
          f"Amax = {AMAX:.6e} m^2, Dh = {DH * 1e3:.4f} mm")
    print(f"plant: max |y_numba - y_hsa| over all {y.size} samples = {deviation:.3e} m")
    assert deviation <= 1e-9, f"numba plant differs from hsa.simulate by {deviation:.3e} m (> 1e-9 m)"
    if quick:
        # The quick run ends before the leakage faults: check the fault
        # schedule on the same short run with the faults moved inside it.
        faults = tuple((duration * (i + 1) / 4, c) for i, (_, c) in enumerate(LEAKAGE_FAULTS))
        hsa_run = hsa.simulate(None, duration=duration, dt=5e-5,
                               faults=[hsa.Fault(time=ft, clearance=c) for ft, c in faults])
        dev = float(np.max(np.abs(run_numba_plant(duration, faults) - np.asarray(hsa_run.y))))
        print(f"plant: with the leakage faults at {', '.join(f'{ft:g}' for ft, _ in faults)} s: "
              f"max |y_numba - y_hsa| = {dev:.3e} m")
        assert dev <= 1e-9, f"numba plant differs from hsa.simulate by {dev:.3e} m (> 1e-9 m)"
    return [(work, fmt_s(hsa_time), f"{fmt_s(numba_time)} (numba {numba.__version__})",
             ratio(hsa_time, numba_time), "<= 0.5")]


def compare_fit(name, X, t, goal, spread, neurons, repeat):
    from reference import method as ref

    hsa_time, net = best_of(repeat, lambda: hsa.RBFNetwork(goal=goal, spread=spread, max_neurons=neurons).fit(X, t))
    ref_time, expected = best_of(repeat, lambda: ref.newrb(X, t, goal=goal, spread=spread, max_neurons=neurons))
    selected, ref_selected = list(net.selected_), list(expected["selected"])
    same = selected == ref_selected
    print(f"{name}: hsa {len(selected)} neurons ({net.stop_reason_}), reference {len(ref_selected)} "
          f"({expected['stop_reason']}); same centres: {same}")
    if not same:
        first = next((i for i, (a, b) in enumerate(zip(selected, ref_selected)) if a != b),
                     min(len(selected), len(ref_selected)))
        print(f"{name}: the selections part at pick {first + 1} (hsa row "
              f"{selected[first] if first < len(selected) else '-'}, reference row "
              f"{ref_selected[first] if first < len(ref_selected) else '-'})")
    k = min(len(selected), len(ref_selected))
    mse_dev = float(np.max(np.abs(np.asarray(net.mse_history_[:k]) - np.asarray(expected["mse_history"][:k])))
                    / max(float(np.max(np.abs(expected["mse_history"][:k]))), 1e-300))
    print(f"{name}: max relative MSE-history deviation over the common picks {mse_dev:.1e}")
    return hsa_time, ref_time, len(selected), same


def row_rbf(size, repeat, quick):
    Q, neurons = size["rbf_rows"], size["rbf_neurons"]
    X, t = rbf_problem(Q)
    hsa_time, ref_time, k, same = compare_fit("rbf", X, t, 0.0, 2.0, neurons, repeat)
    work = (f"RBF fit, Q = {Q}, 4 inputs uniform in [-1, 1], spread 2, {neurons} neurons, goal 0 "
            f"({k} picked, same centres: {same})")
    return [(work, fmt_s(hsa_time), f"{fmt_s(ref_time)} (ref.newrb, full Q x Q)",
             ratio(hsa_time, ref_time), "<= 0.05")]


def row_observer(size, repeat, quick):
    duration = size["observer_duration"]
    X, t = observer_data(duration)
    hsa_time, ref_time, k, same = compare_fit("observer", X, t, 0.08, 2.0, 50, repeat)
    work = (f"RBF fit, the paper's observer data ({duration:g} s normal run, Q = {X.shape[0]}, "
            f"goal 0.08, spread 2, max 50; {k} neurons, same centres: {same})")
    return [(work, fmt_s(hsa_time), f"{fmt_s(ref_time)} (ref.newrb)", ratio(hsa_time, ref_time), "<= 0.05")]


def big_child(rows, neurons):
    """Runs in a child process: one fit, then its time and own peak memory as JSON."""
    X, t = rbf_problem(rows)
    start = time.perf_counter()
    net = hsa.RBFNetwork(goal=0.0, spread=2.0, max_neurons=neurons).fit(X, t)
    wall = time.perf_counter() - start
    print(json.dumps({"seconds": wall, "peak_bytes": peak_rss_bytes(), "neurons": len(net.selected_),
                      "stop_reason": net.stop_reason_}))


def row_big(size, repeat, quick):
    Q, neurons = size["big_rows"], size["big_neurons"]
    best = None
    for _ in range(repeat):
        out = subprocess.run([sys.executable, os.path.abspath(__file__), "--big-child", str(Q), str(neurons)],
                             check=True, capture_output=True, text=True).stdout
        result = json.loads(out.strip().splitlines()[-1])
        if best is None or result["seconds"] < best["seconds"]:
            best = result
    peak_mb = best["peak_bytes"] / 1e6
    print(f"big: child fit Q = {Q}: {best['neurons']} neurons ({best['stop_reason']}), "
          f"{best['seconds']:.2f} s, peak RSS of the child {peak_mb:.0f} MB")
    work = f"RBF fit, Q = {Q}, {neurons} neurons (same random problem; {best['neurons']} picked)"
    return [(work, f"{fmt_s(best['seconds'])}, peak {peak_mb:.0f} MB (child VmHWM)",
             f"newrb {'would need' if quick else 'cannot'}: {Q * Q * 8 / 1e9:.3g} GB (Q*Q*8 bytes)",
             "—", "<= 60 s, < 600 MB")]


def many_specs(duration):
    """8 runs: the four scenarios of Table 12, two noise seeds each."""
    return [dict(scenario=name, duration=duration, noise_std=2e-4, seed=seed)
            for name in hsa.SCENARIOS for seed in (11, 12)]


def row_many(size, repeat, quick):
    duration = size["many_duration"]
    specs = many_specs(duration)
    rows = []
    target = f">= 1.8x on 2 cores (this machine: {os.cpu_count()})"

    def loop_simulate():
        return [hsa.simulate(s["scenario"], **{k: v for k, v in s.items() if k != "scenario"}) for s in specs]

    work = f"8 runs at once ({duration:g} s each): hsa.simulate_many(specs) vs a loop of hsa.simulate"
    if hasattr(hsa, "simulate_many"):
        loop_time, runs = best_of(repeat, loop_simulate)
        try:
            many_time, batch = best_of(repeat, lambda: hsa.simulate_many(specs))
        except Exception as error:  # an API other than a list of simulate() keyword dicts
            print(f"many: hsa.simulate_many(list of dicts) failed: {error!r}")
            rows.append((work, f"call failed: {type(error).__name__}", fmt_s(loop_time), "—", target))
        else:
            dev = max(float(np.max(np.abs(np.asarray(a.y) - np.asarray(b.y)))) for a, b in zip(runs, batch))
            print(f"many: simulate_many vs loop, max |y| difference {dev:.3e} m")
            assert len(batch) == len(runs) and dev == 0.0, "simulate_many differs from a loop of simulate"
            rows.append((work, fmt_s(many_time), fmt_s(loop_time), f"speed-up {loop_time / many_time:.2f}x", target))
    else:
        rows.append((work, "not available", "the loop", "—", target))

    work = f"8 assessments at once ({duration:g} s each): Assessor.assess_many(runs) vs a loop of assess"
    if hasattr(hsa.Assessor, "assess_many"):
        # at least 30 spots, the fewest a meaningful Mahalanobis space has
        train = hsa.simulate("normal", duration=max(duration, 150.0), noise_std=2e-4, seed=1)
        assessor = hsa.Assessor().fit(train.r, train.y)
        pairs = [(np.asarray(r.r), np.asarray(r.y)) for r in loop_simulate()]
        # an assessment takes milliseconds: the best of 50, the loop and the
        # batch in turn (a steadier minimum than 5 in a row each, on a
        # machine whose speed moves from one second to the next; the first
        # call also starts the thread pool)
        tries = max(repeat, 50)

        def loop():
            return [assessor.assess(r, y) for r, y in pairs]

        try:
            (loop_time, results), (many_time, batch) = best_of_interleaved(
                tries, loop, lambda: assessor.assess_many(pairs))
        except Exception as error:
            loop_time, _ = best_of(tries, loop)
            print(f"many: Assessor.assess_many(list of (r, y)) failed: {error!r}")
            rows.append((work, f"call failed: {type(error).__name__}", fmt_s(loop_time), "—", target))
        else:
            same = len(batch) == len(results) and all(
                np.array_equal(np.asarray(a.cv), np.asarray(b.cv)) for a, b in zip(results, batch))
            print(f"many: assess_many equal to the loop: {same}")
            assert same, "assess_many differs from a loop of assess"
            rows.append((work, fmt_s(many_time), fmt_s(loop_time), f"speed-up {loop_time / many_time:.2f}x", target))
    else:
        rows.append((work, "not available", "the loop", "—", target))
    return rows


def row_channels(size, repeat, quick):
    duration = size["observer_duration"]
    run = hsa.simulate("normal", duration=duration, noise_std=2e-4, seed=1)
    aux = {"pa": run.pa}
    (plain_time, _), (aux_time, model) = best_of_interleaved(
        repeat, lambda: hsa.Assessor().fit(run.r, run.y), lambda: hsa.Assessor().fit(run.r, run.y, aux=aux))
    neurons = len(model.observer_.selected_)
    print(f"channels: plain fit {fmt_s(plain_time)}, with pa {fmt_s(aux_time)} (observer {neurons} neurons)")
    test = hsa.simulate("leakage", duration=duration, noise_std=2e-4, seed=2)
    assess_time, result = best_of(max(repeat, 20), lambda: model.assess(test.r, test.y, aux={"pa": test.pa}))
    rate = len(test.r) / assess_time
    print(f"channels: assess with pa {fmt_s(assess_time)} for {len(test.r)} samples: {rate:.3g} samples/s; "
          f"{int(result.alarm.sum())} of {len(result)} spots in alarm")
    # cycles of one move (30 s each, one spot per cycle), with the
    # synchronous average and without it
    count = 12 if quick else 25
    moves = hsa.simulate_many([dict(scenario="normal", duration=30.0, noise_std=2e-4, seed=10 + i)
                               for i in range(count)])
    log = hsa.read_log({"t": np.concatenate([m.t - m.t[0] for m in moves]),
                        "r": np.concatenate([m.r for m in moves]), "y": np.concatenate([m.y for m in moves]),
                        "pa": np.concatenate([m.pa for m in moves]),
                        "cycle": np.repeat(np.arange(count), len(moves[0].r))}, cycle="cycle", aux=["pa"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", hsa.ShortTrainingWarning)
        (plain_cycles, _), (sync_time, cyclic) = best_of_interleaved(
            repeat, lambda: hsa.Assessor(synchronous=False).fit(log), lambda: hsa.Assessor().fit(log))
    assert cyclic.synchronous_
    cycle_time, _ = best_of(max(repeat, 20), lambda: cyclic.assess(log))
    cycle_rate = len(log) / cycle_time
    print(f"channels: {count} cycles of one move with pa: fit {fmt_s(sync_time)} with the synchronous average, "
          f"{fmt_s(plain_cycles)} without; assess {cycle_rate:.3g} samples/s")
    return [
        (f"fit with one extra channel (pa), {duration:g} s run", fmt_s(aux_time), f"plain fit {fmt_s(plain_time)}",
         ratio(aux_time, plain_time), "<= 2"),
        (f"assess with one extra channel, {duration:g} s run", f"{rate:.3g} samples/s", "—", "—", ">= 2e6 samples/s"),
        (f"fit of {count} cycles of one move with pa, synchronous average", fmt_s(sync_time),
         f"without {fmt_s(plain_cycles)}", ratio(sync_time, plain_cycles), "—"),
        (f"assess {count} cycles of one move with pa, synchronous average", f"{cycle_rate:.3g} samples/s", "—", "—",
         ">= 2e6 samples/s"),
    ]


def row_history(size, repeat, quick):
    """Recording runs of 120 spots into a fresh SQLite history (one call per
    run, and in batches of 100), and a forecast for each of many axes of 10
    runs each (the query and the forecast)."""
    import tempfile

    run = hsa.simulate("normal", duration=600.0, noise_std=2e-4, seed=1)
    spots = hsa.Assessor().fit(run.r, run.y).assess(run.r, run.y)
    runs, axes = size["history_runs"], size["history_axes"]
    with tempfile.TemporaryDirectory() as folder:
        one = hsa.History(os.path.join(folder, "one.db"))
        start = time.perf_counter()
        for i in range(runs):
            one.record(f"A{i % 100}", spots, at=1.8e9 + i * 86400.0)
        single = time.perf_counter() - start
        batched = hsa.History(os.path.join(folder, "batch.db"))
        start = time.perf_counter()
        for first in range(0, runs, 100):
            batched.record_many([(f"A{i % 100}", spots, 1.8e9 + i * 86400.0) for i in range(first, min(first + 100, runs))])
        batch = time.perf_counter() - start
        fleet = hsa.History(os.path.join(folder, "fleet.db"))
        # alone: a degrading axis's ten runs, with scatter (the search's
        # slow case: the posterior spread over many transforms)
        scatter = np.array([0.05, -0.12, 0.03, 0.2, -0.07, 0.1, -0.02, 0.0, 0.15, -0.1])
        health = 1 / (1 + np.exp(-2 + 0.1 * np.arange(10) + scatter))
        fleet.record_many([(f"B{a}", spots, 1.8e9 + d * 86400.0) for a in range(axes) for d in range(10)])
        start = time.perf_counter()
        for a in range(axes):
            fleet.forecast(f"B{a}")
        forecasts = time.perf_counter() - start
        start = time.perf_counter()
        for _ in range(axes):
            hsa.forecast(np.arange(10.0), health, limit=0.35)
        alone = time.perf_counter() - start
    print(f"history: {runs} runs of {len(spots)} spots, one record call each {fmt_s(single)}, "
          f"record_many of 100 {fmt_s(batch)}; {axes} forecasts {fmt_s(forecasts)} "
          f"(hsa.forecast alone {fmt_s(alone)})")
    return [
        (f"record {runs} runs of {len(spots)} spots into SQLite, one call each", fmt_s(single),
         f"record_many of 100: {fmt_s(batch)}", ratio(single, batch), "< 10 s (10 000 runs, either way)"),
        (f"forecast for each of {axes} axes (10 runs each)", fmt_s(forecasts), f"hsa.forecast alone {fmt_s(alone)}",
         ratio(forecasts, alone), "< 1 s (1000 axes)"),
    ]


def row_diagnosis(size, repeat, quick):
    """Naming the spots of a leaking run, tiled to ``diagnosis_spots``."""
    from reference import diagnosis as ref_diagnosis

    run = hsa.simulate("normal", duration=300.0, noise_std=2e-4, seed=1)
    aux = lambda r: {c: getattr(r, c) for c in ("current", "pa", "pb")}  # noqa: E731
    model = hsa.Assessor().fit(run.r, run.y, aux=aux(run))
    library = hsa.signatures(model, severities=(2,), seed=2, duration=300.0)
    diagnoser = hsa.Diagnoser().fit(*library)
    leak = hsa.simulate(None, duration=300.0, noise_std=2e-4, seed=3, faults=[hsa.Fault(time=0.0, clearance=1e-3)])
    one = model.assess(leak.r, leak.y, aux=aux(leak))
    reps = max(1, size["diagnosis_spots"] // len(one))
    deviation, alarm = np.tile(one.deviation, (reps, 1)), np.tile(one.alarm, reps)
    core = diagnoser.model_
    hsa_time, (names, _, _) = best_of(repeat, lambda: core.name(deviation, alarm))
    signatures = ref_diagnosis.fit([(l, a.deviation, a.alarm) for a, l in zip(*library)])
    small = len(one)
    ref_time, (ref_names, _) = best_of(1, lambda: ref_diagnosis.name(signatures, one.deviation, one.alarm))
    if list(names[:small]) != ref_names:
        raise SystemExit("diagnosis: hsa and the reference name the spots differently")
    rate, ref_rate = len(alarm) / hsa_time, small / ref_time
    print(f"diagnosis: {len(alarm)} spots named in {fmt_s(hsa_time)} ({rate:.3g} spots/s); "
          f"the reference {ref_rate:.3g} spots/s on {small}")
    return [(f"name {len(alarm)} spots (5 faults, 19 deviations)", f"{rate:.3g} spots/s",
             f"{ref_rate:.3g} spots/s", ratio(ref_rate, rate), ">= 1e6 spots/s (the Rust kernel, cargo bench)")]


ROW_FUNCTIONS = dict(plant=row_plant, rbf=row_rbf, observer=row_observer, big=row_big, many=row_many,
                     channels=row_channels, history=row_history,
                     diagnosis=row_diagnosis)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="small sizes, no speed targets (CI)")
    parser.add_argument("--only", default=",".join(ROWS), help=f"comma-separated rows among {', '.join(ROWS)}")
    parser.add_argument("--repeat", type=int, default=3, help="repetitions per timing, best kept (big and many: 1)")
    parser.add_argument("--big-child", nargs=2, type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.big_child:
        return big_child(*args.big_child)

    only = [r.strip() for r in args.only.split(",") if r.strip()]
    unknown = sorted(set(only) - set(ROWS))
    if unknown:
        parser.error(f"unknown rows {unknown}; choose among {', '.join(ROWS)}")
    sys.path.insert(0, os.path.join(REPO, "tests"))
    size = QUICK if args.quick else FULL

    print(f"machine: {cpu_model()}, {os.cpu_count()} cores; Python {platform.python_version()}")
    print(f"hsa {hsa.__version__}, numpy {np.__version__}, "
          f"numba {numba.__version__ if numba else 'not installed'}; "
          f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']} (set before importing numpy)")
    print(f"mode: {'quick (small sizes, no speed targets)' if args.quick else 'full'}; "
          f"best of {args.repeat} (big and many rows: 1); reference from {os.path.abspath(os.path.join(REPO, 'tests'))}")
    print()

    table = []
    for name in ROWS:
        if name in only:
            repeat = 1 if name in ("big", "many") else args.repeat
            table.extend(ROW_FUNCTIONS[name](size, repeat, args.quick))
            sys.stdout.flush()

    print()
    print("| work | hsa | reference | ratio (hsa time / reference time) | target |")
    print("|---|---|---|---|---|")
    for row in table:
        print("| " + " | ".join(row) + " |")
    if args.quick:
        print("\n(--quick: small sizes; the targets apply to the full run only)")


if __name__ == "__main__":
    main()
