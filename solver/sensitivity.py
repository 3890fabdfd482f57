"""Normalized sensitivities of a solved scenario's outputs to the model's parameters, by two methods.

S_ij = (dy_i / y_i) / (dtheta_j / theta_j): the percent change of output i per percent change of parameter j.

- "differences": central differences over re-solves at theta_j (1 +- DELTA), each warm-started (primal and dual)
  from the optimum, so that it stays in the optimum's basin.
- "nlp": the parametric sensitivity of the NLP at the optimum: the KKT system with the active set held,
  [H J_A^T; J_A 0] [dw; dlam] = -[d(grad L)/dtheta; dg_A/dtheta], where the fixed variables (the start and end
  poses and torques) move with their bounds and the seat placement moves with the body. No re-solve.

| symbol  | meaning                                                         | unit |
|---------|-----------------------------------------------------------------|------|
| theta_j | a model parameter (segment mass, length, inertia, trunk spring  | -    |
|         | or damper, seat stiffness exponent or damping, cost weight)     |      |
| y_i     | an output: peak joint torque, peak vertical GRF, seat-off time  | -    |
| H, J    | Hessian of the Lagrangian and constraint Jacobian at the optimum | -   |
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from solver.body import JOINTS, LINKS, Body
from solver.conditions import Conditions, conditions_for
from solver.ipopt import prepare_grid
from solver.result import Stage
from solver.run import RawSolution, StartRun
from solver.settings import SETTINGS
from solver.solution import Solution
from solver.solve import bounds

DELTA = 0.005  # relative step of the central differences
NLP_STEP = 1e-4  # relative step for differentiating the conditions and the outputs along the NLP direction
# The trunk joints' torques are about 1 N m and their peaks jump between local maxima (not differentiable; the
# two methods disagreed there only): the outputs are the joints a device would drive.
OUTPUT_JOINTS = ("ankle", "knee", "hip")


@dataclass(frozen=True)
class Parameter:
    name: str
    unit: str
    value: Callable[[Body, dict[str, float]], float]
    scaled: Callable[[Body, dict[str, float], float], tuple[Body, dict[str, float]]]


def _scale_array(body: Body, field: str, i: int, factor: float, extra: tuple[str, ...] = ()) -> Body:
    changes = {}
    for name in (field, *extra):
        arr = getattr(body, name).copy()
        arr[i] *= factor
        changes[name] = arr
    return dataclasses.replace(body, **changes)


def _body_param(kind: str, field: str, i: int, unit: str, extra: tuple[str, ...] = ()) -> Parameter:
    label = LINKS[i] if kind in ("mass", "length", "inertia") else JOINTS[i]
    return Parameter(
        f"{kind}:{label}",
        unit,
        lambda b, m: float(getattr(b, field)[i]),
        lambda b, m, f: (_scale_array(b, field, i, f, extra), m),
    )


def _model_param(name: str, key: str, unit: str) -> Parameter:
    return Parameter(
        name, unit, lambda b, m: float(m[key]), lambda b, m, f: (b, dict(m, **{key: m[key] * f}))
    )


def parameters() -> list[Parameter]:
    """Every parameter the sensitivities cover; a length scales its COM distance with it (the same segment)."""
    out = [_body_param("mass", "mass_kg", i, "kg") for i in range(6)]
    out += [_body_param("length", "length_m", i, "m", ("com_m",)) for i in range(6)]
    out += [_body_param("inertia", "inertia_kgm2", i, "kg m^2") for i in range(6)]
    out += [_body_param("stiffness", "stiffness_Nm_rad", i, "N m/rad") for i in (3, 4, 5)]
    out += [_body_param("damping", "damping_Nms_rad", i, "N m s/rad") for i in (3, 4, 5)]
    out += [
        _model_param("seat_stiffness_exponent", "seat_alpha", "1/m"),
        _model_param("seat_damping", "seat_beta", "N s/m"),
        _model_param("knee_effort_weight", "knee_weight", "1"),
        _model_param("torque_rate_weight", "rate_weight", "s^2"),
    ]
    return out


def _model_of(cond: Conditions) -> dict[str, float]:
    knee = cond.knee_weight if cond.knee_weight is not None else cond.scenario.knee_effort_weight
    return {
        "seat_alpha": cond.seat_alpha,
        "seat_beta": cond.seat_beta,
        "rate_weight": cond.rate_weight,
        "knee_weight": knee,
    }


def outputs(sol: Solution) -> dict[str, float]:
    """Peak |torque| per joint, peak vertical GRF and seat-off time (the phase switch, a decision of the NLP)."""
    out = {f"peak_torque_Nm:{j}": float(np.abs(sol.torque[:, JOINTS.index(j)]).max()) for j in OUTPUT_JOINTS}
    out["peak_grf_N"] = float(sol.grf[:, 1].max())
    out["seat_off_s"] = float(sol.time_s[sol.seated_intervals])
    return out


def _solution_at(base: Solution, cond: Conditions, w: np.ndarray) -> Solution:
    eps = SETTINGS.contact_width_m
    stage = Stage(
        start="sensitivity",
        contact_width_m=eps,
        status="",
        success=True,
        iterations=0,
        objective=0.0,
        wall_s=0.0,
    )
    run = StartRun("sensitivity", [stage], w, 0.0, True)
    raw = RawSolution(cond, base.raw.problem, w, run, [run])
    return Solution(base.scenario, raw)


def _conditions(base: Solution, param: Parameter, factor: float) -> Conditions:
    cond = base.raw.conditions
    body, model = param.scaled(cond.body, _model_of(cond), factor)
    return conditions_for(base.scenario, SETTINGS.contact_width_m, body=body, **model)


def _normalize(dy: dict[str, float], y: dict[str, float], rel_step: float) -> dict[str, float]:
    return {k: (dy[k] / rel_step) / y[k] if y[k] else float("nan") for k in y}


def by_differences(sol: Solution, params: list[Parameter] | None = None) -> dict[str, dict[str, float]]:
    prepared = prepare_grid(sol.scenario.num_nodes)
    run = sol.raw.chosen
    assert run.lam_x is not None and run.lam_g is not None
    y0 = outputs(sol)
    eps = SETTINGS.contact_width_m
    result = {}
    resolve = prepared.instances["resolve"]
    for param in params or parameters():
        ys: list[dict[str, float]] = []
        for factor in (1 + DELTA, 1 - DELTA):
            cond = _conditions(sol, param, factor)
            lbx, ubx, lbg, ubg = bounds(cond, prepared.problem)
            out = resolve(
                x0=run.w,
                lam_x0=run.lam_x,
                lam_g0=run.lam_g,
                p=cond.nlp_params(eps),
                lbx=lbx,
                ubx=ubx,
                lbg=lbg,
                ubg=ubg,
            )
            if not resolve.stats()["success"]:
                ys = []
                break
            ys.append(outputs(_solution_at(sol, cond, np.asarray(out["x"]).ravel())))
        if len(ys) < 2:
            result[param.name] = {k: float("nan") for k in y0}
            continue
        dy = {k: 0.5 * (ys[0][k] - ys[1][k]) for k in y0}
        result[param.name] = _normalize(dy, y0, DELTA)
    return result


# About 60 lines, kept whole: the parametric sensitivity in the order of the maths (KKT matrix, parameter
# Jacobian, one solve, the outputs); split, each piece would carry the same five arrays.
def by_nlp(sol: Solution, params: list[Parameter] | None = None) -> dict[str, dict[str, float]]:
    prepared = prepare_grid(sol.scenario.num_nodes)
    solver = prepared.instances["cold"]
    hess_fn = solver.get_function("nlp_hess_l")
    jac_fn = solver.get_function("nlp_jac_g")
    grad_fn = solver.get_function("nlp_grad")
    run = sol.raw.chosen
    assert run.lam_x is not None and run.lam_g is not None
    w, lam_g, lam_x = run.w, run.lam_g, run.lam_x
    cond0 = sol.raw.conditions
    eps = SETTINGS.contact_width_m
    p0 = cond0.nlp_params(eps)
    lbx0, ubx0, lbg, ubg = bounds(cond0, prepared.problem)
    h_triu = np.asarray(hess_fn(w, p0, 1.0, lam_g).full())
    hess = h_triu + h_triu.T - np.diag(np.diag(h_triu))
    jac = np.asarray(jac_fn(w, p0)[1].full())
    # active set: fixed variables and bounds, the equality rows (DEL, steps) and the active inequality rows. At
    # an interior point's optimum slack * multiplier is about IPOPT's barrier parameter for every bound: a bound
    # is active where its multiplier exceeds its slack (inactive ones have tiny multipliers and large slacks).
    g0 = np.asarray(grad_fn(w, p0, 1.0, lam_g)[1]).ravel()
    fixed = (lbx0 == ubx0) | (np.abs(lam_x) > np.minimum(np.abs(w - lbx0), np.abs(w - ubx0)))
    free = ~fixed
    rows = (lbg == ubg) | (np.abs(lam_g) > np.minimum(np.abs(g0 - lbg), np.abs(g0 - ubg)))
    ja = jac[rows]
    nf, na = int(free.sum()), int(rows.sum())
    kkt = np.zeros((nf + na, nf + na))
    kkt[:nf, :nf] = hess[np.ix_(free, free)]
    kkt[:nf, nf:] = ja[:, free].T
    kkt[nf:, :nf] = ja[:, free]
    y0 = outputs(sol)

    def grad_and_g(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        res = grad_fn(w, p, 1.0, lam_g)
        return np.asarray(res[2]).ravel(), np.asarray(res[1]).ravel()

    plist = params or parameters()
    moves, rhs_all = [], []
    for param in plist:
        plus, minus = _conditions(sol, param, 1 + NLP_STEP), _conditions(sol, param, 1 - NLP_STEP)
        dp = (plus.nlp_params(eps) - minus.nlp_params(eps)) / 2  # the device torques D do not move
        gl_p, g_p = grad_and_g(p0 + dp)
        gl_m, g_m = grad_and_g(p0 - dp)
        dw = np.zeros_like(w)
        # fixed variables move with their bounds (start and end poses, torques); active bounds stay put
        lbx_p, _, lbg_p, ubg_p = bounds(plus, prepared.problem)
        lbx_m, _, lbg_m, ubg_m = bounds(minus, prepared.problem)
        moving = lbx0 == ubx0
        dw[moving] = ((lbx_p - lbx_m) / 2)[moving]
        # an active row follows its bound where the bound moves (the seat's depth moves with the body)
        with np.errstate(invalid="ignore"):  # an infinite bound does not move (inf - inf)
            bound_move = np.where(lam_g > 0, ubg_p - ubg_m, lbg_p - lbg_m) / 2
        bound_move = np.where(np.isfinite(bound_move), bound_move, 0.0)
        rhs_all.append(
            np.concatenate(
                [
                    -((gl_p - gl_m)[free] / 2 + hess[np.ix_(free, fixed)] @ dw[fixed]),
                    -((g_p - g_m)[rows] / 2 - bound_move[rows] + ja[:, fixed] @ dw[fixed]),
                ]
            )
        )
        moves.append((param, plus, minus, dw))
    solved = np.linalg.solve(kkt, np.column_stack(rhs_all))  # one factorization for every parameter
    result = {}
    for j, (param, plus, minus, dw) in enumerate(moves):
        dw[free] = solved[:nf, j]
        y_plus = outputs(_solution_at(sol, plus, w + dw))
        y_minus = outputs(_solution_at(sol, minus, w - dw))
        dy = {k: 0.5 * (y_plus[k] - y_minus[k]) for k in y0}
        result[param.name] = _normalize(dy, y0, NLP_STEP)
    return result


SIZEABLE = 0.02  # entries below this |S| are compared in absolute, not relative, terms


def disagreement(a: dict[str, dict[str, float]], b: dict[str, dict[str, float]]) -> float:
    """Largest relative difference between two sensitivity tables over the sizeable entries."""
    worst = 0.0
    for name, row in a.items():
        for key, va in row.items():
            vb = b[name][key]
            if np.isfinite(va) and np.isfinite(vb) and max(abs(va), abs(vb)) >= SIZEABLE:
                worst = max(worst, abs(va - vb) / max(abs(va), abs(vb)))
    return worst


AGREE_WITHIN = 0.25  # two sizeable entries agree when they differ by at most this share of the larger
WHY = {
    "seat_off_s": "seat-off is where the seat force crosses 1 % BW on the time grid; as the parameter changes the "
    "crossing moves from node to node, which re-solves see and the NLP's derivative (active set held) does not",
    "peak": "the peak may move to another node or to another local maximum, where a maximum is not differentiable",
}


def _why(output: str) -> str:
    return WHY["seat_off_s"] if output == "seat_off_s" else WHY["peak"]


def mark(fd: float | None, nlp: float | None, output: str) -> dict[str, Any]:
    """Whether the two methods agree on one entry, and if not, why (the page marks such rows; a summary of
    agreement counts only the rows that agree)."""
    missing = [name for name, v in (("re-solves", fd), ("NLP", nlp)) if v is None or not np.isfinite(v)]
    if missing:
        reason = "a re-solve did not converge" if "re-solves" in missing else "the NLP method gave no value"
        return {"agree": False, "relative_difference": None, "reason": reason}
    assert fd is not None and nlp is not None
    big = max(abs(fd), abs(nlp))
    if big < SIZEABLE:
        return {"agree": True, "relative_difference": None, "reason": None}
    rel = abs(fd - nlp) / big
    if fd * nlp < 0:
        return {"agree": False, "relative_difference": rel, "reason": f"opposite signs: {_why(output)}"}
    if rel > AGREE_WITHIN:
        return {
            "agree": False,
            "relative_difference": rel,
            "reason": f"differ by {100 * rel:.0f} %: {_why(output)}",
        }
    return {"agree": True, "relative_difference": rel, "reason": None}


def agreement(fd: dict[str, dict[str, float]], nlp: dict[str, dict[str, float]]) -> dict[str, Any]:
    """Per parameter and output the mark; and over the rows that agree, the largest relative difference."""
    marks = {
        name: {key: mark(fd[name].get(key), v, key) for key, v in row.items()} for name, row in nlp.items()
    }
    flat = [m for row in marks.values() for m in row.values()]
    agreeing = [m["relative_difference"] or 0.0 for m in flat if m["agree"]]
    return {
        "marks": marks,
        "entries": len(flat),
        "agreeing": len(agreeing),
        "disagreeing": len(flat) - len(agreeing),
        "max_relative_difference_agreeing": max(agreeing, default=0.0),
        "agree_within": AGREE_WITHIN,
    }


def sensitivities(sol: Solution) -> dict[str, Any]:
    """Both methods side by side, their largest disagreement, and the parameters ranked per output."""
    params = parameters()
    fd, nlp = by_differences(sol, params), by_nlp(sol, params)
    y0 = outputs(sol)
    ranking = {
        key: sorted(((p.name, nlp[p.name][key]) for p in params), key=lambda item: -abs(item[1]))
        for key in y0
    }
    return _finite(
        {
            "outputs": y0,
            "parameters": [{"name": p.name, "unit": p.unit} for p in params],
            "differences": fd,
            "nlp": nlp,
            "max_relative_disagreement": disagreement(fd, nlp),
            "agreement": agreement(fd, nlp),
            "ranking": {
                k: [{"parameter": n, "sensitivity": v} for n, v in items] for k, items in ranking.items()
            },
            "definition": "percent change of the output per percent change of the parameter",
            "relative_step": {"differences": DELTA, "nlp": NLP_STEP},
        }
    )


def _finite(obj: Any) -> Any:
    """JSON-ready: NaN (a re-solve that did not converge, a seat-off that did not happen) becomes None."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj
