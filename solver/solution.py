"""Post-processing: trajectories by name, reaction forces, phases and peaks, and the JSON form of a result.

Sign conventions of the result (stated in the JSON too):
- joint angles are anatomical, flexion positive: ankle dorsiflexion, knee, hip, lumbar, thoracic, neck
flexion;
- joint torques are extensor-positive: ankle plantarflexor, knee, hip, lumbar, thoracic and neck extensors;
- link angles are absolute from the vertical, top tilted forward positive; x forward, y up, origin at the
ankle.

| symbol | meaning                                                        | unit  |
|--------|----------------------------------------------------------------|-------|
| F_k+1/2| the seat force the dynamics applied over interval k (midpoint)| N     |
| F_seat | at node k: mean of F_k-1/2 and F_k+1/2 (what f+ and f- apply); | N     |
|        | at the two ends (at rest) the seat force of the node itself    |       |
| a_G    | COM accelerations by central second differences at nodes      | m/s^2 |
| GRF    | sum m_i (a_Gi + g) + m_feet g - F_seat, at nodes               | N     |
| CoP    | M / vertical GRF, forward of the ankle, where M = plantarflexor | m     |
|        | torque - h_ankle GRF_x + x_feet m_feet g (the foot's balance)  |       |
| BW     | body weight, total mass times g                               | N     |
| d      | a profile device's torque at the nodes (extensor positive in   | N m   |
|        | results; the NLP parameter D in the sign of u)                 |       |

The person's torque is the joint torque less the device's: torque - d for a profile, (1 - a) torque for a share
a. Person effort = integral of the sum of the person's squared joint torques (trapezoidal), N^2 m^2 s.
"""

from __future__ import annotations

import importlib.metadata
import json
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from solver.body import FLOOR_FRICTION, GRAVITY_M_S2, JOINTS, LINKS, SEAT_FRICTION
from solver.conditions import EXTENSOR_SIGN, absolute, assist_shares, point_functions, profile_at_nodes
from solver.dynamics import LAYOUT
from solver.ipopt import ipopt_settings, ipopt_version
from solver.limits import person_torque_limits
from solver.person import available_Nm
from solver.result import (
    XY,
    Assistance,
    Balance,
    Basin,
    BodyParameters,
    ChosenStart,
    FootGeometry,
    IntervalForce,
    JointPeaks,
    JointPositions,
    Peaks,
    PhaseEvent,
    Phases,
    Reduction,
    Result,
    SolverFacts,
    Strategy,
    TorqueLimit,
    Unassisted,
)
from solver.run import RawSolution
from solver.scenario import Scenario
from solver.version import MODEL_VERSION, SOLVER_SETTINGS

RAD2DEG = 180.0 / np.pi
ANGLE_NAMES = {
    "ankle": "dorsiflexion",
    "knee": "flexion",
    "hip": "flexion",
    "lumbar": "flexion",
    "thoracic": "flexion",
    "neck": "flexion",
}
SEAT_OFF_SHARE_OF_BW = 0.01  # seat-off: the seat force falls below 1 % of body weight (model.md)
END_OF_EXTENSION_SHARE = 0.05  # hip extension ends when its speed falls below 5 % of its peak (our choice)
# The centre of pressure is reported where the feet carry at least this vertical force (below it M / F_y is
# noise over nothing; the physical variant's constraint makes M vanish with F_y there).
LOADED_FOOT_N = 1.0
ANKLE, HIP = JOINTS.index("ankle"), JOINTS.index("hip")
# The points of joint_positions_m: the six joints and the top of the head (solver/dynamics.py "points").
POINTS = (*JOINTS, "head_top")
# Inside the foot within this distance: the constraint holds to IPOPT's tolerance, not to the last digit.
COP_TOLERANCE_M = 1e-3


def package_version() -> str:
    try:
        return importlib.metadata.version("sts-optimizer")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def node_rate(x: np.ndarray, h: np.ndarray) -> np.ndarray:
    """dx/dt at the nodes of a grid with interval steps h: the second-order three-point difference at the inner
    nodes (the central difference where the two steps are equal), zero at the two ends (at rest)."""
    out = np.zeros_like(x)
    slope = np.diff(x, axis=0) / h[:, None]
    out[1:-1] = (slope[1:] * h[:-1, None] + slope[:-1] * h[1:, None]) / (h[:-1, None] + h[1:, None])
    return out


def seat_off_node(seat_fy: np.ndarray, weight_N: float) -> int | None:
    """Seat-off (model.md): the first node after the start whose seat force is below SEAT_OFF_SHARE_OF_BW."""
    below = np.nonzero(seat_fy < SEAT_OFF_SHARE_OF_BW * weight_N)[0]
    below = below[below > 0]
    return int(below[0]) if below.size else None


@dataclass
class Solution:
    """A solved scenario; `sample(name)` gives any trajectory as an array over the N+1 nodes.

    Arrays over the nodes (rows), named with their units; the notation of solver/dynamics.py in brackets:
    time_s (t), steps_s (h_k, each phase's own); joint_angle_rad, joint_velocity_rad_s (r, r'): relative,
    anatomical signs, per joint;
    link_angle_rad, link_velocity_rad_s (q, q'): absolute from the vertical, per link; control_Nm (u): the joint
    torques in the NLP's sign, and torque = control_Nm * EXTENSOR_SIGN (extensor positive); params (p): the
    LAYOUT parameter vector; weight_N: body weight (BW)."""

    scenario: Scenario
    raw: RawSolution
    # The same scenario without the device, solved for comparison when the scenario is assisted.
    baseline: Solution | None = None

    def __post_init__(self) -> None:
        c = self.raw.conditions
        self.time_s = self.raw.time_s
        self.steps_s = np.diff(self.time_s)  # h_k of each interval: the phases' own steps
        self.seated_intervals = self.raw.problem.seated  # N1: the seat carries the hips on intervals 0..N1-1
        r, u, _ = self.raw.problem.views.split(self.raw.w)
        self.joint_angle_rad, self.control_Nm = r, u
        self.link_angle_rad = absolute(r)
        self.params = c.params(
            self.raw.chosen.stages[-1].contact_width_m
        )  # LAYOUT only: point-wise functions
        self.device_u = c.device()  # a profile device's torques per node, sign of u (zeros without one)
        self.body = c.body
        self._derive()

    # --- derived trajectories
    def interval_params(self, k: int) -> np.ndarray:
        """The LAYOUT params of interval k: its own step, and the seat switched off after seat-off."""
        p = self.params.copy()
        p[LAYOUT.slices["h"]] = self.steps_s[k]
        if k >= self.seated_intervals:
            p[LAYOUT.slices["seat_on"]] = 0.0
        return p

    def _derive(self) -> None:
        f = point_functions()
        h, q = self.steps_s, self.link_angle_rad
        self.link_velocity_rad_s = node_rate(
            q, h
        )  # the end velocities are zero (discrete Legendre conditions)
        self.joint_velocity_rad_s = node_rate(self.joint_angle_rad, h)
        pts = [f["points"](qk, self.params) for qk in q]
        self.joints = np.array([np.asarray(j) for j, _ in pts])  # (N+1, 2, 7)
        coms = np.array([np.asarray(cm) for _, cm in pts])  # (N+1, 2, 6)
        m = self.body.mass_kg
        self.foot = self.raw.conditions.base_of_support
        feet = np.array([self.foot.com_x_m, self.foot.com_y_m])
        m_total = self.body.total_mass_kg
        self.com = (np.einsum("kdi,i->kd", coms, m) + self.body.feet_mass_kg * feet) / m_total
        # COM accelerations over each node's dual cell (h_(k-1) + h_k) / 2: the momentum balance the NLP's floor
        # rows hold (solver/phased.py); the ends are static equilibria
        cell = 0.5 * (h[1:] + h[:-1])
        vel = np.diff(coms, axis=0) / h[:, None, None]
        acc = np.zeros_like(coms)
        acc[1:-1] = np.diff(vel, axis=0) / cell[:, None, None]
        # The seat force the dynamics applied: at each interval's midpoint, and at the nodes their mean weighted
        # by the intervals' steps (the impulse over the dual cell); none after seat-off.
        q_mid, v_mid = 0.5 * (q[1:] + q[:-1]), (q[1:] - q[:-1]) / h[:, None]
        self.t_mid = 0.5 * (self.time_s[1:] + self.time_s[:-1])
        self.seat_mid = np.array(
            [
                np.asarray(f["seat_force"](qk, vk, self.interval_params(k))).ravel()
                for k, (qk, vk) in enumerate(zip(q_mid, v_mid, strict=True))
            ]
        )
        start = np.asarray(f["seat_force"](q[0], np.zeros(q.shape[1]), self.params)).ravel()
        inner = (h[:-1, None] * self.seat_mid[:-1] + h[1:, None] * self.seat_mid[1:]) / (2 * cell[:, None])
        self.seat = np.vstack([start, inner, np.zeros(2)])  # standing at the end: off the seat
        weight = np.array([0.0, GRAVITY_M_S2])
        self.grf = (
            np.einsum("kdi,i->kd", acc + weight[None, :, None], m)
            + self.body.feet_mass_kg * weight
            - self.seat
        )
        self.weight_N = self.body.weight_N
        # The foot's balance about the ankle: the floor's moment M = x_cop F_y.
        self.floor_moment = (
            -self.control_Nm[:, ANKLE]
            - self.foot.ankle_height_m * self.grf[:, 0]
            + self.foot.com_x_m * self.body.feet_mass_kg * GRAVITY_M_S2
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            self.cop = np.where(self.grf[:, 1] > LOADED_FOOT_N, self.floor_moment / self.grf[:, 1], np.nan)
        self.torque = self.control_Nm * EXTENSOR_SIGN
        self.device_torque = self.device_u * EXTENSOR_SIGN  # extensor positive, as applied (clipped)

    def sample(self, name: str) -> np.ndarray:
        """Trajectories by name: t_s, pct, angle_deg:<joint>, velocity_deg_s:<joint>, torque_Nm:<joint>,
        link_angle_deg:<link>, com_x_m, com_y_m, seat_fx_N, seat_fy_N, grf_x_N, grf_y_N, cop_x_m."""
        simple = {
            "t_s": self.time_s,
            "pct": 100 * self.time_s / self.scenario.duration_s,
            "com_x_m": self.com[:, 0],
            "com_y_m": self.com[:, 1],
            "seat_fx_N": self.seat[:, 0],
            "seat_fy_N": self.seat[:, 1],
            "grf_x_N": self.grf[:, 0],
            "grf_y_N": self.grf[:, 1],
            "cop_x_m": self.cop,
        }
        if name in simple:
            return simple[name]
        kind, _, part = name.partition(":")
        if kind == "angle_deg":
            return self.joint_angle_rad[:, JOINTS.index(part)] * RAD2DEG
        if kind == "velocity_deg_s":
            return self.joint_velocity_rad_s[:, JOINTS.index(part)] * RAD2DEG
        if kind == "torque_Nm":
            return self.torque[:, JOINTS.index(part)]
        if kind == "link_angle_deg":
            return self.link_angle_rad[:, LINKS.index(part)] * RAD2DEG
        raise KeyError(f"no trajectory named {name!r}")

    # --- events and peaks
    def phases(self) -> Phases:
        t, pct = self.time_s, 100 * self.time_s / self.scenario.duration_s
        k_off: int | None = self.seated_intervals  # the phase switch (solver/phased.py)
        k_df = k_ext = None
        if k_off is not None:
            ankle = self.joint_angle_rad[:, ANKLE]  # dorsiflexion
            k_df = k_off + int(np.argmax(ankle[k_off:]))
            hip_speed = self.joint_velocity_rad_s[:, HIP]  # hip flexion rate: negative while extending
            k_peak = k_df + int(np.argmin(hip_speed[k_df:]))
            peak = hip_speed[k_peak]
            after = np.nonzero(hip_speed[k_peak:] > END_OF_EXTENSION_SHARE * peak)[0]
            k_ext = k_peak + int(after[0]) if after.size else len(t) - 1

        def ev(k: int | None) -> PhaseEvent:
            return (
                PhaseEvent(t_s=None, pct=None)
                if k is None
                else PhaseEvent(t_s=float(t[k]), pct=float(pct[k]))
            )

        after = self.seat_mid[self.seated_intervals :, 1]
        return Phases(
            seat_off=ev(k_off),
            max_dorsiflexion=ev(k_df),
            end_of_extension=ev(k_ext),
            seat_force_after_seat_off_max_N=float(after.max(initial=0.0)),
        )

    def peaks(self) -> Peaks:
        mass = self.body.total_mass_kg
        joints = {}
        for i, j in enumerate(JOINTS):
            tq = self.torque[:, i]
            ang = self.joint_angle_rad[:, i] * RAD2DEG
            vel = self.joint_velocity_rad_s[:, i] * RAD2DEG
            joints[j] = JointPeaks(
                # a joint that never turns that way reports 0, not the smallest torque of the other sign
                max_extensor_torque_Nm=max(0.0, float(tq.max())),
                max_flexor_torque_Nm=max(0.0, float(-tq.min())),
                peak_abs_torque_Nm=float(np.abs(tq).max()),
                peak_abs_torque_Nm_per_kg=float(np.abs(tq).max() / mass),
                peak_abs_velocity_deg_s=float(np.abs(vel).max()),
                range_of_motion_deg=float(ang.max() - ang.min()),
            )
        return Peaks(
            joints=joints,
            grf_vertical_max_N=float(self.grf[:, 1].max()),
            grf_vertical_max_bw=float(self.grf[:, 1].max() / self.weight_N),
            seat_force_max_N=float(self.seat[:, 1].max()),
            trunk_flexion_max_deg=float(self.trunk_flexion_deg().max()),
        )

    def person_torque(self) -> np.ndarray:
        """Extensor-positive torques the person supplies (the device supplies the rest): a share device leaves
        (1 - a) of the torque, a profile device the torque less its own (a joint has one kind or none)."""
        return self.torque * (1.0 - assist_shares(self.scenario)) - self.device_torque

    def person_effort_by_joint(self) -> np.ndarray:
        """Per joint, the integral over time of the person's squared torque, N^2 m^2 s (trapezoidal)."""
        sq = self.person_torque() ** 2
        return 0.5 * np.sum(self.steps_s[:, None] * (sq[1:] + sq[:-1]), axis=0)

    def person_effort(self) -> float:
        """Integral over time of the sum of the person's squared joint torques, N^2 m^2 s (trapezoidal)."""
        return float(self.person_effort_by_joint().sum())

    def assistance(self) -> Assistance | None:
        """What an assistive device takes over: its torques, the person's, and the reductions against the same
        scenario without the device (person's peak torque and effort per joint, and effort in all).

        `kind` is "share" (a constant share of the joint torque), "profile" (a torque profile over the movement
        with its own limit) or "mixed" (a share at one joint, a profile at the other); `kinds` says which per
        assisted joint. For a profile: the device's torque as applied (after clipping to limit_Nm), the limit,
        and saturated_pct, the share of the nodes at which the limit clipped the profile."""
        if not self.scenario.assisted:
            return None
        shares = assist_shares(self.scenario)
        profiles = profile_at_nodes(self.scenario, 100 * self.time_s / self.scenario.duration_s)
        kinds = {j: "share" for i, j in enumerate(JOINTS) if shares[i] > 0}
        kinds.update({j: "profile" for j in profiles})
        kinds = {j: kinds[j] for j in JOINTS if j in kinds}  # joint order
        person = self.person_torque()
        device = self.torque - person
        for j in profiles:  # the profile as applied, exactly (not recovered from a difference)
            device[:, JOINTS.index(j)] = self.device_torque[:, JOINTS.index(j)]
        effort = self.person_effort_by_joint()
        person_peaks = {j: float(np.abs(person[:, i]).max()) for i, j in enumerate(JOINTS)}
        used = set(kinds.values())
        limit_Nm = saturated_pct = None
        if profiles:
            assert self.scenario.assist_profile is not None
            limits = self.scenario.assist_profile.joints()
            limit_Nm = {j: limits[j].limit_Nm for j in profiles}
            # clipped where the limit changed the value: |as asked| beyond the limit
            saturated_pct = {
                j: float(100.0 * np.mean(np.abs(asked) > limits[j].limit_Nm))
                for j, (asked, _) in profiles.items()
            }
        unassisted, reduction = self._against_baseline(person_peaks, effort)
        return Assistance(
            kind=used.pop() if len(used) == 1 else "mixed",
            kinds=kinds,
            share_pct={j: float(100 * shares[i]) for i, j in enumerate(JOINTS)},
            device_torque_Nm={j: device[:, i].tolist() for i, j in enumerate(JOINTS) if j in kinds},
            person_torque_Nm={j: person[:, i].tolist() for i, j in enumerate(JOINTS)},
            person_peak_torque_Nm=person_peaks,
            device_peak_torque_Nm={
                j: float(np.abs(device[:, i]).max()) for i, j in enumerate(JOINTS) if j in kinds
            },
            person_effort_N2m2s=self.person_effort(),
            person_effort_by_joint_N2m2s={j: float(effort[i]) for i, j in enumerate(JOINTS)},
            limit_Nm=limit_Nm,
            saturated_pct=saturated_pct,
            unassisted=unassisted,
            reduction_pct=reduction,
        )

    def _against_baseline(
        self, person_peaks: dict[str, float], effort: np.ndarray
    ) -> tuple[Unassisted | None, Reduction | None]:
        """The unassisted scenario's peaks and effort, and what the device takes off them (None, None without a
        baseline solve)."""
        if self.baseline is None:
            return None, None
        base = self.baseline
        base_peaks = {j: float(np.abs(base.torque[:, i]).max()) for i, j in enumerate(JOINTS)}
        base_effort = base.person_effort_by_joint()
        unassisted = Unassisted(
            scenario_id=base.scenario.scenario_id(),
            person_peak_torque_Nm=base_peaks,
            person_effort_N2m2s=base.person_effort(),
            person_effort_by_joint_N2m2s={j: float(base_effort[i]) for i, j in enumerate(JOINTS)},
        )
        reduction = Reduction(
            person_peak_torque={
                j: 100.0 * (1.0 - person_peaks[j] / base_peaks[j]) if base_peaks[j] > 0 else 0.0
                for j in JOINTS
            },
            person_effort=100.0 * (1.0 - self.person_effort() / base.person_effort()),
            person_effort_by_joint={
                j: 100.0 * (1.0 - effort[i] / base_effort[i]) if base_effort[i] > 0 else 0.0
                for i, j in enumerate(JOINTS)
            },
        )
        return unassisted, reduction

    def chosen_iterations(self) -> int:
        """IPOPT iterations of the chosen answer's lineage: its start on the coarse grid and its refinements."""
        start = self.raw.chosen.start
        return sum(run.iterations for run in self.raw.starts if run.start == start)

    def basins(self) -> list[Basin]:
        """Every optimum the solve reached, per grid: start, objective, seat-off and whether it was chosen."""
        return [
            Basin(
                start=run.start,
                run=run.name,
                num_nodes=run.num_nodes or self.scenario.num_nodes,
                objective=run.objective,
                converged=run.success,
                iterations=run.iterations,
                seat_off_pct=run.seat_off_pct if run.success else None,
                chosen=run is self.raw.chosen,
            )
            for run in self.raw.starts
        ]

    def balance(self) -> Balance:
        """Whether the floor only pushed and the centre of pressure stayed under the foot, and by how much."""
        loaded = ~np.isnan(self.cop)
        cop = self.cop[loaded]
        behind = float(np.max(self.foot.heel_x_m - cop, initial=0.0))
        ahead = float(np.max(cop - self.foot.toe_x_m, initial=0.0))
        slip = np.abs(self.grf[:, 0]) - FLOOR_FRICTION * np.maximum(self.grf[:, 1], 0.0)
        return Balance(
            cop_constrained=self.scenario.balanced,
            cop_within_foot=bool(max(behind, ahead) <= COP_TOLERANCE_M),
            cop_beyond_heel_max_m=behind,
            cop_beyond_toe_max_m=ahead,
            min_vertical_grf_N=float(self.grf[:, 1].min()),
            min_vertical_grf_bw=float(self.grf[:, 1].min() / self.weight_N),
            floor_friction_margin_min_N=float(-slip.max()),
            seat_friction_coefficient=SEAT_FRICTION,
            floor_friction_coefficient=FLOOR_FRICTION,
        )

    def _strength_used(self) -> dict[str, Any]:
        """torque_available_Nm and strength_used_pct (solver/result.py); none for the paper variant."""
        if not self.scenario.balanced:
            return {}
        available = available_Nm(self.scenario, self.joint_angle_rad, self.joint_velocity_rad_s)
        person = self.person_torque()
        used = {}
        for i, j in enumerate(JOINTS):
            ext, flex = available[j]["extensor"], available[j]["flexor"]
            share = np.where(person[:, i] >= 0, person[:, i] / ext, -person[:, i] / flex)
            used[j] = float(100.0 * share.max())
        return {
            "torque_available_Nm": {
                j: {side: v.tolist() for side, v in sides.items()} for j, sides in available.items()
            },
            "strength_used_pct": used,
        }

    def trunk_flexion_deg(self) -> np.ndarray:
        """Absolute trunk flexion: the hip-to-neck line (P_3 to P_6) from the vertical, forward positive."""
        d = self.joints[:, :, POINTS.index("neck")] - self.joints[:, :, POINTS.index("hip")]
        return np.arctan2(d[:, 0], d[:, 1]) * RAD2DEG

    # --- the typed result
    def result(self) -> Result:
        """The result (solver/result.py); the worker adds what only it knows (solve_id, warm_start,
        solver.iterations_total) with `model_copy`."""
        mass = self.body.total_mass_kg
        per_joint = lambda a: {j: a[:, i].tolist() for i, j in enumerate(JOINTS)}  # noqa: E731
        xy = lambda a: XY(x=a[:, 0].tolist(), y=a[:, 1].tolist())  # noqa: E731
        return Result(
            scenario=self.scenario.canonical(),
            scenario_id=self.scenario.scenario_id(),
            body=BodyParameters(**self.body.as_dict()),
            time_s=self.time_s.tolist(),
            time_pct=(100 * self.time_s / self.scenario.duration_s).tolist(),
            joints=list(JOINTS),
            angle_deg=per_joint(self.joint_angle_rad * RAD2DEG),
            angle_names={j: f"{j}_{ANGLE_NAMES[j]}" for j in JOINTS},
            angular_velocity_deg_s=per_joint(self.joint_velocity_rad_s * RAD2DEG),
            torque_Nm=per_joint(self.torque),
            torque_Nm_per_kg=per_joint(self.torque / mass),
            link_angle_deg={lk: (self.link_angle_rad[:, i] * RAD2DEG).tolist() for i, lk in enumerate(LINKS)},
            trunk_flexion_deg=self.trunk_flexion_deg().tolist(),
            joint_positions_m=JointPositions(
                x=self.joints[:, 0, :].tolist(), y=self.joints[:, 1, :].tolist(), points=list(POINTS)
            ),
            com_m=xy(self.com),
            seat_force_N=xy(self.seat),
            seat_force_bw=xy(self.seat / self.weight_N),
            grf_N=xy(self.grf),
            grf_bw=xy(self.grf / self.weight_N),
            seat_force_interval_N=IntervalForce(
                time_s=self.t_mid.tolist(), x=self.seat_mid[:, 0].tolist(), y=self.seat_mid[:, 1].tolist()
            ),
            cop_x_m=[None if np.isnan(c) else float(c) for c in self.cop],
            foot=FootGeometry(**self.foot.as_dict()),
            balance=self.balance(),
            body_weight_N=self.weight_N,
            assistance=self.assistance(),
            phases=self.phases(),
            peaks=self.peaks(),
            torque_limits_Nm={
                j: TorqueLimit(**lim) for j, lim in person_torque_limits(self.scenario).items()
            },
            **self._strength_used(),
            solver=self.solver_facts(),
            label=self.scenario.label,
        )

    def solver_facts(self) -> SolverFacts:
        chosen = self.raw.chosen
        all_stages = [st for run in self.raw.starts for st in run.stages]
        iterations = sum(st.iterations for st in all_stages)  # the whole solve: every stage of every start
        return SolverFacts(
            status=chosen.stages[-1].status,
            success=chosen.success,
            iterations=iterations,
            iterations_chosen=self.chosen_iterations(),
            iterations_all_starts=iterations,
            objective=chosen.objective,
            max_dynamics_residual_Nm=self.dynamics_residual(),
            wall_time_s=self.raw.wall_s,
            compiled=self.raw.compiled,
            strategy=Strategy(
                starts=[run.name for run in self.raw.starts],
                chosen_start=chosen.name,
                chosen=ChosenStart(
                    start=chosen.start, num_nodes=chosen.num_nodes, iterations=self.chosen_iterations()
                ),
                contact_widths_m=[st.contact_width_m for st in chosen.stages],
                objectives={run.name: run.objective for run in self.raw.starts},
                converged={run.name: run.success for run in self.raw.starts},
                objective_spread=self.raw.objective_spread,
                basins=self.basins(),
                # how the solve began (solver/solve.py): "cold" from the guess, "neighbour" from a seed
                path=self.raw.path,
                atlas_neighbours=[],  # model 3.0 has no atlas: kept empty for the API's clients
                seat_off_hint_pct=None,
            ),
            stages=list(all_stages),
            package_version=package_version(),
            casadi_version=ca.CasadiMeta.version(),
            ipopt_version=ipopt_version(),
            model_version=MODEL_VERSION,
            settings=SOLVER_SETTINGS,
            ipopt_options=ipopt_settings(self.scenario.num_nodes),
        )

    def to_dict(self) -> dict[str, Any]:
        return self.result().to_dict()

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), allow_nan=False)

    def dynamics_residual(self) -> float:
        """Largest forced-DEL residual over the nodes (and the two Legendre conditions), N m."""
        from solver.dynamics import interval_function

        n = self.scenario.num_nodes
        fn = interval_function().map(n)
        d = self.device_u
        a, b, *_ = fn(
            self.link_angle_rad[:-1].T,
            self.link_angle_rad[1:].T,
            self.control_Nm[:-1].T,
            self.control_Nm[1:].T,
            d[:-1].T,
            d[1:].T,
            np.column_stack([self.interval_params(k) for k in range(n)]),
        )
        a, b = np.asarray(a), np.asarray(b)
        # per node, over its dual cell (an end node over its one interval's half)
        cell = np.concatenate(
            [[self.steps_s[0]], 0.5 * (self.steps_s[1:] + self.steps_s[:-1]), [self.steps_s[-1]]]
        )
        res = np.hstack([a[:, :1], b[:, :-1] + a[:, 1:], b[:, -1:]]) / cell
        return float(np.abs(res).max())
