"""The assembled Jacobian and Hessian (solver.derivatives) agree with CasADi's automatic ones (build-only tier),
with and without a profile device's torques D in the NLP's parameter vector."""

import casadi as ca
import numpy as np
import pytest

from solver.conditions import conditions_for
from solver.derivatives import hessian_of_lagrangian, jacobian_of_constraints
from solver.dynamics import LAYOUT
from solver.guess import STARTS, guess
from solver.problem import build_problem
from solver.scenario import Scenario

N = 20
PROFILE = {
    "knee": {"points": [[0, 0], [20, 40], [60, 40], [100, 0]], "limit_Nm": 30},
    "hip": {"points": [[0, -10], [50, 60]], "limit_Nm": 50},
}


@pytest.fixture(scope="module")
def built():
    problem = build_problem(N)
    auto = ca.nlpsol("auto", "ipopt", problem.nlp, {"ipopt.print_level": 0, "print_time": False})
    return problem, auto


@pytest.fixture(scope="module", params=["plain", "profile", "random_device"])
def point(request, built):
    problem, auto = built
    profile = PROFILE if request.param == "profile" else None
    cond = conditions_for(Scenario(num_nodes=N, trunk_flexion_deg=20, assist_profile=profile), 0.004)
    rng = np.random.default_rng(3)
    x = guess(cond, STARTS["hold25"], 0.004) + 0.02 * rng.standard_normal(problem.views.size)
    lam_g = rng.standard_normal(problem.num_constraints)
    p = cond.nlp_params(0.004)
    if request.param == "random_device":  # D on every joint and node, not only where a profile can put it
        p = problem.params.pack(cond.params(0.004), 50.0 * rng.standard_normal((N + 1, 6)))
    assert p.size == LAYOUT.size + 6 * (N + 1)
    assert (np.abs(problem.params.split(p)[1]).max() > 0) == (request.param != "plain")
    return problem, auto, x, p, lam_g


def _dense(m):
    return np.asarray(ca.densify(m))


def test_constraint_jacobian_matches_automatic(point):
    built, auto, x, p, _ = point
    g_ref, j_ref = auto.get_function("nlp_jac_g")(x, p)
    g, j = jacobian_of_constraints(built.nlp, N)(x, p)
    assert np.allclose(_dense(g), _dense(g_ref), atol=1e-12)
    scale = np.abs(_dense(j_ref)).max()
    assert np.abs(_dense(j) - _dense(j_ref)).max() < 1e-10 * scale


def test_lagrangian_hessian_matches_automatic(point):
    built, auto, x, p, lam_g = point
    h_ref = _dense(ca.triu(auto.get_function("nlp_hess_l")(x, p, 0.7, lam_g)))
    h = _dense(hessian_of_lagrangian(N)(x, p, 0.7, lam_g))
    scale = np.abs(h_ref).max()
    assert np.abs(h - h_ref).max() < 1e-10 * scale
    # and the check can fail: another multiplier gives another Hessian
    other = _dense(hessian_of_lagrangian(N)(x, p, 0.7, lam_g * 1.01))
    assert np.abs(other - h_ref).max() > 1e-6 * scale


def test_the_device_torques_move_the_cost_gradient_but_not_g(built):
    """D enters the NLP (the cost counts the person's torque u - d) and only through the cost."""
    problem, auto = built
    cond = conditions_for(Scenario(num_nodes=N), 0.004)
    x = guess(cond, STARTS["hold25"], 0.004)
    rng = np.random.default_rng(5)
    p0 = cond.nlp_params(0.004)
    p1 = problem.params.pack(cond.params(0.004), 30.0 * rng.standard_normal((N + 1, 6)))
    grad = auto.get_function("nlp_grad_f")
    assert np.abs(np.asarray(grad(x, p1)[1]) - np.asarray(grad(x, p0)[1])).max() > 1e-3
    jac_g = auto.get_function("nlp_jac_g")
    assert np.array_equal(np.asarray(jac_g(x, p1)[0]), np.asarray(jac_g(x, p0)[0]))
    # the Hessian in the variables does not depend on D (the cost is quadratic in u - d)
    lam_g = rng.standard_normal(problem.num_constraints)
    hess = hessian_of_lagrangian(N)
    assert np.array_equal(_dense(hess(x, p1, 0.7, lam_g)), _dense(hess(x, p0, 0.7, lam_g)))
