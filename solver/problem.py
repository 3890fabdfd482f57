"""The DMOC nonlinear program for N nodes: variables, objective, dynamics, boundary conditions (symbolic
only).

Built once per node count; every scenario and body enters through the parameter vector and the bounds, so the
built (and compiled) problem is reused. Decision variables are anatomical angles and scaled torques, node
by node.

| symbol | meaning                                                                    | unit  |
|--------|----------------------------------------------------------------------------|-------|
| N      | number of intervals (num_nodes); nodes k = 0..N                            | 1     |
| r_k    | anatomical angles at node k (dorsiflexion, knee, hip, lumbar, thoracic,    | rad   |
|        | neck flexion); theta = A r                                                 |       |
| s_k    | scaled joint torques u_k / U_SCALE                                         | 1     |
| a_k,b_k| D1/D2 L_d + f of interval k (see dynamics.interval_function)               | N m s |
| d_k    | a profile device's torque at node k (sign of u); known, so a parameter     | N m   |
| D      | [d_0 ... d_N], 6 x (N+1); zero without a device                            | N m   |
| J      | sum over intervals of the trapezoidal effort and torque-rate terms of the  | 1     |
|        | person's torque u - d                                                      |       |
| c_k    | node k's rows: the scaled DEL residual (6, = 0) and the floor's conditions | 1     |
|        | (4, >= 0 at inner nodes of the physical variant; free otherwise)           |       |

The NLP's parameter vector is p = [LAYOUT params; vec(D)] (`ParameterViews`): the dynamics see the total torque
u, the cost the person's u - d.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from solver.body import N_LINKS
from solver.dynamics import FLOOR_ROWS, LAYOUT

U_SCALE_NM = 100.0  # torques are hundreds of N m: the NLP sees u / U_SCALE
# The hip may not sink more than this into the seat: keeps IPOPT out of the exponential spring's far range.
MAX_PENETRATION_M = 0.01
N_VARS_PER_NODE = 2 * N_LINKS
N_FLOOR_ROWS = len(FLOOR_ROWS)
ROWS_PER_NODE = N_LINKS + N_FLOOR_ROWS  # c_k: DEL rows first, then the floor's

# theta = ANAT_TO_ABS @ r: theta1 = r1 (dorsiflexion), theta2 = theta1 - knee flexion,
# theta3 = theta2 + hip flexion, theta(i) = theta(i-1) + trunk/neck flexion for i = 4..6.
ANAT_TO_ABS = np.zeros((N_LINKS, N_LINKS))
for _i in range(N_LINKS):
    ANAT_TO_ABS[_i, 0] = 1.0
    for _j in range(1, _i + 1):
        ANAT_TO_ABS[_i, _j] = -1.0 if _j == 1 else 1.0
ABS_TO_ANAT = np.linalg.inv(ANAT_TO_ABS)


@dataclass(frozen=True)
class VariableViews:
    """Where each quantity lives in the flat decision vector w (node-major: [r_0, s_0, r_1, s_1, ...])."""

    num_intervals: int

    @property
    def size(self) -> int:
        return N_VARS_PER_NODE * (self.num_intervals + 1)

    def split(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(r, u) as arrays of shape (N+1, 6): angles in rad, torques in N m."""
        grid = np.asarray(w, dtype=float).reshape(self.num_intervals + 1, N_VARS_PER_NODE)
        return grid[:, :N_LINKS].copy(), grid[:, N_LINKS:] * U_SCALE_NM

    def join(self, r: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.hstack([r, np.asarray(u) / U_SCALE_NM]).ravel()


@dataclass(frozen=True)
class ParameterViews:
    """Where each part lives in the NLP's parameter vector p = [LAYOUT params; vec(D)].

    D is 6 x (N+1), one column per node; vec stacks the columns, so vec(D) is node-major: [d_0, d_1, ...]."""

    num_intervals: int

    @property
    def device_size(self) -> int:
        return N_LINKS * (self.num_intervals + 1)

    @property
    def size(self) -> int:
        return LAYOUT.size + self.device_size

    def pack(self, layout: np.ndarray, device: np.ndarray) -> np.ndarray:
        """layout: LAYOUT params; device: d per node, (N+1, 6), N m in the sign of u."""
        layout = np.asarray(layout, dtype=float).ravel()
        device = np.asarray(device, dtype=float)
        if layout.size != LAYOUT.size or device.shape != (self.num_intervals + 1, N_LINKS):
            raise ValueError(
                f"parameters of shape {layout.shape} and {device.shape}; expected ({LAYOUT.size},) and "
                f"({self.num_intervals + 1}, {N_LINKS})"
            )
        return np.concatenate([layout, device.ravel()])  # row-major (N+1, 6) = node-major vec(D)

    def split(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(LAYOUT params, device torques (N+1, 6)) of a numeric p."""
        p = np.asarray(p, dtype=float).ravel()
        return p[: LAYOUT.size].copy(), p[LAYOUT.size :].reshape(self.num_intervals + 1, N_LINKS).copy()

    def symbolic(self, p: ca.MX) -> tuple[ca.MX, ca.MX]:
        """(LAYOUT params, D as 6 x (N+1)) of a symbolic p."""
        return p[: LAYOUT.size], ca.reshape(p[LAYOUT.size :], N_LINKS, self.num_intervals + 1)
