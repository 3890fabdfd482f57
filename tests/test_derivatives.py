"""The assembled Jacobian and Hessian (solver.derivatives) agree with CasADi's automatic ones (build-only tier)."""

import casadi as ca
import numpy as np
import pytest

from solver.conditions import conditions_for
from solver.derivatives import hessian_of_lagrangian, jacobian_of_constraints
from solver.guess import STARTS, guess
from solver.problem import build_problem
from solver.scenario import Scenario

N = 20


@pytest.fixture(scope="module")
def point():
    built = build_problem(N)
    auto = ca.nlpsol("auto", "ipopt", built.nlp, {"ipopt.print_level": 0, "print_time": False})
    cond = conditions_for(Scenario(num_nodes=N, trunk_flexion_deg=20), 0.004)
    rng = np.random.default_rng(3)
    x = guess(cond, STARTS["hold25"], 0.004) + 0.02 * rng.standard_normal(built.views.size)
    lam_g = rng.standard_normal(built.num_constraints)
    return built, auto, x, cond.params(0.004), lam_g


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
