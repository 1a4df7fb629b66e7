"""hsa.RBFNetwork (spec method.md §1-3) against the independent NumPy
reference ``reference.method.newrb``, which builds newrb's full Q x Q
candidate matrix and re-orthogonalizes all of it every step.

The conformance surface (spec §1 step 7) is the list of chosen training rows
and the MSE after each neuron. Expected values come from the reference, from
numpy/scipy, or from the spec's definitions, never from hsa's own output.
"""

import math
import pickle

import numpy as np
import pandas as pd
import pytest

import hsa
from conformance import PREDICT_RTOL_AFTER_TIE, assert_mse_history
from reference import method as ref

RTOL = 1e-8  # on mse_history and predictions

# newrb's neuron width: a neuron gives 0.5 at distance `spread` (spec §1)
LN_HALF = math.sqrt(-math.log(0.5))


# ---------------------------------------------------------------------------
# helpers and problems
# ---------------------------------------------------------------------------

def settings(goal=0.0, spread=1.0, max_neurons=50, rank_tol=1e-12, goal_metric="mse"):
    return dict(goal=goal, spread=spread, max_neurons=max_neurons, rank_tol=rank_tol,
                goal_metric=goal_metric)


def fit_both(X, t, **kw):
    s = settings(**kw)
    net = hsa.RBFNetwork(**s).fit(X, t)
    expected = ref.newrb(X, t, **s)
    expected["problem"] = (X, t, s["spread"])
    return net, expected


def assert_conforms(net, expected, X, mse_atol=0.0):
    """The same picks (or a near-tie split the other way, checked against
    the selection's own rounding bound; see tests/conformance.py), the same
    MSE per neuron, centres = chosen training rows."""
    X2 = np.asarray(X, dtype=float)
    if X2.ndim == 1:
        X2 = X2[:, None]
    assert all(isinstance(i, int) for i in net.selected_)
    history = net.mse_history_
    assert isinstance(history, np.ndarray) and history.shape == (len(net.selected_),)
    expected["split"] = assert_mse_history(net, expected, rtol=RTOL, atol=mse_atol)
    np.testing.assert_array_equal(net.centers_, X2[net.selected_])
    assert net.centers_.shape == (len(net.selected_), X2.shape[1])
    assert net.n_features_in_ == X2.shape[1]
    assert net.width_ == pytest.approx(expected["width"], rel=1e-15)


def assert_predicts_like_reference(net, expected, X_new):
    got = net.predict(X_new)
    want = ref.rbf_predict(expected, X_new)
    assert got.shape == want.shape
    scale = np.max(np.abs(want))
    rtol = RTOL if expected.get("split") is None else PREDICT_RTOL_AFTER_TIE
    np.testing.assert_allclose(got, want, rtol=rtol, atol=rtol * scale)


def problem_1d():
    rng = np.random.default_rng(1)
    X = rng.uniform(0.0, 4.0, 120)
    t = np.sin(2.0 * X) + 0.05 * rng.standard_normal(120)
    return X, t


def problem_2d():
    rng = np.random.default_rng(2)
    X = rng.uniform(-1.0, 1.0, (200, 2))
    t = np.sin(3.0 * X[:, 0]) * np.cos(2.0 * X[:, 1]) + 0.05 * rng.standard_normal(200)
    return X, t


def problem_4d():
    rng = np.random.default_rng(4)
    X = rng.uniform(-1.0, 1.0, (300, 4))
    t = np.sin(X @ np.array([1.0, -2.0, 0.5, 1.5])) + 0.05 * rng.standard_normal(300)
    return X, t


def problem_3_outputs():
    """Two inputs, three outputs, built (seed 0 of the scaling) so that the
    first pick by newrb's score, sum over outputs of e^2, differs from the
    pick by sum of e: the test can tell the two apart."""
    rng = np.random.default_rng(3)
    X = rng.uniform(-1.0, 1.0, (150, 2))
    base = np.column_stack([np.sin(2 * X[:, 0]), X[:, 1] ** 2, X[:, 0] * X[:, 1]])
    T = base * np.random.default_rng(0).uniform(0.2, 3.0, 3)
    T = T + 0.05 * np.random.default_rng(0).standard_normal((150, 3))
    return X, T


def new_points(rng, low, high, n, R):
    return rng.uniform(low, high, (n, R)) if R > 1 else rng.uniform(low, high, n)


# ---------------------------------------------------------------------------
# conformance with the reference
# ---------------------------------------------------------------------------

@pytest.mark.parametrize(
    "problem, spread, max_neurons",
    [(problem_1d, 0.3, 20), (problem_2d, 0.6, 30), (problem_4d, 1.0, 30)],
    ids=["R=1", "R=2", "R=4"],
)
def test_matches_reference_on_1_2_and_4_inputs(problem, spread, max_neurons):
    X, t = problem()
    net, expected = fit_both(X, t, spread=spread, max_neurons=max_neurons)
    assert len(expected["selected"]) == max_neurons  # guard: a full-length run
    assert_conforms(net, expected, X)
    R = 1 if X.ndim == 1 else X.shape[1]
    X_new = new_points(np.random.default_rng(11), X.min(), X.max(), 57, R)
    assert_predicts_like_reference(net, expected, X_new)
    assert_predicts_like_reference(net, expected, X)
    assert net.predict(X_new).shape == (57,)
    assert net.weights_.shape == (max_neurons,)
    assert isinstance(net.bias_, float)
    assert net.width_ == pytest.approx(LN_HALF / spread, rel=1e-15)


def test_mse_history_is_the_training_error_of_the_final_network():
    X, t = problem_2d()
    net = hsa.RBFNetwork(goal=0.0, spread=0.6, max_neurons=12).fit(X, t)
    assert net.mse_history_[-1] == pytest.approx(np.mean((t - net.predict(X)) ** 2), rel=1e-9)
    # nested least-squares fits: adding a neuron never increases the error
    assert np.all(np.diff(net.mse_history_) <= 1e-12 * net.mse_history_[0])
    # the network is the formula of spec §1 with the fitted parameters
    D = np.linalg.norm(X[:, None, :] - net.centers_[None, :, :], axis=2)
    by_hand = np.exp(-(net.width_ * D) ** 2) @ net.weights_ + net.bias_
    np.testing.assert_allclose(net.predict(X), by_hand, rtol=1e-10, atol=1e-12)


def test_several_outputs_match_reference():
    X, T = problem_3_outputs()
    # guard: the two candidate scores disagree on the first pick
    b = LN_HALF / 0.7
    P = np.exp(-(b * np.linalg.norm(X[:, None, :] - X[None, :, :], axis=2)) ** 2)
    e = (P.T @ T) ** 2 / (np.sum(T ** 2, axis=0)[None, :] * np.sum(P ** 2, axis=0)[:, None])
    by_sum_e2, by_sum_e = int(np.argmax(np.sum(e ** 2, axis=1))), int(np.argmax(np.sum(e, axis=1)))
    assert by_sum_e2 != by_sum_e

    net, expected = fit_both(X, T, spread=0.7, max_neurons=20)
    assert net.selected_[0] == by_sum_e2
    assert_conforms(net, expected, X)
    X_new = np.random.default_rng(12).uniform(-1.0, 1.0, (40, 2))
    assert_predicts_like_reference(net, expected, X_new)
    assert net.predict(X_new).shape == (40, 3)
    assert net.weights_.shape == (20, 3)
    assert np.shape(net.bias_) == (3,)


def test_single_column_target_keeps_its_column():
    X, T = problem_3_outputs()
    net = hsa.RBFNetwork(spread=0.7, max_neurons=8).fit(X, T[:, :1])
    flat = hsa.RBFNetwork(spread=0.7, max_neurons=8).fit(X, T[:, 0])
    assert net.predict(X[:5]).shape == (5, 1)
    assert flat.predict(X[:5]).shape == (5,)
    assert list(net.selected_) == list(flat.selected_)
    np.testing.assert_allclose(net.predict(X)[:, 0], flat.predict(X), rtol=1e-12, atol=1e-12)


def test_stops_on_the_goal():
    X, t = problem_2d()
    full = ref.newrb(X, t, **settings(spread=0.6, max_neurons=30))["mse_history"]
    k = 8
    goal = math.sqrt(full[k - 1] * full[k])  # between the 8th and the 9th neuron's MSE
    assert full[k - 1] > goal * (1 + 1e-4) and full[k] < goal * (1 - 1e-4)  # guard
    net, expected = fit_both(X, t, goal=goal, spread=0.6, max_neurons=30)
    assert_conforms(net, expected, X)
    assert len(net.selected_) == k + 1 < 30  # stopped early, on the goal
    assert net.mse_history_[-1] < goal <= net.mse_history_[-2]
    # and not later than it could have: every earlier MSE from the 2nd on was >= goal
    assert np.all(net.mse_history_[1:-1] >= goal)


def test_goal_is_not_tested_after_the_first_neuron():
    X, t = problem_2d()
    net, expected = fit_both(X, t, goal=1e9, spread=0.6, max_neurons=30)
    assert len(net.selected_) == 2
    assert_conforms(net, expected, X)


def test_stops_at_the_neuron_limit():
    X, t = problem_1d()
    goal = 1e-6
    net, expected = fit_both(X, t, goal=goal, spread=0.3, max_neurons=10)
    assert len(net.selected_) == 10
    assert np.all(net.mse_history_ >= goal)
    assert_conforms(net, expected, X)


def test_neuron_limit_is_clipped_to_the_number_of_rows():
    X = np.linspace(0.0, 3.0, 12)
    t = np.cos(X)
    net, expected = fit_both(X, t, goal=0.0, spread=0.2, max_neurons=50)
    assert sorted(net.selected_) == list(range(12))
    # from 11 neurons on (12 parameters, 12 rows) the fit is exact: compare
    # those MSEs on an absolute scale
    assert_conforms(net, expected, X, mse_atol=1e-12 * np.mean(t ** 2))
    assert net.mse_history_[-1] < 1e-12


def _orthogonal_fraction(P, basis_cols, cols):
    """||p~_j||^2 / ||p_j||^2 of columns `cols` against span(P[:, basis_cols]),
    by Householder QR (not the reference's Gram-Schmidt)."""
    if len(basis_cols) == 0:
        return np.ones(len(cols))
    Qb, _ = np.linalg.qr(P[:, basis_cols])
    Pc = P[:, cols]
    resid = Pc - Qb @ (Qb.T @ Pc)
    return np.sum(resid ** 2, axis=0) / np.sum(Pc ** 2, axis=0)


@pytest.mark.parametrize(
    "R, spread, rank_tol", [(2, 50.0, 1e-12), (4, 50.0, 1e-12), (4, 10.0, 1e-6)]
)
def test_stops_on_rank_tol(R, spread, rank_tol):
    rng = np.random.default_rng(5)
    X = rng.uniform(0.0, 1.0, (100, R))
    t = np.sin(2 * np.pi * X[:, 0]) + X[:, 1]
    net, expected = fit_both(X, t, goal=0.0, spread=spread, max_neurons=30, rank_tol=rank_tol)
    assert_conforms(net, expected, X)
    assert len(net.selected_) < 30
    # the rule itself, checked by QR: every pick kept more than rank_tol of
    # its squared norm, and when training stopped no candidate did (a factor
    # 10 of margin either way: the rule is tested, not the rounding at 1e-12)
    P = np.exp(-(net.width_ * np.linalg.norm(X[:, None, :] - X[None, :, :], axis=2)) ** 2)
    sel = list(net.selected_)
    for i, j in enumerate(sel):
        assert _orthogonal_fraction(P, sel[:i], [j])[0] > rank_tol / 10
    rest = [j for j in range(100) if j not in sel]
    assert np.max(_orthogonal_fraction(P, sel, rest)) < rank_tol * 10


def test_rank_tol_zero_keeps_picking():
    """rank_tol = 0 is plain newrb: it goes on past the rank stop."""
    rng = np.random.default_rng(5)
    X = rng.uniform(0.0, 1.0, (100, 2))
    t = np.sin(2 * np.pi * X[:, 0]) + X[:, 1]
    ruled = hsa.RBFNetwork(goal=0.0, spread=50.0, max_neurons=30).fit(X, t)
    free = hsa.RBFNetwork(goal=0.0, spread=50.0, max_neurons=30, rank_tol=0.0).fit(X, t)
    assert len(ruled.selected_) < len(free.selected_)


def test_duplicated_rows_are_never_both_selected():
    rng = np.random.default_rng(6)
    unique = rng.uniform(0.0, 1.0, 30)
    dup = rng.choice(30, 15, replace=False)
    X = np.r_[unique, unique[dup]]
    t = np.sin(6 * X) + 0.1 * rng.standard_normal(45)  # repeated inputs, different targets
    perm = rng.permutation(45)
    X, t = X[perm], t[perm]
    net, expected = fit_both(X, t, goal=0.0, spread=0.1, max_neurons=45)
    # Identical rows give identical candidate columns, an exact tie that the
    # spec breaks to the lowest index. The full-matrix reference cannot
    # honour that: BLAS rounds identical columns at different positions
    # differently, so its choice among duplicates is rounding noise. Compare
    # the picks as input values, and check the tie rule directly.
    assert [X[j] for j in net.selected_] == [X[j] for j in expected["selected"]]
    np.testing.assert_allclose(net.mse_history_, expected["mse_history"], rtol=RTOL)
    for j in net.selected_:
        assert j == int(np.flatnonzero(X == X[j])[0]), "a tie went to a higher index"
    chosen = X[net.selected_]
    assert len(np.unique(chosen)) == len(chosen)
    # guard: duplicated inputs were in play
    assert sum(np.count_nonzero(X == v) > 1 for v in chosen) >= 5


def test_sse_goal():
    X, t = problem_2d()
    Q = len(t)
    full = ref.newrb(X, t, **settings(spread=0.6, max_neurons=30))["mse_history"]
    k = 6
    goal = Q * math.sqrt(full[k - 1] * full[k])  # a sum of squares between neurons 6 and 7
    net, expected = fit_both(X, t, goal=goal, spread=0.6, max_neurons=30, goal_metric="sse")
    assert_conforms(net, expected, X)
    assert len(net.selected_) == k + 1
    assert Q * net.mse_history_[-1] < goal <= Q * net.mse_history_[-2]
    # mse_history_ stays the MSE; the same number as an MSE goal stops at once
    assert len(hsa.RBFNetwork(goal=goal, spread=0.6, max_neurons=30).fit(X, t).selected_) == 2
    # and the MSE goal goal/Q stops where the SSE goal does
    as_mse = hsa.RBFNetwork(goal=goal / Q, spread=0.6, max_neurons=30).fit(X, t)
    assert list(as_mse.selected_) == list(net.selected_)


# ---------------------------------------------------------------------------
# the paper's two networks on a simulated normal run (spec §2, §3)
# ---------------------------------------------------------------------------

def lagged(v, k):
    """v(i - k), the first sample repeated before the start (spec §2)."""
    return np.concatenate([np.full(k, v[0]), v[:-k]])


@pytest.fixture(scope="module", params=[100.0, 600.0], ids=["100s", "600s"])
def paper(request):
    """A normal run, the observer's data, and the reference observer and
    threshold networks. 600 s is the paper's training run (6000 rows); the
    full-Q x Q reference takes about 3 s per network there."""
    run = hsa.simulate("normal", duration=request.param, noise_std=2e-4, seed=1)
    r, y = np.asarray(run.r), np.asarray(run.y)
    X_obs = np.column_stack([r, lagged(r, 1), lagged(y, 1), lagged(y, 2)])
    t_obs = 1000.0 * y  # millimetres
    obs = ref.newrb(X_obs, t_obs, goal=0.08, spread=2.0, max_neurons=50)
    obs["problem"] = (X_obs, t_obs, 2.0)
    yhat = ref.rbf_predict(obs, X_obs)  # mm
    X_thr = np.column_stack([r, yhat / 1000.0])
    t_thr = np.abs(t_obs - yhat) + 0.2
    thr = ref.newrb(X_thr, t_thr, goal=0.001, spread=2.0, max_neurons=30)
    thr["problem"] = (X_thr, t_thr, 2.0)
    return dict(X_obs=X_obs, t_obs=t_obs, obs=obs, X_thr=X_thr, t_thr=t_thr, thr=thr)


def test_papers_observer_network_matches_reference(paper):
    X, t, expected = paper["X_obs"], paper["t_obs"], paper["obs"]
    net = hsa.RBFNetwork(goal=0.08, spread=2.0, max_neurons=50).fit(X, t)
    assert_conforms(net, expected, X)
    assert net.mse_history_[-1] < 0.08 and len(net.selected_) < 50
    assert_predicts_like_reference(net, expected, X)


def test_papers_threshold_network_matches_reference(paper):
    # both implementations train on the same arrays, built from the
    # reference observer's output
    X, t, expected = paper["X_thr"], paper["t_thr"], paper["thr"]
    net = hsa.RBFNetwork(goal=0.001, spread=2.0, max_neurons=30).fit(X, t)
    assert_conforms(net, expected, X)
    assert len(net.selected_) < 30  # stopped by the rank rule, as spec §1 step 6 says
    assert_predicts_like_reference(net, expected, X)


# ---------------------------------------------------------------------------
# the Python object
# ---------------------------------------------------------------------------

def test_one_dimensional_inputs_are_one_feature():
    X, t = problem_1d()
    a = hsa.RBFNetwork(spread=0.3, max_neurons=10).fit(X, t)
    b = hsa.RBFNetwork(spread=0.3, max_neurons=10).fit(X[:, None], t)
    assert a.n_features_in_ == 1 and a.centers_.shape == (10, 1)
    assert list(a.selected_) == list(b.selected_)
    X_new = np.linspace(0.0, 4.0, 9)
    np.testing.assert_array_equal(a.predict(X_new), b.predict(X_new[:, None]))


def test_lists_and_pandas_are_accepted():
    X, t = problem_2d()
    s = dict(spread=0.6, max_neurons=10)
    base = hsa.RBFNetwork(**s).fit(X, t)
    for Xa, ta in [(X.tolist(), t.tolist()),
                   (pd.DataFrame(X, columns=["a", "b"]), pd.Series(t, name="t"))]:
        other = hsa.RBFNetwork(**s).fit(Xa, ta)
        assert list(other.selected_) == list(base.selected_)
        np.testing.assert_array_equal(other.mse_history_, base.mse_history_)
        np.testing.assert_array_equal(other.predict(Xa), base.predict(X))


def test_fortran_ordered_and_strided_arrays_read_as_their_copies():
    # contiguous arrays are copied as memory, the others element by element
    X, t = problem_2d()
    s = dict(spread=0.6, max_neurons=10)
    base = hsa.RBFNetwork(**s).fit(X, t)
    fortran = np.asfortranarray(X)
    strided = np.repeat(t, 2)[::2]
    assert not fortran.flags.c_contiguous and not strided.flags.c_contiguous
    other = hsa.RBFNetwork(**s).fit(fortran, strided)
    assert list(other.selected_) == list(base.selected_)
    np.testing.assert_array_equal(other.mse_history_, base.mse_history_)
    np.testing.assert_array_equal(other.predict(fortran), base.predict(X))
    reversed_rows = X[::-1]
    np.testing.assert_array_equal(base.predict(reversed_rows), base.predict(reversed_rows.copy()))


def mirrored():
    """Points evenly on [-1, 1] and an even target: each candidate's mirror
    image has its score up to rounding, so near-ties abound."""
    X = np.linspace(-1.0, 1.0, 401)
    return X, np.cos(3.0 * X) + X ** 2


@pytest.mark.parametrize("problem, spread, max_neurons",
                         [(problem_4d, 1.0, 60), (mirrored, 0.3, 20)], ids=["R=4", "mirrored"])
def test_the_kernel_cache_changes_no_bit(problem, spread, max_neurons):
    # without the cache the products after each pick come from cheaper
    # entries (fused exponential and distances), their error counted in the
    # selection's bounds: the same network, its near-ties included
    X, t = problem()
    s = settings(spread=spread, max_neurons=max_neurons)
    cached = hsa.RBFNetwork(**s).fit(X, t)
    computed = hsa.RBFNetwork(**s, kernel_cache_mb=0).fit(X, t)
    assert len(cached.selected_) == max_neurons
    if problem is mirrored:
        assert sum(map(len, cached.pick_ties_)) >= 10  # guard: ties to keep
    assert computed.model_.to_json() == cached.model_.to_json()


def test_init_stores_settings_and_get_set_params():
    s = dict(goal=0.08, spread=2.0, max_neurons=40, goal_metric="sse", rank_tol=1e-10, kernel_cache_mb=64)
    net = hsa.RBFNetwork(**s)
    assert net.get_params() == s
    assert hsa.RBFNetwork(**net.get_params()).get_params() == s
    assert net.set_params(spread=0.6, max_neurons=5) is net
    assert net.get_params() == {**s, "spread": 0.6, "max_neurons": 5}
    X, t = problem_2d()
    net.set_params(goal_metric="mse", goal=0.0)
    net.fit(X, t)
    assert len(net.selected_) == 5
    assert net.width_ == pytest.approx(LN_HALF / 0.6, rel=1e-15)


def test_pickle_round_trip_predicts_identically():
    X, T = problem_3_outputs()
    net = hsa.RBFNetwork(spread=0.7, max_neurons=12).fit(X, T)
    back = pickle.loads(pickle.dumps(net))
    X_new = np.random.default_rng(13).uniform(-1.0, 1.0, (30, 2))
    np.testing.assert_array_equal(back.predict(X_new), net.predict(X_new))
    assert back.get_params() == net.get_params()
    assert list(back.selected_) == list(net.selected_)
    np.testing.assert_array_equal(back.mse_history_, net.mse_history_)
    np.testing.assert_array_equal(back.centers_, net.centers_)
    unfitted = pickle.loads(pickle.dumps(hsa.RBFNetwork(spread=3.0)))
    assert unfitted.get_params()["spread"] == 3.0


# ---------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------

def test_predict_before_fit_is_not_fitted_error():
    with pytest.raises(hsa.NotFittedError, match=r"(?i)fit") as info:
        hsa.RBFNetwork().predict(np.zeros((3, 2)))
    assert isinstance(info.value, hsa.HsaError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "bad, needle",
    [
        (dict(spread=0.0), "spread"),
        (dict(spread=-1.0), "spread"),
        (dict(spread=float("nan")), "spread"),
        (dict(max_neurons=0), "max_neurons"),
        (dict(rank_tol=-1e-3), "rank_tol"),
        (dict(goal=-1.0), "goal"),
        (dict(goal_metric="foo"), "goal_metric|foo"),
    ],
)
def test_invalid_settings_are_parameter_errors_at_fit(bad, needle):
    X, t = problem_2d()
    net = hsa.RBFNetwork(**{**settings(spread=0.6, max_neurons=5), **bad})  # stores only
    with pytest.raises(hsa.ParameterError, match=needle) as info:
        net.fit(X, t)
    assert isinstance(info.value, hsa.HsaError) and isinstance(info.value, ValueError)
    # also when the bad value comes in through set_params
    net = hsa.RBFNetwork(spread=0.6, max_neurons=5).set_params(**bad)
    with pytest.raises(hsa.ParameterError, match=needle):
        net.fit(X, t)


@pytest.mark.parametrize("where", ["X", "t"])
@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_non_finite_training_data_is_a_data_error(where, value):
    X, t = problem_2d()
    X, t = X.copy(), t.copy()
    if where == "X":
        X[17, 1] = value
    else:
        t[17] = value
    with pytest.raises(hsa.DataError, match=r"(?i)nan|non-finite|finite|inf"):
        hsa.RBFNetwork(spread=0.6, max_neurons=5).fit(X, t)


def test_mismatched_rows_are_an_error():
    X, t = problem_2d()
    with pytest.raises(hsa.HsaError, match=r"(?i)rows|length|shape|samples|match"):
        hsa.RBFNetwork(spread=0.6, max_neurons=5).fit(X, t[:-1])


def test_predict_with_the_wrong_number_of_features_is_an_error():
    X, t = problem_2d()
    net = hsa.RBFNetwork(spread=0.6, max_neurons=5).fit(X, t)
    with pytest.raises(hsa.HsaError, match=r"(?i)feature|column|input|shape"):
        net.predict(np.zeros((4, 3)))
