"""The scenario: one definition of what a client may ask for, used by the CLI, the API, the worker and the
cache.

Importing this module must stay cheap (no CasADi): the web process imports it to validate requests.

| field                | unit             | default          | allowed       |
|----------------------|------------------|------------------|---------------|
| duration_s           | s                | 1.8              | 0.8 to 4.0    |
| seat_height_pct      | % of knee height | 100              | 65 to 140     |
| knee_effort_weight   | 1                | 1                | 1 to 100      |
| knee_strength_pct    | %                | 100              | 20 to 100     |
| trunk_flexion_deg    | deg              | 0                | 0 to 60       |
| body_mass_kg         | kg               | null (paper body)| 30 to 200     |
| body_height_m        | m                | null (paper body)| 1.2 to 2.2    |
| num_nodes            | 1                | 100              | 20 to 400     |
| assist_knee_pct      | %                | 0                | 0 to 80       |
| assist_hip_pct       | %                | 0                | 0 to 80       |
| label                | text             | null             | <= 80 chars   |

`body_mass_kg` and `body_height_m` both null select the paper's Table 1 body; setting either selects the
de Leva (1996) body scaled to them, the other one taking the paper subject's value.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from solver.version import MODEL_VERSION, SOLVER_SETTINGS

# The paper's subject (Table 1 sums to 67.08 kg; the FE model it was taken from is 1.75 m tall).
PAPER_SUBJECT_MASS_KG = 67.08
PAPER_SUBJECT_HEIGHT_M = 1.75

# field name -> (low, high, unit, default); the single place the ranges live.
RANGES: dict[str, tuple[float, float, str, float | int | None]] = {
    "duration_s": (0.8, 4.0, "s", 1.8),
    "seat_height_pct": (65.0, 140.0, "% of knee height", 100.0),
    "knee_effort_weight": (1.0, 100.0, "", 1.0),
    "knee_strength_pct": (20.0, 100.0, "%", 100.0),
    "trunk_flexion_deg": (0.0, 60.0, "deg", 0.0),
    "body_mass_kg": (30.0, 200.0, "kg", None),
    "body_height_m": (1.2, 2.2, "m", None),
    "num_nodes": (20, 400, "", 100),
    "assist_knee_pct": (0.0, 80.0, "%", 0.0),
    "assist_hip_pct": (0.0, 80.0, "%", 0.0),
}
LABEL_MAX_CHARS = 80


def _fmt(x: float) -> str:
    return f"{x:g}"


def _range_text(name: str) -> str:
    lo, hi, unit, _ = RANGES[name]
    return f"{_fmt(lo)} to {_fmt(hi)}" + (f" {unit}" if unit else "")


def _number(name: str, integer: bool = False):
    """A before-validator: a real JSON number (not a bool, not a string), finite, inside RANGES[name]."""

    def check(v: Any) -> Any:
        if v is None and RANGES[name][3] is None:
            return None
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ValueError(f"{name} must be a number ({_range_text(name)}), got {type(v).__name__} {v!r}")
        if not math.isfinite(v):
            raise ValueError(f"{name} = {v!r} is not a finite number; allowed {_range_text(name)}")
        if integer and float(v) != int(v):
            raise ValueError(f"{name} = {v!r} must be a whole number; allowed {_range_text(name)}")
        lo, hi, _, _ = RANGES[name]
        if not lo <= v <= hi:
            raise ValueError(f"{name} = {_fmt(v)} is outside the allowed range {_range_text(name)}")
        return int(v) if integer else float(v)

    return BeforeValidator(check)


def _label(v: Any) -> Any:
    if v is None:
        return None
    if not isinstance(v, str):
        raise ValueError(
            f"label must be text of at most {LABEL_MAX_CHARS} characters, got {type(v).__name__}"
        )
    if len(v) > LABEL_MAX_CHARS:
        raise ValueError(f"label has {len(v)} characters; at most {LABEL_MAX_CHARS} are allowed")
    return v


def _example(name: str) -> dict[str, Any]:
    lo, hi, unit, default = RANGES[name]
    extra: dict[str, Any] = {
        "minimum": lo,
        "maximum": hi,
        "examples": [default if default is not None else lo],
    }
    if unit:
        extra["x-unit"] = unit
    return {"json_schema_extra": extra}


class Scenario(BaseModel):
    """A sit-to-stand scenario. Immutable; `canonical()` and `scenario_id()` define the cache key."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    duration_s: Annotated[
        float,
        _number("duration_s"),
        Field(1.8, description="Time from the start of the rise to standing, s.", **_example("duration_s")),
    ]
    seat_height_pct: Annotated[
        float,
        _number("seat_height_pct"),
        Field(
            100.0,
            description="Seat (hip contact) height as % of knee height; 100 = thigh horizontal.",
            **_example("seat_height_pct"),
        ),
    ]
    knee_effort_weight: Annotated[
        float,
        _number("knee_effort_weight"),
        Field(
            1.0,
            description="The paper's alpha_2 (Eq. 11): cost weight of knee torque; higher = weaker knee.",
            **_example("knee_effort_weight"),
        ),
    ]
    knee_strength_pct: Annotated[
        float,
        _number("knee_strength_pct"),
        Field(
            100.0, description="Knee torque bound as % of a healthy adult's.", **_example("knee_strength_pct")
        ),
    ]
    trunk_flexion_deg: Annotated[
        float,
        _number("trunk_flexion_deg"),
        Field(
            0.0,
            description="Trunk flexion in the seated start pose, deg (0 = upright).",
            **_example("trunk_flexion_deg"),
        ),
    ]
    body_mass_kg: Annotated[
        float | None,
        _number("body_mass_kg"),
        Field(
            None,
            description="Body mass, kg; null with body_height_m null = the paper's Table 1 body.",
            **_example("body_mass_kg"),
        ),
    ]
    body_height_m: Annotated[
        float | None,
        _number("body_height_m"),
        Field(
            None,
            description="Body height, m; null with body_mass_kg null = the paper's Table 1 body.",
            **_example("body_height_m"),
        ),
    ]
    num_nodes: Annotated[
        int,
        _number("num_nodes", integer=True),
        Field(100, description="Time nodes of the discretization.", **_example("num_nodes")),
    ]
    assist_knee_pct: Annotated[
        float,
        _number("assist_knee_pct"),
        Field(
            0.0,
            description="An assistive device supplies this share of the knee torque, %; the person the rest.",
            **_example("assist_knee_pct"),
        ),
    ]
    assist_hip_pct: Annotated[
        float,
        _number("assist_hip_pct"),
        Field(
            0.0,
            description="An assistive device supplies this share of the hip torque, %; the person the rest.",
            **_example("assist_hip_pct"),
        ),
    ]
    label: Annotated[
        str | None,
        BeforeValidator(_label),
        Field(
            None,
            description="A name for dashboards; not part of the cache key.",
            json_schema_extra={"maxLength": LABEL_MAX_CHARS},
        ),
    ]

    @model_validator(mode="after")
    def _fill_body(self) -> Scenario:
        # One body rule, applied once: either field set means a scaled de Leva body with both known.
        if (self.body_mass_kg is None) != (self.body_height_m is None):
            object.__setattr__(self, "body_mass_kg", self.body_mass_kg or PAPER_SUBJECT_MASS_KG)
            object.__setattr__(self, "body_height_m", self.body_height_m or PAPER_SUBJECT_HEIGHT_M)
        return self

    @property
    def assisted(self) -> bool:
        return self.assist_knee_pct > 0 or self.assist_hip_pct > 0

    @property
    def body_model(self) -> str:
        return "paper_table1" if self.body_mass_kg is None else "de_leva_1996"

    def canonical(self) -> dict[str, Any]:
        """Defaults filled in, label left out, floats in one format (12 significant digits)."""
        out: dict[str, Any] = {}
        for name in RANGES:
            v = getattr(self, name)
            out[name] = v if v is None or isinstance(v, int) else float(f"{v:.12g}")
        return out

    def canonical_json(self) -> str:
        return json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))

    def scenario_id(self) -> str:
        """sha256 over the canonical scenario, the model version and the solver settings."""
        payload = json.dumps(
            {"scenario": self.canonical(), "model_version": MODEL_VERSION, "solver": SOLVER_SETTINGS},
            sort_keys=True,
            separators=(",", ":"),
        )
        return hashlib.sha256(payload.encode()).hexdigest()

    def with_changes(self, **changes: Any) -> Scenario:
        data = self.model_dump()
        data.update(changes)
        return Scenario.model_validate(data)
