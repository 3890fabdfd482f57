"""A study's plan: a base scenario swept over one or two fields, expanded into validated points, its id, and each
point's seed. Pure (no Redis): app/study_store.py stores and submits what it plans.

A study's id is sha256 over the canonical definition (base scenario with the swept fields left out, sorted unique
swept values, model version, solver settings), so the same study always gets the same id.

Warm starts (`warm_start`, on by default) where they help, that is along every swept field but those in
`FRESH_FIELDS`: the point at the middle of the sweep (the anchor) gets the full strategy under its plain scenario
id, shared with POST /solves; every other point is warm-started from its neighbour one step nearer the anchor
(along the last swept field that allows it), waits for it through an RQ dependency, and is cached under an id
naming that seed (`store.seeded_solve_id`). A point that can only step along a fresh field is an anchor itself.
The seed of each point is a function of the study alone, not of what happened to be finished, so a study always
gives the same answers; and a plain scenario id keeps meaning the full strategy's answer (a seeded optimum can lie
in another basin). Points are submitted parents first.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

from app.errors import Problem
from app.schemas import ScenarioCreate
from app.study_schemas import STUDY_MAX_POINTS, StudyCreate
from solver.scenario import LABEL_MAX_CHARS, canonical_float
from solver.version import MODEL_VERSION, SOLVER_SETTINGS

# Swept fields along which a warm start does not pay: a lower or higher seat moves the fixed start pose, and over
# 100 nodes 3 of 4 warm starts were abandoned, costing more than they saved (0.93 x the time of fresh solves; every
# other field 1.3-6 x faster; bench/study_warm.py, bench/RESULTS.md).
FRESH_FIELDS = frozenset({"seat_height_pct"})

Axes = list[tuple[str, list[Any]]]


def _canon(field: str, v: float) -> float | int:
    """A swept value as Scenario.canonical() writes it: num_nodes an int, any other field the canonical float."""
    return int(v) if field == "num_nodes" and float(v) == int(v) else canonical_float(float(v))


def _invalid(errors: list[dict[str, Any]]) -> Problem:
    return Problem(
        422,
        "Invalid study",
        # one message per distinct fault: 14 points that break one rule say it once (errors lists every point)
        "; ".join(dict.fromkeys(e["message"] for e in errors)),
        slug="validation",
        errors=errors,
    )


def _message(err: Any) -> str:
    return str(err.get("msg", "invalid")).removeprefix("Value error, ")


def axis_values(body: StudyCreate) -> Axes:
    """Each axis's values as sent or generated, in the order given (not yet checked against the ranges)."""
    out: Axes = []
    for ax in body.sweep:
        if ax.values is not None:
            vals = list(ax.values)
        else:
            n = int(ax.num)
            start, stop = float(ax.start), float(ax.stop)
            # both ends exactly as sent: 4 + (0.8 - 4) * 2 / 2 is 0.7999999999999998, below duration_s's range
            vals = [start + (stop - start) * k / (n - 1) for k in range(n - 1)] + [stop]
            if ax.field == "num_nodes":
                vals = [round(v) for v in vals]
        out.append((ax.field, vals))
    return out


@dataclass
class Plan:
    """A validated study: its id, canonical definition and one ScenarioCreate per point."""

    id: str
    label: str | None
    base: dict[str, Any]
    sweep: list[dict[str, Any]]
    points: list[dict[str, Any]]  # {index, values: {field: v}}
    scenarios: list[ScenarioCreate]
    warm_start: bool
    parents: list[int | None]  # each point's seed (see seed_parents)


def _point_label(label: str | None, values: dict[str, Any]) -> str:
    text = ", ".join(f"{f}={v:g}" for f, v in values.items())
    out = f"{label}: {text}" if label else text
    return out if len(out) <= LABEL_MAX_CHARS else out[: LABEL_MAX_CHARS - 1] + "…"


def plan(body: StudyCreate) -> Plan:
    """Expand and validate every point with the Scenario model; 422 naming the field, value and range."""
    axes = _checked_axes(body)
    _check_size(axes)
    label = body.label if body.label is not None else body.base.label
    points, scenarios = _points(body, axes, label)
    swept = [f for f, _ in axes]
    base_canon = body.base.canonical()
    for f in swept:
        base_canon[f] = None  # the base's own value of a swept field does not matter
    sweep = [{"field": f, "values": vals} for f, vals in axes]
    definition: dict[str, Any] = {
        "base": base_canon,
        "sweep": sweep,
        "model_version": MODEL_VERSION,
        "solver": SOLVER_SETTINGS,
    }
    seeded = [body.warm_start and f not in FRESH_FIELDS for f in swept]
    if any(seeded):  # only then: a study of fresh solves keeps the id it had before warm starts existed
        definition["warm_start"] = [f for f, on in zip(swept, seeded, strict=True) if on]
    sid = hashlib.sha256(json.dumps(definition, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
    parents = seed_parents([len(vals) for _, vals in axes], seeded)
    return Plan(sid, label, base_canon, sweep, points, scenarios, any(seeded), parents)


def _checked_axes(body: StudyCreate) -> Axes:
    """Each axis's values validated one by one against the base, canonical, sorted and unique; 422 for any
    value the Scenario model refuses."""
    errors: list[dict[str, Any]] = []
    base_data = body.base.model_dump()
    axes: Axes = []
    for i, (field, vals) in enumerate(axis_values(body)):
        ax = body.sweep[i]
        ok: list[Any] = []
        for k, v in enumerate(vals):
            where = f"sweep.{i}.values.{k}" if ax.values is not None else f"sweep.{i}"
            try:
                checked = ScenarioCreate.model_validate({**base_data, field: v})
            except ValidationError as exc:
                for err in exc.errors():
                    msg = _message(err)
                    if ax.values is None:
                        msg += f" (value {k + 1} of the range {ax.start:g} to {ax.stop:g})"
                    errors.append({"field": where, "message": msg, "value": v if _jsonable(v) else repr(v)})
                continue
            if getattr(checked, field) is None:
                message = f"{field}: a swept value must be a number, got null"
                errors.append({"field": where, "message": message, "value": None})
                continue
            ok.append(_canon(field, getattr(checked, field)))
        axes.append((field, sorted(set(ok))))
    if errors:
        raise _invalid(errors)
    return axes


def _check_size(axes: Axes) -> None:
    total = 1
    for _, vals in axes:
        total *= len(vals)
    if total > STUDY_MAX_POINTS:
        sizes = " x ".join(str(len(v)) for _, v in axes)
        message = f"the sweep makes {sizes} = {total} solves; at most {STUDY_MAX_POINTS} are allowed"
        raise _invalid([{"field": "sweep", "message": message, "value": total}])


def _points(
    body: StudyCreate, axes: Axes, label: str | None
) -> tuple[list[dict[str, Any]], list[ScenarioCreate]]:
    """Every combination of the swept values (row-major, as itertools.product), validated as a whole."""
    errors: list[dict[str, Any]] = []
    base_data = body.base.model_dump()
    swept = [f for f, _ in axes]
    points, scenarios = [], []
    for index, combo in enumerate(itertools.product(*(vals for _, vals in axes))):
        values = dict(zip(swept, combo, strict=True))
        try:
            sc = ScenarioCreate.model_validate({**base_data, **values, "label": _point_label(label, values)})
        except ValidationError as exc:  # combinations are checked too (fields are independent today)
            errors += [{"field": "sweep", "message": _message(err), "value": values} for err in exc.errors()]
            continue
        points.append({"index": index, "values": values})
        scenarios.append(sc)
    if errors:
        raise _invalid(errors)
    return points, scenarios


def _jsonable(v: Any) -> bool:
    try:
        json.dumps(v, allow_nan=False)
        return True
    except (TypeError, ValueError):
        return False


# --- warm start: each point's seed, from the study's shape alone ----------------------------------------------
def seed_parents(shape: list[int], seeded: list[bool] | None = None) -> list[int | None]:
    """For each point (row-major over the axes, as itertools.product), the index of its seed; None for an anchor.

    The anchor is the middle of every axis (the lower middle for an even count); a point steps one value toward
    it along the last axis that differs and may be seeded along (`seeded`, default all), so chains run outward
    from the anchor and finish in parallel. A point differing from the middle only along unseeded axes is an
    anchor too (a fresh solve)."""
    seeded = seeded if seeded is not None else [True] * len(shape)
    centre = [(n - 1) // 2 for n in shape]
    strides = [1] * len(shape)
    for a in range(len(shape) - 2, -1, -1):
        strides[a] = strides[a + 1] * shape[a + 1]
    parents: list[int | None] = []
    for idx in itertools.product(*(range(n) for n in shape)):
        parent: int | None = None
        for a in range(len(shape) - 1, -1, -1):
            if idx[a] != centre[a] and seeded[a]:
                step = 1 if idx[a] < centre[a] else -1
                moved = list(idx)
                moved[a] += step
                parent = sum(i * st for i, st in zip(moved, strides, strict=True))
                break
        parents.append(parent)
    return parents


def submission_order(parents: list[int | None]) -> list[int]:
    """Point indices with every seed before the points that start from it (by steps from the anchor)."""

    def depth(i: int) -> int:
        d = 0
        while (p := parents[i]) is not None:
            i, d = p, d + 1
        return d

    return sorted(range(len(parents)), key=lambda i: (depth(i), i))
