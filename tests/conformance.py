"""Comparing hsa's RBF picks with the NumPy reference's without pinning
rounding (spec method.md, "Reproducibility").

Two correct implementations may split a near-tie the other way: on the
paper's threshold network, several candidates score within 1e-5 of each
other at the third pick, well inside the rounding of those scores. The
scores are checked against ``reference.method.exact_scores`` (the same
scores computed as accurately as float64 allows):

- at every common pick, hsa's score is within the rounding bound hsa states
  for it (``pick_tolerances_``): the bound is honest;
- where the picks first differ, the two candidates' accurate scores are
  closer than the errors the two implementations make (hsa's stated bound,
  and the reference's measured distance from the accurate scores): a
  genuine near-tie, not a wrong pick.

What follows a split is then compared with a tolerance, not by index.
"""

import numpy as np

from reference import method as ref

# after a near-tie was split the other way: measured on the seed-1
# threshold network with the other candidate forced in the reference, the
# MSEs move by 6e-9 relative and the predictions by 3.5e-6 of their scale
MSE_RTOL_AFTER_TIE = 1e-6
PREDICT_RTOL_AFTER_TIE = 1e-4


def tie_split(net, expected, trained_on=None):
    """The first pick where hsa and the reference differ, or None; asserts
    that hsa's bounds hold and that a split is a genuine near-tie.

    ``expected["problem"]`` is the reference's (X, t, spread); ``trained_on``
    hsa's, when hsa trained on other arrays (its own observer's output)."""
    got, want = list(net.selected_), list(expected["selected"])
    scores, tolerances = net.pick_scores_, net.pick_tolerances_
    problem = expected["problem"]
    own = trained_on or problem
    for m, (a, b) in enumerate(zip(got, want)):
        mine = ref.exact_scores(*own, got[:m], [a])[0]
        assert abs(scores[m] - mine) <= tolerances[m], (
            f"pick {m} (row {a}): hsa scores it {scores[m]:.9e}, accurately {mine:.9e}: "
            f"beyond the rounding bound {tolerances[m]:.2e} hsa states")
        if a != b:
            accurate = dict(zip((a, b), ref.exact_scores(*problem, got[:m], [a, b])))
            reference = expected["scores"][m]
            reference_error = abs(reference[a] - accurate[a]) + abs(reference[b] - accurate[b])
            gap = abs(accurate[a] - accurate[b])
            assert gap <= tolerances[m] + reference_error, (
                f"pick {m}: hsa took row {a}, the reference row {b}; their accurate scores "
                f"{accurate[a]:.9e} and {accurate[b]:.9e} are {gap:.2e} apart, more than hsa's "
                f"bound {tolerances[m]:.2e} and the reference's error {reference_error:.2e}: "
                "not a near-tie")
            return m
    assert len(got) == len(want), (
        f"hsa picked {got}, the reference {want} (stop reason {expected['stop_reason']})")
    return None


def assert_mse_history(net, expected, rtol, atol=0.0, trained_on=None):
    """MSE per neuron: tight up to a near-tie split, within MSE_RTOL_AFTER_TIE after."""
    m = tie_split(net, expected, trained_on)
    got, want = np.asarray(net.mse_history_), np.asarray(expected["mse_history"])
    k = len(got) if m is None else m
    np.testing.assert_allclose(got[:k], want[:k], rtol=rtol, atol=atol)
    if m is not None:
        n = min(len(got), len(want))
        np.testing.assert_allclose(got[m:n], want[m:n], rtol=MSE_RTOL_AFTER_TIE, atol=atol)
    return m
