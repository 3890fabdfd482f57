"""Physics checks that need no optimization: inverse dynamics, statics, and the integrator's energy behaviour."""

import casadi as ca
import numpy as np
import pytest

from solver.body import de_leva_body, foot_for_height, paper_body
from solver.conditions import conditions_for, static_torques, variant_params
from solver.dynamics import (
    LAYOUT,
    SEAT_ALPHA_PER_M,
    SEAT_BETA_NS_M,
    body_params,
    continuous_functions,
    discrete_lagrangian,
)
from solver.inverse_dynamics import joint_torques
from solver.person import strength_params
from solver.scenario import Scenario

F = continuous_functions()


def _params(body, gravity=9.81, seat_on=0.0, damping=None):
    bp = body_params(body)
    bp["gravity"] = gravity
    if damping is not None:
        bp["damping"] = damping
    return LAYOUT.pack(
        **bp,
        h=0.018,
        y_seat=0.0,
        x_anchor=0.0,
        eps=0.004,
        seat_on=seat_on,
        alpha=np.ones(6),
        w_rate=0.01,
        cost_scale=1.0,
        seat_alpha=SEAT_ALPHA_PER_M,
        seat_beta=SEAT_BETA_NS_M,
        strength=strength_params(Scenario()),
        person_share=np.ones(6),
        **variant_params(Scenario(), body, foot_for_height(1.75)),
    )


@pytest.mark.parametrize("body", [paper_body(), de_leva_body(80.0, 1.8)], ids=["paper", "de_leva"])
def test_newton_euler_reproduces_the_lagrangian_dynamics(body):
    rng = np.random.default_rng(0)
    p = _params(body)
    for _ in range(20):
        q = rng.uniform(-1.5, 1.5, 6)
        v = rng.uniform(-3, 3, 6)
        u = rng.uniform(-200, 200, 6)
        mass = np.asarray(F["mass_matrix"](q, p))
        rhs = np.asarray(F["generalized_forces"](q, v, u, p)).ravel() - np.asarray(F["bias"](q, v, p)).ravel()
        qdd = np.linalg.solve(mass, rhs)
        assert np.allclose(joint_torques(body, q, v, qdd), u, atol=1e-8, rtol=1e-10)


def test_newton_euler_detects_a_wrong_torque():
    body = paper_body()
    p = _params(body)
    q, v, u = np.full(6, 0.2), np.zeros(6), np.full(6, 10.0)
    mass = np.asarray(F["mass_matrix"](q, p))
    rhs = np.asarray(F["generalized_forces"](q, v, u, p)).ravel() - np.asarray(F["bias"](q, v, p)).ravel()
    qdd = np.linalg.solve(mass, rhs)
    assert not np.allclose(joint_torques(body, q, v, qdd), u + np.eye(6)[2], atol=1e-3)


@pytest.mark.parametrize("kw", [{}, {"trunk_flexion_deg": 30, "seat_height_pct": 80}, {"body_mass_kg": 90}])
def test_seated_start_is_static_equilibrium_by_newton_euler(kw):
    scenario = Scenario(**kw)
    cond = conditions_for(scenario, 0.0005)
    p = cond.params(0.0005)
    seat = np.asarray(F["seat_force"](cond.q_start, np.zeros(6), p)).ravel()
    zero = np.zeros(6)
    u_rnea = joint_torques(cond.body, cond.q_start, zero, zero, seat_force=seat)
    assert np.allclose(static_torques(cond.q_start, p), u_rnea, atol=1e-6)
    assert abs(u_rnea[1]) < 1e-6  # the seat is placed so that the knee is relaxed
    assert seat[1] > 0.3 * cond.body.weight_N  # the seat carries most of the trunk and thighs


def _free_swing_functions(body):
    """A DEL step (Newton) and an RK4 step for the chain with gravity reversed: no torque, damping or seat."""
    p = _params(body, gravity=-9.81, seat_on=0.0, damping=np.zeros(6))
    q0, q1, q2 = (ca.SX.sym(n, 6) for n in ("q0", "q1", "q2"))
    psym = ca.SX.sym("p", LAYOUT.size)
    ld_a = discrete_lagrangian(q0, q1, psym)
    ld_b = discrete_lagrangian(q1, q2, psym)
    residual = ca.gradient(ld_a, q1) + ca.gradient(ld_b, q1)
    res_fn = ca.Function("res", [q2, q0, q1, psym], [residual])
    step = ca.rootfinder("del_step", "newton", res_fn, {"abstol": 1e-12})
    qs, vs = ca.SX.sym("q", 6), ca.SX.sym("v", 6)
    acc = ca.solve(
        F["mass_matrix"](qs, psym),
        F["generalized_forces"](qs, vs, ca.DM.zeros(6), psym) - F["bias"](qs, vs, psym),
    )
    acc_fn = ca.Function("acc", [qs, vs, psym], [acc])
    return p, step, acc_fn


def test_del_energy_is_bounded_while_rk4_drifts():
    body = paper_body()
    p, step, acc = _free_swing_functions(body)
    h, steps = 1.8 / 100, 10_000  # the optimization's step at the default scenario
    energy = F["energy"]
    q_init = np.array([0.3, -0.2, 0.25, 0.25, 0.25, 0.25])
    e0 = float(energy(q_init, np.zeros(6), p))
    e_rest = float(energy(np.zeros(6), np.zeros(6), p))
    scale = e0 - e_rest
    assert scale > 1.0  # a real displacement
    # DEL: q_(k+1) from q_(k-1), q_k; energy at each interval's midpoint
    prev, cur = q_init.copy(), q_init.copy()  # starts at rest (first step with q_(-1) = q_0)
    errors = []
    for _ in range(steps):
        nxt = np.asarray(step(cur, prev, cur, p)).ravel()
        e = float(energy(0.5 * (cur + nxt), (nxt - cur) / h, p))
        errors.append((e - e0) / scale)
        prev, cur = cur, nxt
    errors = np.array(errors)
    assert np.all(np.isfinite(errors))
    assert np.abs(errors).max() < 0.05, np.abs(errors).max()
    drift = abs(errors[-1000:].mean() - errors[:1000].mean())
    assert drift < 0.01, drift
    # RK4 with the same step: the trunk's stiff mode (about 360 rad/s) makes it blow up or drift
    q, v = q_init.copy(), np.zeros(6)
    rk4_error = 0.0
    for _ in range(steps):
        k1v = np.asarray(acc(q, v, p)).ravel()
        k1q = v
        k2v = np.asarray(acc(q + 0.5 * h * k1q, v + 0.5 * h * k1v, p)).ravel()
        k2q = v + 0.5 * h * k1v
        k3v = np.asarray(acc(q + 0.5 * h * k2q, v + 0.5 * h * k2v, p)).ravel()
        k3q = v + 0.5 * h * k2v
        k4v = np.asarray(acc(q + h * k3q, v + h * k3v, p)).ravel()
        k4q = v + h * k3v
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if not np.all(np.isfinite(q)) or np.abs(v).max() > 1e6:
            rk4_error = np.inf
            break
        rk4_error = max(rk4_error, abs(float(energy(q, v, p)) - e0) / scale)
    assert rk4_error > 10 * np.abs(errors).max()
    assert rk4_error > 0.2
