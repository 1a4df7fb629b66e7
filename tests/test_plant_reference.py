"""The Rust plant against the independent NumPy reference plant
(tests/reference/plant.py, written from spec plant.md) and against scipy's
Radau solver."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import hsa
from reference import plant as ref

# (scenario, start s, length s): every scenario, and a stretch across every
# fault time of Table 12.
STRETCHES = [
    ("normal", 0.0, 20.0),
    ("amplifier", 195.0, 10.0),
    ("sensor", 195.0, 10.0),
    ("leakage", 145.0, 10.0),
    ("leakage", 295.0, 10.0),
    ("leakage", 445.0, 10.0),
]


@pytest.mark.parametrize("scenario,start,length", STRETCHES)
def test_rust_plant_matches_reference(scenario, start, length):
    # the state at `start` comes from the Rust plant; from there both run
    # the same stretch independently
    if start > 0:
        state = hsa.simulate(scenario, duration=start + 0.1).final_state
    else:
        state = None
    rust = hsa.simulate(scenario, duration=length, start_time=start, initial_state=state)
    expected = ref.simulate(
        ref.SCENARIOS[scenario], duration=length, start_time=start, initial_state=state
    )
    assert len(rust) == len(expected["t"]) == round(length / 0.1)
    np.testing.assert_allclose(rust.t, expected["t"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(rust.y, expected["y"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(rust.x, expected["x"], rtol=0, atol=1e-9)
    # force (N) and current (mA) follow from the same states
    np.testing.assert_allclose(rust.force, expected["force"], rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(rust.current, expected["current"], rtol=0, atol=1e-7)
    np.testing.assert_allclose(rust.final_state, expected["final_state"], rtol=1e-9, atol=1e-9)


def test_the_faults_show_in_the_stretches():
    # guards the conformance test against comparing two runs that both
    # ignore the fault: the sensor fault shows in y right after 200 s
    state = hsa.simulate("sensor", duration=199.9 + 0.1).final_state
    faulty = hsa.simulate("sensor", duration=1.0, start_time=199.9, initial_state=state)
    clean = hsa.simulate("normal", duration=1.0, start_time=199.9, initial_state=state)
    assert faulty.y[1] == clean.y[1]  # sample at 200.0 s: old gain
    assert abs(faulty.y[2] - 0.75 * faulty.x[2]) < 1e-15


def test_matches_radau_without_friction_switching():
    """scipy's Radau on the continuous-time plant (controller evaluated
    continuously, no Coulomb friction or stiction) to 1e-6 m over 5 s. The
    RK4 plant holds the controller for a step; that and RK4's own error are
    far below the tolerance."""
    overrides = {"coulomb_friction": 0.0, "stiction": 0.0}
    rust = hsa.simulate(None, duration=5.0, params=hsa.PlantParams(**overrides))
    ps = ref.DEFAULT_PARAMS["supply_pressure"]
    params = {**ref.DEFAULT_PARAMS, **overrides}
    solution = solve_ivp(
        lambda t, s: ref.rhs_continuous(t, s, params),
        (0.0, rust.t[-1]),
        [0.0, 0.0, ps / 2, ps / 2, 0.0, 0.0],
        method="Radau",
        t_eval=rust.t,
        rtol=1e-10,
        atol=[1e-12, 1e-10, 1e-3, 1e-3, 1e-10, 1e-7],
    )
    assert solution.success, solution.message
    x = solution.y[0]
    assert np.max(np.abs(rust.x)) < 0.15  # the stops never act
    np.testing.assert_allclose(rust.x, x, rtol=0, atol=1e-6)
    np.testing.assert_allclose(rust.y, x, rtol=0, atol=1e-6)
