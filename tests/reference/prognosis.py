"""The forecast of docs/prognosis.md, written from that page in NumPy and
SciPy (least squares by numpy.polyfit, Student's t from scipy.stats, the
quantiles by scipy.optimize.brentq)."""

import numpy as np
from scipy import optimize, stats

POWERS = np.linspace(0, 2, 41)  # of S
EXPONENTIALS = np.linspace(0.05, 2, 40)  # powers of e^S
TRANSFORMS = [("power", p) for p in POWERS] + [("exponential", b) for b in EXPONENTIALS]


def log_signal(values, on):
    values = np.asarray(values, dtype=float)
    if on == "health":
        h = np.clip(values, 1e-6, 1 - 1e-6)
        return np.log((1 - h) / h)
    return values * np.log(10) / 10


def box_cox(log_s, power):
    return log_s if power == 0 else np.expm1(power * log_s) / power


def transform(log_s, kind, p):
    """(y, log Jacobian of y over S summed over the runs) of one transform."""
    log_s = np.asarray(log_s, dtype=float)
    if kind == "power":
        return box_cox(log_s, p), (p - 1) * np.sum(log_s)
    with np.errstate(over="ignore"):
        return np.expm1(p * np.exp(log_s)) / p, p * np.sum(np.exp(log_s))


def forecast(times, values, limit, on="health", confidence=0.9, levels=None, at=None, median=0.5):
    """(time, low, high, mean power, weight of the exponentials) of the
    forecast, the time at the ``median`` quantile (0.5, or a calibration's),
    the interval at ``levels`` (default (1 -+ confidence)/2); None where
    the page says so. With ``at``: P(T <= at) instead."""
    # the later half of the runs, at least three
    keep = min(len(times), max(3, (len(times) + 1) // 2))
    t = np.asarray(times, dtype=float)[-keep:]
    log_s = log_signal(values, on)[-keep:]
    log_limit = log_signal([limit], on)
    n = len(t)
    tm = t.mean()
    sxx = np.sum((t - tm) ** 2)
    dist = stats.t(df=n - 2)
    parts, evidence, kinds, params = [], [], [], []
    for kind, p in TRANSFORMS:
        y, log_jacobian = transform(log_s, kind, p)
        level = float(transform(log_limit, kind, p)[0][0])
        if not (np.all(np.isfinite(y)) and np.isfinite(level) and np.isfinite(log_jacobian)):
            continue  # overflows: no line
        slope, intercept = np.polyfit(t, y, 1)
        rss = max(np.sum((y - (intercept + slope * t)) ** 2), np.finfo(float).tiny)
        # Box & Cox's posterior: the residuals of y / J^(1/n), n - 2 free
        ev = -0.5 * (n - 2) * (np.log(rss) - 2 * log_jacobian / n)
        if not np.isfinite(ev):
            continue
        # a run's noise, and the line's uncertainty
        centre = intercept + slope * tm - level
        stationary = tm + slope * (1 + 1 / n) * sxx / centre
        lo = stationary if centre < 0 else -np.inf
        hi = stationary if centre > 0 else np.inf
        parts.append((intercept, slope, rss / (n - 2), level, lo, hi))
        evidence.append(ev)
        kinds.append(kind)
        params.append(p)
    evidence, kinds, params = np.array(evidence), np.array(kinds), np.array(params)
    w = np.exp(evidence - evidence.max())
    w /= w.sum()
    powers = kinds == "power"
    wp = np.exp(evidence[powers] - evidence[powers].max())
    power = float(wp @ params[powers] / wp.sum())
    logarithmic = float(w[~powers].sum())

    def crossed(at):
        total = 0.0
        for wi, (a, b, s2, level, lo, hi) in zip(w, parts):
            x = min(max(at, lo), hi)
            se = np.sqrt(s2 * (1 + 1 / n + (x - tm) ** 2 / sxx))
            total += wi * dist.cdf((a + b * x - level) / se)
        return total

    if at is not None:
        return crossed(at)
    span = t[-1] - t[0]
    back, ahead = t[0] - 1e3 * span, t[-1] + 1e3 * span

    def quantile(p, a, b):
        if crossed(a) > p or crossed(b) < p:
            return None
        return optimize.brentq(lambda x: crossed(x) - p, a, b, xtol=1e-12 * span)

    median = quantile(median, back, ahead)
    if median is None:
        return None, None, None, power, logarithmic
    tail = (1 - confidence) / 2
    low, high = (tail, 1 - tail) if levels is None else levels
    return median, quantile(low, back, ahead), quantile(high, back, ahead), power, logarithmic


def calibration(axes, limit, on="health", confidence=0.9):
    """(levels, median, forecasts, axes used): for each axis that reaches
    the limit at run k (the first at or past it), the forecasts from runs
    0..j for j from max(k // 2, 2) to k - 1, each's P(T <= time of run k);
    the levels are those probabilities' (1 -+ confidence)/2 quantiles, the
    median their median."""
    probabilities, used = [], 0
    for times, values in axes:
        values = np.asarray(values, dtype=float)
        past = values <= limit if on == "health" else values >= limit
        if len(values) < 3 or not past.any():
            continue
        k = int(np.argmax(past))
        first = max(k // 2, 2)
        if first >= k:
            continue
        used += 1
        for j in range(first, k):
            probabilities.append(forecast(times[: j + 1], values[: j + 1], limit, on, at=times[k]))
    tail = (1 - confidence) / 2
    # at least one probability expected beyond each level: n (1 - c)/2 >= 1
    if len(probabilities) * tail < 1 - 1e-9:
        raise ValueError(f"{len(probabilities)} forecasts, fewer than 2/(1 - confidence)")
    low, median, high = np.quantile(probabilities, [tail, 0.5, 1 - tail])
    return (low, high), median, len(probabilities), used
