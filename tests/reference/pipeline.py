"""Independent NumPy reference for the whole assessment method (spec
``shared/spec/method.md`` sections 2-7), composed only of the pieces in
``reference.method``.

Written from the spec and section 3 of the paper, without looking at the Rust
implementation.  Plain and slow on purpose: the observer is trained by
``method.newrb``, which builds the full Q x Q candidate matrix (6000 samples:
a 288 MB matrix and about ten seconds with one BLAS thread).

Units (spec "Units"): network inputs are SI (metres) as they are; network
targets, the estimated output, the residual and the threshold are in output
units, SI x ``output_scale`` (millimetres by default).

    model = fit(r_normal, y_normal)          # spec §7 fit
    result = assess(model, r_test, y_test)   # spec §7 assess

Run ``python tests/reference/pipeline.py`` from the repository root (needs the
``hsa`` simulator) to fit on the normal run and print the confidence value per
phase of the paper's four tests.
"""

from __future__ import annotations

import math

import numpy as np

if __package__:
    from . import method
else:  # run as a script
    import method

__all__ = ["DEFAULTS", "regressors", "fit", "assess", "spots"]

DEFAULTS = dict(
    input_lags=2,            # r(k), r(k-1)                    (spec §2)
    output_lags=2,           # y(k-1), y(k-2)                  (spec §2)
    output_scale=1000.0,     # targets in millimetres          (spec "Units")
    observer_goal=0.08,      # paper §3.1
    observer_spread=2.0,
    observer_neurons=50,
    threshold_goal=0.001,    # paper §3.2
    threshold_spread=2.0,
    threshold_neurons=30,
    rank_tol=1e-12,          # spec §1 step 6, both networks
    beta=0.2,                # Eq. 7 correction, output units
    window=50,               # M samples per spot              (spec §4)
    order=3,                 # AR order p                      (spec §4)
    shape=None,              # CV shape a; None = calibrate    (spec §6)
    reference_level=0.9,     # CV of the median training MD
    sample_time=0.1,         # s, for the spot times
)


def _settings(overrides):
    unknown = set(overrides) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown settings: {sorted(unknown)}")
    s = dict(DEFAULTS)
    s.update(overrides)
    if int(s["order"]) != s["order"] or s["order"] < 1:
        raise ValueError(f"order must be an integer >= 1, got {s['order']!r}")
    if int(s["window"]) != s["window"] or s["window"] < s["order"] + 1:
        raise ValueError(f"window must be an integer >= order + 1 = {s['order'] + 1}, got {s['window']!r}")
    if not s["beta"] >= 0.0:
        raise ValueError(f"beta must be >= 0, got {s['beta']!r}")
    if not (math.isfinite(s["output_scale"]) and s["output_scale"] > 0.0):
        raise ValueError(f"output_scale must be finite and > 0, got {s['output_scale']!r}")
    if s["input_lags"] < 0 or s["output_lags"] < 0 or s["input_lags"] + s["output_lags"] < 1:
        raise ValueError("need input_lags >= 0, output_lags >= 0 and at least one regressor")
    return s


def _signal_pair(r, y):
    r = np.asarray(r, dtype=float)
    y = np.asarray(y, dtype=float)
    if r.ndim != 1 or y.ndim != 1:
        raise ValueError(f"r and y must be 1-D, got shapes {r.shape} and {y.shape}")
    if r.size != y.size:
        raise ValueError(f"r has {r.size} samples, y has {y.size}: lengths differ")
    for name, v in (("r", r), ("y", y)):
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise ValueError(f"{name} is not finite at index {bad[0]}")
    return r, y


# ---------------------------------------------------------------------------
# spec §2: regressors of the series-parallel NARX observer
# ---------------------------------------------------------------------------

def regressors(r, y, input_lags, output_lags) -> np.ndarray:
    """(N, input_lags + output_lags) rows
    [r(k), r(k-1), .., r(k-input_lags+1), y(k-1), .., y(k-output_lags)].

    Values before the first sample repeat the first sample (a run starts at
    rest), so N samples give N rows.  SI, as given.
    """
    r = np.asarray(r, dtype=float)
    y = np.asarray(y, dtype=float)
    N = r.size
    k = np.arange(N)
    columns = []
    for lag in range(input_lags):            # r(k - lag), lag = 0 .. input_lags-1
        columns.append(r[np.maximum(k - lag, 0)])
    for lag in range(1, output_lags + 1):    # y(k - lag), lag = 1 .. output_lags
        columns.append(y[np.maximum(k - lag, 0)])
    return np.column_stack(columns)


# ---------------------------------------------------------------------------
# spec §4-5: spots and features
# ---------------------------------------------------------------------------

def _burg_windows(x, window, order, what):
    W = method.windows(x, window)
    phi = np.empty((W.shape[0], order))
    for i, w in enumerate(W):
        try:
            phi[i], _ = method.burg(w, order)        # arburg semantics, no mean removal
        except ValueError as err:
            raise ValueError(f"{what} window {i}: {err}") from None
    return phi


def spots(residual, threshold, window, order):
    """Burg AR(order) of each window of the residual and of the threshold, and
    the features phi(residual window) - phi(threshold window) (spec §4-5)."""
    phi_residual = _burg_windows(residual, window, order, "residual")
    phi_threshold = _burg_windows(threshold, window, order, "threshold")
    return phi_residual, phi_threshold, phi_residual - phi_threshold


def _signals(observer, threshold_net, r, y, s):
    """Estimated output, residual and threshold of a run (output units)."""
    scale = s["output_scale"]
    X = regressors(r, y, s["input_lags"], s["output_lags"])
    yhat = method.rbf_predict(observer, X)                          # mm
    residual = y * scale - yhat                                      # Eq. 6
    threshold_inputs = np.column_stack([r, yhat / scale])            # SI
    threshold = method.rbf_predict(threshold_net, threshold_inputs)  # mm
    return X, yhat, residual, threshold_inputs, threshold


def _spot_results(model, residual, threshold):
    s = model["settings"]
    phi_residual, phi_threshold, features = spots(residual, threshold, s["window"], s["order"])
    md = method.mahalanobis_distance(model["space"], features)
    return {
        "phi_residual": phi_residual,
        "phi_threshold": phi_threshold,
        "features": features,
        "md": md,
        "cv": method.confidence_value(md, model["shape"]),
        "spot_time": np.arange(features.shape[0]) * s["window"] * s["sample_time"],
        "contributions": method.mahalanobis_terms(model["space"], features),
    }


# ---------------------------------------------------------------------------
# spec §7: the whole method
# ---------------------------------------------------------------------------

def fit(r, y, **settings) -> dict:
    """Fit the method on a normal run (spec §7).

    Returns a dict with the two networks ("observer", "threshold_net", as
    returned by ``method.newrb``), the Mahalanobis "space", the CV "shape" a,
    "settings", and every training signal: "X", "yhat", "residual" (eps0),
    "threshold_inputs", "threshold_target", "threshold", "phi_residual",
    "phi_threshold", "features", "md", "cv", "spot_time", "contributions".
    """
    s = _settings(settings)
    r, y = _signal_pair(r, y)
    scale = s["output_scale"]

    # spec §2: the observer, target y(k) in output units
    X = regressors(r, y, s["input_lags"], s["output_lags"])
    observer = method.newrb(X, y * scale, goal=s["observer_goal"], spread=s["observer_spread"],
                            max_neurons=s["observer_neurons"], rank_tol=s["rank_tol"])
    yhat = method.rbf_predict(observer, X)
    eps0 = y * scale - yhat                          # baseline residual

    # spec §3: the adaptive threshold, inputs [r, yhat] (SI), target |eps0| + beta
    threshold_inputs = np.column_stack([r, yhat / scale])
    threshold_target = np.abs(eps0) + s["beta"]
    threshold_net = method.newrb(threshold_inputs, threshold_target, goal=s["threshold_goal"],
                                 spread=s["threshold_spread"], max_neurons=s["threshold_neurons"],
                                 rank_tol=s["rank_tol"])

    threshold = method.rbf_predict(threshold_net, threshold_inputs)   # the threshold signal
    residual = eps0

    # spec §4-6: spots, Mahalanobis space of the training features, shape a
    phi_residual, phi_threshold, features = spots(residual, threshold, s["window"], s["order"])
    space = method.mahalanobis_fit(features)
    md = method.mahalanobis_distance(space, features)
    shape = (method.calibrate_shape(md, s["reference_level"]) if s["shape"] is None
             else float(s["shape"]))

    model = {
        "settings": s,
        "observer": observer,
        "threshold_net": threshold_net,
        "space": space,
        "shape": shape,
        "X": X,
        "yhat": yhat,
        "residual": residual,
        "threshold_inputs": threshold_inputs,
        "threshold_target": threshold_target,
        "threshold": threshold,
    }
    model.update(_spot_results(model, residual, threshold))
    return model


def assess(model, r, y) -> dict:
    """Assess any run with a fitted model (spec §7): "yhat", "residual",
    "threshold", "phi_residual", "phi_threshold", "features", "md", "cv",
    "spot_time" (time of each spot's first sample, i * window * sample_time)
    and "contributions" (``method.mahalanobis_terms``; rows sum to md)."""
    s = model["settings"]
    r, y = _signal_pair(r, y)
    _, yhat, residual, _, threshold = _signals(model["observer"], model["threshold_net"], r, y, s)
    out = {"yhat": yhat, "residual": residual, "threshold": threshold}
    out.update(_spot_results(model, residual, threshold))
    return out


# ---------------------------------------------------------------------------
# the paper's four tests (section 4.3), as a script
# ---------------------------------------------------------------------------

PHASES = {
    "normal": [(0, 120)],
    "amplifier": [(0, 40), (40, 120)],
    "sensor": [(0, 40), (40, 120)],
    "leakage": [(0, 30), (30, 60), (60, 90), (90, 120)],
}
TEST_SEEDS = {"normal": 2, "amplifier": 3, "sensor": 4, "leakage": 5}


def _main():  # pragma: no cover - a script, run by hand
    import os
    import sys
    import time

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    import hsa

    t0 = time.perf_counter()
    train = hsa.simulate("normal", duration=600.0, noise_std=2e-4, seed=1)
    runs = {name: hsa.simulate(name, duration=600.0, noise_std=2e-4, seed=seed)
            for name, seed in TEST_SEEDS.items()}
    t1 = time.perf_counter()
    model = fit(train.r, train.y)
    t2 = time.perf_counter()
    results = {name: assess(model, run.r, run.y) for name, run in runs.items()}
    t3 = time.perf_counter()
    print(f"simulate 5 runs {t1 - t0:.1f} s, fit {t2 - t1:.1f} s, assess 4 runs {t3 - t2:.1f} s")
    print(f"observer: {len(model['observer']['selected'])} neurons ({model['observer']['stop_reason']}), "
          f"mse {model['observer']['mse_history'][-1]:.4g}")
    print(f"threshold: {len(model['threshold_net']['selected'])} neurons "
          f"({model['threshold_net']['stop_reason']}), mse {model['threshold_net']['mse_history'][-1]:.4g}")
    print(f"shape a = {model['shape']:.6g}; training MD mean {model['md'].mean():.6f}, "
          f"median {np.median(model['md']):.6f}")
    for name, res in results.items():
        means = ", ".join(f"{a}-{b - 1}: {res['cv'][a:b].mean():.3f}" for a, b in PHASES[name])
        print(f"{name:10s} {means}")
    if "-v" in sys.argv:
        for name, res in results.items():
            print(name, np.array2string(res["cv"], precision=3, max_line_width=120))


if __name__ == "__main__":  # pragma: no cover
    _main()
