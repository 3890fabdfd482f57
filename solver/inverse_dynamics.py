"""Recursive Newton-Euler inverse dynamics of the chain, in numpy, independent of the Lagrangian code.

Used to check the solver's torques on its own trajectory. Planar, z moments counter-clockwise positive; the
model's
forward tilt (theta positive) is clockwise, so the angular acceleration of link i about z is -theta_dd_i.

| symbol | meaning                                                        | unit  |
|--------|----------------------------------------------------------------|-------|
| F_i    | force of link i-1 (or the ground) on link i at joint P_i       | N     |
| U_i    | total joint torque at i in the u sign (active + spring/damper) | N m   |
| e_i    | unit vector of link i, (sin theta_i, cos theta_i)              | 1     |
"""

from __future__ import annotations

import numpy as np

from solver.body import GRAVITY_M_S2, N_LINKS, Body


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def joint_torques(
    body: Body,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    seat_force: np.ndarray | None = None,
    gravity: float = GRAVITY_M_S2,
) -> np.ndarray:
    """Active joint torques u (model sign) that produce accelerations qdd at state (q, qd).

    seat_force (F_x, F_y) acts on the thigh's upper end (the hip joint), as in the model.
    """
    seat = np.zeros(2) if seat_force is None else np.asarray(seat_force, dtype=float)
    e = np.stack([np.sin(q), np.cos(q)], axis=1)
    e_perp = np.stack([np.cos(q), -np.sin(q)], axis=1)  # d e / d theta
    joints = [np.zeros(2)]
    acc_joint = [np.zeros(2)]
    coms, acc_com = [], []
    for i in range(N_LINKS):
        tangential = qdd[i] * e_perp[i] - qd[i] ** 2 * e[i]
        coms.append(joints[i] + body.com_m[i] * e[i])
        acc_com.append(acc_joint[i] + body.com_m[i] * tangential)
        joints.append(joints[i] + body.length_m[i] * e[i])
        acc_joint.append(acc_joint[i] + body.length_m[i] * tangential)
    g_vec = np.array([0.0, -gravity])
    total = np.zeros(N_LINKS + 1)  # U_i, U_7 = 0
    force_above = np.zeros(2)  # F_(i+1)
    for i in reversed(range(N_LINKS)):
        external = seat if i == 1 else np.zeros(2)
        force = body.mass_kg[i] * (acc_com[i] - g_vec) + force_above - external
        # I alpha_z = -U_i + U_(i+1) + (P_i - G_i) x F_i - (P_(i+1) - G_i) x F_(i+1) + r_ext x F_ext
        moment = (
            _cross(joints[i] - coms[i], force)
            - _cross(joints[i + 1] - coms[i], force_above)
            + _cross(joints[2] - coms[i], external)
        )
        total[i] = total[i + 1] + moment + body.inertia_kgm2[i] * qdd[i]
        force_above = force
    passive = np.zeros(N_LINKS)
    for i in range(1, N_LINKS):
        passive[i] = -body.stiffness_Nm_rad[i] * (q[i] - q[i - 1]) - body.damping_Nms_rad[i] * (
            qd[i] - qd[i - 1]
        )
    return total[:N_LINKS] - passive
