"""Capability questions: time and number of solves per question, for three bodies; and the lowest seat over knee
strength. python -m bench.capability [--nodes 30] [--out bench/capability.md]

Solves in this process (solver.capability with solve_in_process, probe limit 120 s). The person: a weak hip (a
measured 60 N m per leg at 70 deg of hip flexion) so that the knee's strength matters (with a healthy adult's hip and
trunk the model rises from the lowest seat at any knee strength; docs/decisions.md, "Capability questions").
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from solver import capability
from solver.scenario import Scenario

BODIES = {
    "paper (67 kg, 1.75 m)": {},
    "de Leva 90 kg, 1.80 m": {"body_mass_kg": 90.0, "body_height_m": 1.80},
    "de Leva 120 kg, 1.85 m": {"body_mass_kg": 120.0, "body_height_m": 1.85},
}
WEAK_HIP = {"hip_extensor_torque_Nm": 60.0, "hip_measured_angle_deg": 70.0}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--nodes", type=int, default=30)
    ap.add_argument("--out", default=None)
    ap.add_argument("--strengths", default="100,60,40,25")
    args = ap.parse_args()
    ev = capability.solve_in_process(120.0)
    rows = ["| body | question | answer | certain | solves | time s |", "|---|---|---|---|---|---|"]
    for name, body in BODIES.items():
        base = Scenario(num_nodes=args.nodes, knee_strength_pct=25, **body, **WEAK_HIP)
        for question, run in (
            ("lowest seat, knee 25 %", lambda b: capability.lowest_seat(b, evaluate=ev)),
            (
                "least knee share at seat 65 %",
                lambda b: capability.least_assistance(
                    b.with_changes(seat_height_pct=65), joints="knee", evaluate=ev
                ),
            ),
            ("fastest rise, knee 25 %", lambda b: capability.best_duration(b, goal="fastest", evaluate=ev)),
        ):
            t0 = time.perf_counter()
            out = run(base)
            key = capability.ANSWER_KEYS[out["question"]]
            rows.append(
                f"| {name} | {question} | {out[key]} | {out['certain']} | {out['solves']} | "
                f"{time.perf_counter() - t0:.0f} |"
            )
            print(rows[-1], flush=True)
    rows += [
        "",
        "| knee strength % | lowest seat % (120 kg, weak hip) | knee strength used at it % | solves |",
        "|---|---|---|---|",
    ]
    for s in (float(x) for x in args.strengths.split(",")):
        base = Scenario(
            num_nodes=args.nodes, knee_strength_pct=s, **BODIES["de Leva 120 kg, 1.85 m"], **WEAK_HIP
        )
        out = capability.lowest_seat(base, evaluate=ev, with_evidence=False)
        used = (out.get("strength_used_pct") or {}).get("knee")
        rows.append(f"| {s:g} | {out['lowest_seat_height_pct']} | {used} | {out['solves']} |")
        print(rows[-1], flush=True)
    text = "\n".join(rows) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
