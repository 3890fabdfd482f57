"""Validation against the literature and the paper: python -m bench.validation [--write]

Solves, in this process, the bodies and durations issue 11 names on both model variants, then the paper's four
experiments (its trends (a)-(d)) on both variants, and prints Markdown tables; `--write` also stores them in
bench/VALIDATION.md (with the honest reading written there by hand below the tables' marker).

Literature (natural sit-to-stand, per leg; model.md "Model 2.0"): knee extensor about 0.9 and hip about 0.7
N m/kg minimum required (Kotake et al. 1993), knee 0.72 N m/kg in healthy elderly (Turcot et al. 2012), knee
0.7-0.9 and hip 0.5-0.7 N m/kg (Kotake 1993, Inai 2018, Doorenbosch 1994); seat-off at 27-32 % of the rise
(Scarborough et al. 2007 and others); duration 1.6-2.3 s. The paper reports seat-off at about 18 %, maximum
dorsiflexion shortly after 40 % and the end of extension at 80 % of the movement; its torques and forces are in
figures only.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from solver.api import solve
from solver.scenario import Scenario

OUT = Path(__file__).with_name("VALIDATION.md")
MARKER = "<!-- tables above are written by bench/validation.py; the reading below is by hand -->"

LITERATURE = {
    "knee_Nm_kg_leg": (0.7, 0.9, "Kotake 1993 (0.9 minimum required), Turcot 2012 (0.72), Doorenbosch 1994"),
    "hip_Nm_kg_leg": (0.5, 0.7, "Kotake 1993 (0.7), Inai 2018, Doorenbosch 1994"),
    "seat_off_pct": (27.0, 32.0, "Scarborough 2007 and others"),
}
PAPER = {"seat_off_pct": 18.0}

BODIES: list[tuple[str, dict[str, Any]]] = [
    ("Table 1", {}),
    ("de Leva 70 kg 1.75 m", {"body_mass_kg": 70.0, "body_height_m": 1.75}),
    ("de Leva 85 kg 1.80 m", {"body_mass_kg": 85.0, "body_height_m": 1.80}),
]
DURATIONS_S = (1.8, 2.3)
VARIANTS = ("physical", "paper")
EXPERIMENTS: list[tuple[str, str, list[float]]] = [
    ("(a) duration", "duration_s", [1.0, 1.3, 1.8, 2.3]),
    ("(b) knee effort weight", "knee_effort_weight", [1, 5, 20]),
    ("(c) seat height", "seat_height_pct", [80, 100, 120]),
    ("(d) initial trunk flexion", "trunk_flexion_deg", [0, 30]),
]


def figures(result: dict[str, Any]) -> dict[str, Any]:
    """The validation columns of one result, per leg where the literature is per leg."""
    mass = result["body"]["total_mass_kg"]
    peaks = result["peaks"]
    knee = max(result["torque_Nm"]["knee"])
    hip = max(result["torque_Nm"]["hip"])
    seat_off = result["phases"]["seat_off"]["pct"]
    k_off = int(np.argmin(np.abs(np.array(result["time_pct"]) - seat_off))) if seat_off is not None else None
    com_x = result["com_m"]["x"][k_off] if k_off is not None else float("nan")
    foot = result["foot"]
    return {
        "knee_Nm_kg_leg": knee / mass / 2,
        "hip_Nm_kg_leg": hip / mass / 2,
        "knee_Nm": peaks["joints"]["knee"]["peak_abs_torque_Nm"],
        "hip_Nm": peaks["joints"]["hip"]["peak_abs_torque_Nm"],
        "seat_off_pct": seat_off,
        "grf_bw": peaks["grf_vertical_max_bw"],
        "min_grf_bw": result["balance"]["min_vertical_grf_bw"],
        "trunk_deg": peaks["trunk_flexion_max_deg"],
        "com_x_m": com_x,
        "com_over_foot": foot["heel_x_m"] <= com_x <= foot["toe_x_m"],
        "cop_within_foot": result["balance"]["cop_within_foot"],
        "knee_rom_deg": peaks["joints"]["knee"]["range_of_motion_deg"],
        "hip_rom_deg": peaks["joints"]["hip"]["range_of_motion_deg"],
        "J": result["solver"]["objective"],
        "wall_s": result["solver"]["wall_time_s"],
    }


def _solve(**fields: Any) -> dict[str, Any]:
    return figures(solve(Scenario(**fields)).to_dict())


def _band(key: str) -> str:
    lo, hi, _ = LITERATURE[key]
    return f"{lo:g}-{hi:g}"


def body_table() -> list[str]:
    rows = [
        "| variant | body | T (s) | knee N m/kg/leg | hip N m/kg/leg | seat-off % | peak GRF (BW) | min GRF (BW) "
        "| peak trunk flexion (deg) | COM x at seat-off (m, over the foot?) | CoP in foot |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        f"| literature | natural STS | 1.6-2.3 | {_band('knee_Nm_kg_leg')} | {_band('hip_Nm_kg_leg')} | "
        f"{_band('seat_off_pct')} | about 1.2-1.4 | >= 0 | about 30-50 | over the foot | yes |",
        f"| paper | Table 1 | 1.8 (default) | figures only | figures only | about {PAPER['seat_off_pct']:g} | "
        "figures only | not reported | figures only | not reported | not constrained |",
    ]
    for variant in VARIANTS:
        for name, body in BODIES:
            for duration in DURATIONS_S:
                f = _solve(model_variant=variant, duration_s=duration, **body)
                rows.append(
                    f"| {variant} | {name} | {duration:g} | {f['knee_Nm_kg_leg']:.2f} | {f['hip_Nm_kg_leg']:.2f} | "
                    f"{f['seat_off_pct']:.0f} | {f['grf_bw']:.2f} | {f['min_grf_bw']:.2f} | {f['trunk_deg']:.0f} | "
                    f"{f['com_x_m']:+.3f} ({'yes' if f['com_over_foot'] else 'no'}) | "
                    f"{'yes' if f['cop_within_foot'] else 'no'} |"
                )
                print(rows[-1], file=sys.stderr, flush=True)
    return rows


def trend_table() -> list[str]:
    rows = [
        "| variant | experiment | value | knee peak N m | hip peak N m | peak GRF (BW) | knee ROM deg | "
        "hip ROM deg | peak trunk flexion deg | seat-off % | J |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    verdicts = []
    for variant in VARIANTS:
        for title, field, values in EXPERIMENTS:
            fs = [_solve(model_variant=variant, **{field: v}) for v in values]
            for v, f in zip(values, fs, strict=True):
                rows.append(
                    f"| {variant} | {title} | {v:g} | {f['knee_Nm']:.0f} | {f['hip_Nm']:.0f} | {f['grf_bw']:.2f} | "
                    f"{f['knee_rom_deg']:.0f} | {f['hip_rom_deg']:.0f} | {f['trunk_deg']:.0f} | "
                    f"{f['seat_off_pct']:.0f} | {f['J']:.0f} |"
                )
                print(rows[-1], file=sys.stderr, flush=True)
            verdicts.append(f"- {variant}, {title}: {verdict(field, fs)}")
    return rows + [""] + verdicts


def verdict(field: str, fs: list[dict[str, Any]]) -> str:
    """Whether the paper's trend holds, from the numbers (first value against the others, as the paper reads)."""
    first, last = fs[0], fs[-1]
    if field == "duration_s":  # shorter: higher peak torques and GRF
        ok = all(first[k] > last[k] for k in ("knee_Nm", "hip_Nm", "grf_bw"))
        return f"{'holds' if ok else 'does not hold'} (shortest vs longest: knee, hip, GRF higher)"
    if field == "knee_effort_weight":  # weaker: lower knee, more hip and trunk flexion
        checks = {
            "knee lower": last["knee_Nm"] < first["knee_Nm"],
            "hip higher": last["hip_Nm"] > first["hip_Nm"],
            "trunk flexion higher": last["trunk_deg"] > first["trunk_deg"],
        }
        return ", ".join(f"{k}: {'yes' if v else 'no'}" for k, v in checks.items())
    if field == "seat_height_pct":  # lower: larger ROM, higher GRF
        checks = {
            "GRF higher at the lowest seat": first["grf_bw"] > last["grf_bw"],
            "knee and hip ROM larger": first["knee_rom_deg"] > last["knee_rom_deg"]
            and first["hip_rom_deg"] > last["hip_rom_deg"],
        }
        return ", ".join(f"{k}: {'yes' if v else 'no'}" for k, v in checks.items())
    checks = {  # flexed start: earlier seat-off (and, in the paper, lower knee torque)
        "seat-off earlier": last["seat_off_pct"] < first["seat_off_pct"],
        "knee torque lower": last["knee_Nm"] < first["knee_Nm"],
    }
    return ", ".join(f"{k}: {'yes' if v else 'no'}" for k, v in checks.items())


def feet_table() -> list[str]:
    """What moving the feet does (physical variant, Table 1 body): the seated start's shank inclination."""
    rows = [
        "| shank inclination (deg, feet back +) | knee N m/kg/leg | hip N m/kg/leg | seat-off % | "
        "COM x at seat-off (m) | J |",
        "|---|---|---|---|---|---|",
    ]
    for angle in (-10.0, 0.0, 10.0, 20.0, 30.0):
        f = _solve(shank_angle_deg=angle)
        rows.append(
            f"| {angle:g} | {f['knee_Nm_kg_leg']:.2f} | {f['hip_Nm_kg_leg']:.2f} | {f['seat_off_pct']:.0f} | "
            f"{f['com_x_m']:+.3f} | {f['J']:.0f} |"
        )
        print(rows[-1], file=sys.stderr, flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="store the tables in bench/VALIDATION.md")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    solve(Scenario())  # build and load the solvers first
    lines = [
        "## Bodies and durations against the literature and the paper (100 nodes)",
        "",
        *body_table(),
        "",
        "## The paper's trends on both variants (Table 1 body, 100 nodes)",
        "",
        *trend_table(),
        "",
        "## Feet placement (physical variant, Table 1 body, 1.8 s, 100 nodes)",
        "",
        *feet_table(),
        "",
        f"Measured with `python -m bench.validation --write` in {time.perf_counter() - t0:.0f} s.",
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        old = OUT.read_text() if OUT.exists() else ""
        reading = old.split(MARKER, 1)[1] if MARKER in old else "\n"
        OUT.write_text("# Validation\n\n" + text + "\n\n" + MARKER + reading)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
