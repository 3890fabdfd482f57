"""Physics checks on solved scenarios (slow tier): DEL residual, statics at the ends, inverse dynamics,
the paper's trends, grid convergence and reproducibility."""

import numpy as np
import pytest

from solver.dynamics import continuous_functions
from solver.inverse_dynamics import joint_torques

pytestmark = pytest.mark.slow
F = continuous_functions()


def test_discrete_euler_lagrange_residual_is_at_solver_tolerance(solved):
    sol = solved()
    d = sol.to_dict()
    assert d["solver"]["success"]
    # IPOPT's tol is 1e-6 on residuals scaled by h * 100 N m; in N m that is about 1e-4 at most
    assert sol.dynamics_residual() < 1e-4
    # and the check can fail: a perturbed torque history breaks the DEL
    sol.u[40, 1] += 1.0
    assert sol.dynamics_residual() > 0.1
    sol.u[40, 1] -= 1.0


def test_start_and_end_are_static_equilibria(solved):
    sol = solved()
    zero = np.zeros(6)
    for k in (0, -1):
        seat = np.asarray(F["seat_force"](sol.q[k], zero, sol.p)).ravel()
        statics = joint_torques(sol.body, sol.q[k], zero, zero, seat_force=seat)
        assert np.allclose(sol.u[k], statics, atol=1e-6)
    # the Legendre conditions: zero momentum at both ends, so the first and last steps are small (O(h^2))
    largest_step = np.abs(np.diff(sol.q, axis=0)).max()
    assert np.abs(sol.q[1] - sol.q[0]).max() < 0.1 * largest_step
    assert np.abs(sol.q[-1] - sol.q[-2]).max() < 0.1 * largest_step


def _id_error(sol):
    """RMS difference between Newton-Euler torques on the solver's trajectory and the solver's own torques."""
    h, q = sol.h, sol.q
    qd = (q[2:] - q[:-2]) / (2 * h)
    qdd = (q[2:] - 2 * q[1:-1] + q[:-2]) / h**2
    errs = []
    for k in range(1, len(q) - 1):
        seat = np.asarray(F["seat_force"](q[k], qd[k - 1], sol.p)).ravel()
        errs.append(joint_torques(sol.body, q[k], qd[k - 1], qdd[k - 1], seat_force=seat) - sol.u[k])
    return float(np.sqrt(np.mean(np.square(errs))))


def test_inverse_dynamics_agree_and_converge_at_second_order(solved):
    coarse = _id_error(solved(num_nodes=50))
    fine = _id_error(solved(num_nodes=100))
    peak = np.abs(solved(num_nodes=100).u).max()
    assert fine < 0.02 * peak
    ratio = coarse / fine
    assert 2.5 < ratio < 6.5, (coarse, fine, ratio)


def _peak(sol, joint):
    return sol.to_dict()["peaks"]["joints"][joint]["peak_abs_torque_Nm"]


def _grf(sol):
    return sol.to_dict()["peaks"]["grf_vertical_max_N"]


def test_shorter_duration_raises_peak_torques_and_grf(solved):
    fast, slow = solved(duration_s=1.0), solved(duration_s=1.8)
    for joint in ("knee", "hip"):
        assert _peak(fast, joint) > _peak(slow, joint)
    assert _grf(fast) > _grf(slow)


def test_weaker_knee_lowers_knee_torque_raises_hip_torque_and_trunk_flexion(solved):
    normal, weak = solved(), solved(knee_effort_weight=5)
    assert _peak(weak, "knee") < 0.8 * _peak(normal, "knee")
    assert _peak(weak, "hip") > _peak(normal, "hip")
    assert (
        weak.to_dict()["peaks"]["trunk_flexion_max_deg"] > normal.to_dict()["peaks"]["trunk_flexion_max_deg"]
    )


def test_lower_seat_raises_peak_grf_and_range_of_motion(solved):
    low, high = solved(seat_height_pct=80), solved(seat_height_pct=120)
    assert _grf(low) > _grf(high)
    rom = lambda s, j: s.to_dict()["peaks"]["joints"][j]["range_of_motion_deg"]  # noqa: E731
    for joint in ("knee", "hip"):
        assert rom(low, joint) > rom(high, joint)


def test_flexed_trunk_leaves_the_seat_earlier(solved):
    upright, flexed = solved(), solved(trunk_flexion_deg=30)
    assert flexed.phases()["seat_off"]["pct"] < upright.phases()["seat_off"]["pct"]


def test_grid_convergence(solved):
    sols = {n: solved(num_nodes=n).to_dict() for n in (50, 100, 200)}
    j = {n: s["solver"]["objective"] for n, s in sols.items()}
    assert abs(j[200] - j[100]) / j[200] < 0.01
    for joint in ("ankle", "knee", "hip"):
        pk = {n: s["peaks"]["joints"][joint]["peak_abs_torque_Nm"] for n, s in sols.items()}
        assert abs(pk[200] - pk[100]) / pk[200] < 0.01, (joint, pk)


def test_grid_convergence_is_monotone(solved):
    j = {n: solved(num_nodes=n).to_dict()["solver"]["objective"] for n in (50, 100, 200)}
    assert abs(j[100] - j[50]) > abs(j[200] - j[100])


def test_same_scenario_same_numbers():
    from solver.api import solve
    from solver.scenario import Scenario

    a = solve(Scenario(duration_s=1.3, num_nodes=50)).to_dict()
    b = solve(Scenario(duration_s=1.3, num_nodes=50)).to_dict()
    for key in ("torque_Nm", "angle_deg", "grf_N", "com_m"):
        assert a[key] == b[key]
    assert a["solver"]["objective"] == b["solver"]["objective"]
