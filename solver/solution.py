"""Post-processing: trajectories by name, reaction forces, phases and peaks, and the JSON form of a result.

Sign conventions of the result (stated in the JSON too):
- joint angles are anatomical, flexion positive: ankle dorsiflexion, knee, hip, lumbar, thoracic, neck
flexion;
- joint torques are extensor-positive: ankle plantarflexor, knee, hip, lumbar, thoracic and neck extensors;
- link angles are absolute from the vertical, top tilted forward positive; x forward, y up, origin at the
ankle.

| symbol | meaning                                                        | unit  |
|--------|----------------------------------------------------------------|-------|
| a_G    | COM accelerations by central second differences at nodes      | m/s^2 |
| GRF    | sum m_i (a_Gi + g) + m_feet g - F_seat                        | N     |
| CoP    | plantarflexor torque / vertical GRF, forward of the ankle     | m     |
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
from functools import cache
from typing import Any

import casadi as ca
import numpy as np

from solver.body import GRAVITY_M_S2, JOINTS, LINKS
from solver.conditions import EXTENSOR_SIGN, absolute, assist_shares, profile_at_nodes
from solver.dynamics import continuous_functions
from solver.limits import person_torque_limits
from solver.scenario import Scenario
from solver.solve import RawSolution, ipopt_version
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
# Both feet's COM relative to the ankle (de Leva body only), scaled with height: ahead of and below the ankle.
FEET_COM_M = np.array([0.04, -0.05])


def package_version() -> str:
    try:
        return importlib.metadata.version("sts-optimizer")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


@cache
def _functions() -> dict[str, ca.Function]:
    return continuous_functions()


@dataclass
class Solution:
    """A solved scenario; `sample(name)` gives any trajectory as an array over the N+1 nodes."""

    scenario: Scenario
    raw: RawSolution
    # The same scenario without the device, solved for comparison when the scenario is assisted.
    baseline: Solution | None = None

    def __post_init__(self) -> None:
        c = self.raw.conditions
        n = self.scenario.num_nodes
        self.h = self.scenario.duration_s / n
        self.t = np.linspace(0.0, self.scenario.duration_s, n + 1)
        r, u = self.raw.problem.views.split(self.raw.w)
        self.r, self.u = r, u
        self.q = absolute(r)
        self.p = c.params(self.raw.chosen.stages[-1].contact_width_m)  # LAYOUT only: point-wise functions
        self.device_u = c.device()  # a profile device's torques per node, sign of u (zeros without one)
        self.body = c.body
        self._derive()

    # --- derived trajectories
    def _derive(self) -> None:
        f = _functions()
        h, q = self.h, self.q
        v = np.zeros_like(q)
        v[1:-1] = (q[2:] - q[:-2]) / (2 * h)  # the end velocities are zero (discrete Legendre conditions)
        self.v = v
        self.r_dot = np.zeros_like(self.r)
        self.r_dot[1:-1] = (self.r[2:] - self.r[:-2]) / (2 * h)
        pts = [f["points"](qk, self.p) for qk in q]
        self.joints = np.array([np.asarray(j) for j, _ in pts])  # (N+1, 2, 7)
        coms = np.array([np.asarray(cm) for _, cm in pts])  # (N+1, 2, 6)
        m = self.body.mass_kg
        feet = FEET_COM_M * ((self.scenario.body_height_m or 1.741) / 1.741)
        m_total = self.body.total_mass_kg
        self.com = (np.einsum("kdi,i->kd", coms, m) + self.body.feet_mass_kg * feet) / m_total
        acc = np.zeros_like(coms)
        acc[1:-1] = (coms[2:] - 2 * coms[1:-1] + coms[:-2]) / h**2  # ends are static equilibria
        self.seat = np.array(
            [np.asarray(f["seat_force"](qk, vk, self.p)).ravel() for qk, vk in zip(q, v, strict=True)]
        )
        weight = np.array([0.0, GRAVITY_M_S2])
        self.grf = (
            np.einsum("kdi,i->kd", acc + weight[None, :, None], m)
            + self.body.feet_mass_kg * weight
            - self.seat
        )
        self.bw = self.body.weight_N
        tau_pf = -self.u[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            self.cop = np.where(self.grf[:, 1] > 1.0, tau_pf / self.grf[:, 1], np.nan)
        self.torque = self.u * EXTENSOR_SIGN
        self.device_torque = self.device_u * EXTENSOR_SIGN  # extensor positive, as applied (clipped)

    def sample(self, name: str) -> np.ndarray:
        """Trajectories by name: t_s, pct, angle_deg:<joint>, velocity_deg_s:<joint>, torque_Nm:<joint>,
        link_angle_deg:<link>, com_x_m, com_y_m, seat_fx_N, seat_fy_N, grf_x_N, grf_y_N, cop_x_m."""
        simple = {
            "t_s": self.t,
            "pct": 100 * self.t / self.scenario.duration_s,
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
            return self.r[:, JOINTS.index(part)] * RAD2DEG
        if kind == "velocity_deg_s":
            return self.r_dot[:, JOINTS.index(part)] * RAD2DEG
        if kind == "torque_Nm":
            return self.torque[:, JOINTS.index(part)]
        if kind == "link_angle_deg":
            return self.q[:, LINKS.index(part)] * RAD2DEG
        raise KeyError(f"no trajectory named {name!r}")

    # --- events and peaks
    def phases(self) -> dict[str, dict[str, float | None]]:
        t, pct = self.t, 100 * self.t / self.scenario.duration_s
        fy = self.seat[:, 1]
        below = np.nonzero(fy < SEAT_OFF_SHARE_OF_BW * self.bw)[0]
        below = below[below > 0]
        k_off = int(below[0]) if below.size else None
        events: dict[str, int | None] = {"seat_off": k_off}
        if k_off is not None:
            ankle = self.r[:, 0]
            k_df = k_off + int(np.argmax(ankle[k_off:]))
            hip_speed = self.r_dot[:, 2]  # hip flexion rate: negative while extending
            k_peak = k_df + int(np.argmin(hip_speed[k_df:]))
            peak = hip_speed[k_peak]
            after = np.nonzero(hip_speed[k_peak:] > END_OF_EXTENSION_SHARE * peak)[0]
            k_ext = k_peak + int(after[0]) if after.size else len(t) - 1
            events.update(max_dorsiflexion=k_df, end_of_extension=k_ext)
        else:
            events.update(max_dorsiflexion=None, end_of_extension=None)

        def ev(k: int | None) -> dict[str, float | None]:
            return {"t_s": None, "pct": None} if k is None else {"t_s": float(t[k]), "pct": float(pct[k])}

        return {name: ev(k) for name, k in events.items()}

    def peaks(self) -> dict[str, Any]:
        joints: dict[str, Any] = {}
        mass = self.body.total_mass_kg
        for i, j in enumerate(JOINTS):
            tq = self.torque[:, i]
            ang = self.r[:, i] * RAD2DEG
            vel = self.r_dot[:, i] * RAD2DEG
            joints[j] = {
                "max_extensor_torque_Nm": float(tq.max()),
                "max_flexor_torque_Nm": float(-tq.min()),
                "peak_abs_torque_Nm": float(np.abs(tq).max()),
                "peak_abs_torque_Nm_per_kg": float(np.abs(tq).max() / mass),
                "peak_abs_velocity_deg_s": float(np.abs(vel).max()),
                "range_of_motion_deg": float(ang.max() - ang.min()),
            }
        trunk = self.trunk_flexion_deg()
        return {
            "joints": joints,
            "grf_vertical_max_N": float(self.grf[:, 1].max()),
            "grf_vertical_max_bw": float(self.grf[:, 1].max() / self.bw),
            "seat_force_max_N": float(self.seat[:, 1].max()),
            "trunk_flexion_max_deg": float(trunk.max()),
        }

    def person_torque(self) -> np.ndarray:
        """Extensor-positive torques the person supplies (the device supplies the rest): a share device leaves
        (1 - a) of the torque, a profile device the torque less its own (a joint has one kind or none)."""
        return self.torque * (1.0 - assist_shares(self.scenario)) - self.device_torque

    def person_effort_by_joint(self) -> np.ndarray:
        """Per joint, the integral over time of the person's squared torque, N^2 m^2 s (trapezoidal)."""
        sq = self.person_torque() ** 2
        return self.h * (sq.sum(axis=0) - 0.5 * (sq[0] + sq[-1]))

    def person_effort(self) -> float:
        """Integral over time of the sum of the person's squared joint torques, N^2 m^2 s (trapezoidal)."""
        sq = np.sum(self.person_torque() ** 2, axis=1)
        return float(self.h * (sq.sum() - 0.5 * (sq[0] + sq[-1])))

    def assistance(self) -> dict[str, Any] | None:
        """What an assistive device takes over: its torques, the person's, and the reductions against the same
        scenario without the device (person's peak torque and effort per joint, and effort in all).

        `kind` is "share" (a constant share of the joint torque), "profile" (a torque profile over the movement
        with its own limit) or "mixed" (a share at one joint, a profile at the other); `kinds` says which per
        assisted joint. For a profile: the device's torque as applied (after clipping to limit_Nm), the limit,
        and saturated_pct, the share of the nodes at which the limit clipped the profile."""
        if not self.scenario.assisted:
            return None
        shares = assist_shares(self.scenario)
        profiles = profile_at_nodes(self.scenario)
        kinds = {j: "share" for i, j in enumerate(JOINTS) if shares[i] > 0}
        kinds.update({j: "profile" for j in profiles})
        kinds = {j: kinds[j] for j in JOINTS if j in kinds}  # joint order
        person = self.person_torque()
        device = self.torque - person
        for j in profiles:  # the profile as applied, exactly (not recovered from a difference)
            device[:, JOINTS.index(j)] = self.device_torque[:, JOINTS.index(j)]
        effort = self.person_effort_by_joint()
        used = set(kinds.values())
        out: dict[str, Any] = {
            "kind": used.pop() if len(used) == 1 else "mixed",
            "kinds": kinds,
            "share_pct": {j: float(100 * shares[i]) for i, j in enumerate(JOINTS)},
            "device_torque_Nm": {j: device[:, i].tolist() for i, j in enumerate(JOINTS) if j in kinds},
            "person_torque_Nm": {j: person[:, i].tolist() for i, j in enumerate(JOINTS)},
            "person_peak_torque_Nm": {j: float(np.abs(person[:, i]).max()) for i, j in enumerate(JOINTS)},
            "device_peak_torque_Nm": {
                j: float(np.abs(device[:, i]).max()) for i, j in enumerate(JOINTS) if j in kinds
            },
            "person_effort_N2m2s": self.person_effort(),
            "person_effort_by_joint_N2m2s": {j: float(effort[i]) for i, j in enumerate(JOINTS)},
        }
        if profiles:
            assert self.scenario.assist_profile is not None
            limits = self.scenario.assist_profile.joints()
            out["limit_Nm"] = {j: limits[j].limit_Nm for j in profiles}
            # clipped where the limit changed the value: |as asked| beyond the limit
            out["saturated_pct"] = {
                j: float(100.0 * np.mean(np.abs(asked) > limits[j].limit_Nm))
                for j, (asked, _) in profiles.items()
            }
        if self.baseline is not None:
            base = self.baseline
            base_peaks = {j: float(np.abs(base.torque[:, i]).max()) for i, j in enumerate(JOINTS)}
            base_effort = base.person_effort_by_joint()
            out["unassisted"] = {
                "scenario_id": base.scenario.scenario_id(),
                "person_peak_torque_Nm": base_peaks,
                "person_effort_N2m2s": base.person_effort(),
                "person_effort_by_joint_N2m2s": {j: float(base_effort[i]) for i, j in enumerate(JOINTS)},
            }
            out["reduction_pct"] = {
                "person_peak_torque": {
                    j: 100.0 * (1.0 - out["person_peak_torque_Nm"][j] / base_peaks[j])
                    if base_peaks[j] > 0
                    else 0.0
                    for j in JOINTS
                },
                "person_effort": 100.0 * (1.0 - out["person_effort_N2m2s"] / base.person_effort()),
                "person_effort_by_joint": {
                    j: 100.0 * (1.0 - effort[i] / base_effort[i]) if base_effort[i] > 0 else 0.0
                    for i, j in enumerate(JOINTS)
                },
            }
        return out

    def trunk_flexion_deg(self) -> np.ndarray:
        """Absolute trunk flexion: the hip-to-neck line (P_3 to P_6) from the vertical, forward positive."""
        d = self.joints[:, :, 5] - self.joints[:, :, 2]
        return np.arctan2(d[:, 0], d[:, 1]) * RAD2DEG

    # --- JSON
    def to_dict(self) -> dict[str, Any]:
        mass = self.body.total_mass_kg
        chosen = self.raw.chosen
        all_stages = [st for run in self.raw.starts for st in run.stages]
        res = self.dynamics_residual()
        return {
            "scenario": self.scenario.canonical(),
            "scenario_id": self.scenario.scenario_id(),
            "label": self.scenario.label,
            "conventions": {
                "angle_deg": "anatomical, flexion positive (ankle: dorsiflexion positive)",
                "torque_Nm": "extensor positive (ankle: plantarflexor positive)",
                "link_angle_deg": "absolute from the vertical, top tilted forward positive",
                "axes": "x forward, y up, origin at the ankle",
            },
            "body": self.body.as_dict(),
            "time_s": self.t.tolist(),
            "time_pct": (100 * self.t / self.scenario.duration_s).tolist(),
            "joints": list(JOINTS),
            "angle_deg": {j: (self.r[:, i] * RAD2DEG).tolist() for i, j in enumerate(JOINTS)},
            "angle_names": {j: f"{j}_{ANGLE_NAMES[j]}" for j in JOINTS},
            "angular_velocity_deg_s": {
                j: (self.r_dot[:, i] * RAD2DEG).tolist() for i, j in enumerate(JOINTS)
            },
            "torque_Nm": {j: self.torque[:, i].tolist() for i, j in enumerate(JOINTS)},
            "torque_Nm_per_kg": {j: (self.torque[:, i] / mass).tolist() for i, j in enumerate(JOINTS)},
            "link_angle_deg": {lk: (self.q[:, i] * RAD2DEG).tolist() for i, lk in enumerate(LINKS)},
            "trunk_flexion_deg": self.trunk_flexion_deg().tolist(),
            "joint_positions_m": {
                "x": self.joints[:, 0, :].tolist(),
                "y": self.joints[:, 1, :].tolist(),
                "points": ["ankle", "knee", "hip", "lumbar", "thoracic", "neck", "head_top"],
            },
            "com_m": {"x": self.com[:, 0].tolist(), "y": self.com[:, 1].tolist()},
            "seat_force_N": {"x": self.seat[:, 0].tolist(), "y": self.seat[:, 1].tolist()},
            "seat_force_bw": {
                "x": (self.seat[:, 0] / self.bw).tolist(),
                "y": (self.seat[:, 1] / self.bw).tolist(),
            },
            "grf_N": {"x": self.grf[:, 0].tolist(), "y": self.grf[:, 1].tolist()},
            "grf_bw": {"x": (self.grf[:, 0] / self.bw).tolist(), "y": (self.grf[:, 1] / self.bw).tolist()},
            "cop_x_m": [None if np.isnan(c) else float(c) for c in self.cop],
            "body_weight_N": self.bw,
            "assistance": self.assistance(),
            "phases": self.phases(),
            "peaks": self.peaks(),
            "torque_limits_Nm": person_torque_limits(self.scenario),
            "solver": {
                "status": chosen.stages[-1].status,
                "success": chosen.success,
                "iterations": sum(st.iterations for st in chosen.stages),
                "iterations_all_starts": sum(st.iterations for st in all_stages),
                "objective": chosen.objective,
                "max_dynamics_residual_Nm": res,
                "wall_time_s": self.raw.wall_s,
                "compiled": self.raw.compiled,
                "strategy": {
                    "starts": [run.name for run in self.raw.starts],
                    "chosen_start": chosen.name,
                    "contact_widths_m": [st.contact_width_m for st in chosen.stages],
                    "objectives": {run.name: run.objective for run in self.raw.starts},
                    "converged": {run.name: run.success for run in self.raw.starts},
                    "objective_spread": self.raw.objective_spread,
                },
                "stages": [st.__dict__ for st in all_stages],
                "package_version": package_version(),
                "casadi_version": ca.CasadiMeta.version(),
                "ipopt_version": ipopt_version(),
                "model_version": MODEL_VERSION,
                "settings": SOLVER_SETTINGS,
            },
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), allow_nan=False)

    def dynamics_residual(self) -> float:
        """Largest forced-DEL residual over the nodes (and the two Legendre conditions), N m."""
        from solver.dynamics import interval_function

        n = self.scenario.num_nodes
        fn = interval_function().map(n)
        d = self.device_u
        a, b, _ = fn(
            self.q[:-1].T,
            self.q[1:].T,
            self.u[:-1].T,
            self.u[1:].T,
            d[:-1].T,
            d[1:].T,
            np.tile(self.p, (n, 1)).T,
        )
        a, b = np.asarray(a), np.asarray(b)
        res = np.hstack([a[:, :1], b[:, :-1] + a[:, 1:], b[:, -1:]]) / self.h
        return float(np.abs(res).max())
