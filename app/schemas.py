"""Request and response schemas, in families: ...Create (what a client sends), ...Public (what the API answers)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, JsonValue, model_validator

from solver.result import Result
from solver.scenario import Scenario
from solver.settings import SETTINGS

SolveStatus = Literal["queued", "started", "finished", "failed"]


def lone_surrogate_key(value: Any, place: str = "") -> str | None:
    """Why a JSON body cannot be read (None: it can): the first object key, at any depth, holding a lone surrogate
    (JSON may escape one, "\\ud800"; UTF-8 has no form for it). A validator naming such a key in its message could
    not encode it (a 500); checked before any validator runs, this answers 422 naming the place and the key with
    the character escaped. (String values are left to the field validators, which refuse them by name.)"""
    if isinstance(value, dict):
        for key, item in value.items():
            text = str(key)
            for i, ch in enumerate(text):
                if 0xD800 <= ord(ch) <= 0xDFFF:
                    where = f"{place}: the key" if place else "the key"
                    return (
                        f"{where} {text!r} contains a lone surrogate (U+{ord(ch):04X}) at position "
                        f"{i + 1}; keys must be field names (valid Unicode)"
                    )
            bad = lone_surrogate_key(item, f"{place}.{text}" if place else text)
            if bad is not None:
                return bad
    if isinstance(value, list | tuple):
        for i, item in enumerate(value):
            bad = lone_surrogate_key(item, f"{place}.{i}" if place else str(i))
            if bad is not None:
                return bad
    return None


def refuse_lone_surrogates(data: Any, place: str = "") -> Any:
    """A before-validator's body: `data` unchanged, or a ValueError naming where a lone surrogate is."""
    bad = lone_surrogate_key(data, place)
    if bad is not None:
        raise ValueError(bad)
    return data


# Rules across fields that JSON Schema does not express here (issue 25: schema-valid bodies were refused by rules
# the document did not state). Each breach is a 422 naming the fields; stated in the description and, for tools,
# under the extension `x-cross-field-rules`.
SCENARIO_RULES = [
    "a joint's device is a share or a profile, not both: assist_knee_pct > 0 excludes assist_profile.knee, "
    "assist_hip_pct > 0 excludes assist_profile.hip",
    "assist_profile.<joint>.points: the pct values (first of each pair) strictly increase",
    "a measured strength is a torque with its angle: knee_extensor_torque_Nm and knee_measured_angle_deg are given "
    "together or not at all, and so are hip_extensor_torque_Nm and hip_measured_angle_deg",
    "knee_extensor_torque_Nm replaces knee_strength_pct: with a measured knee torque, knee_strength_pct stays 100",
    f"the grid resolves the body: duration_s / num_nodes is at most {SETTINGS.max_step_s:g} s (num_nodes defaults "
    "to 100)",
    "object keys are field names: a key holding a lone surrogate (\\ud800) is refused",
]


def rules_schema(rules: list[str]) -> list[JsonValue]:
    """The rules as the schema's `x-cross-field-rules` extension."""
    return list(rules)


def rules_text(rules: list[str]) -> str:
    return " Rules across fields (each breach: 422 naming the fields): " + "; ".join(rules) + "."


class ScenarioCreate(Scenario):
    """A sit-to-stand scenario. Every field is optional (defaults below); unknown fields, NaN, infinities,
    booleans and out-of-range values are rejected with a 422 naming the field, the value and the allowed range."""

    model_config = ConfigDict(
        title="ScenarioCreate",
        json_schema_extra={
            "x-cross-field-rules": rules_schema(SCENARIO_RULES),
            "examples": [
                {},
                {
                    "duration_s": 1.3,
                    "seat_height_pct": 80,
                    "knee_effort_weight": 5,
                    "label": "low seat, weak knee",
                },
                {"trunk_flexion_deg": 30, "body_mass_kg": 82, "body_height_m": 1.80, "num_nodes": 100},
                {
                    "assist_profile": {
                        "knee": {"points": [[0, 0], [20, 40], [60, 40], [100, 0]], "limit_Nm": 30}
                    },
                    "label": "knee device, 40 N m from 20 to 60 %, limited to 30 N m",
                },
            ],
        },
    )

    @model_validator(mode="before")
    @classmethod
    def _no_lone_surrogates(cls, data: Any) -> Any:
        # before the solver's validators, which name keys in their messages (assist_profile.<key>)
        return refuse_lone_surrogates(data)


ScenarioCreate.__doc__ = (ScenarioCreate.__doc__ or "") + rules_text(SCENARIO_RULES)


class ProgressPublic(BaseModel):
    iteration: int = Field(description="IPOPT iterations so far, summed over all stages and starts")
    objective: float | None = Field(None, description="objective of the current iterate")
    constraint_violation: float | None = Field(
        None, description="max constraint violation of the current iterate"
    )
    elapsed_s: float = Field(description="seconds since the solve started")
    stage: int | None = Field(None, description="current stage (start x contact width), 1-based")
    stages: int | None = Field(None, description="number of stages")
    activity: str | None = Field(None, description="compiling, searching or refining (when the solver says)")
    num_nodes: int | None = Field(None, description="the node count of the current stage")
    starts: int | None = Field(None, description="how many ways to rise are being tried (while searching)")
    fraction: float | None = Field(None, description="share of the solve done, 0 to 1, never decreasing")
    text: str | None = Field(None, description="what the solver is doing, in words (worker/progress.py)")


class SolveErrorPublic(BaseModel):
    kind: str = Field(description="infeasible, did_not_converge, timed_out, or worker_error")
    message: str
    solver_status: str | None = Field(None, description="IPOPT's own return status text, when it gave one")


class SolveLinksPublic(BaseModel):
    self: str
    events: str
    csv: str


class ResultPublic(Result):
    """A finished solve's result, field by field with units (solver/result.py is its one definition; the
    worker stores it, the API serves the stored JSON as it is). `solve_id` differs from `scenario_id` for a study
    point warm-started from a neighbour; `label` is the requesting client's."""

    model_config = ConfigDict(title="ResultPublic")


class SolvePublic(BaseModel):
    """A solve: its status, live progress while running, the result when finished, the error when failed."""

    id: str = Field(
        description="the cache key: sha256 of the canonical scenario, model version and solver settings"
    )
    status: SolveStatus
    label: str | None = Field(
        None,
        description="your label for this solve (the one you submitted it with; a result shared with other "
        "clients never shows theirs); also the result's label",
    )
    progress: ProgressPublic | None = None
    error: SolveErrorPublic | None = None
    result: ResultPublic | None = Field(None, description="the result (finished only)")
    links: SolveLinksPublic


class FieldErrorPublic(BaseModel):
    field: str = Field(description="the field, dotted for nested locations; 'body' for the whole body")
    message: str = Field(description="names the field, the value and the allowed range")
    value: Any = Field(
        None, description="the value sent (non-finite numbers as the strings 'NaN', 'Infinity')"
    )


class ProblemPublic(BaseModel):
    """RFC 9457 problem details (application/problem+json)."""

    model_config = ConfigDict(extra="allow")

    type: str = "about:blank"
    title: str
    status: int
    detail: str | None = None
    instance: str | None = None


class ValidationProblemPublic(ProblemPublic):
    errors: list[FieldErrorPublic]


class PresetPublic(BaseModel):
    name: str
    title: str
    varies: str = Field(description="the scenario field this experiment varies")
    values: list[float]
    scenarios: list[dict[str, Any]] = Field(description="ready ScenarioCreate bodies, labelled")


class PresetsPublic(BaseModel):
    presets: list[PresetPublic]


class HealthPublic(BaseModel):
    status: Literal["ok", "degraded"] = Field(
        description="ok; degraded: the service answers but cannot do its work (Redis refuses writes, memory "
        "within the admission reserve, jobs waiting with no live worker): `problems` says what"
    )
    problems: list[str] = Field(default_factory=list, description="what makes the service degraded, in words")
    redis: dict[str, Any] = Field(
        description="reachable, ping_ms; used_bytes and maxmemory_bytes; with a maxmemory, reserve_bytes (kept "
        "for the running work) and admits_new_work; writable (false: Redis refuses writes)"
    )
    queue: dict[str, Any] = Field(
        description="name; length (= queued); per state the job count: queued, started, deferred (study points "
        "waiting for their seed), scheduled, failed, finished, canceled; waiting = queued + deferred + scheduled "
        "(what the backlog cap STS_MAX_QUEUED_JOBS bounds)"
    )
    workers: dict[str, Any] = Field(
        description="live (heart-beating within STS_WORKER_TTL_S), busy (of the live, solving), registered (RQ's "
        "list) and stale (registered but silent: a worker killed or paused)"
    )
    limits: dict[str, Any] | None = Field(
        None,
        description="the caps in force: max_queued_jobs, client_max_queued_jobs, rate_limit_per_min, "
        "sse_max_per_client, sse_max_total",
    )
    model_version: str


class ComparePublic(BaseModel):
    ids: list[str]
    labels: list[str] = Field(description="legend names, HTML-escaped")
    figures: dict[str, dict[str, Any]] = Field(
        description="Plotly figure JSON (data, layout) by name: torque_Nm, torque_Nm_per_kg, angle_deg, "
        "angular_velocity_deg_s, grf_N, grf_bw, com_m, seat_force_N, cop_x_m; x axis % of the movement, phase "
        "events marked"
    )
    summary: dict[str, Any] = Field(
        description="the results in plain words: `solves` (per solve: sentences, hardest_joint, peaks, at_limit) "
        "and `across` (sentences on how the solves differ); made by app/summary.py from the numbers"
    )
