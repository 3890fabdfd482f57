"""The assembled Jacobian and Hessian of the two-phase NLP (solver.phased_derivatives) agree with CasADi's
automatic ones (build-only tier), with and without device torques D in the NLP's parameter vector, at points
where the two phases have different steps."""

import casadi as ca
import numpy as np
import pytest

from solver.conditions import conditions_for
from solver.dynamics import LAYOUT
from solver.phased import build_phased
from solver.phased_derivatives import hessian_of_lagrangian, jacobian_of_constraints
from solver.scenario import Scenario
from solver.solve import initial

N, N1 = 20, 8


@pytest.fixture(scope="module")
def built():
    problem = build_phased(N, N1)
    auto = ca.nlpsol("auto", "ipopt", problem.nlp, {"ipopt.print_level": 0, "print_time": False})
    return problem, auto


@pytest.fixture(scope="module", params=["plain", "random_device"])
def point(request, built):
    problem, auto = built
    cond = conditions_for(Scenario(num_nodes=N, trunk_flexion_deg=20), 0.0005)
    rng = np.random.default_rng(3)
    x = initial(cond, problem, 0.3) + 0.02 * rng.standard_normal(problem.views.size)
    lam_g = rng.standard_normal(problem.rows.size)
    p = cond.nlp_params(0.0005)
    if request.param == "random_device":  # D on every joint and node
        p = problem.params.pack(cond.params(0.0005), 50.0 * rng.standard_normal((N + 1, 6)))
    assert p.size == LAYOUT.size + 6 * (N + 1)
    _, _, eta = problem.views.split(x)
    assert abs(eta[0] - eta[N1]) > 0.1  # the two phases' steps differ
    return problem, auto, x, p, lam_g


def _dense(m):
    return np.asarray(ca.densify(m))


def test_constraint_jacobian_matches_automatic(point):
    built, auto, x, p, _ = point
    g_ref, j_ref = auto.get_function("nlp_jac_g")(x, p)
    g, j = jacobian_of_constraints(built)(x, p)
    assert np.allclose(_dense(g), _dense(g_ref), atol=1e-12)
    scale = np.abs(_dense(j_ref)).max()
    assert np.abs(_dense(j) - _dense(j_ref)).max() < 1e-10 * scale


def test_lagrangian_hessian_matches_automatic(point):
    built, auto, x, p, lam_g = point
    h_ref = _dense(ca.triu(auto.get_function("nlp_hess_l")(x, p, 0.7, lam_g)))
    h = _dense(hessian_of_lagrangian(built)(x, p, 0.7, lam_g))
    scale = np.abs(h_ref).max()
    assert np.abs(h - h_ref).max() < 1e-10 * scale
    # and the check can fail: another multiplier gives another Hessian
    other = _dense(hessian_of_lagrangian(built)(x, p, 0.7, lam_g * 1.01))
    assert np.abs(other - h_ref).max() > 1e-6 * scale


def test_the_steps_rows_hold_the_duration(built):
    """N1 eta_0 + N2 eta_N1 = N: the two phases fill the movement, whatever the seat-off."""
    problem, _ = built
    cond = conditions_for(Scenario(num_nodes=N), 0.0005)
    for hold in (0.2, 0.5):
        x = initial(cond, problem, hold)
        times = problem.views.times(x, 1.8)
        assert times[-1] == pytest.approx(1.8)
        assert problem.views.seat_off_s(x, 1.8) == pytest.approx(hold * 1.8)
        g = np.asarray(
            ca.Function("g", [problem.nlp["x"], problem.nlp["p"]], [problem.nlp["g"]])(
                x, cond.nlp_params(0.0005)
            )
        ).ravel()
        steps = slice(problem.rows.first_strength_row - problem.rows.num_step_rows, problem.rows.first_strength_row)
        assert np.abs(g[steps]).max() < 1e-12
