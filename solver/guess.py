"""Initial guesses: the thighs held on the seat for a share of the movement, then a smooth rise, with a
trunk bump.

The two-phase solve (solver/solve.py) starts from one of these, seated for a share of the movement; the guess
is made on a uniform grid and moved onto the phases' nodes there.

| symbol  | meaning                                                     | unit |
|---------|-------------------------------------------------------------|------|
| s       | normalized time t / T                                       | 1    |
| s_hold  | share of the movement the thighs stay in the seated pose    | 1    |
| phi     | peak trunk flexion (absolute, from vertical) of the bump    | rad  |
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from solver.conditions import DEG, Conditions, anatomical, static_torques, torque_bound_grid
from solver.problem import VariableViews


@dataclass(frozen=True)
class Start:
    name: str
    hold_share: float
    trunk_peak_deg: float


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def guess(cond: Conditions, start: Start, eps: float) -> np.ndarray:
    n = cond.scenario.num_nodes
    s = np.linspace(0.0, 1.0, n + 1)
    q0, q1 = cond.q_start, cond.q_end
    rise = _smoothstep((s - start.hold_share) / (1.0 - start.hold_share))
    q = np.outer(1.0 - rise, q0) + np.outer(rise, q1)
    # The shank tilts forward while the body passes over the feet (dorsiflexion bump, about 15 deg).
    q[:, 0] += 15.0 * DEG * np.sin(np.pi * rise)
    # Trunk: from its start flexion up to the peak while still seated, then back to upright.
    phi0 = cond.q_start[2]
    peak = max(start.trunk_peak_deg * DEG, phi0)
    s_peak = min(start.hold_share + 0.1, 0.5)
    up = _smoothstep(s / s_peak)
    down = _smoothstep((s - s_peak) / (1.0 - s_peak))
    trunk = np.where(s <= s_peak, phi0 + (peak - phi0) * up, peak * (1.0 - down))
    q[:, 2:] = trunk[:, None]
    p = cond.params(eps)  # point-wise: the LAYOUT params alone
    # the total torques that hold each guessed pose, within that node's bounds (the person's, shifted by d_k)
    lo, hi = torque_bound_grid(cond.scenario)
    u = np.array(
        [np.clip(static_torques(qk, p), lo_k, hi_k) for qk, lo_k, hi_k in zip(q, lo, hi, strict=True)]
    )
    u[0], u[-1] = cond.u_start, cond.u_end
    return VariableViews(n).join(anatomical(q), u)
