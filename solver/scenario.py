"""The scenario: one definition of what a client may ask for, used by the CLI, the API, the worker and the
cache.

Importing this module must stay cheap (no CasADi): the web process imports it to validate requests.

| field                | unit             | default          | allowed       |
|----------------------|------------------|------------------|---------------|
| duration_s           | s                | 1.8              | 0.8 to 4.0    |
| seat_height_pct      | % of knee height | 100              | 40 to 140     |
| knee_effort_weight   | 1                | 1                | 1 to 100      |
| knee_strength_pct    | % of the norm    | 100              | 20 to 100     |
| strength_pct         | % of the norm    | 100              | 20 to 100     |
| sex                  | name             | "male"           | male, female  |
| age_group            | name             | "young"          | young, middle, older |
| trunk_flexion_deg    | deg              | 0                | 0 to 60       |
| body_mass_kg         | kg               | null (paper body)| 30 to 200     |
| body_height_m        | m                | null (paper body)| 1.2 to 2.2    |
| num_nodes            | 1                | 100              | 20 to 400, and duration_s / num_nodes <= 0.12 s |
| shank_angle_deg      | deg              | null (variant's) | -10 to 30     |
| model_variant        | name             | "physical"       | see below     |
| assist_knee_pct      | %                | 0                | 0 to 80       |
| assist_hip_pct       | %                | 0                | 0 to 80       |
| assist_profile       | % and N m        | null             | see below     |
| label                | text             | null             | <= 80 chars   |

`body_mass_kg` and `body_height_m` both null select the paper's Table 1 body; setting either selects the
de Leva (1996) body scaled to them, the other one taking the paper subject's value.

`model_variant` names the formulation: "physical" (the default, model 2.0: the floor only pushes, the centre of
pressure stays under the foot, floor and seat forces are bounded by friction) or "paper" (the paper's own: a pinned
ankle with no balance constraint and Eq. (9)'s seat with its horizontal force). `shank_angle_deg` sets the feet:
the seated start's shank inclination from the vertical, forward positive (feet set back behind the knees); null
takes the variant's own (physical: 10 deg, paper: 0 deg, its shank vertical).

`assist_profile` is the second kind of assistive device: it plays a torque profile over the movement, clipped to
its own limit. Per joint (knee, hip; either or both):

| key       | unit                          | allowed                                              |
|-----------|-------------------------------|------------------------------------------------------|
| points    | [% of the movement, N m] each | 2 to 21 points; pct 0 to 100, strictly increasing;   |
|           |                               | torque -200 to 200 N m, extensor positive            |
| limit_Nm  | N m                           | above 0, at most 200; the profile is clipped to +-it |

Between points the torque is interpolated linearly; before the first and after the last point the end value is
held. A joint has either a share (assist_<joint>_pct > 0) or a profile, not both. The canonical form (the cache
key) names `assist_profile` only when it is set, so every scenario without one keeps its id.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import unicodedata
from collections.abc import Mapping, Sequence
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from solver.settings import SETTINGS
from solver.strength import STRENGTH_FIELDS, STRENGTH_RANGES
from solver.strength_norm import AGE_GROUPS, AGE_RANGES, SEXES
from solver.version import MODEL_VERSION, SOLVER_SETTINGS

# The paper's subject (Table 1 sums to 67.08 kg; the FE model it was taken from is 1.75 m tall).
PAPER_SUBJECT_MASS_KG = 67.08
PAPER_SUBJECT_HEIGHT_M = 1.75

# field name -> (low, high, unit, default); the single place the ranges live.
RANGES: dict[str, tuple[float, float, str, float | int | None]] = {
    "duration_s": (0.8, 4.0, "s", 1.8),
    "seat_height_pct": (40.0, 140.0, "% of knee height", 100.0),
    "knee_effort_weight": (1.0, 100.0, "", 1.0),
    "knee_strength_pct": (20.0, 100.0, "%", 100.0),
    "strength_pct": (20.0, 100.0, "%", 100.0),
    "trunk_flexion_deg": (0.0, 60.0, "deg", 0.0),
    "body_mass_kg": (30.0, 200.0, "kg", None),
    "body_height_m": (1.2, 2.2, "m", None),
    "num_nodes": (20, 400, "", 100),
    "shank_angle_deg": (-10.0, 30.0, "deg", None),
    "assist_knee_pct": (0.0, 80.0, "%", 0.0),
    "assist_hip_pct": (0.0, 80.0, "%", 0.0),
}
LABEL_MAX_CHARS = 80


def fewest_nodes(duration_s: float) -> int:
    """The grid rule: the smallest num_nodes whose uniform step duration_s / num_nodes is at most
    SETTINGS.max_step_s (the independent inverse dynamics agrees within 2 % RMS there: docs/decisions.md)."""
    return max(int(RANGES["num_nodes"][0]), math.ceil(duration_s / SETTINGS.max_step_s - 1e-9))


# The model variants (model.md, "Model 2.0"): the name a client sends -> what it means, for messages and docs.
MODEL_VARIANTS: dict[str, str] = {
    "physical": "a rise a person could perform: unilateral floor, centre of pressure under the foot, friction",
    "paper": "the paper's formulation: pinned ankle, no balance constraint, Eq. (9) seat with its horizontal force",
}
DEFAULT_MODEL_VARIANT = "physical"
# The seated start's shank inclination per variant when shank_angle_deg is null, deg forward of the vertical.
# physical: 10 deg, the middle of the three standardized foot placements (0, 10, 20 deg of shank inclination) of
# the STS study at PMC4122698, between the feet-under-knees and feet-back positions; feet placed back ease the
# rise (Shepherd and Koh 1996, Scand J Rehabil Med 28:79). paper: its start pose has the shank vertical (Sec. 2).
DEFAULT_SHANK_ANGLE_DEG: dict[str, float] = {"physical": 10.0, "paper": 0.0}

# The assist profile (our choices). 200 N m (both legs summed) is half the knee's extension bound in
# solver/conditions.py, the order of the strongest powered knee exoskeletons' peak torques; 21 points place one
# every 5 % of the movement, finer than a device's controller would be specified.
PROFILE_JOINTS = ("knee", "hip")
PROFILE_PCT_RANGE = (0.0, 100.0)  # % of the movement
PROFILE_TORQUE_RANGE_NM = (-200.0, 200.0)  # extensor positive, N m
PROFILE_LIMIT_MAX_NM = 200.0  # the device's own limit, N m; above 0
PROFILE_POINTS_RANGE = (2, 21)
PROFILE_KEYS = ("points", "limit_Nm")


def _fmt(x: float) -> str:
    return f"{x:g}"


def _range_text(name: str) -> str:
    lo, hi, unit, _ = RANGES[name]
    return f"{_fmt(lo)} to {_fmt(hi)}" + (f" {unit}" if unit else "")


def _strength_range_text(name: str) -> str:
    lo, hi, unit = STRENGTH_RANGES[name]
    return f"{_fmt(lo)} to {_fmt(hi)} {unit}"


def _shown(v: Any, limit: int = 60) -> str:
    """repr for a message, cut short: a rejected value may be a whole request's worth of JSON."""
    text = repr(v)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _fits_float(v: int | float) -> bool:
    """False for a JSON integer beyond the float range (1 and 400 zeros): math.isfinite would raise on it."""
    return isinstance(v, float) or abs(v) <= sys.float_info.max


def _number(name: str, integer: bool = False):
    """A before-validator: a real JSON number (not a bool, not a string), finite, inside RANGES[name]."""

    def check(v: Any) -> Any:
        if v is None and RANGES[name][3] is None:
            return None
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ValueError(f"{name} must be a number ({_range_text(name)}), got {type(v).__name__} {v!r}")
        if not _fits_float(v):
            raise ValueError(f"{name} = {_shown(v)} is outside the allowed range {_range_text(name)}")
        if not math.isfinite(v):
            raise ValueError(f"{name} = {v!r} is not a finite number; allowed {_range_text(name)}")
        if integer and float(v) != int(v):
            raise ValueError(f"{name} = {v!r} must be a whole number; allowed {_range_text(name)}")
        lo, hi, _, _ = RANGES[name]
        if not lo <= v <= hi:
            raise ValueError(f"{name} = {_fmt(v)} is outside the allowed range {_range_text(name)}")
        return int(v) if integer else float(v)

    return BeforeValidator(check)


# Characters a label may not hold: they cannot be encoded (lone surrogates: UTF-8 has no form for them) or shown
# safely (control characters; the bidirectional overrides and isolates, which reorder what is displayed after them).
_BIDI_CONTROLS = frozenset("\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")


# The same rule as a JSON Schema pattern for the OpenAPI document (lone surrogates cannot be written in one).
LABEL_PATTERN = "^[^\\u0000-\\u001f\\u007f-\\u009f\\u202a-\\u202e\\u2066-\\u2069]*$"


def text_problem(field: str, v: str) -> str | None:
    """Why `v` cannot be a text field's value (None: it can): names the field, the character and its place."""
    for i, ch in enumerate(v):
        kind = unicodedata.category(ch)
        if kind == "Cs":
            what = "a lone surrogate"
        elif kind == "Cc":
            what = "a control character"
        elif ch in _BIDI_CONTROLS:
            what = "a bidirectional control character"
        else:
            continue
        return (
            f"{field} contains {what} (U+{ord(ch):04X}) at position {i + 1}; text fields allow printable "
            "characters only (no control characters, no lone surrogates)"
        )
    return None


def _label(v: Any) -> Any:
    if v is None:
        return None
    if not isinstance(v, str):
        raise ValueError(
            f"label must be text of at most {LABEL_MAX_CHARS} characters, got {type(v).__name__}"
        )
    if len(v) > LABEL_MAX_CHARS:
        raise ValueError(f"label has {len(v)} characters; at most {LABEL_MAX_CHARS} are allowed")
    problem = text_problem("label", v)
    if problem is not None:
        raise ValueError(problem)
    return v


def _choice(name: str, allowed: tuple[str, ...]):
    """A before-validator: one of `allowed` (text)."""

    def check(v: Any) -> Any:
        if not isinstance(v, str) or v not in allowed:
            raise ValueError(
                f"{name} = {_shown(v)} is not allowed; allowed: " + ", ".join(f'"{a}"' for a in allowed)
            )
        return v

    return BeforeValidator(check)


def _model_variant(v: Any) -> Any:
    if not isinstance(v, str) or v not in MODEL_VARIANTS:
        allowed = ", ".join(f'"{k}"' for k in MODEL_VARIANTS)
        raise ValueError(f"model_variant = {_shown(v)} is not a model variant; allowed: {allowed}")
    return v


def _profile_number(where: str, v: Any, allowed: str) -> float:
    """One number of a profile: a real JSON number (not a bool, not a string), finite. `where` names it, e.g.
    "assist_profile.knee.points.2: pct" or "assist_profile.knee.limit_Nm"."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ValueError(f"{where} must be a number ({allowed}), got {type(v).__name__} {_shown(v)}")
    if not _fits_float(v):
        raise ValueError(f"{where} = {_shown(v)} is outside the allowed range {allowed}")
    if not math.isfinite(v):
        raise ValueError(f"{where} = {v!r} is not a finite number; allowed {allowed}")
    return float(v)


def _joint_profile(where: str, v: Any) -> dict[str, Any]:
    """One joint's profile, checked key by key; messages name the dotted field, the value and the range."""
    if isinstance(v, BaseModel):
        v = v.model_dump()
    if not isinstance(v, Mapping):
        raise ValueError(
            f"{where} must be an object {{points, limit_Nm}} or null, got {type(v).__name__} {_shown(v)}"
        )
    for key in v:
        if key not in PROFILE_KEYS:
            raise ValueError(f"{where}.{key} is not a profile field; allowed: {', '.join(PROFILE_KEYS)}")
    for key in PROFILE_KEYS:
        if key not in v:
            raise ValueError(f"{where}.{key} is required")
    lo_pct, hi_pct = PROFILE_PCT_RANGE
    lo_tq, hi_tq = PROFILE_TORQUE_RANGE_NM
    pct_text = f"{_fmt(lo_pct)} to {_fmt(hi_pct)} %"
    tq_text = f"{_fmt(lo_tq)} to {_fmt(hi_tq)} N m"
    fewest, most = PROFILE_POINTS_RANGE
    points = v["points"]
    if isinstance(points, str | bytes) or not isinstance(points, Sequence):
        raise ValueError(
            f"{where}.points must be a list of [pct, torque_Nm] pairs ({fewest} to {most}), "
            f"got {type(points).__name__} {_shown(points)}"
        )
    if not fewest <= len(points) <= most:
        count = f"{len(points)} point" + ("" if len(points) == 1 else "s")
        raise ValueError(f"{where}.points has {count}; allowed {fewest} to {most}")
    out: list[list[float]] = []
    for i, point in enumerate(points):
        at = f"{where}.points.{i}"
        if isinstance(point, str | bytes) or not isinstance(point, Sequence) or len(point) != 2:
            raise ValueError(f"{at} must be a pair [pct, torque_Nm], got {_shown(point)}")
        pct = _profile_number(f"{at}: pct", point[0], pct_text)
        torque = _profile_number(f"{at}: torque_Nm", point[1], tq_text)
        shown = f"[{_fmt(pct)}, {_fmt(torque)}]"
        if not lo_pct <= pct <= hi_pct:
            raise ValueError(f"{at} = {shown}: pct {_fmt(pct)} is outside the allowed range {pct_text}")
        if not lo_tq <= torque <= hi_tq:
            raise ValueError(
                f"{at} = {shown}: torque_Nm {_fmt(torque)} is outside the allowed range {tq_text}"
            )
        if out and pct <= out[-1][0]:
            raise ValueError(
                f"{at} = {shown}: pct {_fmt(pct)} must be greater than the previous point's "
                f"{_fmt(out[-1][0])} (strictly increasing, {pct_text})"
            )
        out.append([pct, torque])
    limit_text = f"above 0 up to {_fmt(PROFILE_LIMIT_MAX_NM)} N m"
    limit = _profile_number(f"{where}.limit_Nm", v["limit_Nm"], limit_text)
    if not 0.0 < limit <= PROFILE_LIMIT_MAX_NM:
        raise ValueError(f"{where}.limit_Nm = {_fmt(limit)} is outside the allowed range {limit_text}")
    return {"points": out, "limit_Nm": limit}


def _assist_profile(v: Any) -> Any:
    """A before-validator for assist_profile: null, or {knee?, hip?}, each a profile or null."""
    if v is None:
        return None
    if isinstance(v, BaseModel):
        v = v.model_dump()
    if not isinstance(v, Mapping):
        raise ValueError(
            f"assist_profile must be an object with a profile per joint ({', '.join(PROFILE_JOINTS)}) or "
            f"null, got {type(v).__name__} {_shown(v)}"
        )
    for key in v:
        if key not in PROFILE_JOINTS:
            raise ValueError(
                f"assist_profile.{key} is not a joint a device can assist; allowed: {', '.join(PROFILE_JOINTS)}"
            )
    joints = {j: _joint_profile(f"assist_profile.{j}", v[j]) for j in PROFILE_JOINTS if v.get(j) is not None}
    # An object naming no joint ({} or every joint null, as a design tool toggling joints may send) is no device:
    # the same scenario, and the same id, as null.
    return joints or None


class JointProfile(BaseModel):
    """One joint's device torque over the movement (checked by `_assist_profile`, which names every field)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    points: tuple[
        tuple[
            Annotated[float, Field(ge=PROFILE_PCT_RANGE[0], le=PROFILE_PCT_RANGE[1])],
            Annotated[float, Field(ge=PROFILE_TORQUE_RANGE_NM[0], le=PROFILE_TORQUE_RANGE_NM[1])],
        ],
        ...,
    ] = Field(
        description=(
            "The device's torque over the movement as [pct, torque_Nm] points: pct = % of the movement "
            f"({_fmt(PROFILE_PCT_RANGE[0])} to {_fmt(PROFILE_PCT_RANGE[1])}, strictly increasing), torque_Nm = "
            f"the device's torque, N m, extensor positive like the result's torque_Nm "
            f"({_fmt(PROFILE_TORQUE_RANGE_NM[0])} to {_fmt(PROFILE_TORQUE_RANGE_NM[1])}). Linear between "
            "points; before the first and after the last point the end value is held."
        ),
        min_length=PROFILE_POINTS_RANGE[0],
        max_length=PROFILE_POINTS_RANGE[1],
    )
    limit_Nm: float = Field(
        description=(
            "The device's own torque limit, N m: the profile is clipped to +-limit_Nm "
            f"(above 0 up to {_fmt(PROFILE_LIMIT_MAX_NM)})."
        ),
        gt=0.0,
        le=PROFILE_LIMIT_MAX_NM,
    )

    def canonical(self) -> dict[str, Any]:
        return {
            "points": [[canonical_float(pct), canonical_float(tq)] for pct, tq in self.points],
            "limit_Nm": canonical_float(self.limit_Nm),
        }


class AssistProfile(BaseModel):
    """A device that plays a torque profile at the knee, the hip, or both."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    knee: JointProfile | None = Field(None, description="The knee device's profile; null = none.")
    hip: JointProfile | None = Field(None, description="The hip device's profile; null = none.")

    def joints(self) -> dict[str, JointProfile]:
        """The assisted joints' profiles, in PROFILE_JOINTS order."""
        return {j: p for j in PROFILE_JOINTS if (p := getattr(self, j)) is not None}

    def canonical(self) -> dict[str, Any]:
        return {j: p.canonical() for j, p in self.joints().items()}


def _strength_number(name: str):
    """A before-validator for a measured strength field (solver/strength.py): null, or a real JSON number inside
    STRENGTH_RANGES[name]."""
    lo, hi, unit = STRENGTH_RANGES[name]
    allowed = f"{_fmt(lo)} to {_fmt(hi)} {unit}"

    def check(v: Any) -> Any:
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ValueError(
                f"{name} must be a number ({allowed}) or null, got {type(v).__name__} {_shown(v)}"
            )
        if not _fits_float(v) or not math.isfinite(v):
            raise ValueError(f"{name} = {_shown(v)} is not a finite number in the allowed range {allowed}")
        if not lo <= v <= hi:
            raise ValueError(f"{name} = {_fmt(v)} is outside the allowed range {allowed}")
        return float(v)

    return BeforeValidator(check)


def _strength_field(name: str, description: str) -> Any:
    lo, hi, unit = STRENGTH_RANGES[name]
    return Annotated[
        float | None,
        _strength_number(name),
        Field(
            None,
            description=f"{description} ({_fmt(lo)} to {_fmt(hi)} {unit}); null = not measured.",
        ),
    ]


def canonical_float(v: float) -> float:
    """The one float format of canonical scenarios (and of app/study_plan.py's swept values): 12 significant
    digits; + 0.0 turns -0.0 into 0.0: the same number must give the same cache key (and one solve)."""
    return float(f"{v:.12g}") + 0.0


class Scenario(BaseModel):
    """A sit-to-stand scenario. Immutable; `canonical()` and `scenario_id()` define the cache key."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    duration_s: Annotated[
        float,
        _number("duration_s"),
        Field(1.8, description="Time from the start of the rise to standing, s."),
    ]
    seat_height_pct: Annotated[
        float,
        _number("seat_height_pct"),
        Field(
            100.0,
            description="Seat (hip contact) height as % of knee height; 100 = thigh horizontal.",
        ),
    ]
    knee_effort_weight: Annotated[
        float,
        _number("knee_effort_weight"),
        Field(
            1.0,
            description="The paper's alpha_2 (Eq. 11): cost weight of knee torque; higher = weaker knee.",
        ),
    ]
    knee_strength_pct: Annotated[
        float,
        _number("knee_strength_pct"),
        Field(
            100.0,
            description="The knee extensors' and flexors' strength as % of the strength norm's (sex, age_group), "
            "on top of strength_pct.",
        ),
    ]
    strength_pct: Annotated[
        float,
        _number("strength_pct"),
        Field(
            100.0,
            description="Every joint's strength as % of the strength norm's (sex, age_group): a frailty share.",
        ),
    ]
    sex: Annotated[
        str,
        _choice("sex", SEXES),
        Field(
            "male", description="The strength norm's sex (Anderson et al. 2007): " + ", ".join(SEXES) + "."
        ),
    ]
    age_group: Annotated[
        str,
        _choice("age_group", AGE_GROUPS),
        Field(
            "young",
            description="The strength norm's age group (Anderson et al. 2007): "
            + ", ".join(f"{g} ({AGE_RANGES[g]} years)" for g in AGE_GROUPS)
            + ".",
            json_schema_extra={"enum": list(AGE_GROUPS)},
        ),
    ]
    trunk_flexion_deg: Annotated[
        float,
        _number("trunk_flexion_deg"),
        Field(
            0.0,
            description="Trunk flexion in the seated start pose, deg (0 = upright).",
        ),
    ]
    body_mass_kg: Annotated[
        float | None,
        _number("body_mass_kg"),
        Field(
            None,
            description="Body mass, kg; null with body_height_m null = the paper's Table 1 body.",
        ),
    ]
    body_height_m: Annotated[
        float | None,
        _number("body_height_m"),
        Field(
            None,
            description="Body height, m; null with body_mass_kg null = the paper's Table 1 body.",
        ),
    ]
    num_nodes: Annotated[
        int,
        _number("num_nodes", integer=True),
        Field(
            100,
            description="Time steps of the discretization, N: the movement is cut into N intervals (the seated and the "
            "standing-up phase each on its own step, seat-off between them), so the result has N + 1 time points "
            f"(nodes 0 to N); duration_s / N may be at most {_fmt(SETTINGS.max_step_s)} s. The service spec names "
            "the field num_nodes.",
        ),
    ]
    shank_angle_deg: Annotated[
        float | None,
        _number("shank_angle_deg"),
        Field(
            None,
            description=(
                "Where the feet are set: the seated start's shank inclination from the vertical, deg, forward "
                "positive (feet set back behind the knees); null = the model variant's own (physical: "
                f"{_fmt(DEFAULT_SHANK_ANGLE_DEG['physical'])}, paper: {_fmt(DEFAULT_SHANK_ANGLE_DEG['paper'])})."
            ),
        ),
    ]
    model_variant: Annotated[
        str,
        BeforeValidator(_model_variant),
        Field(
            DEFAULT_MODEL_VARIANT,
            description="The formulation: "
            + "; ".join(f'"{k}" = {v}' for k, v in MODEL_VARIANTS.items())
            + ".",
        ),
    ]
    assist_knee_pct: Annotated[
        float,
        _number("assist_knee_pct"),
        Field(
            0.0,
            description="An assistive device supplies this share of the knee torque, %; the person the rest.",
        ),
    ]
    assist_hip_pct: Annotated[
        float,
        _number("assist_hip_pct"),
        Field(
            0.0,
            description="An assistive device supplies this share of the hip torque, %; the person the rest.",
        ),
    ]
    assist_profile: Annotated[
        AssistProfile | None,
        BeforeValidator(_assist_profile),
        Field(
            None,
            description=(
                "An assistive device that plays a torque profile over the movement, with its own limit: "
                '{"knee": {"points": [[pct, torque_Nm], ...], "limit_Nm": L}, "hip": {...}} (either joint or '
                "both). pct = % of the movement (0 to 100, strictly increasing, 2 to 21 points); torque_Nm = the "
                "device's torque, N m, extensor positive (-200 to 200); linear between points, the end values "
                "held before the first and after the last point; clipped to +-limit_Nm (above 0 up to 200). A "
                "joint has either a share (assist_knee_pct, assist_hip_pct) or a profile, not both. null (or an "
                "object naming no joint) = none."
            ),
        ),
    ]
    knee_extensor_torque_Nm: _strength_field(  # type: ignore[valid-type]
        "knee_extensor_torque_Nm",
        "Measured peak isometric knee extensor torque, per leg, N m; sets the knee's bound through the "
        "torque-angle relationship (solver/strength.py) instead of knee_strength_pct",
    )
    knee_measured_angle_deg: _strength_field(  # type: ignore[valid-type]
        "knee_measured_angle_deg", "Knee flexion at which knee_extensor_torque_Nm was measured, deg"
    )
    hip_extensor_torque_Nm: _strength_field(  # type: ignore[valid-type]
        "hip_extensor_torque_Nm",
        "Measured peak isometric hip extensor torque, per leg, N m; sets the hip's bound through the "
        "torque-angle relationship (solver/strength.py)",
    )
    hip_measured_angle_deg: _strength_field(  # type: ignore[valid-type]
        "hip_measured_angle_deg", "Hip flexion at which hip_extensor_torque_Nm was measured, deg"
    )
    label: Annotated[
        str | None,
        BeforeValidator(_label),
        Field(
            None,
            description="A name for dashboards; not part of the cache key. Printable text: no control characters.",
        ),
    ]

    @model_validator(mode="after")
    def _fill_body(self) -> Scenario:
        # One body rule, applied once: either field set means a scaled de Leva body with both known.
        if (self.body_mass_kg is None) != (self.body_height_m is None):
            object.__setattr__(self, "body_mass_kg", self.body_mass_kg or PAPER_SUBJECT_MASS_KG)
            object.__setattr__(self, "body_height_m", self.body_height_m or PAPER_SUBJECT_HEIGHT_M)
        return self

    @model_validator(mode="after")
    def _grid_resolves_the_body(self) -> Scenario:
        fewest = fewest_nodes(self.duration_s)
        if self.num_nodes < fewest:
            raise ValueError(
                f"num_nodes = {self.num_nodes} is too coarse for duration_s = {_fmt(self.duration_s)}: a step of "
                f"{1000 * self.duration_s / self.num_nodes:.0f} ms; the grid's step may be at most "
                f"{1000 * SETTINGS.max_step_s:.0f} ms, so at least {fewest} nodes for this duration"
            )
        return self

    @model_validator(mode="after")
    def _one_device_per_joint(self) -> Scenario:
        if self.assist_profile is not None:
            for joint in self.assist_profile.joints():
                share = getattr(self, f"assist_{joint}_pct")
                if share > 0:
                    raise ValueError(
                        f"assist_{joint}_pct = {_fmt(share)} and assist_profile.{joint} both assist the {joint}; "
                        f"a joint's device has either a share or a profile: set assist_{joint}_pct to 0 or "
                        f"leave the {joint} out of assist_profile"
                    )
        return self

    @model_validator(mode="after")
    def _measured_strength(self) -> Scenario:
        for joint, (torque, angle) in STRENGTH_FIELDS.items():
            if (getattr(self, torque) is None) != (getattr(self, angle) is None):
                given, missing = (torque, angle) if getattr(self, angle) is None else (angle, torque)
                raise ValueError(
                    f"{given} = {_fmt(getattr(self, given))} needs {missing}: a measured {joint} strength is a "
                    f"torque with the angle it was measured at ({missing}: {_strength_range_text(missing)})"
                )
        if self.knee_extensor_torque_Nm is not None and self.knee_strength_pct != 100.0:
            raise ValueError(
                f"knee_strength_pct = {_fmt(self.knee_strength_pct)} and knee_extensor_torque_Nm = "
                f"{_fmt(self.knee_extensor_torque_Nm)} both set the knee's strength: give one (knee_strength_pct "
                "100 with a measured torque)"
            )
        return self

    def measured_strength(self) -> dict[str, float | None]:
        """The measured strength fields (solver/strength.py), None where not measured."""
        return {name: getattr(self, name) for name in STRENGTH_RANGES}

    @property
    def assisted(self) -> bool:
        return self.assist_knee_pct > 0 or self.assist_hip_pct > 0 or self.assist_profile is not None

    @property
    def shank_angle(self) -> float:
        """The start's shank inclination, deg: the field, or the variant's own when null. Kept unresolved in the
        field so that `with_changes(model_variant=...)` takes the new variant's default."""
        if self.shank_angle_deg is None:
            return DEFAULT_SHANK_ANGLE_DEG[self.model_variant]
        return self.shank_angle_deg

    @property
    def balanced(self) -> bool:
        """True when the floor only pushes and the centre of pressure stays under the foot (physical variant)."""
        return self.model_variant == "physical"

    @property
    def body_model(self) -> str:
        return "paper_table1" if self.body_mass_kg is None else "de_leva_1996"

    def canonical(self) -> dict[str, Any]:
        """Defaults filled in, label left out, floats in one format (12 significant digits).

        `assist_profile` appears only when set: scenarios without one keep the ids they had before it existed."""
        out: dict[str, Any] = {}
        for name in RANGES:
            v = getattr(self, name)
            out[name] = v if v is None or isinstance(v, int) else canonical_float(v)
        out["shank_angle_deg"] = canonical_float(
            self.shank_angle
        )  # null and the variant's own are one scenario
        out["model_variant"] = self.model_variant
        out["sex"], out["age_group"] = self.sex, self.age_group
        if self.assist_profile is not None:
            out["assist_profile"] = self.assist_profile.canonical()
        # like assist_profile, only when measured: every scenario without a measurement keeps its id
        for name, v in self.measured_strength().items():
            if v is not None:
                out[name] = canonical_float(v)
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
