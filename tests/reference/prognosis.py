"""The forecast of docs/prognosis.md, written from that page in NumPy and
SciPy (least squares by numpy.polyfit, Student's t from scipy.stats, the
quantiles by scipy.optimize.brentq)."""

import numpy as np
from scipy import optimize, stats

POWERS = np.linspace(0, 2, 41)


def log_signal(values, on):
    values = np.asarray(values, dtype=float)
    if on == "health":
        h = np.clip(values, 1e-6, 1 - 1e-6)
        return np.log((1 - h) / h)
    return values * np.log(10) / 10


def box_cox(log_s, power):
    return log_s if power == 0 else np.expm1(power * log_s) / power


def forecast(times, values, limit, on="health", confidence=0.9):
    """(time, low, high, mean power) of the forecast; None where the page
    says so."""
    # the later half of the runs, at least three
    keep = min(len(times), max(3, (len(times) + 1) // 2))
    t = np.asarray(times, dtype=float)[-keep:]
    log_s = log_signal(values, on)[-keep:]
    log_limit = float(log_signal([limit], on)[0])
    n = len(t)
    tm = t.mean()
    sxx = np.sum((t - tm) ** 2)
    dist = stats.t(df=n - 2)
    parts, evidence = [], []
    for power in POWERS:
        y = box_cox(log_s, power)
        slope, intercept = np.polyfit(t, y, 1)
        rss = max(np.sum((y - (intercept + slope * t)) ** 2), np.finfo(float).tiny)
        level = box_cox(log_limit, power)
        centre = intercept + slope * tm - level
        stationary = tm + slope * sxx / (n * centre)
        lo = stationary if centre < 0 else -np.inf
        hi = stationary if centre > 0 else np.inf
        parts.append((intercept, slope, rss / (n - 2), level, lo, hi))
        evidence.append(-0.5 * (n - 2) * np.log(rss) + (power - 1) * log_s.sum())
    w = np.exp(np.array(evidence) - max(evidence))
    w /= w.sum()

    def crossed(at):
        total = 0.0
        for wi, (a, b, s2, level, lo, hi) in zip(w, parts):
            x = min(max(at, lo), hi)
            se = np.sqrt(s2 * (1 / n + (x - tm) ** 2 / sxx))
            total += wi * dist.cdf((a + b * x - level) / se)
        return total

    span = t[-1] - t[0]
    back, ahead = t[0] - 1e3 * span, t[-1] + 1e3 * span

    def quantile(p, a, b):
        if crossed(a) > p or crossed(b) < p:
            return None
        return optimize.brentq(lambda x: crossed(x) - p, a, b, xtol=1e-12 * span)

    median = quantile(0.5, back, ahead)
    if median is None:
        return None, None, None, float(w @ POWERS)
    tail = (1 - confidence) / 2
    return median, quantile(tail, back, median), quantile(1 - tail, median, ahead), float(w @ POWERS)
