"""Model 3.0's transcription: the rise in two phases, seated and standing up, with the seat-off time a decision.

Phase 1 (seated, intervals 0 .. N1-1) has the step h1 = t_s / N1; the seat carries the hips, which never leave it
(penetration >= 0 at every phase-1 node) and are unloaded at the switch (penetration 0 at node N1, where the
spring's force is 0.5 N). Phase 2 (standing up, intervals N1 .. N-1) has the step h2 = (T - t_s) / N2; the seat
is switched off and the hips stay above it (penetration <= 0). The discrete Euler-Lagrange equations hold at every
inner node, node N1 too, where the two steps meet. So the seat can neither throw the body (it cannot leave the
seat before t_s, nor touch it after) nor be misreported (seat-off is the switch itself).

The floor's rows (centre of pressure, friction) are written in impulse form: each interval's share of a node's
row is multiplied by its step over the uniform one (eta_k), so at the switch node the momentum change is balanced
over the dual cell (h_(N1-1) + h_N1) / 2; on a uniform grid the rows are those of solver/problem.py.

Each node carries its interval's step, scaled: eta_k = h_k / (T / N). Within a phase the steps are equal (linear
rows eta_(k+1) = eta_k), and N1 eta_0 + N2 eta_(N1) = N. Keeping h on the node keeps every interval's equations
local to its two nodes, so the Jacobian and the Hessian stay block-banded.

| symbol | meaning                                                                  | unit |
|--------|--------------------------------------------------------------------------|------|
| N1, N2 | intervals of the seated and the standing-up phase (N1 + N2 = N)          | 1    |
| t_s    | seat-off: the phase switch, N1 h1                                        | s    |
| eta_k  | interval k's step over the uniform one, h_k / (T/N); eta_N unused (1)    | 1    |
| pen_k  | seat penetration at node k over MAX_PENETRATION_M                        | 1    |
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from solver.body import N_LINKS
from solver.dynamics import LAYOUT, STRENGTH_ROWS, interval_function
from solver.problem import (
    ANAT_TO_ABS,
    MAX_PENETRATION_M,
    N_FLOOR_ROWS,
    ROWS_PER_NODE,
    U_SCALE_NM,
    ParameterViews,
)

NODE_VARS = 2 * N_LINKS + 1  # [r_k, s_k, eta_k]
_H = LAYOUT.slices["h"].start
_SEAT_ON = LAYOUT.slices["seat_on"].start


def seated_intervals(num_intervals: int, share: float) -> int:
    """N1: the seated phase's share of the intervals (at least 2 in each phase)."""
    return int(min(max(round(share * num_intervals), 2), num_intervals - 2))


@dataclass(frozen=True)
class PhasedViews:
    """The flat decision vector, node-major: [r_0, s_0, eta_0, r_1, s_1, eta_1, ...]."""

    num_intervals: int
    seated: int  # N1

    @property
    def size(self) -> int:
        return NODE_VARS * (self.num_intervals + 1)

    def split(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(r rad, u N m, eta) as (N+1, 6), (N+1, 6), (N+1,)."""
        grid = np.asarray(w, dtype=float).reshape(self.num_intervals + 1, NODE_VARS)
        return grid[:, :N_LINKS].copy(), grid[:, N_LINKS : 2 * N_LINKS] * U_SCALE_NM, grid[:, -1].copy()

    def join(self, r: np.ndarray, u: np.ndarray, eta: np.ndarray) -> np.ndarray:
        return np.hstack([r, np.asarray(u) / U_SCALE_NM, np.asarray(eta).reshape(-1, 1)]).ravel()

    def times(self, w: np.ndarray, duration_s: float) -> np.ndarray:
        """Node times, s, (N+1,)."""
        _, _, eta = self.split(w)
        h = eta[:-1] * duration_s / self.num_intervals
        return np.concatenate([[0.0], np.cumsum(h)])

    def seat_off_s(self, w: np.ndarray, duration_s: float) -> float:
        return float(self.times(w, duration_s)[self.seated])


@dataclass(frozen=True)
class PhasedRows:
    """g: node rows (N+1, 10) as in solver.problem, then the penetration of every node (N+1), then the step rows
    (equal steps within each phase, and the duration row), then each interval's strength rows (>= 0: the person's
    torque within their strength at the interval's midpoint, solver.dynamics.strength_rows)."""

    num_intervals: int
    seated: int

    @property
    def num_node_rows(self) -> int:
        return ROWS_PER_NODE * (self.num_intervals + 1)

    @property
    def num_step_rows(self) -> int:
        return (self.seated - 1) + (self.num_intervals - self.seated - 1) + 1

    @property
    def first_strength_row(self) -> int:
        return self.num_node_rows + self.num_intervals + 1 + self.num_step_rows

    @property
    def size(self) -> int:
        return self.first_strength_row + STRENGTH_ROWS * self.num_intervals

    def bounds(self, balanced: bool) -> tuple[np.ndarray, np.ndarray]:
        n, n1 = self.num_intervals, self.seated
        lo = np.zeros((n + 1, ROWS_PER_NODE))
        hi = np.zeros((n + 1, ROWS_PER_NODE))
        lo[:, N_LINKS:] = -np.inf
        hi[:, N_LINKS:] = np.inf
        if balanced:
            lo[1:n, N_LINKS:] = 0.0
        pen_lo = np.full(n + 1, -np.inf)
        pen_hi = np.zeros(n + 1)
        pen_lo[: n1 + 1] = 0.0  # seated: the hips stay on the seat
        pen_hi[:n1] = 1.0  # ... at most MAX_PENETRATION_M deep
        # node n1: penetration 0 (unloaded); standing up: above the seat
        steps = np.zeros(self.num_step_rows)
        strength = np.zeros(STRENGTH_ROWS * n)
        return (
            np.concatenate([lo.ravel(), pen_lo, steps, strength]),
            np.concatenate([hi.ravel(), pen_hi, steps, np.full(strength.size, np.inf)]),
        )


@dataclass
class PhasedProblem:
    num_intervals: int
    seated: int
    nlp: dict[str, ca.MX]

    @property
    def views(self) -> PhasedViews:
        return PhasedViews(self.num_intervals, self.seated)

    @property
    def rows(self) -> PhasedRows:
        return PhasedRows(self.num_intervals, self.seated)

    @property
    def params(self) -> ParameterViews:
        return ParameterViews(self.num_intervals)


def _interval_params(par: ca.MX, eta: ca.MX, seated: int, n: int) -> ca.MX:
    """Per interval, the LAYOUT params with its own step h_k = eta_k T/N and the seat on in phase 1 only."""
    h_ref = par[_H]
    h_row = ca.reshape(eta, 1, n) * h_ref
    seat_row = ca.DM(np.r_[np.ones(seated), np.zeros(n - seated)].reshape(1, n)) * par[_SEAT_ON]
    rep = ca.repmat(par, 1, n)
    return ca.vertcat(rep[:_H, :], h_row, rep[_H + 1 : _SEAT_ON, :], seat_row, rep[_SEAT_ON + 1 :, :])


def build_phased(num_intervals: int, seated: int) -> PhasedProblem:
    n, n1 = num_intervals, seated
    views = PhasedViews(n, n1)
    w = ca.MX.sym("w", views.size)
    p = ca.MX.sym("p", ParameterViews(n).size)
    par, device = ParameterViews(n).symbolic(p)
    grid = ca.reshape(w, NODE_VARS, n + 1)
    r = grid[:N_LINKS, :]
    q = ca.mtimes(ca.DM(ANAT_TO_ABS), r)
    u = grid[N_LINKS : 2 * N_LINKS, :] * U_SCALE_NM
    eta = grid[2 * N_LINKS, :]
    pars = _interval_params(par, eta[:, :n], n1, n)
    interval = interval_function().map(n, "serial")
    a, b, cost, fa, fb, _, strength = interval(
        q[:, :n], q[:, 1:], u[:, :n], u[:, 1:], device[:, :n], device[:, 1:], pars
    )
    residual_scale = 1.0 / (par[_H] * U_SCALE_NM)
    # the floor rows in impulse form: each interval's share times its step over the uniform one, so that a node
    # between two steps balances the momentum change over its dual cell (h_(k-1) + h_k) / 2
    cell = ca.repmat(eta[:, :n], N_FLOOR_ROWS, 1)
    a_rows = ca.vertcat(a * residual_scale, fa * cell)
    b_rows = ca.vertcat(b * residual_scale, fb * cell)
    g = ca.horzcat(a_rows[:, 0], b_rows[:, : n - 1] + a_rows[:, 1:], b_rows[:, n - 1])
    length = par[LAYOUT.slices["length"]]
    hip_y = length[0] * ca.cos(q[0, :]) + length[1] * ca.cos(q[1, :])
    pen = (par[LAYOUT.slices["y_seat"]] - hip_y) / MAX_PENETRATION_M
    steps = ca.vertcat(
        ca.vec(eta[:, 1:n1] - eta[:, : n1 - 1]),
        ca.vec(eta[:, n1 + 1 : n] - eta[:, n1 : n - 1]),
        n1 * eta[:, 0] + (n - n1) * eta[:, n1] - n,
    )
    nlp = {
        "x": w,
        "p": p,
        "f": ca.sum2(cost),
        "g": ca.vertcat(ca.vec(g), ca.vec(pen), steps, ca.vec(strength)),
    }
    return PhasedProblem(n, n1, nlp)
