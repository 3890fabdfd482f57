"""Schemas of the studies, actuator requirements and convergence reports (...Create: sent, ...Public: answered)."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    WithJsonSchema,
    field_validator,
    model_validator,
)

from app.schemas import (
    SCENARIO_RULES,
    ScenarioCreate,
    SolveErrorPublic,
    SolveStatus,
    refuse_lone_surrogates,
    rules_schema,
    rules_text,
)
from solver.scenario import LABEL_MAX_CHARS, LABEL_PATTERN, text_problem

STUDY_MAX_POINTS = 50  # solves one study may fan out to
SweepField = Literal[
    "duration_s",
    "shank_angle_deg",
    "seat_height_pct",
    "knee_effort_weight",
    "knee_strength_pct",
    "strength_pct",
    "trunk_flexion_deg",
    "body_mass_kg",
    "body_height_m",
    "num_nodes",
    "assist_knee_pct",
    "assist_hip_pct",
]
StudyStatus = Literal["queued", "running", "finished", "failed"]
PointStatus = Literal["queued", "started", "finished", "failed", "missing"]


# Validated by the route (each value against its field's range, with a 422 naming it), so the Python type is Any;
# the schema states what is accepted, for clients and fuzzers.
_Number = Annotated[Any, WithJsonSchema({"type": "number"})]
_NumberOrNull = Annotated[Any, WithJsonSchema({"anyOf": [{"type": "number"}, {"type": "null"}]})]
_CountOrNull = Annotated[
    Any,
    WithJsonSchema(
        {"anyOf": [{"type": "integer", "minimum": 2, "maximum": STUDY_MAX_POINTS}, {"type": "null"}]}
    ),
]


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _default_base() -> ScenarioCreate:
    return ScenarioCreate.model_validate({})


SWEEP_RULES = [
    "sweep: each axis gives either values, or all three of start, stop and num (not values with any of them)"
]
STUDY_RULES = [
    "sweep: the two swept fields (when there are two) differ",
    "every generated point is a valid scenario: each swept value lies in its field's range and obeys the "
    "scenario's rules with the base",
]


class SweepAxisCreate(BaseModel):
    """One swept field: either `values`, or `start`, `stop` and `num` (evenly spaced, both ends included)."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "x-cross-field-rules": rules_schema(SWEEP_RULES),
            "examples": [
                {"field": "seat_height_pct", "values": [70, 85, 100, 115, 130]},
                {"field": "duration_s", "start": 1.0, "stop": 2.3, "num": 4},
            ],
        },
    )

    field: SweepField = Field(description="the scenario field to vary (any numeric scenario field)")
    values: list[_Number] | None = Field(
        None,
        min_length=1,
        max_length=STUDY_MAX_POINTS,
        description="the values, each within the field's allowed range (sorted, duplicates dropped)",
    )
    start: _NumberOrNull = Field(None, description="first value of an evenly spaced range")
    stop: _NumberOrNull = Field(None, description="last value of the range (included)")
    num: _CountOrNull = Field(None, description=f"how many values, 2 to {STUDY_MAX_POINTS}")

    @model_validator(mode="after")
    def _values_or_range(self) -> SweepAxisCreate:
        ranged = [self.start is not None, self.stop is not None, self.num is not None]
        if self.values is not None and any(ranged):
            raise ValueError(f"{self.field}: give either values or start/stop/num, not both")
        if self.values is None:
            if not all(ranged):
                raise ValueError(f"{self.field}: give values, or all of start, stop and num")
            for name in ("start", "stop"):
                v = getattr(self, name)
                if not _is_number(v) or not math.isfinite(v):
                    raise ValueError(f"{self.field}: {name} must be a finite number, got {v!r}")
            if isinstance(self.num, float) and self.num.is_integer():
                self.num = int(self.num)  # 28.0 is a whole number (JSON Schema's integer includes it)
            if (
                not isinstance(self.num, int)
                or isinstance(self.num, bool)
                or not 2 <= self.num <= STUDY_MAX_POINTS
            ):
                raise ValueError(
                    f"{self.field}: num = {self.num!r} must be a whole number from 2 to {STUDY_MAX_POINTS}"
                )
        return self


class StudyCreate(BaseModel):
    """A study: a base scenario and one or two fields swept over it; each point is an ordinary, cached solve."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "x-cross-field-rules": rules_schema(STUDY_RULES + SCENARIO_RULES),
            "examples": [
                {
                    "base": {"num_nodes": 50},
                    "sweep": [{"field": "seat_height_pct", "values": [70, 85, 100, 115, 130]}],
                    "label": "seat height",
                }
            ],
        },
    )

    base: ScenarioCreate = Field(
        default_factory=_default_base, description="the scenario every point starts from"
    )
    sweep: list[SweepAxisCreate] = Field(min_length=1, max_length=2, description="one or two swept fields")
    label: str | None = Field(
        None,
        max_length=LABEL_MAX_CHARS,
        description="a name for the study (not in its id; yours: other clients asking the same study never see "
        "it). Printable text: no control characters",
        json_schema_extra={"pattern": LABEL_PATTERN},
    )
    warm_start: StrictBool = Field(
        True,
        description="start each point from its neighbour's optimum, chained outward from the middle point "
        "(which gets the full strategy), along every swept field but seat_height_pct (where fresh solves are "
        "faster); seeded points are cached under ids naming their seed. false: every point is an independent "
        "solve under its plain scenario id",
    )

    @model_validator(mode="before")
    @classmethod
    def _no_lone_surrogates(cls, data: Any) -> Any:
        return refuse_lone_surrogates(data)  # a key no validator could name (app/schemas.py)

    @field_validator("label", mode="before")
    @classmethod
    def _printable(cls, v: Any) -> Any:
        problem = text_problem("label", v) if isinstance(v, str) else None
        if problem is not None:
            raise ValueError(problem)
        return v

    @model_validator(mode="after")
    def _distinct(self) -> StudyCreate:
        if len(self.sweep) == 2 and self.sweep[0].field == self.sweep[1].field:
            raise ValueError(f"sweep: the two swept fields must differ, got {self.sweep[0].field} twice")
        return self


SweepAxisCreate.__doc__ = (SweepAxisCreate.__doc__ or "") + rules_text(SWEEP_RULES)
StudyCreate.__doc__ = (StudyCreate.__doc__ or "") + rules_text(
    STUDY_RULES + ["the base obeys ScenarioCreate's"]
)


class SweepAxisPublic(BaseModel):
    field: str
    values: list[float]


class StudyPointPublic(BaseModel):
    index: int
    values: dict[str, float] = Field(description="swept field -> value at this point")
    solve_id: str
    status: PointStatus
    error: SolveErrorPublic | None = None
    seed_id: str | None = Field(
        None,
        description="the neighbouring point's solve it starts from (null: the full strategy, under the plain "
        "scenario id)",
    )


class StudyProgressPublic(BaseModel):
    finished: int
    failed: int
    total: int
    fraction: float = Field(description="(finished + failed) / total")


class StudySummaryPointPublic(BaseModel):
    values: dict[str, float]
    solve_id: str
    warm_started: bool | None = Field(
        None,
        description="null: not seeded; true: the warm start converged; false: it fell back to the full strategy",
    )
    peak_torque_Nm: dict[str, float] = Field(description="per joint, peak |torque|")
    peak_torque_Nm_per_kg: dict[str, float]
    peak_grf_N: float = Field(description="peak vertical ground reaction force")
    peak_grf_bw: float
    seat_off_pct: float | None = Field(description="seat-off, % of the movement")
    seat_off_s: float | None
    peak_trunk_flexion_deg: float
    objective: float | None = None
    iterations: int | None = None
    wall_time_s: float | None = None


class StudySummaryPublic(BaseModel):
    fields: list[str] = Field(
        description="the swept fields; curves run along the first, one per value of the second"
    )
    points: list[StudySummaryPointPublic] = Field(description="finished points, sorted by the swept values")


class StudyLinksPublic(BaseModel):
    self: str
    actuators: str
    actuators_csv: str
    page: str


class StudyPublic(BaseModel):
    """A study: per-point status, progress, and when finished the summary curves as data and Plotly figures."""

    id: str = Field(description="sha256 of the canonical study (base scenario, swept values, model version)")
    status: StudyStatus
    label: str | None
    base: dict[str, Any] = Field(description="the canonical base scenario")
    sweep: list[SweepAxisPublic]
    progress: StudyProgressPublic
    points: list[StudyPointPublic]
    summary: StudySummaryPublic | None = Field(
        None, description="when finished (or failed with finished points)"
    )
    figures: dict[str, dict[str, Any]] | None = Field(
        None,
        description="Plotly figure JSON by name: peak_torque_Nm, peak_torque_Nm_per_kg, peak_grf, seat_off_pct, "
        "peak_trunk_flexion_deg; x axis the first swept field",
    )
    links: StudyLinksPublic


class TorqueVelocityPublic(BaseModel):
    extension_velocity_rad_s: list[float]
    torque_Nm: list[float]
    power_W: list[float]


class JointActuatorPublic(BaseModel):
    peak_abs_torque_Nm: float
    peak_abs_torque_Nm_per_kg: float
    max_extensor_torque_Nm: float = Field(description="largest extensor (ankle: plantarflexor) torque, >= 0")
    max_flexor_torque_Nm: float = Field(description="largest flexor (ankle: dorsiflexor) torque, >= 0")
    rms_torque_Nm: float = Field(description="root mean square over time (trapezoidal)")
    peak_positive_power_W: float = Field(description="largest motoring (concentric) power, >= 0")
    peak_negative_power_W: float = Field(description="largest braking (eccentric) power, <= 0")
    positive_work_J: float
    negative_work_J: float
    peak_abs_angular_velocity_deg_s: float
    peak_abs_angular_velocity_rad_s: float
    range_of_motion_deg: float
    min_angle_deg: float
    max_angle_deg: float
    torque_velocity: TorqueVelocityPublic | None = None


class ActuatorsPublic(BaseModel):
    """Actuator requirements per joint of one finished solve."""

    solve_id: str | None
    label: str | None
    index: int | None = Field(None, description="in a study: the point's index")
    values: dict[str, float] | None = Field(None, description="in a study: the point's swept values")
    body_mass_kg: float
    conventions: str = Field(
        description="torque extensor positive (ankle plantarflexor), angles flexion positive (ankle "
        "dorsiflexion); power = -torque x angular velocity (rad/s): > 0 motoring, < 0 braking"
    )
    joints: dict[str, JointActuatorPublic]


class EnvelopeValuePublic(BaseModel):
    value: float
    at: dict[str, Any] = Field(description="the study point where it occurs: solve_id and swept values")


class StudyActuatorsPublic(BaseModel):
    """The envelope over a study's finished points (max; min for negative power/work and the smallest angle)."""

    study_id: str
    conventions: str
    points_included: int
    joints: dict[str, dict[str, EnvelopeValuePublic]]
    points: list[ActuatorsPublic] = Field(
        description="each finished point's table, without torque-velocity samples"
    )


class ChangePublic(BaseModel):
    coarse: float | None
    fine: float | None
    change: float | None = Field(description="fine - coarse")
    relative_change: float | None = Field(description="(fine - coarse) / |coarse|")


class ConvergencePublic(BaseModel):
    """The same scenario at N and 2N nodes: the changes in objective and peaks once both are finished."""

    coarse_id: str
    fine_id: str
    num_nodes: dict[str, int] = Field(description="coarse and fine node counts")
    status: SolveStatus = Field(description="the fine solve's status (the coarse one is finished)")
    objective: ChangePublic | None = None
    peak_torque_Nm: dict[str, ChangePublic] | None = None
    peak_grf_N: ChangePublic | None = None
    seat_off_pct: ChangePublic | None = None
    max_abs_relative_change: float | None = Field(None, description="over the objective and the peaks")
    links: dict[str, str]
