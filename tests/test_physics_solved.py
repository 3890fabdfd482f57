"""Physics checks on solved scenarios (slow tier): DEL residual, statics at the ends, inverse dynamics,
the paper's trends, grid convergence and reproducibility."""

import copy

import numpy as np
import pytest

from solver.body import GRAVITY_M_S2, JOINTS, LINKS, N_LINKS, Body
from solver.conditions import EXTENSOR_SIGN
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
    # and the check can fail: a perturbed torque history breaks the DEL (on a copy: the fixture is shared)
    perturbed = copy.copy(sol)
    perturbed.control_Nm = sol.control_Nm.copy()
    perturbed.control_Nm[40, 1] += 1.0
    assert perturbed.dynamics_residual() > 0.1
    assert sol.dynamics_residual() < 1e-4


def test_start_and_end_are_static_equilibria(solved):
    sol = solved()
    zero = np.zeros(6)
    for k in (0, -1):
        seat = np.asarray(F["seat_force"](sol.link_angle_rad[k], zero, sol.params)).ravel()
        statics = joint_torques(sol.body, sol.link_angle_rad[k], zero, zero, seat_force=seat)
        assert np.allclose(sol.control_Nm[k], statics, atol=1e-6)
    # the Legendre conditions: zero momentum at both ends, so the first and last steps are small (O(h^2))
    largest_step = np.abs(np.diff(sol.link_angle_rad, axis=0)).max()
    assert np.abs(sol.link_angle_rad[1] - sol.link_angle_rad[0]).max() < 0.1 * largest_step
    assert np.abs(sol.link_angle_rad[-1] - sol.link_angle_rad[-2]).max() < 0.1 * largest_step


def _exported(result):
    """Kinematics, forces and torques as a client reads them from the result (SI units, the model's u sign)."""
    q = np.radians(np.array([result["link_angle_deg"][lk] for lk in LINKS]).T)
    u = np.array([result["torque_Nm"][j] for j in JOINTS]).T * EXTENSOR_SIGN
    seat = np.array([result["seat_force_N"]["x"], result["seat_force_N"]["y"]]).T
    grf = np.array([result["grf_N"]["x"], result["grf_N"]["y"]]).T
    return q, u, seat, grf, np.asarray(result["time_s"])


def _rates(q, t):
    """First and second derivatives at the inner nodes of a grid whose steps may differ (the two phases'): the
    three-point differences, second-order where the steps are equal."""
    h = np.diff(t)
    slope = np.diff(q, axis=0) / h[:, None]
    qd = (slope[1:] * h[:-1, None] + slope[:-1] * h[1:, None]) / (h[:-1, None] + h[1:, None])
    qdd = 2 * (slope[1:] - slope[:-1]) / (h[:-1, None] + h[1:, None])
    return qd, qdd


def ground_reaction(
    body: Body, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, seat_force: np.ndarray
) -> np.ndarray:
    """Force of the ground on the chain at the ankle plus the feet's weight, N: Newton's law over the links'
    centres of mass, independent of the solver's GRF (kept here, the one place that uses it)."""
    e = np.stack([np.sin(q), np.cos(q)], axis=1)
    e_perp = np.stack([np.cos(q), -np.sin(q)], axis=1)
    acc_joint = np.zeros(2)
    total = np.zeros(2)
    for i in range(N_LINKS):
        tangential = qdd[i] * e_perp[i] - qd[i] ** 2 * e[i]
        total += body.mass_kg[i] * (acc_joint + body.com_m[i] * tangential)
        acc_joint = acc_joint + body.length_m[i] * tangential
    weight = np.array([0.0, GRAVITY_M_S2])
    return total + body.total_mass_kg * weight - np.asarray(seat_force)


def _id_error(sol):
    """RMS difference between Newton-Euler torques (and ground force) from the exported kinematics and seat force
    and the exported torques (and ground force): an independent inverse dynamics of what a client receives."""
    q, u, seat, grf, t = _exported(sol.to_dict())
    qd, qdd = _rates(q, t)
    torque_errs, force_errs = [], []
    for k in range(1, len(q) - 1):
        torque_errs.append(joint_torques(sol.body, q[k], qd[k - 1], qdd[k - 1], seat_force=seat[k]) - u[k])
        force_errs.append(ground_reaction(sol.body, q[k], qd[k - 1], qdd[k - 1], seat[k]) - grf[k])
    return float(np.sqrt(np.mean(np.square(torque_errs)))), float(np.abs(force_errs).max())


def test_inverse_dynamics_from_the_exported_forces_agree_and_converge_at_second_order(solved):
    (coarse, coarse_grf), (fine, fine_grf) = _id_error(solved(num_nodes=50)), _id_error(solved(num_nodes=100))
    peak = np.abs(solved(num_nodes=100).control_Nm).max()
    assert fine < 0.02 * peak
    ratio = coarse / fine
    assert 2.5 < ratio < 6.5, (coarse, fine, ratio)
    # the exported ground force is the momentum balance of the exported motion and seat force: Newton-Euler's
    # (from central differences of the angles) and the export's (of the centres of mass) agree to O(h^2)
    assert fine_grf < 1e-3 * solved().body.weight_N
    assert 2.5 < coarse_grf / fine_grf < 6.5, (coarse_grf, fine_grf)


# The paper's trends (a)-(d) hold on its own formulation and on the default physical model (bench/VALIDATION.md).
VARIANTS = pytest.mark.parametrize("variant", ["paper", "physical"])


def _peak(sol, joint):
    return sol.to_dict()["peaks"]["joints"][joint]["peak_abs_torque_Nm"]


def _grf(sol):
    return sol.to_dict()["peaks"]["grf_vertical_max_N"]


@VARIANTS
def test_shorter_duration_raises_peak_torques_and_grf(solved, variant):
    fast, slow = solved(duration_s=1.0, model_variant=variant), solved(duration_s=1.8, model_variant=variant)
    for joint in ("knee", "hip"):
        assert _peak(fast, joint) > _peak(slow, joint)
    assert _grf(fast) > _grf(slow)


@VARIANTS
def test_weaker_knee_lowers_knee_torque_raises_hip_torque_and_trunk_flexion(solved, variant):
    normal, weak = solved(model_variant=variant), solved(knee_effort_weight=5, model_variant=variant)
    assert _peak(weak, "knee") < 0.8 * _peak(normal, "knee")
    assert _peak(weak, "hip") > _peak(normal, "hip")
    assert (
        weak.to_dict()["peaks"]["trunk_flexion_max_deg"] > normal.to_dict()["peaks"]["trunk_flexion_max_deg"]
    )


@VARIANTS
def test_lower_seat_raises_peak_grf_and_range_of_motion(solved, variant):
    # the physical variant from 90 %: below it the default person's strength binds and a strength-limited rise
    # pushes less on the floor (bench/VALIDATION.md)
    low, high = (
        solved(seat_height_pct=80 if variant == "paper" else 90, model_variant=variant),
        solved(seat_height_pct=120, model_variant=variant),
    )
    assert _grf(low) > _grf(high)
    rom = lambda s, j: s.to_dict()["peaks"]["joints"][j]["range_of_motion_deg"]  # noqa: E731
    for joint in ("knee", "hip"):
        assert rom(low, joint) > rom(high, joint)


@VARIANTS
def test_flexed_trunk_leaves_the_seat_earlier(solved, variant):
    upright, flexed = solved(model_variant=variant), solved(trunk_flexion_deg=30, model_variant=variant)
    assert flexed.phases().seat_off.pct < upright.phases().seat_off.pct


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
