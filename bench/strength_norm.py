"""Print docs/strength.md's tables from solver/strength_norm.py: the coefficients of every norm and the peaks per
leg per kg at 0 and 180 deg/s (concentric) for a young man and an older woman.

    .venv/bin/python -m bench.strength_norm
"""

from __future__ import annotations

import numpy as np

from solver import strength_norm as sn

DEG = np.pi / 180.0


def coefficient_table() -> str:
    lines = [
        "| joint | direction | sex | age | C1 | C2 1/rad | C3 deg | C4 rad/s | C5 rad/s | C6 s/rad | E | conf. |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for joint in sn.JOINTS:
        for direction in sn.DIRECTIONS:
            for sex in sn.SEXES:
                for age in sn.AGE_GROUPS:
                    c = sn.coefficients(joint, direction, sex, age)
                    lines.append(
                        f"| {joint} | {direction} | {sex} | {age} | {c.c1:.4f} | {c.c2:.3f} | {c.c3 / DEG:.1f} | "
                        f"{c.c4:.3f} | {c.c5:.3f} | {c.c6:.3f} | {c.eccentric_plateau:.2f} | {c.confidence} |"
                    )
    return "\n".join(lines)


def peak_table(people: list[tuple[sn.Sex, sn.AgeGroup, float]]) -> str:
    head = (
        "| joint | direction | " + " | ".join(f"{s} {a} ({h} m): 0 / 180 deg/s" for s, a, h in people) + " |"
    )
    lines = [head, "|---|---|" + "---|" * len(people)]
    tables = [sn.peak_table_Nm_per_kg(s, a, (0.0, 180.0), h) for s, a, h in people]
    for joint in sn.JOINTS:
        for direction in sn.DIRECTIONS:
            cells = [f"{t[(joint, direction)][0]:.2f} / {t[(joint, direction)][1]:.2f}" for t in tables]
            lines.append(f"| {joint} | {direction} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def bounds_table(mass_kg: float, people: list[tuple[sn.Sex, sn.AgeGroup, float]]) -> str:
    lines = ["| person | " + " | ".join(sn.JOINTS) + " |", "|---|" + "---|" * len(sn.JOINTS)]
    for s, a, h in people:
        lo, hi = sn.isometric_bounds_Nm(mass_kg, s, a, h)
        cells = [f"{lo_:.0f} / {hi_:.0f}" for lo_, hi_ in zip(lo, hi, strict=True)]
        lines.append(f"| {s} {a}, {mass_kg:.0f} kg, {h} m | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    people: list[tuple[sn.Sex, sn.AgeGroup, float]] = [("male", "young", 1.75), ("female", "older", 1.62)]
    print(peak_table(people))
    print()
    print(bounds_table(70.0, people))
    print()
    print(coefficient_table())


if __name__ == "__main__":
    main()
