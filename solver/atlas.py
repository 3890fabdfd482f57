"""The atlas: best-known optima over the scenario space, on the coarse grid, shipped with the package.

Offline (scripts/build_atlas.py), each design point is solved by the dense search (`dense_search`: twelve
seat-off holds on the coarse grid, every basin within the tolerance refined on the compare grid) and the coarse
optimum of the lineage that won on the compare grid is stored with its multipliers. Online, a solve starts from
its nearest atlas points (in normalised parameters, within its model variant) instead of the cold scan
(solver/solve.py); the answer depends on the scenario and the atlas version only.

| symbol | meaning                                                                       | unit |
|--------|-------------------------------------------------------------------------------|------|
| c      | a scenario's coordinates: each axis field mapped to [0, 1] over its valid range | 1    |
| d      | Euclidean distance between two scenarios' coordinates                         | 1    |
| w      | a coarse optimum's primal point (solver.problem.VariableViews layout)          | -    |
| lam    | its multipliers (lam_x per variable, lam_g per constraint row)                 | -    |
| s_off  | the seat-off its own solve's line search reached on the compare grid           | %    |
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from solver.scenario import MODEL_VARIANTS, PAPER_SUBJECT_HEIGHT_M, PAPER_SUBJECT_MASS_KG, RANGES, Scenario
from solver.version import SOLVER_SETTINGS

ATLAS_PATH = Path(__file__).parent / "data" / "atlas.npz"
# The seat-off holds of the dense search, % of the movement (the 12 of bench/optimality.py's scan).
DENSE_HOLDS_PCT = tuple(range(5, 61, 5))


@dataclass(frozen=True)
class Axis:
    """One scenario field as an atlas coordinate: its valid range, on a log scale where the field is a ratio."""

    field: str
    log: bool = False

    @property
    def bounds(self) -> tuple[float, float]:
        lo, hi, _, _ = RANGES[self.field]
        return float(lo), float(hi)

    def to_unit(self, value: float) -> float:
        lo, hi = self.bounds
        if self.log:
            return (math.log(value) - math.log(lo)) / (math.log(hi) - math.log(lo))
        return (value - lo) / (hi - lo)

    def from_unit(self, u: float) -> float:
        lo, hi = self.bounds
        if self.log:
            return math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))
        return lo + u * (hi - lo)


# Every numeric scenario field but the node count; the model variant splits the atlas in two. Not axes: the
# torque-profile device and measured strengths (their scenarios start from the atlas point of the rest).
AXES: tuple[Axis, ...] = (
    Axis("duration_s"),
    Axis("seat_height_pct"),
    Axis("knee_effort_weight", log=True),
    Axis("knee_strength_pct"),
    Axis("trunk_flexion_deg"),
    Axis("shank_angle_deg"),
    Axis("body_mass_kg"),
    Axis("body_height_m"),
    Axis("assist_knee_pct"),
    Axis("assist_hip_pct"),
)


# The atlas' design samples bodies within this body-mass index, kg/m^2 (a 200 kg, 1.2 m person is in the valid
# ranges but no design point is spent on them; their solves start from the nearest point like any other).
BMI_RANGE = (15.0, 45.0)
# A body axis changed alone keeps the other at the de Leva reference's value: mass kg, height m.
REFERENCE_BODY = (70.0, 1.75)


def one_axis_fields(field: str, value: float, bmi_filter: bool = True) -> dict[str, float] | None:
    """The scenario fields of the default with one axis changed (a body axis with the other at REFERENCE_BODY);
    None for a body outside BMI_RANGE when `bmi_filter`. What the atlas' corners and lines are made of."""
    fields = {field: value}
    if field in ("body_mass_kg", "body_height_m"):
        fields.setdefault("body_mass_kg", REFERENCE_BODY[0])
        fields.setdefault("body_height_m", REFERENCE_BODY[1])
        bmi = fields["body_mass_kg"] / fields["body_height_m"] ** 2
        if bmi_filter and not BMI_RANGE[0] <= bmi <= BMI_RANGE[1]:
            return None
    return fields


def field_values(scenario: Scenario) -> dict[str, float]:
    """The axis fields' values, the paper's subject standing in for a null body and the variant's own shank
    angle for a null one."""
    values = {axis.field: getattr(scenario, axis.field) for axis in AXES}
    values["shank_angle_deg"] = scenario.shank_angle
    if scenario.body_mass_kg is None:
        values["body_mass_kg"], values["body_height_m"] = PAPER_SUBJECT_MASS_KG, PAPER_SUBJECT_HEIGHT_M
    return values


def coordinates(scenario: Scenario) -> np.ndarray:
    values = field_values(scenario)
    return np.array([axis.to_unit(values[axis.field]) for axis in AXES])


@dataclass(frozen=True)
class Entry:
    """One atlas point: its scenario, its coarse optimum (primal and dual) and the J its lineage reached on the
    compare grid."""

    index: int
    scenario: Scenario
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    objective: float
    start: str
    seat_off_pct: float | None = None  # s_off; None in a file built before it was stored


@dataclass(frozen=True)
class Atlas:
    meta: dict[str, Any]
    scenarios: list[Scenario]
    coords: np.ndarray  # (P, len(AXES))
    variants: np.ndarray  # (P,) variant names
    bodies: np.ndarray  # (P,) body models (Scenario.body_model)
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    objective: np.ndarray
    start: np.ndarray
    seat_off_pct: np.ndarray  # (P,), NaN where unknown

    def entry(self, i: int) -> Entry:
        return Entry(
            i,
            self.scenarios[i],
            self.w[i].astype(float),
            self.lam_x[i].astype(float),
            self.lam_g[i].astype(float),
            float(self.objective[i]),
            str(self.start[i]),
            None if np.isnan(self.seat_off_pct[i]) else float(self.seat_off_pct[i]),
        )

    def nearest(self, scenario: Scenario, k: int, radius: float = math.inf) -> list[tuple[float, Entry]]:
        """The k nearest points of the scenario's own variant and body model within `radius`, (distance, entry),
        nearest first; ties by index. The body model splits like the variant: the paper's Table 1 body and a de
        Leva body of the same mass and height are different bodies, and a seed carried across them failed."""
        same = np.flatnonzero(
            (self.variants == scenario.model_variant) & (self.bodies == scenario.body_model)
        )
        if same.size == 0:
            return []
        d = np.linalg.norm(self.coords[same] - coordinates(scenario), axis=1)
        order = [j for j in np.lexsort((same, d))[:k] if d[j] <= radius]
        return [(float(d[j]), self.entry(int(same[j]))) for j in order]


def file_version(path: Path = ATLAS_PATH) -> str:
    """The atlas' version: the sha256 of its file (12 hex digits); SOLVER_SETTINGS["atlas"] must name it."""
    return hashlib.sha256(path.read_bytes()).hexdigest()[:12]


def save(
    path: Path, meta: dict[str, Any], entries: list[tuple[Scenario, Any]], seat_off_pct: list[float | None]
) -> None:
    """Write the atlas: per point its scenario (canonical JSON), its coarse optimum as float32 and s_off."""
    path.parent.mkdir(parents=True, exist_ok=True)
    runs = [run for _, run in entries]
    np.savez_compressed(
        path,
        meta=np.array(json.dumps(meta, sort_keys=True)),
        scenarios=np.array([sc.canonical_json() for sc, _ in entries]),
        w=np.array([r.w for r in runs], dtype=np.float32),
        lam_x=np.array([r.lam_x for r in runs], dtype=np.float32),
        lam_g=np.array([r.lam_g for r in runs], dtype=np.float32),
        objective=np.array([r.objective for r in runs]),
        start=np.array([r.start for r in runs]),
        seat_off_pct=np.array([np.nan if s is None else s for s in seat_off_pct], dtype=float),
    )


def read(path: Path) -> Atlas:
    """The atlas in a file; a scenario stored twice (a preset that is also a range corner) counts once, first."""
    with np.load(path, allow_pickle=False) as data:
        texts = [str(s) for s in data["scenarios"]]
        keep = [i for i, t in enumerate(texts) if texts.index(t) == i]
        scenarios = [Scenario.model_validate(json.loads(texts[i])) for i in keep]
        return Atlas(
            json.loads(str(data["meta"])),
            scenarios,
            np.array([coordinates(sc) for sc in scenarios]).reshape(len(scenarios), len(AXES)),
            np.array([sc.model_variant for sc in scenarios]),
            np.array([sc.body_model for sc in scenarios]),
            data["w"][keep],
            data["lam_x"][keep],
            data["lam_g"][keep],
            data["objective"][keep],
            data["start"][keep],
            data["seat_off_pct"][keep] if "seat_off_pct" in data.files else np.full(len(keep), np.nan),
        )


@cache
def shipped() -> Atlas | None:
    """The atlas that ships with the package, when its version is the one the solver settings name (a stale or
    missing file gives None: every solve then runs the cold scan, as the results report)."""
    if not ATLAS_PATH.exists() or file_version() != SOLVER_SETTINGS.get("atlas"):
        return None
    atlas = read(ATLAS_PATH)
    assert set(atlas.variants) <= set(MODEL_VARIANTS)
    return atlas
