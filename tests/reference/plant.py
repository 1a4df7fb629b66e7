"""Independent reference implementation of the hsa plant.

Written only from the spec ``shared/spec/plant.md`` ("the spec") and the paper
``shared/paper/performance-assessment-hydraulic-servo.md``. It is meant to be
slow and obviously correct: scalar ``math`` on Python floats, one classic RK4
step function, every equation written as in the spec with the section cited.
numpy is used only to hand back arrays at the end.

Units are SI throughout (m, s, Pa, m^3/s, N, kg); currents are in mA.
The reference records no measurement noise.
"""

import math

import numpy as np

# ---------------------------------------------------------------------------
# Parameters (spec: every section; values marked *paper* come from its tables)
# ---------------------------------------------------------------------------

DEFAULT_PARAMS = {
    # spec "Servo valve": supply / tank
    "supply_pressure": 100e5,  # Pa
    "tank_pressure": 0.0,  # Pa
    # spec "Servo valve" (paper Table 1): rating of every metering edge
    "rated_flow": 75.0 / 60000.0,  # m^3/s (75 L/min)
    "rated_pressure_drop": 100e5,  # Pa (100 bar)
    "flow_coefficient_max": 0.7,
    "critical_flow_number": 1000.0,
    # spec "Servo valve": fluid
    "density": 850.0,  # kg/m^3
    "kinematic_viscosity": 60e-6,  # m^2/s (60 cSt)
    "bulk_modulus": 17000e5,  # Pa (17 000 bar)
    # spec "Servo valve": spool dynamics
    "valve_natural_frequency": 500.0,  # Hz
    "valve_damping": 0.8,
    "rated_current": 1.0,  # mA
    # spec "Cylinder" (paper Tables 2 and 3)
    "piston_diameter": 0.09,  # m
    "rod_diameter": 0.03,  # m
    "chamber_length": 0.15,  # m, L0
    "dead_volume": 5e-5,  # m^3 per chamber
    "leakage_diameter": 0.09,  # m, D
    "contact_length": 0.03,  # m, Lc
    "clearance": 1e-8,  # m, ON DIAMETER (gap c = clearance/2)
    # spec "Load" (paper Table 4)
    "mass": 10.0,  # kg
    "viscous_friction": 5000.0,  # N s/m
    "coulomb_friction": 1000.0,  # N
    "stiction": 1000.0,  # N
    "stick_velocity": 1e-4,  # m/s
    "stick_time_constant": 1e-3,  # s
    "stroke_limit": 0.15,  # m
    # spec "Controller and sensors" (paper Tables 5-7)
    "amplifier_gain": 50.0,  # mA/m
    "force_feedback_gain": 0.0,  # mA/N
    "sensor_gain": 1.0,
    "sensor_offset": 0.0,  # m
    "force_sensor_gain": 1.0,
}

# spec "Faults", table of the paper's four tests (paper Table 12)
SCENARIOS = {
    "normal": [],
    "amplifier": [(200.0, {"amplifier_gain": 30.0})],
    "sensor": [(200.0, {"sensor_gain": 0.75})],
    "leakage": [
        (150.0, {"clearance": 1.0e-3}),
        (300.0, {"clearance": 1.1e-3}),
        (450.0, {"clearance": 1.2e-3}),
    ],
}


def _merge(params):
    """DEFAULT_PARAMS updated with the overrides in ``params`` (unknown keys rejected)."""
    merged = dict(DEFAULT_PARAMS)
    if params:
        for key, value in params.items():
            if key not in DEFAULT_PARAMS:
                raise KeyError("unknown plant parameter: %r" % (key,))
            merged[key] = float(value)
    return merged


def _sign(value):
    if value > 0.0:
        return 1.0
    if value < 0.0:
        return -1.0
    return 0.0


def piston_area(params):
    """spec "Cylinder": annular area A = pi/4*(D^2 - d^2), the same on both sides."""
    p = _merge(params)
    return math.pi / 4.0 * (p["piston_diameter"] ** 2 - p["rod_diameter"] ** 2)


# ---------------------------------------------------------------------------
# Servo valve (spec "Servo valve")
# ---------------------------------------------------------------------------


def _flow_coefficient(cq_max, lambda_crit, dh, nu, rho, dp):
    """spec "Servo valve": Cq = Cq_max*tanh(2*lambda/lambda_crit), lambda = Dh*sqrt(2|dp|/rho)/nu."""
    lam = dh * math.sqrt(2.0 * abs(dp) / rho) / nu
    return cq_max * math.tanh(2.0 * lam / lambda_crit)


def valve_area(params):
    """(Amax, Dh) fixed by the rating (spec "Servo valve").

    At xs = 1 and dp = rated_pressure_drop one edge passes exactly rated_flow:
        rated_flow = Cq(lambda(Dh)) * Amax * sqrt(2*dp/rho),  Dh = sqrt(4*Amax/pi).
    Solved by fixed-point iteration on Amax, starting from Cq = Cq_max.
    """
    p = _merge(params)
    q_rated = p["rated_flow"]
    dp = p["rated_pressure_drop"]
    rho = p["density"]
    nu = p["kinematic_viscosity"]
    cq_max = p["flow_coefficient_max"]
    lambda_crit = p["critical_flow_number"]
    velocity = math.sqrt(2.0 * dp / rho)
    cq = cq_max
    amax = q_rated / (cq * velocity)
    for _ in range(200):
        dh = math.sqrt(4.0 * amax / math.pi)
        cq = _flow_coefficient(cq_max, lambda_crit, dh, nu, rho, dp)
        amax_new = q_rated / (cq * velocity)
        converged = abs(amax_new - amax) <= 1e-15 * amax
        amax = amax_new
        if converged:
            break
    else:
        raise RuntimeError("valve sizing did not converge")
    dh = math.sqrt(4.0 * amax / math.pi)
    return amax, dh


def _edge_flow(amax, dh, cq_max, lambda_crit, rho, nu, opening, dp):
    """spec "Servo valve": q = Cq(lambda)*opening*Amax*sqrt(2|dp|/rho)*sign(dp)."""
    cq = _flow_coefficient(cq_max, lambda_crit, dh, nu, rho, dp)
    return cq * opening * amax * math.sqrt(2.0 * abs(dp) / rho) * _sign(dp)


def edge_flow(params, opening, dp):
    """Flow (m^3/s) through one metering edge open by ``opening`` (0..1) under ``dp`` (Pa)."""
    p = _merge(params)
    amax, dh = valve_area(p)
    return _edge_flow(
        amax, dh, p["flow_coefficient_max"], p["critical_flow_number"],
        p["density"], p["kinematic_viscosity"], opening, dp,
    )


# ---------------------------------------------------------------------------
# Cylinder leakage and natural frequency (spec "Cylinder", "What a correct plant shows")
# ---------------------------------------------------------------------------


def _leakage(leak_diameter, clearance, dp, mu, contact_length):
    """spec "Cylinder": qL = pi*D*c^3*dp/(12*mu*Lc), c = clearance/2 (clearance on diameter)."""
    c = clearance / 2.0
    return math.pi * leak_diameter * c ** 3 * dp / (12.0 * mu * contact_length)


def leakage_flow(params, clearance, dp):
    """Laminar annular-gap leakage (m^3/s) for a clearance on diameter (m) and dp = pA - pB (Pa)."""
    p = _merge(params)
    mu = p["density"] * p["kinematic_viscosity"]  # spec "Cylinder": mu = rho*nu
    return _leakage(p["leakage_diameter"], clearance, dp, mu, p["contact_length"])


def natural_frequency(params, x=0.0):
    """spec "What a correct plant shows": omega_h = sqrt(beta*A^2*(1/VA + 1/VB)/m), rad/s."""
    p = _merge(params)
    area = piston_area(p)
    va = area * (p["chamber_length"] + x) + p["dead_volume"]  # spec "Cylinder"
    vb = area * (p["chamber_length"] - x) + p["dead_volume"]  # spec "Cylinder"
    return math.sqrt(p["bulk_modulus"] * area ** 2 * (1.0 / va + 1.0 / vb) / p["mass"])


# ---------------------------------------------------------------------------
# Command (spec "Controller and sensors", paper Eq. 18)
# ---------------------------------------------------------------------------


def sine_command(t):
    """r(t) = 0.1*sin(t/(2*pi)) m (paper Eq. 18)."""
    return 0.1 * math.sin(t / (2.0 * math.pi))


# ---------------------------------------------------------------------------
# The plant's right-hand side
# ---------------------------------------------------------------------------


def _constants(params):
    """Everything the right-hand side needs, as a dict of floats (valve sized from the rating)."""
    p = _merge(params)
    amax, dh = valve_area(p)
    c = dict(p)
    c["amax"] = amax
    c["dh"] = dh
    c["area"] = math.pi / 4.0 * (p["piston_diameter"] ** 2 - p["rod_diameter"] ** 2)
    c["mu"] = p["density"] * p["kinematic_viscosity"]
    c["omega_v"] = 2.0 * math.pi * p["valve_natural_frequency"]
    # the fixed arguments of _edge_flow, gathered once
    c["edge_args"] = (amax, dh, p["flow_coefficient_max"], p["critical_flow_number"],
                      p["density"], p["kinematic_viscosity"])
    return c


def _valve_flows(c, xs, pa, pb):
    """spec "Servo valve": flows INTO chambers A and B through the four metering edges."""
    ps = c["supply_pressure"]
    pt = c["tank_pressure"]
    args = c["edge_args"]
    if xs >= 0.0:
        # xs >= 0: P->A and B->T open with area xs*Amax
        q_pa = _edge_flow(*args, xs, ps - pa)
        q_bt = _edge_flow(*args, xs, pb - pt)
        return q_pa, -q_bt
    # xs < 0: P->B and A->T open with area |xs|*Amax
    q_pb = _edge_flow(*args, -xs, ps - pb)
    q_at = _edge_flow(*args, -xs, pa - pt)
    return -q_at, q_pb


def _derivatives(c, state, current, stuck, direction):
    """Time derivatives of the six states for a held current and a held friction mode.

    state = (x, v, pA, pB, xs, vs).
    stuck:     v' = -v/tau                                       (spec "Load", Karnopp stuck)
    slipping:  v' = (Fh - Coulomb*direction)/m, Fh = (pA-pB)*A - b*v   (spec "Load")
    """
    x, v, pa, pb, xs, vs = state
    area = c["area"]

    # spec "Cylinder": chamber volumes
    va = area * (c["chamber_length"] + x) + c["dead_volume"]
    vb = area * (c["chamber_length"] - x) + c["dead_volume"]

    # spec "Servo valve": flows into the chambers
    qa, qb = _valve_flows(c, xs, pa, pb)

    # spec "Cylinder": internal leakage A -> B
    ql = _leakage(c["leakage_diameter"], c["clearance"], pa - pb, c["mu"], c["contact_length"])

    # spec "Cylinder": pressures
    beta = c["bulk_modulus"]
    dpa = beta / va * (qa - area * v - ql)
    dpb = beta / vb * (qb + area * v + ql)

    # spec "Load"
    if stuck:
        dv = -v / c["stick_time_constant"]
    else:
        fh = (pa - pb) * area - c["viscous_friction"] * v
        dv = (fh - c["coulomb_friction"] * direction) / c["mass"]
    dx = v

    # spec "Servo valve": spool xs'' = wv^2*(i/i_rated - xs) - 2*zeta*wv*xs'
    wv = c["omega_v"]
    dxs = vs
    dvs = wv * wv * (current / c["rated_current"] - xs) - 2.0 * c["valve_damping"] * wv * vs

    return (dx, dv, dpa, dpb, dxs, dvs)


def _friction_mode(c, state):
    """spec "Load": Karnopp mode decided once from the start-of-step state.

    Returns (stuck, direction).
    """
    x, v, pa, pb, xs, vs = state
    fh = (pa - pb) * c["area"] - c["viscous_friction"] * v
    if abs(v) < c["stick_velocity"] and abs(fh) <= c["stiction"]:
        return True, 0.0
    if abs(v) >= c["stick_velocity"]:
        return False, _sign(v)
    return False, _sign(fh)


def _controller(c, state, r):
    """spec "Controller and sensors": (y, F, i) from a state and a command value."""
    x, v, pa, pb, xs, vs = state
    y = c["sensor_gain"] * x + c["sensor_offset"]
    force = c["force_sensor_gain"] * (pa - pb) * c["area"]
    current = c["amplifier_gain"] * (r - y) - c["force_feedback_gain"] * force
    return y, force, current


def rk4_step(c, state, dt, current, stuck, direction):
    """One classic fourth-order Runge-Kutta step (spec "State") with held current and friction mode."""
    def f(s):
        return _derivatives(c, s, current, stuck, direction)

    k1 = f(state)
    k2 = f([s + 0.5 * dt * k for s, k in zip(state, k1)])
    k3 = f([s + 0.5 * dt * k for s, k in zip(state, k2)])
    k4 = f([s + dt * k for s, k in zip(state, k3)])
    return tuple(
        s + dt / 6.0 * (a + 2.0 * b + 2.0 * c_ + d) for s, a, b, c_, d in zip(state, k1, k2, k3, k4)
    )


def _clamp(c, state):
    """spec "Servo valve" / "Load": end stops after each step (clamp, zero outward velocity)."""
    x, v, pa, pb, xs, vs = state
    # spool end stop |xs| <= 1
    if xs >= 1.0:
        xs = 1.0
        if vs > 0.0:
            vs = 0.0
    elif xs <= -1.0:
        xs = -1.0
        if vs < 0.0:
            vs = 0.0
    # stroke end stop |x| <= limit
    limit = c["stroke_limit"]
    if x >= limit:
        x = limit
        if v > 0.0:
            v = 0.0
    elif x <= -limit:
        x = -limit
        if v < 0.0:
            v = 0.0
    return (x, v, pa, pb, xs, vs)


def rhs_continuous(t, state, params, command=sine_command):
    """Continuous right-hand side for scipy.integrate.solve_ivp.

    Same physics as the stepped plant, but the controller is evaluated at the
    given state and time, friction always slips with direction sign(v) (meant
    for coulomb_friction = stiction = 0), and no end stops are applied.
    ``params`` are overrides of DEFAULT_PARAMS (a full dict works too).
    """
    c = _constants(params)
    state = tuple(float(s) for s in state)
    _, _, current = _controller(c, state, command(t))
    direction = _sign(state[1])
    return list(_derivatives(c, state, current, False, direction))


# ---------------------------------------------------------------------------
# Simulation (spec "Time base" and "Faults")
# ---------------------------------------------------------------------------


def _fault_step(time, dt):
    """First global step n with n*dt >= time, i.e. (n-1)*dt < time <= n*dt in floating point."""
    n = int(math.ceil(time / dt))
    while (n - 1) * dt >= time:
        n -= 1
    while n * dt < time:
        n += 1
    return n


def simulate(faults=(), duration=20.0, dt=5e-5, sample_time=0.1, params=None,
             command=sine_command, start_time=0.0, initial_state=None):
    """Run the closed-loop plant and return the sampled signals.

    faults: list of (time, {param: value}); params: overrides of DEFAULT_PARAMS;
    initial_state: (x, v, pA, pB, xs, vs), default (0, 0, ps/2, ps/2, 0, 0).
    Returns dict of numpy arrays "t", "r", "y", "x", "force", "current" and
    "final_state" (the six states at the last recorded sample).
    """
    # spec "Time base": the step must divide the sample time
    steps_per_sample = int(round(sample_time / dt))
    if steps_per_sample < 1 or abs(steps_per_sample * dt - sample_time) > 1e-9 * sample_time:
        raise ValueError("dt=%r does not divide sample_time=%r" % (dt, sample_time))
    n_samples = int(round(duration / sample_time))
    if n_samples < 1:
        raise ValueError("duration gives no sample")

    current_params = _merge(params)

    # spec "Faults": each change applies at the first step whose start time is >= its time
    n0 = int(round(start_time / dt))
    schedule = []
    for index, (time, change) in enumerate(faults):
        for key in change:
            if key not in DEFAULT_PARAMS:
                raise KeyError("unknown plant parameter in fault: %r" % (key,))
        schedule.append((_fault_step(float(time), dt), index, dict(change)))
    schedule.sort(key=lambda item: (item[0], item[1]))
    pending = []
    for step, index, change in schedule:
        if step < n0:
            current_params.update({k: float(v) for k, v in change.items()})
        else:
            pending.append((step, change))

    c = _constants(current_params)

    if initial_state is None:
        half = c["supply_pressure"] / 2.0
        state = (0.0, 0.0, half, half, 0.0, 0.0)  # spec "State": initial values
    else:
        state = tuple(float(s) for s in initial_state)
        if len(state) != 6:
            raise ValueError("initial_state needs six values")

    rec_t, rec_r, rec_y, rec_x, rec_f, rec_i = [], [], [], [], [], []

    def record(k, s):
        t_k = start_time + k * sample_time
        r_k = command(t_k)
        y_k, f_k, i_k = _controller(c, s, r_k)
        rec_t.append(t_k)
        rec_r.append(r_k)
        rec_y.append(y_k)
        rec_x.append(s[0])
        rec_f.append(f_k)
        rec_i.append(i_k)

    total_steps = (n_samples - 1) * steps_per_sample
    pending_index = 0
    for m in range(total_steps):
        n = n0 + m
        # (1) a sample step records with the CURRENT params (before faults due now)
        if m % steps_per_sample == 0:
            record(m // steps_per_sample, state)
        # (2) apply faults due at this step (the valve is re-sized from the new params)
        changed = False
        while pending_index < len(pending) and pending[pending_index][0] <= n:
            current_params.update({k: float(v) for k, v in pending[pending_index][1].items()})
            pending_index += 1
            changed = True
        if changed:
            c = _constants(current_params)
        # (3) controller, sensors and friction mode once, at the start of the step
        t_n = n * dt
        _, _, current = _controller(c, state, command(t_n))
        stuck, direction = _friction_mode(c, state)
        # (4) one classic RK4 step of all six states
        state = rk4_step(c, state, dt, current, stuck, direction)
        # (5) end stops
        state = _clamp(c, state)

    # last sample, still with the params in force before any fault due at this step
    record(n_samples - 1, state)

    return {
        "t": np.array(rec_t),
        "r": np.array(rec_r),
        "y": np.array(rec_y),
        "x": np.array(rec_x),
        "force": np.array(rec_f),
        "current": np.array(rec_i),
        "final_state": tuple(state),
    }


if __name__ == "__main__":
    import time as _time

    amax, dh = valve_area(None)
    print("Amax = %.6e m^2, Dh = %.6e m" % (amax, dh))
    q = edge_flow(None, 1.0, 100e5)
    print("edge flow at xs=1, dp=100 bar: %.9f L/min (must be 75)" % (q * 60000.0))
    print("leakage at 10 bar, clearance 1 mm: %.6e m^3/s (spec ~1.925e-3)"
          % leakage_flow(None, 1e-3, 10e5))
    print("leakage at 10 bar, normal clearance 1e-5 mm: %.6e m^3/s"
          % leakage_flow(None, DEFAULT_PARAMS["clearance"], 10e5))
    print("omega_h at x=0: %.3f rad/s (%.3f Hz)"
          % (natural_frequency(None), natural_frequency(None) / (2.0 * math.pi)))
    wall = _time.perf_counter()
    out = simulate(SCENARIOS["normal"], duration=20.0)
    wall = _time.perf_counter() - wall
    err = np.abs(out["r"] - out["y"])
    print("normal 20 s run: peak |r - y| = %.4f mm at t = %.1f s (spec: ~2 mm over the full run)"
          % (1e3 * err.max(), out["t"][int(err.argmax())]))
    print("wall time of the 20 s run: %.2f s (%.3f s per simulated second at dt=5e-5)"
          % (wall, wall / 20.0))
