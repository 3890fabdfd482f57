"""Initial guesses: the thighs held on the seat for a share of the movement, then a smooth rise, with a
trunk bump.

The objective is nearly flat in the seat-off time, with ripples (model.md): guesses that place seat-off at
different times let the multi-start find the lowest ripple. Each start is named; the names enter the cache
key.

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
from solver.version import SOLVER_SETTINGS


@dataclass(frozen=True)
class Start:
    name: str
    hold_share: float
    trunk_peak_deg: float


# A trunk bump below this hold reaches 30 deg, from it on 45 deg (an early rise has less time to lean).
EARLY_HOLD_PCT = 20


def start_named(pct: int) -> Start:
    """The start that holds the thighs seated for pct % of the movement; its name is hold<pct, 2 digits>."""
    return Start(f"hold{pct:02d}", pct / 100.0, 30.0 if pct < EARLY_HOLD_PCT else 45.0)


# The scan: seat-off placed from early to late (solver/version.py holds the list, which enters the cache key).
STARTS: dict[str, Start] = {
    s.name: s
    for s in map(start_named, SOLVER_SETTINGS["start_holds_pct"])  # type: ignore[call-overload]
}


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


# The seat-off share a transferred optimum is taken to rise at when its own is unknown.
TRANSFER_HOLD_SHARE = 0.35


def transfer(
    w: np.ndarray, source: Conditions, target: Conditions, hold_share: float, eps: float
) -> np.ndarray:
    """An optimum of the source scenario moved to the target one (same grid): the difference of the two
    scenarios' guesses with the same seat-off added to it. The boundary poses and torques then match the
    target's, and the inner nodes move with them, in proportion to the rise; a seed left as it was must first
    repair its fixed ends, which took IPOPT 108 iterations where the moved seed took 19 (docs/decisions.md)."""
    start = Start("transfer", hold_share, 45.0)
    # the difference first: a point moved to its own scenario stays exactly itself
    return np.asarray(w) + (guess(target, start, eps) - guess(source, start, eps))
