"""The two-phase NLP's constraint Jacobian and Lagrangian Hessian, assembled from one interval's blocks (as
solver/derivatives.py does for the uniform grid), now with each node's step eta_k among its variables.

| symbol   | meaning                                                                   | unit |
|----------|---------------------------------------------------------------------------|------|
| z_k      | the 26 variables of interval k: [r_k, s_k, eta_k, r_(k+1), s_(k+1), eta_(k+1)] | -    |
| on_k     | 1 in the seated phase, 0 after: the seat's switch of interval k            | 1    |
| l_k      | sigma J_k + lambda_k . a'_k + lambda_(k+1) . b'_k + mu pen terms          | 1    |

The step rows (equal steps within a phase, the duration row) are linear: constant Jacobian entries, no Hessian.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from solver.body import N_LINKS
from solver.dynamics import LAYOUT, STRENGTH_ROWS, interval_function
from solver.phased import _H, _SEAT_ON, NODE_VARS, PhasedProblem, PhasedRows
from solver.problem import ANAT_TO_ABS, MAX_PENETRATION_M, ROWS_PER_NODE, U_SCALE_NM, ParameterViews

BLOCK = 2 * NODE_VARS  # 26


def _with_step(p: ca.SX, eta: ca.SX, on: ca.SX) -> ca.SX:
    return ca.vertcat(p[:_H], eta * p[_H], p[_H + 1 : _SEAT_ON], on * p[_SEAT_ON], p[_SEAT_ON + 1 :])


def _interval_in_z(z: ca.SX, d0: ca.SX, d1: ca.SX, p: ca.SX, on: ca.SX):  # type: ignore[no-untyped-def]
    """a', b' (scaled as in the NLP), cost, pen(node k), pen(node k+1) of interval k in its variables z."""
    par = LAYOUT.view(p)
    a_mat = ca.DM(ANAT_TO_ABS)
    q0 = a_mat @ z[0:N_LINKS]
    u0 = U_SCALE_NM * z[N_LINKS : 2 * N_LINKS]
    eta0 = z[2 * N_LINKS]
    q1 = a_mat @ z[NODE_VARS : NODE_VARS + N_LINKS]
    u1 = U_SCALE_NM * z[NODE_VARS + N_LINKS : NODE_VARS + 2 * N_LINKS]
    a, b, cost, fa, fb, _, strength = interval_function()(q0, q1, u0, u1, d0, d1, _with_step(p, eta0, on))
    scale = 1.0 / (par["h"] * U_SCALE_NM)

    def pen(q: ca.SX) -> ca.SX:
        hip_y = par["length"][0] * ca.cos(q[0]) + par["length"][1] * ca.cos(q[1])
        return (par["y_seat"] - hip_y) / MAX_PENETRATION_M

    rows_a, rows_b = ca.vertcat(a * scale, fa * eta0), ca.vertcat(b * scale, fb * eta0)
    return rows_a, rows_b, cost, pen(q0), pen(q1), strength


def _on_row(problem: PhasedProblem) -> ca.DM:
    n, n1 = problem.num_intervals, problem.seated
    return ca.DM(np.r_[np.ones(n1), np.zeros(n - n1)].reshape(1, n))


def _block_function() -> tuple[ca.Function, ca.Sparsity]:
    z = ca.SX.sym("z", BLOCK)
    d0, d1 = ca.SX.sym("d0", N_LINKS), ca.SX.sym("d1", N_LINKS)
    p = ca.SX.sym("p", LAYOUT.size)
    on = ca.SX.sym("on")
    lam_a = ca.SX.sym("lam_a", ROWS_PER_NODE)
    lam_b = ca.SX.sym("lam_b", ROWS_PER_NODE)
    sigma, first, mu0, mu1 = ca.SX.sym("sigma"), ca.SX.sym("first"), ca.SX.sym("mu0"), ca.SX.sym("mu1")
    lam_s = ca.SX.sym("lam_s", STRENGTH_ROWS)
    a, b, cost, pen0, pen1, strength = _interval_in_z(z, d0, d1, p, on)
    lag = sigma * cost + ca.dot(lam_a, a) + ca.dot(lam_b, b) + first * mu0 * pen0 + mu1 * pen1
    lag += ca.dot(lam_s, strength)
    hess = ca.hessian(lag, z)[0]
    inputs = [z, d0, d1, p, on, lam_a, lam_b, sigma, first, mu0, mu1, lam_s]
    return ca.Function("interval_hessian", inputs, [ca.vec(hess.nz[:])]), hess.sparsity()


def _triu_scatter(n: int, local: ca.Sparsity) -> tuple[ca.Sparsity, ca.DM]:
    nx = NODE_VARS * (n + 1)
    li, lj = (np.array(v) for v in local.get_triplet())
    per_block = local.nnz()
    keep = li <= lj
    rows = np.concatenate([NODE_VARS * k + li[keep] for k in range(n)])
    cols = np.concatenate([NODE_VARS * k + lj[keep] for k in range(n)])
    src = np.concatenate([per_block * k + np.nonzero(keep)[0] for k in range(n)])
    return _summing(nx, nx, rows, cols, src, per_block * n)


def _summing(
    nrow: int, ncol: int, rows: np.ndarray, cols: np.ndarray, src: np.ndarray, total: int
) -> tuple[ca.Sparsity, ca.DM]:
    """The sparsity of the (row, col) pairs and the constant matrix that sums the source values onto them."""
    sp = ca.Sparsity.triplet(nrow, ncol, rows.tolist(), cols.tolist())
    key = cols * nrow + rows
    unique = np.unique(key)
    nz = np.searchsorted(unique, key)
    scatter = ca.DM.triplet(nz.tolist(), src.tolist(), np.ones(len(src)).tolist(), sp.nnz(), total)
    return sp, scatter


def hessian_of_lagrangian(problem: PhasedProblem) -> ca.Function:
    n = problem.num_intervals
    w = ca.MX.sym("x", NODE_VARS * (n + 1))
    params = ParameterViews(n)
    p = ca.MX.sym("p", params.size)
    par, device = params.symbolic(p)
    rows = PhasedRows(n, problem.seated)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", rows.size)
    n_dyn = rows.num_node_rows
    grid = ca.reshape(w, NODE_VARS, n + 1)
    z = ca.vertcat(grid[:, :n], grid[:, 1:])
    lam = ca.reshape(lam_g[:n_dyn], ROWS_PER_NODE, n + 1)
    mu = ca.transpose(lam_g[n_dyn : n_dyn + n + 1])
    lam_s = ca.reshape(lam_g[rows.first_strength_row :], STRENGTH_ROWS, n)
    first = ca.DM.zeros(1, n)
    first[0] = 1.0
    block, local = _block_function()
    blocks = block.map(n, "serial")(
        z,
        device[:, :n],
        device[:, 1:],
        ca.repmat(par, 1, n),
        _on_row(problem),
        lam[:, :n],
        lam[:, 1:],
        ca.repmat(lam_f, 1, n),
        first,
        mu[:, :n],
        mu[:, 1:],
        lam_s,
    )
    sp, scatter = _triu_scatter(n, local)
    hess = ca.MX(sp, ca.mtimes(scatter, ca.vec(blocks)))
    return ca.Function(
        "nlp_hess_l", [w, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]
    )


def _step_jacobian(problem: PhasedProblem, row0: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rows, cols, values) of the linear step rows."""
    n, n1 = problem.num_intervals, problem.seated
    eta = 2 * N_LINKS
    rows, cols, vals = [], [], []
    r = row0
    for lo, hi in ((0, n1), (n1, n)):
        for k in range(lo, hi - 1):
            rows += [r, r]
            cols += [NODE_VARS * (k + 1) + eta, NODE_VARS * k + eta]
            vals += [1.0, -1.0]
            r += 1
    rows += [r, r]
    cols += [eta, NODE_VARS * n1 + eta]
    vals += [float(n1), float(n - n1)]
    return np.array(rows), np.array(cols), np.array(vals)


def jacobian_of_constraints(problem: PhasedProblem) -> ca.Function:
    n = problem.num_intervals
    nx = NODE_VARS * (n + 1)
    rows_v = PhasedRows(n, problem.seated)
    n_dyn, ng = rows_v.num_node_rows, rows_v.size
    w, p = problem.nlp["x"], problem.nlp["p"]
    par, _ = ParameterViews(n).symbolic(p)
    grid = ca.reshape(w, NODE_VARS, n + 1)
    z = ca.vertcat(grid[:, :n], grid[:, 1:])
    zs, ps, on = ca.SX.sym("z", BLOCK), ca.SX.sym("p", LAYOUT.size), ca.SX.sym("on")
    d = ca.SX.zeros(N_LINKS)  # the constraints do not depend on the device torques
    a, b, _, pen0, pen1, strength = _interval_in_z(zs, d, d, ps, on)
    ja, jb, jp, jl, js = (ca.jacobian(e, zs) for e in (a, b, pen0, pen1, strength))
    block = ca.Function(
        "interval_jacobian", [zs, ps, on], [ca.vertcat(*(ca.vec(j.nz[:]) for j in (ja, jb, jp, js)))]
    )
    last = ca.Function("last_pen_jacobian", [zs, ps, on], [ca.vec(jl.nz[:])])
    per_block = ja.nnz() + jb.nnz() + jp.nnz() + js.nnz()
    rows, cols, src = [], [], []
    for k in range(n):
        off, base = NODE_VARS * k, per_block * k
        for j, row0, shift in (
            (ja, ROWS_PER_NODE * k, 0),
            (jb, ROWS_PER_NODE * (k + 1), ja.nnz()),
            (jp, n_dyn + k, ja.nnz() + jb.nnz()),
            (js, rows_v.first_strength_row + STRENGTH_ROWS * k, ja.nnz() + jb.nnz() + jp.nnz()),
        ):
            i, c = (np.array(v) for v in j.sparsity().get_triplet())
            rows.append(row0 + i)
            cols.append(off + c)
            src.append(base + shift + np.arange(j.nnz()))
    i, c = (np.array(v) for v in jl.sparsity().get_triplet())
    rows.append(n_dyn + n + i)
    cols.append(NODE_VARS * (n - 1) + c)
    src.append(per_block * n + np.arange(jl.nnz()))
    sr, sc, sv = _step_jacobian(problem, n_dyn + n + 1)
    n_var = per_block * n + jl.nnz()
    rows.append(sr)
    cols.append(sc)
    src.append(n_var + np.arange(len(sv)))
    sp, scatter = _summing(
        ng, nx, np.concatenate(rows), np.concatenate(cols), np.concatenate(src), n_var + len(sv)
    )
    on_row = _on_row(problem)
    values = ca.vertcat(
        ca.vec(block.map(n, "serial")(z, ca.repmat(par, 1, n), on_row)),
        last(z[:, n - 1], par, on_row[n - 1]),
        ca.DM(sv),
    )
    jac = ca.MX(sp, ca.mtimes(scatter, values))
    return ca.Function("nlp_jac_g", [w, p], [problem.nlp["g"], jac], ["x", "p"], ["g", "jac_g_x"])


def nlp_options(problem: PhasedProblem) -> dict[str, object]:
    return {"hess_lag": hessian_of_lagrangian(problem), "jac_g": jacobian_of_constraints(problem)}
