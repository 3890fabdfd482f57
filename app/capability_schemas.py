"""Schemas of the capability questions (POST /capabilities: ...Create sent, ...Public answered)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from app.schemas import SCENARIO_RULES, ScenarioCreate, refuse_lone_surrogates, rules_schema, rules_text
from solver.capability import ANSWER_KEYS, ASSIST_JOINTS, DURATION_GOALS, MAX_PROBES, QUESTIONS, VERDICTS
from solver.scenario import AssistProfile

Question = Literal["lowest_seat", "least_assistance", "best_duration"]
Joints = Literal["knee", "hip", "both"]
Goal = Literal["least_effort", "fastest"]
MIN_PROBES = 3  # the low end, the high end and one halving
CapabilityStatus = Literal["queued", "started", "finished", "failed"]
assert set(Question.__args__) == set(QUESTIONS)  # type: ignore[attr-defined]
assert set(Joints.__args__) == set(ASSIST_JOINTS)  # type: ignore[attr-defined]
assert set(Goal.__args__) == set(DURATION_GOALS)  # type: ignore[attr-defined]


def _default_base() -> ScenarioCreate:
    return ScenarioCreate.model_validate({})


CAPABILITY_RULES = [
    "profile: its points' pct values strictly increase (as a scenario's assist_profile); it is used by "
    "least_assistance only (ignored otherwise)",
    "the base obeys ScenarioCreate's rules",
]


class CapabilityCreate(BaseModel):
    """A question about a person (the base scenario): the lowest seat they can rise from, the least assistance that
    lets them rise, or the best duration."""

    model_config = ConfigDict(
        extra="forbid",
        allow_inf_nan=False,
        json_schema_extra={"x-cross-field-rules": rules_schema(CAPABILITY_RULES + SCENARIO_RULES)},
    )

    question: Question = Field(
        description="lowest_seat: the lowest seat_height_pct (to 1 %) from which a rise is feasible; "
        "least_assistance: the smallest share at `joints` (to 1 point), or with `profile` the smallest scale of "
        "that torque profile (to 0.01), that makes it feasible; best_duration: the duration_s with the least "
        "effort (goal least_effort) or the fastest feasible rise (goal fastest), to 0.05 s."
    )
    base: ScenarioCreate = Field(
        default_factory=_default_base,
        description="The person and the chair; the searched field is overridden (its value here is ignored).",
    )
    joints: Joints = Field("knee", description="least_assistance: where a constant-share device helps.")
    profile: AssistProfile | None = Field(
        None,
        description="least_assistance (ignored by the other questions): a torque profile to scale instead of a share "
        '({"knee": {"points": [[pct, torque_Nm], ...], "limit_Nm": L}}; as a scenario\'s assist_profile).',
    )
    goal: Goal = Field("least_effort", description="best_duration: least_effort or fastest.")
    max_probes: int = Field(
        MAX_PROBES, ge=3, le=MAX_PROBES, description="The most solves the search may make."
    )

    @model_validator(mode="before")
    @classmethod
    def _no_lone_surrogates(cls, data: Any) -> Any:
        return refuse_lone_surrogates(data)  # a key no validator could name (app/schemas.py)

    @field_validator("max_probes", mode="before")
    @classmethod
    def _probes_in_range(cls, v: Any) -> Any:
        if isinstance(v, float) and v.is_integer():
            v = int(v)  # JSON Schema's integer: 14.0 is 14
        if isinstance(v, bool) or not isinstance(v, int) or not MIN_PROBES <= v <= MAX_PROBES:
            raise ValueError(
                f"max_probes = {v!r} is outside the allowed range {MIN_PROBES} to {MAX_PROBES} (a whole number)"
            )
        return v

    def definition(self) -> dict[str, Any]:
        """The canonical definition: what the id is computed over and what the worker is sent."""
        out: dict[str, Any] = {
            "question": self.question,
            "base": self.base.canonical(),
            "max_probes": self.max_probes,
        }
        if self.question == "least_assistance":
            out["joints"] = self.joints
            # a profile naming no joint is no profile (as a scenario's assist_profile)
            joints = self.profile.canonical() if self.profile is not None else {}
            out["profile"] = joints or None
        if self.question == "best_duration":
            out["goal"] = self.goal
        return out


CapabilityCreate.__doc__ = (CapabilityCreate.__doc__ or "") + rules_text(CAPABILITY_RULES)


class CapabilityProgress(BaseModel):
    probes_done: int
    probes_max: int
    probes: list[dict[str, Any]]


class CapabilityPublic(BaseModel):
    """A question's state; `result` when finished carries the answer at its top level (lowest_seat_height_pct,
    least_assist_pct or best_duration_s), the bracket, every probe with its verdict, and the evidence."""

    id: str
    status: CapabilityStatus
    question: Question
    progress: CapabilityProgress | None = None
    result: dict[str, Any] | None = None
    error: dict[str, Any] | None = None
    links: dict[str, str]
    verdicts: dict[str, str] = Field(default_factory=lambda: dict(VERDICTS))
    answer_key: str = ""

    @model_validator(mode="after")
    def _key(self) -> CapabilityPublic:
        self.answer_key = ANSWER_KEYS[self.question]
        return self
