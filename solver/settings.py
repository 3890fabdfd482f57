"""Every constant of the solve that can change a result, in one frozen, typed object (`SETTINGS`).

Importing this module must stay cheap (no numpy, no CasADi): solver/version.py reports it in SOLVER_SETTINGS,
which enters every scenario id, so a change of any value here changes the ids and the cache never serves an
answer computed with another value. tests/test_settings_source.py fails when a result-changing constant is
defined in a solver module outside this object.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass


@dataclass(frozen=True)
class SolveSettings:
    # --- the transcription (solver/phased.py)
    seated_share: float = 0.4
    """N1 / N: the seated phase's share of the intervals (1)"""
    step_ratio_range: tuple[float, float] = (0.2, 3.0)
    """bounds on each phase's step over the uniform step T / N (1)"""
    max_step_s: float = 0.12
    """the grid rule: a scenario's uniform step T / N at most this (s); a coarser grid is refused (422)"""
    # --- the seat (model.md, "The seat")
    contact_width_m: float = 0.0005
    """the seat's smoothing width (m): the last stage of model 2.0's continuation, solved directly"""
    penetration_margin_m: float = 0.0005
    """the hips sink at most this far below where they rest seated (m): the seat carries, never throws"""
    # --- the search (solver/solve.py)
    coarse_nodes: int = 30
    """the first solve's grid (1); the scenario's own grid starts from its optimum"""
    hold_shares: tuple[float, ...] = (0.4, 0.25, 0.55)
    """the starts' seat-off guesses, share of the movement, tried in order until one converges (1)"""
    profile_tolerance_Nm: float = 1e-3
    """a profile device is sampled at the optimum's node times, which move with the seat-off: re-solved until its
    torque moves by less than this (N m)"""
    profile_rounds: int = 6
    """... at most this many solves"""
    # --- IPOPT (solver/ipopt.py)
    tol: float = 1e-6
    """IPOPT's tolerance"""
    max_iter: int = 1000
    """IPOPT's iteration cap per call"""
    cold_mu_init: float = 1e-2
    """IPOPT's initial barrier parameter from a guess"""
    warm_mu_init: float = 1e-3
    """... from a coarser optimum or a seed"""
    torque_rate_weight_s2: float = 0.01
    """w of the cost's torque-rate term (s^2), model.md"""

    def as_dict(self) -> dict[str, object]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}


SETTINGS = SolveSettings()
