"""Independent NumPy reference for the diagnoser (``docs/diagnosis.md``),
written from that page: NumPy's eigh and inverse, the tolerance factor of
``reference.health``, plain loops.
"""

from __future__ import annotations

import numpy as np

from reference import health as ref_health

MIN_SPOTS = 5
FOLDS = 10


def deviations(training_inputs, inputs):
    """d = C^(-1/2) (x - mean) / sd against the space of ``training_inputs``."""
    x0 = np.asarray(training_inputs, dtype=float)
    mean, sd = x0.mean(axis=0), x0.std(axis=0, ddof=1)
    c = np.corrcoef(((x0 - mean) / sd).T)
    lam, v = np.linalg.eigh(c)
    w = v @ np.diag(lam ** -0.5) @ v.T
    z = (np.asarray(inputs, dtype=float) - mean) / sd
    return z @ w.T


def ledoit_wolf(u):
    """Mean, shrunk covariance and shrinkage of the rows of ``u``."""
    n, k = u.shape
    mean = u.mean(axis=0)
    uc = u - mean
    s0 = uc.T @ uc / n
    nu = np.trace(s0) / k
    delta2 = np.sum((s0 - nu * np.eye(k)) ** 2)
    beta2 = sum(np.sum((np.outer(r, r) - s0) ** 2) for r in uc) / n**2
    rho = 1.0 if delta2 == 0 else min(beta2, delta2) / delta2
    return mean, rho * nu * np.eye(k) + (1 - rho) * s0, rho


def q_and_logdet(mean, cov, u, size):
    c = cov + np.eye(len(mean)) / size**2
    r = u - mean
    return float(r @ np.linalg.solve(c, r)), float(np.linalg.slogdet(c)[1])


def component(u, sizes, unknown_rate, confidence):
    n = len(u)
    folds = min(FOLDS, n)
    log_q = np.empty(n)
    for f in range(folds):
        held = np.arange(n) % folds == f
        mean, cov, _ = ledoit_wolf(u[~held])
        for j in np.flatnonzero(held):
            log_q[j] = np.log(q_and_logdet(mean, cov, u[j], sizes[j])[0])
    k = ref_health.tolerance_factor(n, unknown_rate, confidence)
    limit = float(np.exp(log_q.mean() + k * log_q.std(ddof=1)))
    mean, cov, rho = ledoit_wolf(u)
    return {"mean": mean, "cov": cov, "shrinkage": rho, "limit": limit, "spots": n}


def fit(examples, unknown_rate=0.01, confidence=0.9, all_spots=False):
    """``examples``: (label, deviation, alarm) per Assessment. Returns
    {label: [component, ...]} in sorted label order."""
    by_label = {}
    for label, deviation, alarm in examples:
        deviation = np.asarray(deviation, dtype=float)
        size = np.linalg.norm(deviation, axis=1)
        keep = (np.asarray(alarm) | all_spots) & np.isfinite(deviation).all(axis=1) & (size > 0)
        by_label.setdefault(label, []).append((deviation[keep] / size[keep, None], size[keep]))
    signatures = {}
    for label in sorted(by_label):
        parts = [p for p in by_label[label] if len(p[1]) >= MIN_SPOTS]
        small = [p for p in by_label[label] if len(p[1]) < MIN_SPOTS]
        if small and sum(len(p[1]) for p in small) >= MIN_SPOTS:
            parts.append((np.vstack([p[0] for p in small]), np.concatenate([p[1] for p in small])))
        if not parts:
            raise ValueError(f"label {label!r} has too few spots")
        signatures[label] = [component(u, s, unknown_rate, confidence) for u, s in parts]
    return signatures


def name(signatures, deviation, alarm, all_spots=False):
    """Per spot its label ("normal", "unknown", "" not assessed) and the
    probabilities (spots x labels, NaN where not named)."""
    labels = list(signatures)
    deviation = np.asarray(deviation, dtype=float)
    names, proba = [], np.full((len(deviation), len(labels)), np.nan)
    for i, d in enumerate(deviation):
        if not np.isfinite(d).all():
            names.append("")
            continue
        size = float(np.linalg.norm(d))
        if not (alarm[i] or all_spots) or size == 0:
            names.append("normal")
            continue
        u = d / size
        ll, known = [], False
        for label in labels:
            terms = []
            for c in signatures[label]:
                q, logdet = q_and_logdet(c["mean"], c["cov"], u, size)
                terms.append(-0.5 * (q + logdet))
                known |= q <= c["limit"]
            terms = np.array(terms)
            top = terms.max()
            ll.append(top + np.log(np.mean(np.exp(terms - top))))
        ll = np.array(ll)
        p = np.exp(ll - ll.max())
        proba[i] = p / p.sum()
        names.append(labels[int(np.argmax(ll))] if known else "unknown")
    return names, proba
