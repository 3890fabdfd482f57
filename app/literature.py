"""What the literature reports for natural sit-to-stand: one place for the bands the plots draw and the summary cites.

Per leg, extensor, healthy adults rising at a natural speed from a seat about knee height (shared/spec/model.md):
- knee: 0.72 N m/kg in healthy elderly (Turcot 2012) to about 0.9 N m/kg minimum required (Kotake 1993);
- hip: about 0.7 N m/kg minimum required (Kotake 1993); drawn as 0.6-0.8, the band's width is ours, not the paper's;
- seat-off: 27-32 % of the rise (Scarborough 2007 and others).
The model's torques are both legs summed: a band drawn on a both-legs plot is doubled, and says so.
The pages read these through GET /api/v1/literature (app/api/routes/literature.py), never from a copy of their own.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Band:
    key: str
    low: float
    high: float
    unit: str
    what: str
    source: str
    digits: int = 2

    def text(self, factor: float = 1.0) -> str:
        return f"{self.low * factor:.{self.digits}f}-{self.high * factor:.{self.digits}f} {self.unit}"

    def both_legs_note(self) -> str:
        """A per-leg band drawn on a plot of both legs summed: its numbers both ways."""
        return f"{self.text()}, drawn for both legs: {self.text(LEGS).replace(' per leg', '')}"

    def hover_lines(self, note: str) -> list[str]:
        """What a plot shows on hovering the band: what it is, its range as drawn (note), and its source."""
        return [f"literature: {self.what}", note, self.source]

    def hover(self, note: str) -> str:
        """hover_lines on one line."""
        what, range_, source = self.hover_lines(note)
        return f"{what}, {range_}; {source}"


LEGS = 2  # the model's torques are both legs summed


PEAK_EXTENSOR_PER_LEG = {
    "knee": Band(
        "knee",
        0.72,
        0.9,
        "N·m/kg per leg",
        "peak knee extensor torque in natural sit-to-stand",
        "Turcot 2012 (healthy elderly, 0.72); Kotake 1993 (about 0.9 minimum required)",
    ),
    "hip": Band(
        "hip",
        0.6,
        0.8,
        "N·m/kg per leg",
        "peak hip extensor torque in natural sit-to-stand",
        "Kotake 1993 (about 0.7 minimum required; the band's width of 0.1 either side is ours)",
    ),
}
SEAT_OFF_PCT = Band(
    "seat_off",
    27.0,
    32.0,
    "% of the movement",
    "seat-off in natural sit-to-stand",
    "Scarborough 2007 and others",
    digits=0,
)
