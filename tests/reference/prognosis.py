"""The forecast of docs/prognosis.md, written from that page in NumPy and
SciPy (least squares by numpy.polyfit, Student's t from scipy.stats, the
interval's ends by scipy.optimize.brentq)."""

import numpy as np
from scipy import optimize, stats


def log_signal(values, on):
    values = np.asarray(values, dtype=float)
    if on == "health":
        h = np.clip(values, 1e-6, 1 - 1e-6)
        return np.log((1 - h) / h)
    return values * np.log(10) / 10


def forecast(times, values, limit, on="health", confidence=0.9):
    """(time, low, high) of the trend's crossing of ``limit``; None where
    the page says so."""
    t = np.asarray(times, dtype=float)
    z = log_signal(values, on)
    level = float(log_signal([limit], on)[0])
    n = len(t)
    slope, intercept = np.polyfit(t, z, 1)
    if slope <= 0:
        return None, None, None
    s2 = np.sum((z - (intercept + slope * t)) ** 2) / (n - 2)
    tm = t.mean()
    sxx = np.sum((t - tm) ** 2)
    dist = stats.t(df=n - 2)

    def crossed(at):
        se = np.sqrt(s2 * (1 / n + (at - tm) ** 2 / sxx))
        return dist.cdf((intercept + slope * at - level) / se)

    median = (level - intercept) / slope
    tail = (1 - confidence) / 2
    span = t[-1] - t[0]
    # g's one stationary point (the page): the searches stay on its sides
    centre = intercept + slope * tm - level
    stationary = tm + slope * sxx / (n * centre)
    start = max(stationary, t[0] - 1e3 * span) if centre < 0 else t[0] - 1e3 * span
    end = min(stationary, t[-1] + 1e3 * span) if centre > 0 else t[-1] + 1e3 * span
    low = high = None
    if crossed(start) <= tail:
        low = optimize.brentq(lambda a: crossed(a) - tail, start, median, xtol=1e-12 * span)
    if crossed(end) >= 1 - tail:
        high = optimize.brentq(lambda a: crossed(a) - (1 - tail), median, end, xtol=1e-12 * span)
    return median, low, high
