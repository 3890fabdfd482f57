"""The NLP's constraint Jacobian and Lagrangian Hessian, assembled from one interval's blocks.

CasADi's automatic derivatives of the mapped MX graph colour the whole block-banded matrices and run many
sweeps; here each interval's blocks are SX derivatives of the same interval function the NLP uses (so they
cannot disagree), mapped over the horizon, and constant sparse matrices sum the overlapping blocks into the
global matrices IPOPT asks for (the upper triangle, for the Hessian).

| symbol   | meaning                                                                   | unit |
|----------|---------------------------------------------------------------------------|------|
| z_k      | the 24 variables of interval k: [r_k, s_k, r_(k+1), s_(k+1)]              | -    |
| l_k      | sigma J_k + lambda_k . a'_k + lambda_(k+1) . b'_k + mu pen terms          | 1    |
| a'_k,b'_k| interval k's shares of its nodes' rows: [a / (h U); fa], [b / (h U); fb]   | 1    |
| H_k      | d^2 l_k / d z_k^2, dense                                                  | -    |
| S        | constant scatter: triu nonzeros = S vec([H_0 ... H_(N-1)])                | 1    |
| d_k      | a profile device's torque at node k (the NLP parameter D's column k)      | N m  |

Both functions take the NLP's whole parameter vector [LAYOUT params; vec(D)] (problem.ParameterViews). The
constraints do not depend on D (the body feels the total torque u, whoever supplies it), so neither does their
Jacobian: its blocks are built without d, and building fails if that ever stops being true. The Hessian blocks
are evaluated with each interval's own d_k, d_(k+1), although the cost is quadratic in the person's torque
u - d, so that its second derivatives are constant in d: passing d keeps them right if that ever changes.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from solver.body import N_LINKS
from solver.dynamics import LAYOUT, interval_function
from solver.problem import (
    ANAT_TO_ABS,
    MAX_PENETRATION_M,
    N_VARS_PER_NODE,
    ROWS_PER_NODE,
    U_SCALE_NM,
    ConstraintViews,
    ParameterViews,
)

BLOCK = 2 * N_VARS_PER_NODE  # 24


def _interval_in_z(z: ca.SX, d0: ca.SX, d1: ca.SX, p: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
    """a', b' (the interval's shares of its two nodes' rows, scaled as in the NLP), cost, pen(node k),
    pen(node k+1) of one interval, in the NLP's own variables z; d0, d1 are the device's torques at its nodes and
    p the LAYOUT params."""
    par = LAYOUT.view(p)
    a_mat = ca.DM(ANAT_TO_ABS)
    q0 = a_mat @ z[0:N_LINKS]
    u0 = U_SCALE_NM * z[N_LINKS : 2 * N_LINKS]
    q1 = a_mat @ z[2 * N_LINKS : 3 * N_LINKS]
    u1 = U_SCALE_NM * z[3 * N_LINKS : 4 * N_LINKS]
    a, b, cost, fa, fb, _ = interval_function()(q0, q1, u0, u1, d0, d1, p)
    scale = 1.0 / (par["h"] * U_SCALE_NM)

    def pen(q: ca.SX) -> ca.SX:
        hip_y = par["length"][0] * ca.cos(q[0]) + par["length"][1] * ca.cos(q[1])
        return (par["y_seat"] - hip_y) / MAX_PENETRATION_M

    return ca.vertcat(a * scale, fa), ca.vertcat(b * scale, fb), cost, pen(q0), pen(q1)


def _without_device(expr: ca.SX, d: ca.SX, what: str) -> ca.SX:
    """expr, checked not to depend on the device torques d (so the caller may leave them out)."""
    if ca.depends_on(expr, d):
        raise AssertionError(f"{what} depends on the device torques: pass them in")
    return expr


def _jacobian_blocks() -> tuple[ca.Function, ca.Sparsity, ca.Sparsity, ca.Sparsity]:
    z = ca.SX.sym("z", BLOCK)
    p = ca.SX.sym("p", LAYOUT.size)
    d0, d1 = ca.SX.sym("d0", N_LINKS), ca.SX.sym("d1", N_LINKS)
    d = ca.vertcat(d0, d1)
    a, b, _, pen0, _ = _interval_in_z(z, d0, d1, p)
    ja, jb, jp = (
        _without_device(ca.jacobian(expr, z), d, "the constraint Jacobian") for expr in (a, b, pen0)
    )
    fn = ca.Function(
        "interval_jacobian", [z, p], [ca.vertcat(ca.vec(ja.nz[:]), ca.vec(jb.nz[:]), ca.vec(jp.nz[:]))]
    )
    return fn, ja.sparsity(), jb.sparsity(), jp.sparsity()


def _block_function() -> tuple[ca.Function, ca.Sparsity]:
    z = ca.SX.sym("z", BLOCK)
    d0, d1 = ca.SX.sym("d0", N_LINKS), ca.SX.sym("d1", N_LINKS)
    p = ca.SX.sym("p", LAYOUT.size)
    lam_a = ca.SX.sym("lam_a", ROWS_PER_NODE)
    lam_b = ca.SX.sym("lam_b", ROWS_PER_NODE)
    sigma = ca.SX.sym("sigma")
    first = ca.SX.sym("first")  # 1 on interval 0, which also carries node 0's penetration term
    mu0 = ca.SX.sym("mu0")
    mu1 = ca.SX.sym("mu1")
    a, b, cost, pen0, pen1 = _interval_in_z(z, d0, d1, p)
    lag = sigma * cost + ca.dot(lam_a, a) + ca.dot(lam_b, b) + first * mu0 * pen0 + mu1 * pen1
    hess = ca.hessian(lag, z)[0]
    # Only the structural nonzeros travel: the torque-torque blocks are diagonal, much of the rest is empty.
    inputs = [z, d0, d1, p, lam_a, lam_b, sigma, first, mu0, mu1]
    return ca.Function("interval_hessian", inputs, [ca.vec(hess.nz[:])]), hess.sparsity()


def _scatter(num_intervals: int, local: ca.Sparsity) -> tuple[ca.Sparsity, ca.DM]:
    """Upper-triangular sparsity of the global Hessian and S mapping stacked block nonzeros onto it."""
    nx = N_VARS_PER_NODE * (num_intervals + 1)
    rows, cols, src = [], [], []
    local_i, local_j = (np.array(v) for v in local.get_triplet())  # in nonzero order
    per_block = local.nnz()
    keep = local_i <= local_j  # blocks start on the diagonal, so local triu = global triu
    for k in range(num_intervals):
        off = N_VARS_PER_NODE * k
        rows.append(off + local_i[keep])
        cols.append(off + local_j[keep])
        src.append(per_block * k + np.nonzero(keep)[0])
    r, c, s = np.concatenate(rows), np.concatenate(cols), np.concatenate(src)
    sp = ca.Sparsity.triplet(nx, nx, r.tolist(), c.tolist())
    # nonzeros are stored column by column, rows ascending: a pair's rank among the unique pairs is its index
    key = c * nx + r
    unique = np.unique(key)
    nz = np.searchsorted(unique, key)
    assert len(unique) == sp.nnz()
    scatter = ca.DM.triplet(
        nz.tolist(), s.tolist(), np.ones(len(s)).tolist(), sp.nnz(), per_block * num_intervals
    )
    return sp, scatter


def hessian_of_lagrangian(num_intervals: int) -> ca.Function:
    """hess_lag(x, p, lam_f, lam_g) -> triu(H) for nlpsol's `hess_lag` option."""
    n = num_intervals
    w = ca.MX.sym("x", N_VARS_PER_NODE * (n + 1))
    params = ParameterViews(n)
    p = ca.MX.sym("p", params.size)
    par, device = params.symbolic(p)
    lam_f = ca.MX.sym("lam_f")
    rows = ConstraintViews(n)
    n_dyn = rows.num_node_rows
    lam_g = ca.MX.sym("lam_g", rows.size)
    grid = ca.reshape(w, N_VARS_PER_NODE, n + 1)
    z = ca.vertcat(grid[:, :n], grid[:, 1:])
    lam = ca.reshape(lam_g[:n_dyn], ROWS_PER_NODE, n + 1)
    mu = ca.transpose(lam_g[n_dyn:])
    first = ca.DM.zeros(1, n)
    first[0] = 1.0
    block, local = _block_function()
    blocks = block.map(n, "serial")(
        z,
        device[:, :n],
        device[:, 1:],
        ca.repmat(par, 1, n),
        lam[:, :n],
        lam[:, 1:],
        ca.repmat(lam_f, 1, n),
        first,
        mu[:, :n],
        mu[:, 1:],
    )
    sp, scatter = _scatter(n, local)
    values = ca.mtimes(scatter, ca.vec(blocks))
    hess = ca.MX(sp, values)
    return ca.Function(
        "nlp_hess_l", [w, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]
    )


def jacobian_of_constraints(nlp: dict[str, ca.MX], num_intervals: int) -> ca.Function:
    """jac_g(x, p) -> (g, dg/dx) for nlpsol's `jac_g` option, on the NLP's own g."""
    n = num_intervals
    nx = N_VARS_PER_NODE * (n + 1)
    n_dyn = ConstraintViews(n).num_node_rows
    ng = ConstraintViews(n).size
    w, p = nlp["x"], nlp["p"]
    par, _ = ParameterViews(n).symbolic(p)  # the constraints do not depend on the device torques D
    grid = ca.reshape(w, N_VARS_PER_NODE, n + 1)
    z = ca.vertcat(grid[:, :n], grid[:, 1:])
    block, sp_a, sp_b, sp_p = _jacobian_blocks()
    per_block = sp_a.nnz() + sp_b.nnz() + sp_p.nnz()
    rows, cols, src = [], [], []
    # the last node's penetration row comes from the last interval's pen(node k+1)
    z_last = ca.SX.sym("z", BLOCK)
    p_sym = ca.SX.sym("p", LAYOUT.size)
    d_last = ca.SX.sym("d", 2 * N_LINKS)
    pen_last = _interval_in_z(z_last, d_last[:N_LINKS], d_last[N_LINKS:], p_sym)[4]
    jp_last = _without_device(ca.jacobian(pen_last, z_last), d_last, "the constraint Jacobian")
    last_fn = ca.Function("last_pen_jacobian", [z_last, p_sym], [ca.vec(jp_last.nz[:])])
    for k in range(n):
        off = N_VARS_PER_NODE * k
        base = per_block * k
        for sp, row0, shift in (
            (sp_a, ROWS_PER_NODE * k, 0),
            (sp_b, ROWS_PER_NODE * (k + 1), sp_a.nnz()),
            (sp_p, n_dyn + k, sp_a.nnz() + sp_b.nnz()),
        ):
            i, j = (np.array(v) for v in sp.get_triplet())
            rows.append(row0 + i)
            cols.append(off + j)
            src.append(base + shift + np.arange(sp.nnz()))
    i, j = (np.array(v) for v in jp_last.sparsity().get_triplet())
    rows.append(n_dyn + n + i)
    cols.append(N_VARS_PER_NODE * (n - 1) + j)
    src.append(per_block * n + np.arange(jp_last.sparsity().nnz()))
    r, c, s_idx = np.concatenate(rows), np.concatenate(cols), np.concatenate(src)
    sp_global = ca.Sparsity.triplet(ng, nx, r.tolist(), c.tolist())
    key = c * ng + r
    unique = np.unique(key)
    nz = np.searchsorted(unique, key)
    total = per_block * n + jp_last.sparsity().nnz()
    scatter = ca.DM.triplet(nz.tolist(), s_idx.tolist(), np.ones(len(s_idx)).tolist(), sp_global.nnz(), total)
    values = ca.vertcat(ca.vec(block.map(n, "serial")(z, ca.repmat(par, 1, n))), last_fn(z[:, n - 1], par))
    jac = ca.MX(sp_global, ca.mtimes(scatter, values))
    return ca.Function("nlp_jac_g", [w, p], [nlp["g"], jac], ["x", "p"], ["g", "jac_g_x"])
