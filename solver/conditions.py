"""Boundary conditions, bounds and parameter values of one scenario (numbers, no symbols).

| symbol      | meaning                                                            | unit    |
|-------------|--------------------------------------------------------------------|---------|
| r_start     | seated pose: shank vertical, thigh from seat height, trunk flexed  | rad     |
| r_end       | standing pose: every link vertical                                 | rad     |
| u_start/end | joint torques of static equilibrium in those poses                 | N m     |
| y_seat      | seat surface height, placed so the seated start needs no knee torque | m     |
| pen_0       | seat penetration of the seated start                               | m       |
| d_k         | a profile device's torque at node k, in the sign of u (0 elsewhere) | N m    |
| a_i         | a share device's share of joint i's torque                         | 1       |

The person's torque is u - d (profile) or (1 - a) u (share); the bounds of a plausible adult hold for it.
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from solver.body import FLOOR_FRICTION, JOINTS, N_LINKS, SEAT_FRICTION, Body, Foot, body_for, foot_for
from solver.dynamics import LAYOUT, SEAT_ALPHA_PER_M, SEAT_BETA_NS_M, body_params, continuous_functions
from solver.person import extremes_Nm, strength_params
from solver.problem import ABS_TO_ANAT, ANAT_TO_ABS, U_SCALE_NM, ParameterViews, VariableViews
from solver.scenario import Scenario
from solver.settings import SETTINGS

DEG = np.pi / 180.0

# The paper variant keeps the paper-era constant bounds (both legs summed, N m, lower = the negative sense of u):
# orders of magnitude of published isometric maxima of young adults (Anderson et al. 2007; trunk: McGill 1997), our
# reading of the paper's "bounds of a plausible adult". Its strength is these at any angle and speed (no strength
# rows), so that it keeps reproducing the paper's trends; the physical variant's is the norm's (solver/person.py).
PAPER_TORQUE_LOWER_NM = np.array([-300.0, -200.0, -400.0, -300.0, -300.0, -60.0])
PAPER_TORQUE_UPPER_NM = np.array([100.0, 400.0, 200.0, 300.0, 300.0, 60.0])
KNEE = JOINTS.index("knee")
HIP = JOINTS.index("hip")
# u -> extensor-positive torque, per joint (ankle: plantarflexion positive = -u1; knee extension = +u2; hip,
# trunk and neck extension = -u): the results' convention, and that of a profile's torque_Nm.
EXTENSOR_SIGN = np.array([-1.0, 1.0, -1.0, -1.0, -1.0, -1.0])

# Anatomical angle bounds, deg: dorsiflexion, knee, hip, lumbar, thoracic, neck flexion (our reading of
# normal ranges of motion, e.g. AAOS; the trunk ranges split the lumbar and thoracic shares).
ANGLE_LOWER_DEG = np.array([-30.0, -5.0, -20.0, -30.0, -25.0, -60.0])
ANGLE_UPPER_DEG = np.array([45.0, 150.0, 140.0, 60.0, 45.0, 60.0])

WEIGHT_TORQUE_RATE_S2 = SETTINGS.torque_rate_weight_s2
COST_SCALE = 1.0e4  # J is of order (100 N m)^2 s


@cache
def point_functions() -> dict[str, ca.Function]:
    """The named point-wise functions (solver.dynamics), built once per process and shared (25 ms a build)."""
    return continuous_functions()


@dataclass
class Conditions:
    scenario: Scenario
    body: Body
    q_start: np.ndarray
    q_end: np.ndarray
    u_start: np.ndarray
    u_end: np.ndarray
    y_seat: float
    x_anchor: float
    penetration_start_m: float
    lbx: np.ndarray
    ubx: np.ndarray
    # model constants that sensitivity studies vary (defaults: the model's own values)
    seat_alpha: float = SEAT_ALPHA_PER_M
    seat_beta: float = SEAT_BETA_NS_M
    rate_weight: float = WEIGHT_TORQUE_RATE_S2
    knee_weight: float | None = None  # None: the scenario's knee_effort_weight
    foot: Foot | None = None  # None: the scenario's (foot_for)
    # each node's time, % of the movement, where a profile device is sampled (None: a uniform grid); the
    # two-phase grid's nodes move with the seat-off (solver/solve.py samples the profile at its optimum's)
    node_pct: np.ndarray | None = None

    def at_node_pct(self, pct: np.ndarray) -> Conditions:
        """The same conditions with a profile device sampled at these node times (bounds moved with it)."""
        lbx, ubx = _bounds(self.scenario, self.q_start, self.q_end, self.u_start, self.u_end, pct)
        return dataclasses.replace(self, lbx=lbx, ubx=ubx, node_pct=np.asarray(pct, dtype=float))

    @property
    def base_of_support(self) -> Foot:
        return self.foot or foot_for(self.scenario)

    def params(self, eps: float, seat_on: float = 1.0) -> np.ndarray:
        s = self.scenario
        alpha = np.ones(N_LINKS)
        alpha[KNEE] = s.knee_effort_weight if self.knee_weight is None else self.knee_weight
        # The cost counts the person's effort: a device supplying share a of a joint's torque leaves (1-a) u.
        alpha = alpha * (1.0 - assist_shares(s)) ** 2
        return LAYOUT.pack(
            **body_params(self.body),
            h=s.duration_s / s.num_nodes,
            y_seat=self.y_seat,
            x_anchor=self.x_anchor,
            eps=eps,
            seat_on=seat_on,
            alpha=alpha,
            w_rate=self.rate_weight,
            cost_scale=COST_SCALE,
            seat_alpha=self.seat_alpha,
            seat_beta=self.seat_beta,
            strength=strength_params(s),
            person_share=1.0 - assist_shares(s),
            **variant_params(s, self.body, self.base_of_support),
        )

    def device(self) -> np.ndarray:
        """d: a profile device's torque per node, (N+1, 6), N m in the sign of u (zeros without a device)."""
        return device_torques(self.scenario, self.node_pct)

    def nlp_params(self, eps: float, seat_on: float = 1.0) -> np.ndarray:
        """The NLP's parameter vector, [LAYOUT params; vec(D)]. Point-wise functions take `params` alone."""
        return ParameterViews(self.scenario.num_nodes).pack(self.params(eps, seat_on), self.device())


def variant_params(scenario: Scenario, body: Body, foot: Foot) -> dict[str, float]:
    """The model variant's parameters: the seat's horizontal force law, friction and the foot."""
    return {
        "seat_paper": 0.0 if scenario.balanced else 1.0,
        "mu_seat": SEAT_FRICTION,
        "mu_floor": FLOOR_FRICTION,
        "heel_x": foot.heel_x_m,
        "toe_x": foot.toe_x_m,
        "ankle_h": foot.ankle_height_m,
        "feet_mass": body.feet_mass_kg,
        "feet_com_x": foot.com_x_m,
    }


def start_pose(scenario: Scenario, body: Body) -> np.ndarray:
    """Absolute angles: the shank at shank_angle_deg, the hip at seat_height_pct of the (standing) knee height,
    the shank's length, so that moving the feet keeps the chair's height; trunk links at trunk_flexion_deg."""
    shank, thigh = body.length_m[0], body.length_m[1]
    theta_shank = scenario.shank_angle * DEG
    cos_thigh = (scenario.seat_height_pct / 100.0 - np.cos(theta_shank)) * shank / thigh
    theta_thigh = -np.arccos(np.clip(cos_thigh, -1.0, 1.0))  # the hip is behind the knee: tilted backward
    trunk = scenario.trunk_flexion_deg * DEG
    return np.array([theta_shank, theta_thigh, trunk, trunk, trunk, trunk])


def _hip(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    joints, _ = point_functions()["points"](q, p)
    return np.asarray(joints)[:, 2]


def static_torques(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """u with B u + Q_seat(q, 0) = dV/dq: the torques that hold pose q still."""
    f = point_functions()
    zero = np.zeros(N_LINKS)
    dv = np.asarray(f["potential_gradient"](q, p)).ravel()
    q_passive = np.asarray(f["generalized_forces"](q, zero, zero, p)).ravel()  # seat only, at rest
    rhs = dv - q_passive
    # B is upper bidiagonal (Q_i = u_i - u_(i+1)): back-substitute from the neck down.
    u = np.zeros(N_LINKS)
    acc = 0.0
    for i in reversed(range(N_LINKS)):
        acc += rhs[i]
        u[i] = acc
    return u


def _place_seat(q0: np.ndarray, base: np.ndarray) -> tuple[float, float]:
    """Seat height such that the seated start needs no knee torque (the thighs rest on the seat)."""
    hip_y = _hip(q0, base)[1]
    p = base.copy()

    def knee_torque(pen: float) -> float:
        p[LAYOUT.slices["y_seat"]] = hip_y + pen
        return float(static_torques(q0, p)[KNEE])

    # The knee torque falls as the seat pushes harder (deeper penetration): bisect for zero.
    lo, hi = 0.0, 0.02
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if knee_torque(mid) < 0:
            hi = mid
        else:
            lo = mid
    pen = 0.5 * (lo + hi)
    return hip_y + pen, pen


_SHARED: OrderedDict[tuple[str, float], Conditions] = OrderedDict()
_SHARED_MAX = 32


def shared_conditions(scenario: Scenario, eps: float) -> Conditions:
    """conditions_for(scenario, eps), built once per scenario (all its fields, the grid's too) and width, and
    shared: read it, never change it. A solve builds the same conditions for each of its searches, and the seat
    placement's bisection cost 12 ms a time (a fifth of the default's solve, ten times over)."""
    key = (scenario.model_dump_json(), eps)
    if key in _SHARED:
        _SHARED.move_to_end(key)
        return _SHARED[key]
    cond = _SHARED[key] = conditions_for(scenario, eps)
    for array in (cond.q_start, cond.q_end, cond.u_start, cond.u_end, cond.lbx, cond.ubx):
        array.flags.writeable = False  # shared between searches: a change would leak into the next one
    if len(_SHARED) > _SHARED_MAX:
        _SHARED.popitem(last=False)
    return cond


def conditions_for(scenario: Scenario, eps: float, body: Body | None = None, **model: float) -> Conditions:
    """Start, end, seat placement and bounds; `body` and `model` (seat_alpha, seat_beta, rate_weight,
    knee_weight) override the scenario's own values, for sensitivity studies."""
    body = body or body_for(scenario)
    q_start = start_pose(scenario, body)
    q_end = np.zeros(N_LINKS)
    base = _params_without_seat(scenario, body, eps, model)
    base[LAYOUT.slices["x_anchor"]] = _hip(q_start, base)[0]
    y_seat, pen0 = _place_seat(q_start, base)
    base[LAYOUT.slices["y_seat"]] = y_seat
    u_start = static_torques(q_start, base)
    u_end = static_torques(q_end, base)
    lbx, ubx = _bounds(scenario, q_start, q_end, u_start, u_end)
    return Conditions(
        scenario,
        body,
        q_start,
        q_end,
        u_start,
        u_end,
        y_seat,
        float(base[LAYOUT.slices["x_anchor"]][0]),
        pen0,
        lbx,
        ubx,
        **model,  # type: ignore[arg-type]
    )


def _params_without_seat(scenario: Scenario, body: Body, eps: float, model: dict[str, float]) -> np.ndarray:
    zeros = np.zeros(N_LINKS)
    c = Conditions(
        scenario,
        body,
        zeros,
        zeros,
        zeros,
        zeros,
        0.0,
        0.0,
        0.0,
        np.zeros(0),
        np.zeros(0),
        **model,  # type: ignore[arg-type]
    )
    return c.params(eps)


def assist_shares(scenario: Scenario) -> np.ndarray:
    """Share of each joint's torque an assistive device supplies (0 = none)."""
    shares = np.zeros(N_LINKS)
    shares[KNEE] = scenario.assist_knee_pct / 100.0
    shares[HIP] = scenario.assist_hip_pct / 100.0
    return shares


def node_pct(scenario: Scenario) -> np.ndarray:
    """Each node's time as % of the movement, (N+1,)."""
    return np.linspace(0.0, 100.0, scenario.num_nodes + 1)


def profile_at_nodes(
    scenario: Scenario, pct: np.ndarray | None = None
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per profiled joint, (as asked, as applied) at the nodes, extensor positive, N m: linear between the points,
    the end values held outside them (np.interp's rule), then clipped to +-limit_Nm."""
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    if scenario.assist_profile is None:
        return out
    pct = node_pct(scenario) if pct is None else pct
    for joint, profile in scenario.assist_profile.joints().items():
        xs, ys = np.array(profile.points).T
        asked = np.interp(pct, xs, ys)
        out[joint] = (asked, np.clip(asked, -profile.limit_Nm, profile.limit_Nm))
    return out


def device_torques(scenario: Scenario, pct: np.ndarray | None = None) -> np.ndarray:
    """d: the profile device's torque at every node, (N+1, 6), N m in the sign of u (zeros without one)."""
    d = np.zeros((scenario.num_nodes + 1, N_LINKS))
    for joint, (_, applied) in profile_at_nodes(scenario, pct).items():
        i = JOINTS.index(joint)
        d[:, i] = EXTENSOR_SIGN[i] * applied
    return d


def torque_bounds(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on the joint torque u (person plus device): the most the person's joints give at any angle and
    speed (solver/person.py; the NLP's strength rows hold the torque at each angle and speed) / (1 - the device's
    share)."""
    lower, upper = person_limits_Nm(scenario, extremes_Nm(scenario))
    person = 1.0 - assist_shares(scenario)
    return lower / person, upper / person


def person_limits_Nm(
    scenario: Scenario, by_direction: dict[tuple[str, str], float]
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) on the person's u: the physical variant's from per-direction magnitudes of its strength norm,
    the paper variant's its constants (knee_strength_pct and strength_pct applied)."""
    if scenario.balanced:
        return person_bounds_Nm(scenario, by_direction)
    share = np.full(N_LINKS, scenario.strength_pct / 100.0)
    share[KNEE] *= scenario.knee_strength_pct / 100.0
    return PAPER_TORQUE_LOWER_NM * share, PAPER_TORQUE_UPPER_NM * share


def person_bounds_Nm(
    scenario: Scenario, by_direction: dict[tuple[str, str], float]
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) on u from per-direction magnitudes: the extensors bound +u at the knee and -u elsewhere."""
    lower, upper = np.zeros(N_LINKS), np.zeros(N_LINKS)
    for i, joint in enumerate(JOINTS):
        ext, flex = by_direction[(joint, "extensor")], by_direction[(joint, "flexor")]
        lower[i], upper[i] = (-flex, ext) if EXTENSOR_SIGN[i] > 0 else (-ext, flex)
    return lower, upper


def torque_bound_grid(scenario: Scenario, pct: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Per-node bounds on u, (N+1, 6): the person's torque u - d_k within the person's bounds, so
    u_k in [lo + d_k, hi + d_k] (the start and end nodes are fixed separately, in `_bounds`)."""
    lo, hi = torque_bounds(scenario)
    d = device_torques(scenario, pct)
    return lo + d, hi + d


def _bounds(
    scenario: Scenario,
    q_start: np.ndarray,
    q_end: np.ndarray,
    u_start: np.ndarray,
    u_end: np.ndarray,
    pct: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    n = scenario.num_nodes
    views = VariableViews(n)
    u_lo_grid, u_hi_grid = torque_bound_grid(scenario, pct)
    r_lo = np.tile(ANGLE_LOWER_DEG * DEG, (n + 1, 1))
    r_hi = np.tile(ANGLE_UPPER_DEG * DEG, (n + 1, 1))
    # A start pose beyond the angle bounds is still the start: widen the bounds to it rather than fail.
    r_start = ABS_TO_ANAT @ q_start
    r_lo = np.minimum(r_lo, r_start)
    r_hi = np.maximum(r_hi, r_start)
    # The start and end torques stay the total static torques; the person's there is u - d_k, whatever d_k is.
    for k, q, u in ((0, q_start, u_start), (n, q_end, u_end)):
        r = ABS_TO_ANAT @ q
        r_lo[k] = r_hi[k] = r
        u_lo_grid[k] = u_hi_grid[k] = u
    return views.join(r_lo, u_lo_grid), views.join(r_hi, u_hi_grid)


def anatomical(q: np.ndarray) -> np.ndarray:
    return (ABS_TO_ANAT @ np.asarray(q).T).T


def absolute(r: np.ndarray) -> np.ndarray:
    return (ANAT_TO_ABS @ np.asarray(r).T).T


__all__ = [
    "Conditions",
    "conditions_for",
    "device_torques",
    "profile_at_nodes",
    "static_torques",
    "start_pose",
    "torque_bound_grid",
    "torque_bounds",
    "U_SCALE_NM",
]
