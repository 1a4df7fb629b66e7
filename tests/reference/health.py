"""Independent NumPy reference for severity, health and alarm
(``docs/health.md``), written from that page: plain loops, scipy's normal
quantiles, the reference Burg and Mahalanobis space of ``reference.method``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from reference import method as ref


def spot_windows(n_spots, window, settle, starts):
    """Sample ranges of the spots: the first spot after a start (a spot
    index in ``starts``) leaves out its first ``settle`` samples."""
    return [range(i * window + (settle if i in starts else 0), (i + 1) * window) for i in range(n_spots)]


def severity(residual, threshold):
    """10 log10(sum e^2 / sum t^2), dB."""
    e = np.asarray(residual, dtype=float)
    t = np.asarray(threshold, dtype=float)
    return 10.0 * math.log10(float(np.sum(e * e)) / float(np.sum(t * t)))


def fisher_z(x, order):
    """Fisher's z of the window's Burg reflection coefficients, atanh k_m."""
    return np.arctanh(ref.burg_reflection(x, order))


def health_inputs(residual, threshold, window=50, order=3, settle=3, starts=(0,)):
    """Per spot [z(eps_W) - z(tau_W), severity_W] over the spot's window W
    (z: ``fisher_z``)."""
    n_spots = len(residual) // window
    rows = []
    for w in spot_windows(n_spots, window, settle, set(starts)):
        e, t = np.asarray(residual)[list(w)], np.asarray(threshold)[list(w)]
        feature = fisher_z(e, order) - fisher_z(t, order)
        rows.append(np.concatenate([feature, [severity(e, t)]]))
    return np.array(rows)


def channel_health_features(residual, training_power, order=3):
    """A channel's health features over a window of its residual: z of its
    Burg reflection coefficients, its power against the training residual's
    mean square (dB), its level."""
    e = np.asarray(residual, dtype=float)
    return np.concatenate([fisher_z(e, order), [10.0 * math.log10(np.mean(e * e) / training_power),
                                                 np.mean(e) / math.sqrt(training_power)]])


def tolerance_factor(n, alpha, confidence):
    """Natrella's one-sided normal tolerance factor."""
    zp = stats.norm.ppf(1.0 - alpha)
    zc = stats.norm.ppf(confidence)
    a = 1.0 - zc**2 / (2.0 * (n - 1))
    b = zp**2 - zc**2 / n
    return (zp + math.sqrt(zp**2 - a * b)) / a


def exact_tolerance_factor(n, alpha, confidence):
    """The exact factor, from the noncentral t distribution."""
    zp = stats.norm.ppf(1.0 - alpha)
    return stats.nct.ppf(confidence, df=n - 1, nc=zp * math.sqrt(n)) / math.sqrt(n)


def leave_one_out_squared_distances(inputs):
    """D^2 of each spot to the space of the other n - 1, by refitting that
    space n times (no closed form)."""
    inputs = np.asarray(inputs, dtype=float)
    n, k = inputs.shape
    out = []
    for i in range(n):
        rest = ref.mahalanobis_fit(np.delete(inputs, i, axis=0))
        out.append(k * float(ref.mahalanobis_distance(rest, inputs[i : i + 1])[0]))
    return np.array(out)


def severity_limits(severity, alpha, confidence):
    """docs/health.md, "Alarm": each limit the wider of the tolerance
    bounds on the dB values and on the power ratio's cube root 10^(s/30)
    (back in dB; a bound not above 0: the smallest positive double)."""
    s = np.asarray(severity, dtype=float)
    k = tolerance_factor(len(s), alpha, confidence)
    root = 10.0 ** (s / 30.0)
    low = max(root.mean() - k * root.std(ddof=1), np.finfo(float).tiny)
    high = root.mean() + k * root.std(ddof=1)
    return (float(min(s.mean() - k * s.std(ddof=1), 30.0 * np.log10(low))),
            float(max(s.mean() + k * s.std(ddof=1), 30.0 * np.log10(high))))


def fit(inputs, level=0.9, alpha=1e-3, confidence=0.9):
    """The calibration on the training spots' health inputs (severity in
    column ``order``: here the inputs' last column when there are no
    channels)."""
    return fit_with_severity(inputs, inputs.shape[1] - 1, level, alpha, confidence)


def fit_with_severity(inputs, severity_column, level=0.9, alpha=1e-3, confidence=0.9):
    inputs = np.asarray(inputs, dtype=float)
    n, k = inputs.shape
    space = ref.mahalanobis_fit(inputs)
    distances = np.sqrt(k * ref.mahalanobis_distance(space, inputs))
    sev = inputs[:, severity_column]
    low, high = severity_limits(sev, alpha / 4.0, confidence)
    log_loo = np.log(leave_one_out_squared_distances(inputs))
    log_limit = log_loo.mean() + tolerance_factor(n, alpha / 2.0, confidence) * log_loo.std(ddof=1)
    return {
        "space": space,
        "severity_column": severity_column,
        "half_distance": level / (1.0 - level) * float(np.median(distances)),
        "alarm_limit": high,
        "severity_low_limit": low,
        "distance_limit": float(np.sqrt(np.exp(log_limit))),
    }


def distance(model, inputs):
    inputs = np.atleast_2d(np.asarray(inputs, dtype=float))
    k = inputs.shape[1]
    return np.sqrt(k * ref.mahalanobis_distance(model["space"], inputs))


def health(model, inputs):
    """D_half / (D_half + D) per spot."""
    d = distance(model, inputs)
    return model["half_distance"] / (model["half_distance"] + d)


def health_limit(model):
    return model["half_distance"] / (model["half_distance"] + model["distance_limit"])


def alarm(model, inputs):
    """Severity outside [low, high] or the distance beyond its limit."""
    inputs = np.atleast_2d(np.asarray(inputs, dtype=float))
    sev = inputs[:, model["severity_column"]]
    return (sev > model["alarm_limit"]) | (sev < model["severity_low_limit"]) | (
        distance(model, inputs) > model["distance_limit"]
    )


def synchronous_average(cycles):
    """docs/health.md, "Synchronous average of cycles of one move": the
    training cycles' residuals (cycles x samples) averaged sample by sample."""
    cycles = np.asarray(cycles, dtype=float)
    return cycles.sum(axis=0) / cycles.shape[0]


def synchronous_training_residuals(cycles):
    """Each training cycle less the average of the other n - 1."""
    cycles = np.asarray(cycles, dtype=float)
    n = cycles.shape[0]
    out = np.empty_like(cycles)
    for c in range(n):
        others = [cycles[j] for j in range(n) if j != c]
        out[c] = cycles[c] - np.mean(others, axis=0)
    return out
