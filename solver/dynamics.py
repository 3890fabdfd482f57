"""Continuous mechanics of the six-link chain, its seat, and the midpoint discrete Lagrangian (CasADi SX).

Coordinates: absolute link angles from the vertical, theta_i, positive = the link's top tilted forward (+x).
The ankle is a pin at the origin; x points forward, y up. Everything here is symbolic; numbers come in as the
parameter vector described by `ParamLayout`, so one built problem serves every body and scenario.

| symbol      | meaning                                                        | unit        |
|-------------|----------------------------------------------------------------|-------------|
| q, theta    | absolute link angles                                           | rad         |
| v           | angular velocities dq/dt                                        | rad/s       |
| u           | joint torques; u_i acts +u_i on link i and -u_i on link i-1    | N m         |
| d           | a profile device's torque, part of u, known per node; person   | N m         |
|             | = u - d                                                        |             |
| Q           | generalized forces: u_i - u_(i+1) + damping + J^T F_seat       | N m         |
| P_i         | lower joint of link i (P_1 ankle, P_3 hip, P_7 top of head)    | m           |
| G_i         | centre of mass of link i                                       | m           |
| h           | time step T / N                                                | s           |
| y_seat      | height of the seat surface under the hip                       | m           |
| x_anchor    | where the hip sat (the horizontal seat spring's rest point)    | m           |
| eps         | contact smoothing width (continued from 4 mm to 0.5 mm)        | m           |
| alpha_seat  | exponent of the seat spring 0.5*10^(alpha*pen), Eq. (9)        | 1/m         |
| beta_seat   | seat damping, Eq. (9)                                          | N s/m       |
| L_d         | midpoint discrete Lagrangian h*L((q0+q1)/2, (q1-q0)/h)         | J s         |
| mu_seat     | seat friction coefficient: |F_x| <= mu_seat F_y (physical)    | 1           |
| P_k+1/2     | linear momentum of the links over interval k, sum m_i dG_i / h | N s         |
| GRF_k       | floor force at node k: (P_k+1/2 - P_k-1/2)/h + W j - F_seat,k  | N           |
| F_seat,k    | the seat force applied at node k: mean of the adjacent         | N           |
|             | intervals' midpoint forces (what the DEL's f+, f- apply)       |             |
| M_k         | x_cop F_y: -u_ankle - h_ankle GRF_x + x_feet m_feet g          | N m         |
| W           | body weight, g (sum m_i + m_feet)                              | N           |

The floor rows of node k are linear in (GRF_k, M_k), so each splits into a part of interval k (its first node, k)
and a part of interval k-1 (its second node): like the DEL, row_k = fb_(k-1) + fa_k.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from solver import strength_norm
from solver.body import GRAVITY_M_S2, N_LINKS, Body

# Seat constants (model.md, "The seat"; measured to support the seated body with about 4 mm penetration);
# they enter the NLP as parameters (seat_alpha, seat_beta) so that sensitivities can vary them.
SEAT_ALPHA_PER_M = 750.0
SEAT_BETA_NS_M = 4000.0
# The exponent is capped (penetration reaches centimetres during iterations) and continued linearly beyond it.
SEAT_FORCE_CAP_N = 3000.0
# Horizontal seat force, physical variant: friction. Sticking is a compliant spring-damper around where the hip
# sat (a cushion's shear, 1 cm per 50 N), saturated smoothly at the friction cone mu_seat F_y:
# F_x = -mu F_y tanh(F_stick / (mu F_y + F0)), so |F_x| < mu F_y and F_x vanishes with F_y (model.md's prototype).
# A stiffer one (2e4 N/m, 4000 N s/m) made stick-slip events that the grid could not resolve (model 1.1.0).
SEAT_X_STIFFNESS_N_M = 5.0e3
SEAT_X_DAMPING_NS_M = 500.0
SEAT_FRICTION_SMOOTH_N = 1.0  # F0: keeps the ratio finite when the hip carries no load
# Paper variant: Eq. (9)'s two-sided exponential -sign(dx) 0.5 10^(alpha |dx|), made odd and smooth by a
# saturating displacement s tanh(dx / s) inside the exponent (model.md: converged on the 12 paper scenarios);
# at most 0.5 10^(alpha s), about 500 N. Its damper is Eq. (9)'s beta, in contact only.
SEAT_X_PAPER_SATURATION_M = 0.004
# Far from the seat even the exponential spring's tail is switched off, so a standing body feels nothing.
SEAT_FAR_M = 0.02
# Smooth max(F, 0): the damper must never pull the hip down into the seat.
SEAT_FORCE_SMOOTH_N = 1.0
# u -> the extensor's sign per joint (solver.conditions.EXTENSOR_SIGN, defined here for the strength rows).
EXTENSOR_SIGN_U = strength_norm.U_EXTENSOR_SIGN
STRENGTH_ROW_SCALE_NM = 100.0  # the strength rows in hundreds of N m, as the NLP sees torques


class ParamLayout:
    """Named views into the NLP parameter vector (never bare slicing at call sites)."""

    fields: tuple[tuple[str, int], ...] = (
        ("mass", N_LINKS),
        ("length", N_LINKS),
        ("com", N_LINKS),
        ("inertia", N_LINKS),
        ("stiffness", N_LINKS),
        ("damping", N_LINKS),
        ("gravity", 1),
        ("h", 1),
        ("y_seat", 1),
        ("x_anchor", 1),
        ("eps", 1),
        ("seat_on", 1),
        ("alpha", N_LINKS),
        ("w_rate", 1),
        ("seat_alpha", 1),
        ("seat_beta", 1),
        ("cost_scale", 1),
        ("seat_paper", 1),  # 1: Eq. (9)'s horizontal seat force (paper variant); 0: friction (physical)
        ("mu_seat", 1),
        ("mu_floor", 1),
        ("heel_x", 1),
        ("toe_x", 1),
        ("ankle_h", 1),
        ("feet_mass", 1),
        ("feet_com_x", 1),
        # the person's strength (solver/strength_norm.py): per joint, extensor then flexor, STRENGTH_FIELDS each
        ("strength", N_LINKS * 2 * 7),
        ("person_share", N_LINKS),  # the share of u the person supplies (1 - a share device's share)
    )

    def __init__(self) -> None:
        self.slices: dict[str, slice] = {}
        start = 0
        for name, size in self.fields:
            self.slices[name] = slice(start, start + size)
            start += size
        self.size = start

    def view(self, p: ca.SX) -> dict[str, ca.SX]:
        return {name: p[s] for name, s in self.slices.items()}

    def pack(self, **values: float | np.ndarray) -> np.ndarray:
        missing = set(self.slices) - set(values)
        if missing:
            raise KeyError(f"parameters missing: {sorted(missing)}")
        out = np.zeros(self.size)
        for name, s in self.slices.items():
            out[s] = values[name]
        return out


LAYOUT = ParamLayout()


def body_params(body: Body) -> dict[str, np.ndarray | float]:
    return {
        "mass": body.mass_kg,
        "length": body.length_m,
        "com": body.com_m,
        "inertia": body.inertia_kgm2,
        "stiffness": body.stiffness_Nm_rad,
        "damping": body.damping_Nms_rad,
        "gravity": GRAVITY_M_S2,
    }


@dataclass
class Symbols:
    q: ca.SX
    v: ca.SX
    u: ca.SX
    p: ca.SX
    par: dict[str, ca.SX]


def _anatomical(theta: ca.SX) -> ca.SX:
    """Anatomical angles (dorsiflexion, knee, hip, lumbar, thoracic, neck flexion) of absolute link angles."""
    rel = [theta[0], theta[0] - theta[1]] + [theta[i] - theta[i - 1] for i in range(2, N_LINKS)]
    return ca.vertcat(*rel)


def _unit(theta: ca.SX) -> ca.SX:
    return ca.vertcat(ca.sin(theta), ca.cos(theta))


def joints_and_coms(q: ca.SX, par: dict[str, ca.SX]) -> tuple[list[ca.SX], list[ca.SX]]:
    """P_1..P_7 (lower joint of each link and the top of the head) and G_1..G_6."""
    joints = [ca.SX.zeros(2)]
    coms = []
    for i in range(N_LINKS):
        e = _unit(q[i])
        coms.append(joints[i] + par["com"][i] * e)
        joints.append(joints[i] + par["length"][i] * e)
    return joints, coms


def kinetic_energy(q: ca.SX, v: ca.SX, par: dict[str, ca.SX]) -> ca.SX:
    _, coms = joints_and_coms(q, par)
    total = ca.SX(0)
    for i in range(N_LINKS):
        vg = ca.jtimes(coms[i], q, v)
        total += 0.5 * par["mass"][i] * ca.dot(vg, vg) + 0.5 * par["inertia"][i] * v[i] ** 2
    return total


def potential_energy(q: ca.SX, par: dict[str, ca.SX]) -> ca.SX:
    """Gravity and the trunk springs, at rest at zero relative angle."""
    _, coms = joints_and_coms(q, par)
    total = ca.SX(0)
    for i in range(N_LINKS):
        total += par["mass"][i] * par["gravity"] * coms[i][1]
    for i in range(1, N_LINKS):
        total += 0.5 * par["stiffness"][i] * (q[i] - q[i - 1]) ** 2
    return total


def lagrangian(q: ca.SX, v: ca.SX, par: dict[str, ca.SX]) -> ca.SX:
    return kinetic_energy(q, v, par) - potential_energy(q, par)


def energy(q: ca.SX, v: ca.SX, par: dict[str, ca.SX]) -> ca.SX:
    return kinetic_energy(q, v, par) + potential_energy(q, par)


def _sigmoid(x: ca.SX) -> ca.SX:
    return 0.5 * (1.0 + ca.tanh(0.5 * x))  # 1/(1+exp(-x)) without overflow far from contact


def _smooth_pos(x: ca.SX, scale: float) -> ca.SX:
    return 0.5 * (x + ca.sqrt(x**2 + scale**2))


def seat_force(q: ca.SX, v: ca.SX, par: dict[str, ca.SX]) -> ca.SX:
    """Force of the chair on the hip, (F_x, F_y): the paper's Eq. (9), smoothed for a gradient solver."""
    joints, _ = joints_and_coms(q, par)
    hip = joints[2]
    hip_vel = ca.jtimes(hip, q, v)
    pen = par["y_seat"] - hip[1]
    pen_rate = -hip_vel[1]
    # Exponential spring 0.5*10^(alpha*pen): smooth in itself; capped in exponent, continued linearly (C1).
    e = par["seat_alpha"] * np.log(10.0) * pen
    e_cap = float(np.log(2.0 * SEAT_FORCE_CAP_N))
    spring = ca.if_else(e < e_cap, 0.5 * ca.exp(ca.fmin(e, e_cap)), SEAT_FORCE_CAP_N * (1 + e - e_cap))
    contact = _sigmoid(pen / par["eps"])  # the damper and the horizontal force act only in contact
    far = _sigmoid((pen + SEAT_FAR_M) / 0.005)
    fy = far * _smooth_pos(spring + contact * par["seat_beta"] * pen_rate, SEAT_FORCE_SMOOTH_N)
    dx = hip[0] - par["x_anchor"]
    stick = SEAT_X_STIFFNESS_N_M * dx + SEAT_X_DAMPING_NS_M * hip_vel[0]
    cone = par["mu_seat"] * fy
    friction = -cone * ca.tanh(stick / (cone + SEAT_FRICTION_SMOOTH_N))
    s = SEAT_X_PAPER_SATURATION_M
    e_x = par["seat_alpha"] * np.log(10.0) * s * ca.tanh(dx / s)
    paper = -contact * (ca.sinh(e_x) + par["seat_beta"] * hip_vel[0])
    fx = par["seat_paper"] * paper + (1.0 - par["seat_paper"]) * friction
    return par["seat_on"] * ca.vertcat(fx, fy)


def links_momentum(q0: ca.SX, q1: ca.SX, par: dict[str, ca.SX]) -> ca.SX:
    """P_k+1/2 = sum m_i (G_i(q1) - G_i(q0)) / h: the links' linear momentum over one interval, N s."""
    _, g0 = joints_and_coms(q0, par)
    _, g1 = joints_and_coms(q1, par)
    total = ca.SX.zeros(2)
    for i in range(N_LINKS):
        total += par["mass"][i] * (g1[i] - g0[i])
    return total / par["h"]


def body_weight(par: dict[str, ca.SX]) -> ca.SX:
    return par["gravity"] * (ca.sum1(par["mass"]) + par["feet_mass"])


FLOOR_ROWS = ("cop_after_heel", "cop_before_toe", "friction_forward", "friction_backward")

# Per joint and direction in the parameter block "strength": the available torque's isometric peak (N m, both
# legs summed at the ankle, knee and hip) and the shape of its angle and velocity factors (strength_norm).
STRENGTH_FIELDS = ("peak_Nm", "c2", "c3", "c4", "c5", "eccentric_plateau", "eccentric_scale_rad_s")
STRENGTH_ROWS = 2 * N_LINKS  # per interval: each joint's extensors, then its flexors, >= 0


@dataclass
class _Coefficients:
    """One joint's one direction as strength_norm's functions read it, from the NLP's parameters."""

    c2: ca.SX
    c3: ca.SX
    c4: ca.SX
    c5: ca.SX
    eccentric_plateau: ca.SX
    eccentric_scale_rad_s: ca.SX


def strength_rows(r: ca.SX, rdot: ca.SX, person: ca.SX, par: dict[str, ca.SX]) -> ca.SX:
    """The person's torque within their strength at angle r and speed rdot (anatomical, rad and rad/s): per joint
    (available extensor torque - the extensor torque used) / U and (available flexor torque - the flexor torque
    used) / U, each >= 0. person is the person's torque in the sign of u (EXTENSOR_SIGN gives the extensor's)."""
    k = len(STRENGTH_FIELDS)
    block = par["strength"]
    ext_rows: list[ca.SX] = []
    flex_rows: list[ca.SX] = []
    for i in range(N_LINKS):
        extensor_used = EXTENSOR_SIGN_U[i] * person[i]
        for d, rows in ((0, ext_rows), (1, flex_rows)):
            base = (2 * i + d) * k
            peak = block[base]
            c = _Coefficients(*(block[base + j] for j in range(1, k)))
            shortening = -rdot[i] if d == 0 else rdot[i]
            available = peak * strength_norm.available_share(c, r[i], shortening, xp=ca)
            used = extensor_used if d == 0 else -extensor_used
            rows.append((available - used) / STRENGTH_ROW_SCALE_NM)
    return ca.vertcat(*ext_rows, *flex_rows)  # type: ignore[no-any-return]


def floor_rows(grf: ca.SX, moment: ca.SX, par: dict[str, ca.SX]) -> ca.SX:
    """The floor's conditions at a node, each >= 0, in body weights (moments per foot length): the centre of
    pressure x_cop = M / F_y between heel and toe (x_heel F_y <= M <= x_toe F_y, which also makes F_y >= 0), and
    floor friction |F_x| <= mu_floor F_y. Linear in (GRF, M), so they split over the two intervals of a node."""
    w = body_weight(par)
    fx, fy = grf[0], grf[1]
    lever = par["toe_x"] - par["heel_x"]
    return ca.vertcat(
        (moment - par["heel_x"] * fy) / (w * lever),
        (par["toe_x"] * fy - moment) / (w * lever),
        (par["mu_floor"] * fy - fx) / w,
        (par["mu_floor"] * fy + fx) / w,
    )


def generalized_forces(q: ca.SX, v: ca.SX, u: ca.SX, par: dict[str, ca.SX]) -> ca.SX:
    """Q = B u (Eq. 6) + trunk damping + J^T F_seat (the seat acts at the hip joint)."""
    u_next = ca.vertcat(u[1:], 0)
    forces = u - u_next
    for i in range(1, N_LINKS):
        f = par["damping"][i] * (v[i] - v[i - 1])
        forces[i] -= f
        forces[i - 1] += f
    joints, _ = joints_and_coms(q, par)
    hip_jac = ca.jacobian(joints[2], q)
    return forces + hip_jac.T @ seat_force(q, v, par)


def symbols() -> Symbols:
    q = ca.SX.sym("q", N_LINKS)
    v = ca.SX.sym("v", N_LINKS)
    u = ca.SX.sym("u", N_LINKS)
    p = ca.SX.sym("p", LAYOUT.size)
    return Symbols(q, v, u, p, LAYOUT.view(p))


def continuous_functions() -> dict[str, ca.Function]:
    """Named point-wise functions used in post-processing and tests."""
    s = symbols()
    joints, coms = joints_and_coms(s.q, s.par)
    lag = lagrangian(s.q, s.v, s.par)
    dl_dv = ca.gradient(lag, s.v)
    dl_dq = ca.gradient(lag, s.q)
    qf = generalized_forces(s.q, s.v, s.u, s.par)
    mass_matrix = ca.jacobian(dl_dv, s.v)
    # M(q) a + c(q, v) = Q  with  c = d/dt(dL/dv)|_(a=0) - dL/dq
    bias = ca.jtimes(dl_dv, s.q, s.v) - dl_dq
    return {
        "points": ca.Function(
            "points", [s.q, s.p], [ca.horzcat(*joints), ca.horzcat(*coms)], ["q", "p"], ["joints", "coms"]
        ),
        "seat_force": ca.Function(
            "seat_force", [s.q, s.v, s.p], [seat_force(s.q, s.v, s.par)], ["q", "v", "p"], ["F"]
        ),
        "generalized_forces": ca.Function(
            "generalized_forces", [s.q, s.v, s.u, s.p], [qf], ["q", "v", "u", "p"], ["Q"]
        ),
        "energy": ca.Function("energy", [s.q, s.v, s.p], [energy(s.q, s.v, s.par)], ["q", "v", "p"], ["E"]),
        "mass_matrix": ca.Function("mass_matrix", [s.q, s.p], [mass_matrix], ["q", "p"], ["M"]),
        "bias": ca.Function("bias", [s.q, s.v, s.p], [bias], ["q", "v", "p"], ["c"]),
        "potential_gradient": ca.Function(
            "potential_gradient",
            [s.q, s.p],
            [ca.substitute(-dl_dq, s.v, ca.DM.zeros(N_LINKS))],
            ["q", "p"],
            ["dV"],
        ),
    }


def _pointwise(builder) -> ca.Function:  # type: ignore[no-untyped-def]
    # Differentiation needs pure symbols; a Function of (q, v, u, p) can then be called on expressions.
    s = symbols()
    return ca.Function(builder.__name__.strip("_"), [s.q, s.v, s.u, s.p], [builder(s.q, s.v, s.u, s.par)])


def _lagrangian_quv(q: ca.SX, v: ca.SX, u: ca.SX, par: dict[str, ca.SX]) -> ca.SX:
    return lagrangian(q, v, par)


def discrete_lagrangian(q0: ca.SX, q1: ca.SX, p: ca.SX) -> ca.SX:
    h = LAYOUT.view(p)["h"]
    lag = _pointwise(_lagrangian_quv)
    return h * lag(0.5 * (q0 + q1), (q1 - q0) / h, ca.SX.zeros(N_LINKS), p)


def _seat_pointwise(q: ca.SX, v: ca.SX, u: ca.SX, par: dict[str, ca.SX]) -> ca.SX:
    return seat_force(q, v, par)


def interval_function() -> ca.Function:
    """One interval [k, k+1] of the forced DEL equations, of the floor's conditions and of the cost.

    Outputs a = D1 L_d(q0, q1) + f-, b = D2 L_d(q0, q1) + f+, with f- = f+ = (h/2) Q at the interval midpoint,
    and the interval's share of J (trapezoidal effort plus torque-rate term). The DEL at an inner node k is
    b_(k-1) + a_k = 0; the Legendre transforms give p_0 = -a_0 and p_N = b_(N-1). Likewise fa (node k's share of
    its floor rows, `floor_rows`) and fb (node k+1's): the rows of an inner node k are fb_(k-1) + fa_k >= 0. The
    seat force applied over the interval is its midpoint value F (output "seat"), the same one that enters Q.

    u0, u1 are the total joint torques (person and device): the body feels them all. d0, d1 are a profile
    device's torques at the two nodes (zeros without one): the cost counts the person's torques u - d only, in
    the effort and in the torque-rate term. a, b, fa, fb do not depend on d; the cost is quadratic in u - d, so
    its Hessian in u does not depend on d either, only its gradient does.
    """
    q0 = ca.SX.sym("q0", N_LINKS)
    q1 = ca.SX.sym("q1", N_LINKS)
    u0 = ca.SX.sym("u0", N_LINKS)
    u1 = ca.SX.sym("u1", N_LINKS)
    d0 = ca.SX.sym("d0", N_LINKS)
    d1 = ca.SX.sym("d1", N_LINKS)
    p = ca.SX.sym("p", LAYOUT.size)
    par = LAYOUT.view(p)
    h = par["h"]
    q_mid, v_mid = 0.5 * (q0 + q1), (q1 - q0) / h
    ld = discrete_lagrangian(q0, q1, p)
    forces = _pointwise(generalized_forces)
    force = 0.5 * h * forces(q_mid, v_mid, 0.5 * (u0 + u1), p)
    a = ca.gradient(ld, q0) + force
    b = ca.gradient(ld, q1) + force
    # --- the floor: node k's share (this interval's first node) and node k+1's
    seat = _pointwise(_seat_pointwise)(q_mid, v_mid, ca.SX.zeros(N_LINKS), p)
    rate = links_momentum(q0, q1, par) / h
    half_weight = ca.vertcat(0.0, 0.5 * body_weight(par))
    grf_a = rate - 0.5 * seat + half_weight
    grf_b = -rate - 0.5 * seat + half_weight
    half_feet = 0.5 * par["feet_com_x"] * par["feet_mass"] * par["gravity"]
    moment_a = -u0[0] - par["ankle_h"] * grf_a[0] + half_feet  # the ankle torque of node k, once
    moment_b = -par["ankle_h"] * grf_b[0] + half_feet
    fa = floor_rows(grf_a, moment_a, par)
    fb = floor_rows(grf_b, moment_b, par)
    # --- the person's strength at the interval's midpoint: angle, speed and torque
    r_mid, r_rate = _anatomical(q_mid), _anatomical(v_mid)
    person_mid = par["person_share"] * 0.5 * (u0 + u1) - 0.5 * (d0 + d1)
    strength = strength_rows(r_mid, r_rate, person_mid, par)
    # --- the cost
    person0, person1 = u0 - d0, u1 - d1
    effort = 0.5 * h * (ca.dot(par["alpha"], person0**2) + ca.dot(par["alpha"], person1**2))
    rate_cost = par["w_rate"] * h * ca.sumsqr((person1 - person0) / h)
    cost = (effort + rate_cost) / par["cost_scale"]
    return ca.Function(
        "interval",
        [q0, q1, u0, u1, d0, d1, p],
        [a, b, cost, fa, fb, seat, strength],
        ["q0", "q1", "u0", "u1", "d0", "d1", "p"],
        ["a", "b", "cost", "fa", "fb", "seat", "strength"],
    )
