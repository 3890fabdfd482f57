"""/literature: the literature's ranges for natural sit-to-stand that the plots draw as bands (app/literature.py).

Read-only and the same for every caller: the pages draw their bands from it, so that the numbers and their sources
live in app/literature.py alone.
"""

from __future__ import annotations

from fastapi import APIRouter
from pydantic import BaseModel, ConfigDict, Field

from app.literature import LEGS, PEAK_EXTENSOR_PER_LEG, SEAT_OFF_PCT, Band

router = APIRouter(tags=["literature"])


class LiteratureBandBothLegs(BaseModel):
    """A band as a plot of both legs summed draws it (the model's torques are both legs summed)."""

    model_config = ConfigDict(frozen=True)
    low: float = Field(description="lower edge, both legs")
    high: float = Field(description="upper edge, both legs")
    unit: str
    hover_lines: list[str] = Field(
        description="what a plot shows on hovering the band, line by line: what, the range both ways, the source"
    )


class LiteratureBand(BaseModel):
    model_config = ConfigDict(frozen=True)
    key: str = Field(description="`knee`, `hip` or `seat_off`")
    low: float
    high: float
    unit: str = Field(description="the unit of low and high, e.g. `N·m/kg per leg`, `% of the movement`")
    what: str = Field(description="the quantity, in words")
    source: str = Field(description="where the range comes from")
    text: str = Field(description="the range in words, e.g. `0.72-0.90 N·m/kg per leg`")
    both_legs: LiteratureBandBothLegs | None = Field(
        default=None, description="for a per-leg torque: the band doubled, as drawn on a both-legs plot"
    )
    hover_lines: list[str] = Field(
        description="what a plot shows on hovering the band as given, line by line: what, the range, the source"
    )


class LiteraturePublic(BaseModel):
    model_config = ConfigDict(frozen=True)
    peak_extensor_torque_per_leg: dict[str, LiteratureBand] = Field(
        description="peak extensor torque per kg of body mass and per leg, by joint (`knee`, `hip`)"
    )
    seat_off_pct: LiteratureBand = Field(description="seat-off, % of the movement")


def _public(band: Band, per_leg: bool) -> LiteratureBand:
    both = None
    if per_leg:
        both = LiteratureBandBothLegs(
            low=LEGS * band.low,
            high=LEGS * band.high,
            unit=band.unit.replace(" per leg", ""),
            hover_lines=band.hover_lines(band.both_legs_note()),
        )
    return LiteratureBand(
        key=band.key,
        low=band.low,
        high=band.high,
        unit=band.unit,
        what=band.what,
        source=band.source,
        text=band.text(),
        both_legs=both,
        hover_lines=band.hover_lines(band.text()),
    )


@router.get(
    "/literature",
    response_model=LiteraturePublic,
    summary="The literature's ranges for natural sit-to-stand",
    description="Peak knee and hip extensor torque (N·m/kg per leg) and seat-off (% of the movement) in natural "
    "sit-to-stand, each with its source: the grey bands of the plots and the ranges the plain-words summary "
    "cites. Per-leg torque bands also come doubled (`both_legs`), as drawn on the plots of both legs summed.",
)
def read_literature() -> LiteraturePublic:
    return LiteraturePublic(
        peak_extensor_torque_per_leg={j: _public(b, True) for j, b in PEAK_EXTENSOR_PER_LEG.items()},
        seat_off_pct=_public(SEAT_OFF_PCT, False),
    )
