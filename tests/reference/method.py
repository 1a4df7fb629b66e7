"""Independent NumPy reference for the assessment method (``shared/spec/method.md``).

Written from the spec and from section 3 of the paper only, without looking at
the Rust implementation.  Everything here is deliberately plain and slow: the
point is to be obviously correct, not fast.  Section numbers ("spec §1 step 2")
refer to ``shared/spec/method.md``; equation numbers ("Eq. 14") to the paper.

Contents
--------
* RBF network trained by forward orthogonal least squares, MATLAB ``newrb``
  semantics plus the spec's rank rule (spec §1).
* Burg AR estimation with MATLAB ``arburg`` semantics, AIC order selection
  (spec §4, paper Eqs. 8-9).
* Mahalanobis space of the Mahalanobis-Taguchi system (spec §5, Eqs. 10-14).
* Confidence value and the calibration of its shape parameter (spec §6, Eq. 17).
* Windowing into spots (spec §4).

Run ``python -m tests.reference.method`` (from the repository root) or
``python tests/reference/method.py`` to run the self-checks at the bottom
(they use scipy, and statsmodels / spectrum when installed).  On a small,
busy machine set OPENBLAS_NUM_THREADS=1: threaded BLAS under CPU contention
made newrb 3-5x slower here.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "rbf_width",
    "rbf_design",
    "newrb",
    "exact_scores",
    "rbf_predict",
    "burg",
    "burg_reflection",
    "aic",
    "aic_order",
    "mahalanobis_fit",
    "mahalanobis_distance",
    "mahalanobis_terms",
    "confidence_value",
    "calibrate_shape",
    "windows",
]


# ---------------------------------------------------------------------------
# small validation helpers
# ---------------------------------------------------------------------------

def _finite_array(a, name):
    a = np.asarray(a, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains non-finite values (NaN or inf)")
    return a


def _as_inputs(X, name="X"):
    """Inputs as a (Q, R) float array; a 1-D array is one input (R = 1)."""
    X = _finite_array(X, name)
    if X.ndim == 1:
        X = X[:, None]
    if X.ndim != 2:
        raise ValueError(f"{name} must be 1-D or 2-D (rows = samples), got shape {X.shape}")
    return X


def _positive_int(v, name, minimum=1):
    if isinstance(v, bool) or int(v) != v:
        raise ValueError(f"{name} must be an integer, got {v!r}")
    v = int(v)
    if v < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {v}")
    return v


# ---------------------------------------------------------------------------
# spec §1: RBF network
# ---------------------------------------------------------------------------

def rbf_width(spread) -> float:
    """Width b = sqrt(-ln 0.5) / spread (spec §1; newrb's ``b = sqrt(-log(.5))/sp``).

    A neuron's output is exp(-(b*d)^2), which is exactly 0.5 at d = spread.
    """
    spread = float(spread)
    if not (math.isfinite(spread) and spread > 0.0):
        raise ValueError(f"spread must be finite and > 0, got {spread!r}")
    return math.sqrt(-math.log(0.5)) / spread


def rbf_design(X, centers, b) -> np.ndarray:
    """Q x K matrix with entry (i, k) = exp(-(b * ||x_i - c_k||)^2) (spec §1).

    Computed as MATLAB does, ``radbas(dist(...) * b)``: Euclidean distance
    first, times b, then exp(-n^2).  One column per centre, in a plain loop.
    """
    X = _as_inputs(X, "X")
    C = _as_inputs(centers, "centers")
    if C.shape[1] != X.shape[1]:
        raise ValueError(f"centers have {C.shape[1]} inputs, X has {X.shape[1]}")
    b = float(b)
    if not math.isfinite(b):
        raise ValueError("width b must be finite")
    Q, K = X.shape[0], C.shape[0]
    Phi = np.empty((Q, K))
    for k in range(K):
        dist = np.sqrt(np.sum((X - C[k]) ** 2, axis=1))  # ||x_i - c_k||
        n = dist * b                                    # newrb: dist(...)*b
        Phi[:, k] = np.exp(-(n * n))                     # radbas(n) = exp(-n^2)
    return Phi


def _refit_output_layer(Phi, T2):
    """Output weights and bias by rank-revealing least squares on [Phi, 1].

    Spec §1 step 4 (newrb's ``solvelin2``: ``x = t/[p; ones]``).  numpy's lstsq
    (SVD, rcond = eps*max(M,N)) gives the minimum-norm solution; MATLAB's ``/``
    gives a basic QR solution.  They coincide whenever [Phi, 1] has full column
    rank, which the rank rule of step 6 keeps true in practice.
    """
    A = np.hstack([Phi, np.ones((Phi.shape[0], 1))])
    x, *_ = np.linalg.lstsq(A, T2, rcond=None)
    return x[:-1, :], x[-1, :]


def newrb(X, T, goal, spread, max_neurons, rank_tol=1e-12, goal_metric="mse") -> dict:
    """Train an RBF network by forward OLS with MATLAB ``newrb`` semantics (spec §1).

    Parameters
    ----------
    X : (Q, R) inputs (1-D means R = 1).
    T : (Q,) or (Q, S) targets.
    goal : performance goal; training stops when perf < goal (strictly), tested
        from the 2nd neuron on (spec §1 step 5).
    spread : neuron spread (width b = sqrt(-ln .5)/spread).
    max_neurons : MN, clipped to Q.
    rank_tol : spec §1 step 6.  A candidate is eligible only if its
        orthogonalized squared norm exceeds rank_tol * (its raw squared norm).
        rank_tol = 0 disables the rule entirely (pure newrb).
    goal_metric : "mse" (mean over all rows and outputs, newrb's ``mse``) or
        "sse" (sum of squared errors, older newrb's ``sumsqr``), used only for
        the goal test.  ``mse_history`` always holds the MSE; ``perf_history``
        holds the metric actually compared with the goal.

    Returns
    -------
    dict with "centers" (K, R), "weights" (K, S) or (K,), "bias" (S,) or float,
    "width" b, "selected" (row indices, pick order), "mse_history" (one per
    neuron), plus "perf_history", "goal_metric", "stop_reason", and "scores":
    per pick, every candidate's score at that step (-inf where not eligible),
    so that a test can tell a near-tie from a wrong pick.
    """
    X = _as_inputs(X, "X")
    T = _finite_array(T, "T")
    Q = X.shape[0]
    if Q < 1:
        raise ValueError("need at least one training row")
    one_output = T.ndim == 1
    T2 = T[:, None] if one_output else T
    if T2.ndim != 2 or T2.shape[0] != Q:
        raise ValueError(f"T must have {Q} rows, got shape {T.shape}")
    goal = float(goal)
    if not math.isfinite(goal):
        raise ValueError("goal must be finite")
    max_neurons = _positive_int(max_neurons, "max_neurons")
    rank_tol = float(rank_tol)
    if not (math.isfinite(rank_tol) and 0.0 <= rank_tol < 1.0):
        raise ValueError(f"rank_tol must be in [0, 1), got {rank_tol!r}")
    if goal_metric not in ("mse", "sse"):
        raise ValueError(f"goal_metric must be 'mse' or 'sse', got {goal_metric!r}")

    b = rbf_width(spread)

    # Step 1: the FULL Q x Q candidate matrix, column j = phi(||X - X_j||),
    # as newrb's ``P = radbas(dist(p',p)*b)``.
    P = rbf_design(X, X, b)
    PP0 = np.einsum("ij,ij->j", P, P)    # p_j^T p_j of the raw columns (step 6)
    d = T2                               # raw targets, no centring, no bias column
    dd = np.sum(d * d, axis=0)           # t^T t per output, shape (S,)
    # newrb deletes chosen columns from P; we keep P whole and mark columns
    # instead (same candidates, same order, no Q x Q copy per pick).  Chosen
    # columns keep being orthogonalized below, which is harmless: they are
    # never candidates again.
    remaining = np.ones(Q, dtype=bool)
    used = []                            # picks, in order (original row indices)
    W = []                               # chosen orthogonalized columns (w_k)

    iterations = min(max_neurons, Q)     # step 5: MN clipped to Q
    mse_history, perf_history, score_history = [], [], []
    stop_reason = "max_neurons"
    block = 512                          # columns per block, only to bound temporaries

    for k in range(iterations):
        if k > 0:
            # Step 2 (MGS, one step per iteration, newrb's
            #   a = wj'*P/(wj'*wj); P = P - wj*a):
            # orthogonalize ALL candidates against the last chosen orthogonal
            # column only; they are already orthogonal to the earlier ones from
            # the previous iterations.  Done in column blocks, in place.
            wj = W[-1]
            wjwj = wj @ wj
            for s in range(0, Q, block):
                Pb = P[:, s:s + block]
                a = (wj @ Pb) / wjwj
                Pb -= np.outer(wj, a)
        PP = np.einsum("ij,ij->j", P, P)  # p~_j^T p~_j

        # Step 2: error-reduction ratio per output (rows) and candidate (cols):
        #   e[s, j] = (p~_j^T t_s)^2 / ((t_s^T t_s) (p~_j^T p~_j))
        # newrb: e = ((P'*d)'.^2) ./ (dd*PP').
        with np.errstate(divide="ignore", invalid="ignore"):
            e = ((P.T @ d).T ** 2) / np.outer(dd, PP)
        # findLargeColumn: NaN -> 0, then the column score is sum over outputs
        # of e^2 (``m = sum(m.^2, 1)``), literally.  With one output this ranks
        # exactly like e itself.
        e = np.where(np.isnan(e), 0.0, e)
        score = np.sum(e ** 2, axis=0)

        # Only columns not chosen yet are candidates.
        eligible = remaining.copy()
        # Step 6 (the spec's deviation from newrb): numerically dependent
        # candidates (p~^T p~ <= rank_tol * p^T p) are not eligible.
        if rank_tol > 0.0:
            eligible &= PP > rank_tol * PP0
        if not np.any(eligible):
            stop_reason = "no_eligible_candidate"
            break
        score = np.where(eligible, score, -np.inf)
        score_history.append(score.copy())

        # Step 3: best score; np.argmax returns the first maximum, i.e. the
        # lowest row index among the candidates (newrb: ``i = i(1)`` over the
        # remaining columns, which stay in original order).
        pick = int(np.argmax(score))
        W.append(P[:, pick].copy())
        used.append(pick)
        remaining[pick] = False

        # Step 4: refit weights and bias on the chosen centres, recomputing the
        # design from the centres (newrb: a1 = radbas(dist(w1,p)*b)).
        centers = X[used]
        Phi = rbf_design(X, centers, b)
        w2, b2 = _refit_output_layer(Phi, T2)
        resid = T2 - (Phi @ w2 + b2)
        sse = float(np.sum(resid ** 2))
        mse = sse / resid.size           # mean over all rows and outputs
        mse_history.append(mse)
        perf = mse if goal_metric == "mse" else sse
        perf_history.append(perf)

        # Step 5: goal strictly, never tested after the first neuron.
        if k >= 1 and perf < goal:
            stop_reason = "goal"
            break

    if not used:  # cannot happen (first candidate is always eligible); be safe
        raise ValueError("no neuron could be selected")

    centers = X[used].copy()
    Phi = rbf_design(X, centers, b)
    w2, b2 = _refit_output_layer(Phi, T2)
    if one_output:
        weights, bias = w2[:, 0].copy(), float(b2[0])
    else:
        weights, bias = w2, b2
    return {
        "centers": centers,
        "weights": weights,
        "bias": bias,
        "width": b,
        "selected": [int(i) for i in used],
        "mse_history": mse_history,
        "perf_history": perf_history,
        "goal_metric": goal_metric,
        "stop_reason": stop_reason,
        "scores": score_history,
    }


def exact_scores(X, T, spread, picks, candidates) -> np.ndarray:
    """Spec §1 step 2's score of each candidate after ``picks``, computed as
    accurately as float64 allows: p~_j is p_j minus its projection on the
    chosen columns, by Householder QR (numpy's) and a second projection
    ("twice is enough"), not by the running Gram-Schmidt of newrb.  Used
    to tell a near-tie from a wrong pick, and to check an implementation's
    stated rounding bounds."""
    X = _as_inputs(X, "X")
    T = _finite_array(T, "T")
    T2 = T[:, None] if T.ndim == 1 else T
    b = rbf_width(spread)
    candidates = [int(j) for j in candidates]
    P = rbf_design(X, X[candidates], b)
    if len(picks):
        Qb, _ = np.linalg.qr(rbf_design(X, X[list(picks)], b))
        P = P - Qb @ (Qb.T @ P)
        P = P - Qb @ (Qb.T @ P)
    norm = np.einsum("ij,ij->j", P, P)
    dd = np.sum(T2 * T2, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = ((P.T @ T2).T ** 2) / np.outer(dd, norm)
    e = np.where(np.isnan(e), 0.0, e)
    return np.sum(e ** 2, axis=0)


def rbf_predict(net, X) -> np.ndarray:
    """y(x) = sum_k w_k exp(-(b ||x - c_k||)^2) + w0 (spec §1)."""
    Phi = rbf_design(X, net["centers"], net["width"])
    return Phi @ np.asarray(net["weights"]) + np.asarray(net["bias"])


# ---------------------------------------------------------------------------
# spec §4: Burg AR, AIC
# ---------------------------------------------------------------------------

def _burg_core(x, order):
    """Burg recursion exactly as MATLAB ``arburg`` (real data).

    Returns a = [1, a_1..a_p] (MATLAB's polynomial), E_p, and the reflection
    coefficients k_1..k_p (arburg's third output, same sign convention).

        ef = eb = x;  a = [1];  E_0 = x'x / N
        for m = 1..p:
            efp = ef[1:], ebp = eb[:-1]
            k_m = -2 ebp'efp / (efp'efp + ebp'ebp)
            ef  = efp + k_m ebp ;  eb = ebp + k_m efp
            a   = [a, 0] + k_m [0, flip(a)]            (Levinson update)
            E_m = (1 - k_m^2) E_{m-1}
    """
    x = _finite_array(x, "x")
    if x.ndim != 1:
        raise ValueError(f"x must be 1-D, got shape {x.shape}")
    order = _positive_int(order, "order")
    N = x.size
    if N <= order:
        raise ValueError(f"series too short: {N} samples for AR order {order} (need more samples than the order)")
    energy = float(x @ x)
    if energy == 0.0:
        raise ValueError("zero-energy window: all samples are zero, AR coefficients undefined")

    ef = x.copy()
    eb = x.copy()
    a = np.array([1.0])
    E = energy / N
    k = np.zeros(order)
    for m in range(order):
        efp = ef[1:]
        ebp = eb[:-1]
        num = -2.0 * (ebp @ efp)
        den = efp @ efp + ebp @ ebp
        if den == 0.0:
            raise ValueError(
                f"Burg recursion broke down at stage {m + 1}: forward and backward "
                "prediction errors vanished (degenerate window)")
        k[m] = num / den
        ef, eb = efp + k[m] * ebp, ebp + k[m] * efp
        a = np.concatenate([a, [0.0]]) + k[m] * np.concatenate([[0.0], a[::-1]])
        E = (1.0 - k[m] * k[m]) * E
    return a, float(E), k


def burg(x, order, demean=False):
    """AR(p) by Burg's method with MATLAB ``arburg`` semantics (spec §4, Eq. 8).

    Returns (phi, E_p): phi with x_t = sum_i phi_i x_{t-i} + a_t, i.e.
    phi = -a[1:] for MATLAB's polynomial a = [1, a_1..a_p]; E_p is arburg's
    noise-variance estimate E_0 * prod(1 - k_m^2), E_0 = x'x/N.
    No mean removal unless demean=True.
    """
    x = _finite_array(x, "x")
    if demean:
        x = x - x.mean()
    a, E, _ = _burg_core(x, order)
    return -a[1:], E


def burg_reflection(x, order) -> np.ndarray:
    """Reflection coefficients k_1..k_p, arburg's third output (MATLAB sign).

    With this convention a positively correlated series has k_1 < 0 and
    phi_1 = -k_1 for p = 1.
    """
    return _burg_core(x, order)[2]


def aic(x, max_order) -> np.ndarray:
    """AIC(n) = N ln sigma^2(n) + 2n for n = 1..max_order (Eq. 9, spec §4).

    N is the series length and sigma^2(n) the Burg noise variance E_n of an
    order-n fit, computed here by a separate burg() call per order.
    """
    x = _finite_array(x, "x")
    max_order = _positive_int(max_order, "max_order")
    N = x.size
    out = np.empty(max_order)
    for n in range(1, max_order + 1):
        _, s2 = burg(x, n)
        if not s2 > 0.0:
            raise ValueError(f"Burg noise variance is {s2!r} at order {n}: AIC undefined (perfectly predictable series)")
        out[n - 1] = N * math.log(s2) + 2 * n
    return out


def aic_order(x, max_order) -> int:
    """1-based order at the global AIC minimum (first one on exact ties)."""
    return int(np.argmin(aic(x, max_order))) + 1


# ---------------------------------------------------------------------------
# spec §5: Mahalanobis space (Mahalanobis-Taguchi system)
# ---------------------------------------------------------------------------

def mahalanobis_fit(F) -> dict:
    """Mahalanobis space from the reference spots F (n spots x k features).

    mean (Eq. 10), sample std with n-1 (Eq. 11), standardized Z (Eq. 12),
    correlation C = Z^T Z / (n-1) (Eq. 13) and its inverse.
    """
    F = _finite_array(F, "features")
    if F.ndim != 2:
        raise ValueError(f"features must be 2-D (spots x features), got shape {F.shape}")
    n, k = F.shape
    if k < 1:
        raise ValueError("need at least one feature")
    if n < k + 1:
        raise ValueError(f"too few spots: {n} spots for {k} features (need at least {k + 1})")
    mean = F.mean(axis=0)                                   # Eq. 10
    std = np.sqrt(np.sum((F - mean) ** 2, axis=0) / (n - 1))  # Eq. 11
    for i in range(k):
        if not (std[i] > 0.0):
            raise ValueError(f"constant feature {i}: standard deviation is zero, correlation undefined")
    Z = (F - mean) / std                                    # Eq. 12
    C = (Z.T @ Z) / (n - 1)                                 # Eq. 13
    if not np.all(np.isfinite(C)):
        raise ValueError("correlation matrix is not finite")
    # Singular: numerical rank (numpy default tol = s_max * k * eps) below k.
    if np.linalg.matrix_rank(C) < k:
        raise ValueError(
            f"singular correlation matrix (rank {np.linalg.matrix_rank(C)} < {k}): "
            "features are linearly dependent")
    Cinv = np.linalg.inv(C)
    return {"mean": mean, "std": std, "correlation": C, "inverse": Cinv, "n_spots": n}


def _standardize(space, F):
    F = _finite_array(F, "features")
    if F.ndim == 1:
        F = F[None, :]
    k = space["mean"].size
    if F.ndim != 2 or F.shape[1] != k:
        raise ValueError(f"features must have {k} columns, got shape {F.shape}")
    return (F - space["mean"]) / space["std"], k


def mahalanobis_distance(space, F) -> np.ndarray:
    """MD_j = z_j^T C^-1 z_j / k per spot (Eq. 14); F is (n, k) or one spot (k,)."""
    Z, k = _standardize(space, F)
    Cinv = space["inverse"]
    md = np.empty(Z.shape[0])
    for j in range(Z.shape[0]):
        z = Z[j]
        md[j] = (z @ Cinv @ z) / k
    return md


def mahalanobis_terms(space, F) -> np.ndarray:
    """(n, k) terms z_i (C^-1 z)_i / k; each row sums to that spot's MD."""
    Z, k = _standardize(space, F)
    Cinv = space["inverse"]
    out = np.empty_like(Z)
    for j in range(Z.shape[0]):
        z = Z[j]
        out[j] = z * (Cinv @ z) / k
    return out


# ---------------------------------------------------------------------------
# spec §6: confidence value
# ---------------------------------------------------------------------------

def confidence_value(d, a) -> np.ndarray:
    """CV = 1 - (atan(d + a) - atan(a)) / (pi/2 - atan(a))  (Eq. 17), literally."""
    d = _finite_array(d, "d")
    a = float(a)
    if not math.isfinite(a):
        raise ValueError("shape parameter a must be finite")
    return 1.0 - (np.arctan(d + a) - np.arctan(a)) / (np.pi / 2.0 - np.arctan(a))


def calibrate_shape(d_ref, level=0.9) -> float:
    """Shape a >= 0 with CV(median(d_ref), a) == level (spec §6).

    Bracket and uniqueness.  For fixed d > 0, CV(d, a) as a function of a
    tends to 1 both for a -> -inf and a -> +inf and has a single minimum in
    between (1 - CV is the conditional Cauchy CDF P(X <= a+d | X > a), whose
    hazard rises then falls), so the equation can have two roots.  We search
    a >= 0 only: if CV(m, 0) < level, CV(m, a) on [0, inf) first stays below
    CV(m, 0) and then rises monotonically to 1, so there is exactly one root,
    found by brentq on [0, a_hi] with a_hi doubled from 1 until
    CV(m, a_hi) >= level (capped at 1e8).  If CV(m, 0) >= level, i.e.
    m <= tan((1 - level) * pi/2) (0.158 for level 0.9), no a >= 0 on the
    rising branch exists and a ValueError is raised (CV(m, 0) == level
    exactly returns 0).  The median is numpy's (mean of the two middle values
    for an even count).
    """
    from scipy.optimize import brentq

    d_ref = _finite_array(d_ref, "d_ref").ravel()
    if d_ref.size == 0:
        raise ValueError("d_ref is empty")
    level = float(level)
    if not (0.0 < level < 1.0):
        raise ValueError(f"level must be in (0, 1), got {level!r}")
    m = float(np.median(d_ref))
    if m < 0.0:
        raise ValueError(f"median distance is negative ({m})")

    def f(a):
        return float(confidence_value(m, a)) - level

    f0 = f(0.0)
    if f0 == 0.0:
        return 0.0
    if f0 > 0.0:
        raise ValueError(
            f"cannot calibrate: median MD {m:.6g} is too small; CV(median, a) >= {level} "
            f"already at a = 0 (needs median > tan((1-level)*pi/2) = {math.tan((1 - level) * math.pi / 2):.6g})")
    a_hi = 1.0
    while f(a_hi) < 0.0:
        a_hi *= 2.0
        if a_hi > 1e8:
            raise ValueError(f"cannot calibrate: no a <= 1e8 gives CV(median={m:.6g}) = {level}")
    return float(brentq(f, 0.0, a_hi, xtol=1e-14, rtol=4 * np.finfo(float).eps, maxiter=500))


# ---------------------------------------------------------------------------
# spec §4: windows (spots)
# ---------------------------------------------------------------------------

def windows(x, M) -> np.ndarray:
    """(floor(N/M), M) consecutive windows; spot i = samples i*M .. i*M+M-1.

    A trailing partial window is dropped.  (No finiteness check here: that is
    done per window by burg(), which names the problem.)
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"x must be 1-D, got shape {x.shape}")
    M = _positive_int(M, "M")
    n = x.size // M
    return x[: n * M].reshape(n, M).copy()


# ---------------------------------------------------------------------------
# self-checks
# ---------------------------------------------------------------------------

def _ar_series(rng, coefs, N, burn=200, scale=1.0):
    """x_t = sum phi_i x_{t-i} + scale * e_t (plain loop)."""
    p = len(coefs)
    x = np.zeros(N + burn)
    e = scale * rng.standard_normal(N + burn)
    for t in range(N + burn):
        acc = e[t]
        for i in range(1, p + 1):
            if t - i >= 0:
                acc += coefs[i - 1] * x[t - i]
        x[t] = acc
    return x[burn:]


def _self_checks():  # pragma: no cover - a script, run by hand
    import time
    from scipy.spatial.distance import mahalanobis as scipy_mahalanobis

    rng = np.random.default_rng(20240611)
    res = {}

    # ---- Burg vs statsmodels / spectrum ---------------------------------
    for N, p in [(50, 3), (1000, 3), (200, 8), (7, 3)]:
        x = _ar_series(rng, [0.6, -0.3, 0.2], N) + 0.3  # nonzero mean on purpose
        phi, E = burg(x, p)
        kref = burg_reflection(x, p)
        try:
            from statsmodels.regression.linear_model import burg as sm_burg
            sphi, ss2 = sm_burg(x, p, demean=False)
            res[f"burg_vs_statsmodels_phi N={N} p={p}"] = np.max(np.abs(phi - sphi))
            # statsmodels' sigma2 normalizes the last stage by N-p, arburg by N:
            # not comparable, only report.
            res[f"  (statsmodels sigma2 / E_p, different normalization) N={N}"] = ss2 / E
            # demean=True path: ours with demean vs statsmodels default
            dphi, _ = burg(x, p, demean=True)
            sdphi, _ = sm_burg(x, p, demean=True)
            res[f"burg_demean_vs_statsmodels_phi N={N} p={p}"] = np.max(np.abs(dphi - sdphi))
        except ImportError:
            res["statsmodels"] = "not installed"
        try:
            import spectrum
            A, P, K = spectrum.arburg(x, p)
            res[f"burg_vs_spectrum_phi N={N} p={p}"] = np.max(np.abs(phi - (-np.real(A))))
            res[f"burg_vs_spectrum_E N={N} p={p} (rel)"] = abs(E - P) / P
            res[f"burg_vs_spectrum_k N={N} p={p}"] = np.max(np.abs(kref - np.real(K)))
        except ImportError:
            res["spectrum"] = "not installed"

    # internal consistency: Levinson from k reproduces a; E = E0 prod(1-k^2)
    x = _ar_series(rng, [0.9], 500)
    a, E, k = _burg_core(x, 4)
    a2 = np.array([1.0])
    for km in k:
        a2 = np.concatenate([a2, [0.0]]) + km * np.concatenate([[0.0], a2[::-1]])
    res["burg_levinson_from_k"] = np.max(np.abs(a - a2))
    res["burg_E_identity (rel)"] = abs(E - (x @ x / x.size) * np.prod(1 - k ** 2)) / E
    # Burg's k_1 minimizes the summed forward+backward error energy of stage 1
    f = lambda kk: np.sum((x[1:] + kk * x[:-1]) ** 2) + np.sum((x[:-1] + kk * x[1:]) ** 2)
    res["burg_k1_is_minimizer (f(k1) <= f(k1+-1e-4))"] = bool(f(k[0]) <= min(f(k[0] + 1e-4), f(k[0] - 1e-4)))
    res["sign: AR(1) phi=0.9 -> k1, phi1"] = (float(k[0]), float(burg(x, 1)[0][0]))

    # MATLAB doc example polynomial (Signal Processing Toolbox arburg page,
    # "Use a vector of polynomial coefficients to generate an AR(4) process"):
    #   A = [1 -2.7607 3.8106 -2.6535 0.9238]; y = filter(1,A,0.2*randn(1024,1));
    #   MATLAB (rng default) gets [1 -2.7743 3.8408 -2.6843 0.9360].
    # MATLAB's randn stream cannot be reproduced here, so this is a
    # statistical check with numpy noise: estimates close to the true A, and
    # noise variance close to 0.2^2 = 0.04.
    A_true = np.array([1, -2.7607, 3.8106, -2.6535, 0.9238])
    y = _ar_series(rng, -A_true[1:], 1024, burn=2000, scale=0.2)
    phi4, E4 = burg(y, 4)
    res["matlab_example_A_est"] = np.round(np.concatenate([[1.0], -phi4]), 4).tolist()
    res["matlab_example_max|A_est-A_true|"] = np.max(np.abs(np.concatenate([[1.0], -phi4]) - A_true))
    res["matlab_example_E (true 0.04)"] = E4

    # AIC: the sample was AR(4): order selection should find 4 (or close)
    res["aic_order on AR(4) example, max 10"] = aic_order(y, 10)

    # ---- newrb: tiny 1-D hand check ------------------------------------
    X1 = np.linspace(0.0, 2.0, 9)[:, None]
    t1 = np.sin(2.0 * X1[:, 0]) + 0.1 * X1[:, 0]
    net = newrb(X1, t1, goal=0.0, spread=0.7, max_neurons=4)
    b = rbf_width(0.7)
    Pfull = rbf_design(X1, X1, b)
    err1 = (Pfull.T @ t1) ** 2 / ((t1 @ t1) * np.sum(Pfull ** 2, axis=0))
    res["newrb_tiny ERR of first pick per candidate"] = np.round(err1, 4).tolist()
    res["newrb_tiny first pick == argmax ERR"] = (net["selected"][0], int(np.argmax(err1)))
    # second pick: orthogonalize every column against the first chosen one
    w = Pfull[:, net["selected"][0]]
    Pt = Pfull - np.outer(w, (w @ Pfull) / (w @ w))
    with np.errstate(divide="ignore", invalid="ignore"):
        err2 = (Pt.T @ t1) ** 2 / ((t1 @ t1) * np.sum(Pt ** 2, axis=0))
    err2[net["selected"][0]] = -1.0  # the chosen column itself (0/0 here)
    res["newrb_tiny second pick == argmax ERR after 1 MGS step"] = (net["selected"][1], int(np.argmax(err2)))
    # independent check of the selection: classical Gram-Schmidt from scratch
    # (project each candidate off an orthonormal basis of the chosen columns via QR)
    sel = []
    for _ in range(4):
        if sel:
            Qb, _r = np.linalg.qr(Pfull[:, sel])
            R_ = Pfull - Qb @ (Qb.T @ Pfull)
        else:
            R_ = Pfull
        with np.errstate(divide="ignore", invalid="ignore"):
            ee = (R_.T @ t1) ** 2 / ((t1 @ t1) * np.sum(R_ ** 2, axis=0))
        ee[sel] = -1.0
        sel.append(int(np.argmax(np.nan_to_num(ee))))
    res["newrb_tiny selection vs QR-based forward selection"] = (net["selected"], sel)
    # MSE history equals direct least squares on the chosen centres
    hist = []
    for K in range(1, len(net["selected"]) + 1):
        A_ = np.hstack([Pfull[:, net["selected"][:K]], np.ones((9, 1))])
        c_, *_ = np.linalg.lstsq(A_, t1, rcond=None)
        hist.append(np.mean((t1 - A_ @ c_) ** 2))
    res["newrb_tiny mse_history vs direct"] = np.max(np.abs(np.array(hist) - net["mse_history"]))
    res["newrb_tiny predict vs training fit (last mse)"] = abs(
        np.mean((t1 - rbf_predict(net, X1)) ** 2) - net["mse_history"][-1])
    res["rbf width: phi(spread) == 0.5"] = float(rbf_design([[0.7]], [[0.0]], b)[0, 0])

    # goal: strict, not before the 2nd neuron
    net_g = newrb(X1, t1, goal=1e9, spread=0.7, max_neurons=5)
    res["newrb goal huge -> neurons (expect 2)"] = len(net_g["selected"])
    net_s = newrb(X1, t1, goal=net["mse_history"][2] * 9, spread=0.7, max_neurons=9, goal_metric="sse")
    res["newrb sse goal = 9*mse_3 -> neurons (strict: expect 4)"] = len(net_s["selected"])

    # multi-output: score = sum_s e_s^2 (findLargeColumn), checked by hand on
    # random 3-output targets chosen so that sum e^2 and sum e disagree.
    for seed in range(1000):
        T3 = np.random.default_rng(seed).standard_normal((9, 3))
        e_s = (Pfull.T @ T3) ** 2 / (np.sum(T3 ** 2, axis=0)[None, :] * np.sum(Pfull ** 2, axis=0)[:, None])
        if np.argmax(np.sum(e_s ** 2, axis=1)) != np.argmax(np.sum(e_s, axis=1)):
            break
    net3 = newrb(X1, T3, goal=0.0, spread=0.7, max_neurons=3)
    res["newrb 3-output (seed %d) first pick, argmax sum e^2, argmax sum e" % seed] = (
        net3["selected"][0], int(np.argmax(np.sum(e_s ** 2, axis=1))), int(np.argmax(np.sum(e_s, axis=1))))
    res["newrb 3-output shapes w, b"] = (net3["weights"].shape, np.shape(net3["bias"]))
    res["newrb 3-output predict shape"] = rbf_predict(net3, X1).shape

    # rank rule: wide Gaussians on narrow inputs stop early; rank_tol=0 does not
    Xn = np.linspace(0.0, 0.2, 40)[:, None]
    tn = Xn[:, 0] ** 2
    n_rule = newrb(Xn, tn, goal=0.0, spread=2.0, max_neurons=20)
    n_free = newrb(Xn, tn, goal=0.0, spread=2.0, max_neurons=20, rank_tol=0.0)
    res["rank rule: neurons with 1e-12 / with 0"] = (len(n_rule["selected"]), n_rule["stop_reason"],
                                                     len(n_free["selected"]))

    # timing: Q=2000, R=4, 50 neurons
    Xb = rng.uniform(-1.0, 1.0, size=(2000, 4))
    tb = np.sin(Xb @ np.array([1.0, -2.0, 0.5, 1.5])) + 0.05 * rng.standard_normal(2000)
    t0 = time.perf_counter()
    nb = newrb(Xb, tb, goal=0.0, spread=1.0, max_neurons=50)
    res["newrb Q=2000 R=4 MN=50 seconds"] = time.perf_counter() - t0
    res["  neurons / stop / final mse"] = (len(nb["selected"]), nb["stop_reason"], nb["mse_history"][-1])

    # ---- Mahalanobis ---------------------------------------------------
    n, k = 120, 3
    L = np.array([[1.0, 0, 0], [0.6, 0.8, 0], [-0.3, 0.2, 0.9]])
    F = rng.standard_normal((n, k)) @ L.T * np.array([0.1, 2.0, 0.01]) + np.array([0.5, -1.0, 3.0])
    sp = mahalanobis_fit(F)
    md = mahalanobis_distance(sp, F)
    VI = np.linalg.inv(np.cov(F.T, ddof=1))
    md_scipy = np.array([scipy_mahalanobis(F[j], F.mean(axis=0), VI) ** 2 / k for j in range(n)])
    res["MD vs scipy (d^2/k) max abs"] = np.max(np.abs(md - md_scipy))
    Fn = rng.standard_normal((10, k)) * 3
    md_new = mahalanobis_distance(sp, Fn)
    md_new_s = np.array([scipy_mahalanobis(Fn[j], F.mean(axis=0), VI) ** 2 / k for j in range(10)])
    res["MD vs scipy on new spots max rel (MD up to %.3g)" % md_new.max()] = np.max(np.abs(md_new - md_new_s) / md_new_s)
    res["mean MD on reference - (n-1)/n"] = abs(md.mean() - (n - 1) / n)
    res["terms sum - MD max abs"] = np.max(np.abs(mahalanobis_terms(sp, F).sum(axis=1) - md))
    res["correlation vs np.corrcoef max abs"] = np.max(np.abs(sp["correlation"] - np.corrcoef(F.T)))
    res["std vs np.std ddof=1"] = np.max(np.abs(sp["std"] - F.std(axis=0, ddof=1)))

    # ---- confidence value ----------------------------------------------
    a_ = 3.7
    res["CV(0)"] = float(confidence_value(0.0, a_))
    res["CV(sqrt(1+a^2)) - 0.5"] = float(confidence_value(math.sqrt(1 + a_ ** 2), a_)) - 0.5
    dd_ = np.linspace(0, 100, 1001)
    res["CV decreasing"] = bool(np.all(np.diff(confidence_value(dd_, a_)) < 0))
    a_cal = calibrate_shape(md, 0.9)
    res["calibrate_shape a (median MD %.4f)" % np.median(md)] = a_cal
    res["CV(median, a_cal) - 0.9"] = float(confidence_value(np.median(md), a_cal)) - 0.9
    # the same value from the cancellation-free form of Eq. 17 (a >= 0, d >= 0):
    mm = float(np.median(md))
    cv_stable = 1 - math.atan(mm / (1 + a_cal * (a_cal + mm))) / math.atan2(1.0, a_cal)
    res["CV stable form - literal at a_cal"] = cv_stable - float(confidence_value(mm, a_cal))

    # ---- windows ---------------------------------------------------------
    wv = windows(np.arange(6010.0), 50)
    res["windows shape (6010, M=50)"] = wv.shape
    res["windows spot 40 first sample"] = wv[40, 0]

    # ---- errors ----------------------------------------------------------
    def raises(fn):
        try:
            fn()
        except ValueError as exc:
            return "ValueError: " + str(exc)
        return "NO ERROR"

    res["err short series"] = raises(lambda: burg(np.ones(3), 3))
    res["err zero energy"] = raises(lambda: burg(np.zeros(50), 3))
    res["err non-finite burg"] = raises(lambda: burg(np.r_[np.ones(10), np.nan], 3))
    res["err non-finite newrb"] = raises(lambda: newrb(np.r_[0.0, np.inf], [1.0, 2.0], 0, 1, 2))
    res["err constant feature"] = raises(lambda: mahalanobis_fit(np.c_[rng.standard_normal(10), np.ones(10)]))
    res["err too few spots"] = raises(lambda: mahalanobis_fit(rng.standard_normal((3, 3))))
    res["err singular correlation"] = raises(
        lambda: mahalanobis_fit(np.c_[np.arange(10.0), 2 * np.arange(10.0) + 1, rng.standard_normal(10)]))
    res["err calibrate impossible"] = raises(lambda: calibrate_shape([0.01, 0.02, 0.03]))

    for key, val in res.items():
        print(f"{key}: {val}")
    return res


if __name__ == "__main__":
    _self_checks()
