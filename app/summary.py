"""The result in plain words, from the numbers themselves: for one solve and for a comparison.

Every sentence the pages show comes from WORDING below (one place to reword); the numbers come from the result
(peaks from the torque curves, seat-off from the phases, limits from torque_limits_Nm) and the literature from
app.literature. Torques in results are both legs summed: per leg is half, per kg divides by the body mass.
Directions: positive = extensor (ankle: plantarflexor), negative = flexor (ankle: dorsiflexor).
"""

from __future__ import annotations

from typing import Any

from app.literature import PEAK_EXTENSOR_PER_LEG, SEAT_OFF_PCT
from solver.result import DIRECTION_NAMES, Result
from solver.strength import STRENGTH_FIELDS

WORDING = {
    "hardest": (
        "The {joint} works hardest: its peak is {a_direction} torque of {per_kg_leg:.2f} N·m/kg per leg "
        "({per_leg:.0f} N·m per leg, {both:.0f} N·m for both legs) at {pct:.0f} % of the movement."
    ),
    "peak": (
        "Peak {joint} torque: {per_kg_leg:.2f} N·m/kg per leg ({both:.0f} N·m for both legs), {direction}, "
        "at {pct:.0f} % of the movement."
    ),
    "band_within": (
        "The peak {joint} extensor torque, {value:.2f} N·m/kg per leg, is within the {band} reported for natural "
        "sit-to-stand ({source})."
    ),
    "band_above": (
        "The peak {joint} extensor torque, {value:.2f} N·m/kg per leg, is above the {band} reported for natural "
        "sit-to-stand ({source}): {ratio:.1f} times its upper end."
    ),
    "band_below": (
        "The peak {joint} extensor torque, {value:.2f} N·m/kg per leg, is below the {band} reported for natural "
        "sit-to-stand ({source})."
    ),
    "seat_off": (
        "The person leaves the seat at {pct:.0f} % of the movement ({t:.2f} s); natural sit-to-stand: {band} "
        "({source})."
    ),
    "no_seat_off": (
        "The seat force never falls below 1 % of body weight: in this result the person does not leave the seat."
    ),
    "knee_flexor_early": (
        "Before seat-off the knee torque is a flexor torque (up to {value:.0f} N·m for both legs, at {pct:.0f} % "
        "of the movement), while the thighs still rest on the seat and the seat carries part of the weight; it "
        "turns extensor at {turn:.0f} %, ahead of seat-off at {off:.0f} %."
    ),
    "at_limit": (
        "The {joint} torque sits at its {side} limit of {limit:.0f} N·m (both legs) for {share:.0f} % of the "
        "movement ({seconds:.2f} s, between {start:.0f} % and {end:.0f} %): the person's {joint} cannot do more, "
        "and the other joints make up for it."
    ),
    "no_limit": "No joint torque reaches its limit.",
    "limits_unknown": "This result does not record the torque limits (solved by an older version), so none is checked.",
    "balance_within": (
        "The centre of pressure stays within the foot (heel {heel:.2f} m to toe {toe:.2f} m forward of the ankle): "
        "the rise keeps its balance."
    ),
    "balance_outside": (
        "The centre of pressure leaves the foot (heel {heel:.2f} m to toe {toe:.2f} m forward of the ankle): "
        "a real person would lose balance."
    ),
    "assist": "The device at the {joint} takes {value:.0f} % off the person's peak {joint} torque.",
    "strength": "Strength used: {knee}; {hip} (norm: {norm}, Anderson et al. 2007, scaled to the body).",
    "strength_measured": (
        "the {joint} as measured, {torque:g} N·m per leg at {angle:g} deg of flexion, which is {peak:.0f} N·m for "
        "both legs at its strongest angle (the norm's torque-angle relationship)"
    ),
    "strength_pct": "the {joint} at {pct:g} % of the norm's strength",
    "strength_healthy": "the {joint} at the norm's strength",
    "strength_limit": ", an extensor limit of {limit:.0f} N·m for both legs",
    "cmp_range": "{what} ranges from {lo} ({lo_label}) to {hi} ({hi_label}).",
    "cmp_same": "{what} is {value} in every solve.",
    "cmp_hardest": "The joint that works hardest differs: {which}.",
}
LEG_JOINTS = ("ankle", "knee", "hip")
DIRECTIONS = DIRECTION_NAMES


def _direction(joint: str, value: float) -> str:
    pos, neg = DIRECTIONS.get(joint, ("extensor", "flexor"))
    return pos if value >= 0 else neg


def _article(word: str) -> str:
    return ("an " if word[0] in "aeiou" else "a ") + word


def _peak(result: Result, joint: str) -> dict[str, float | str]:
    """The largest |torque| of a joint: signed value, direction, when, per leg and per kg."""
    curve = result.torque_Nm[joint]
    k = max(range(len(curve)), key=lambda i: abs(curve[i]))
    mass = float(result.body.total_mass_kg)
    both = float(curve[k])
    return {
        "joint": joint,
        "both": abs(both),
        "per_leg": abs(both) / 2,
        "per_kg_leg": abs(both) / 2 / mass,
        "direction": _direction(joint, both),
        "a_direction": _article(_direction(joint, both)),
        "pct": float(result.time_pct[k]),
    }


def _literature(result: Result, joint: str) -> str | None:
    band = PEAK_EXTENSOR_PER_LEG.get(joint)
    if band is None:
        return None
    value = max(0.0, max(result.torque_Nm[joint])) / 2 / float(result.body.total_mass_kg)
    facts = {
        "joint": joint,
        "value": value,
        "band": band.text(),
        "source": band.source,
        "ratio": value / band.high,
    }
    key = (
        "band_within"
        if band.low <= value <= band.high
        else ("band_above" if value > band.high else "band_below")
    )
    return WORDING[key].format(**facts)


def _seat_off(result: Result) -> str:
    p = result.phases.seat_off
    if p.pct is None:
        return WORDING["no_seat_off"]
    return WORDING["seat_off"].format(
        pct=p.pct, t=p.t_s, band=SEAT_OFF_PCT.text(), source=SEAT_OFF_PCT.source
    )


def _knee_flexor_early(result: Result) -> str | None:
    off = result.phases.seat_off.pct
    pct, knee = result.time_pct, result.torque_Nm["knee"]
    before = [i for i, p in enumerate(pct) if off is not None and p < off]
    if not before:
        return None
    k = min(before, key=lambda i: knee[i])
    if knee[k] >= -0.05 * max(abs(v) for v in knee):  # a flexor dip worth naming: 5 % of the knee's peak
        return None
    turn = next((pct[i] for i in range(k, len(knee)) if knee[i] >= 0), pct[-1])
    return WORDING["knee_flexor_early"].format(value=-knee[k], pct=pct[k], turn=turn, off=off)


def torque_at_limits(result: Result) -> list[dict[str, Any]]:
    """Per joint and side, where the person's torque sits at its limit (`Result.torque_at_limits`), in the
    wording's terms."""
    return [
        {
            "joint": h.joint,
            "side": h.side_name,
            "limit": h.limit_Nm,
            "share": h.share_pct,
            "seconds": h.seconds,
            "start": h.start_pct,
            "end": h.end_pct,
        }
        for h in result.torque_at_limits()
    ]


def _limits(result: Result) -> list[str]:
    if not result.torque_limits_Nm:
        return [WORDING["limits_unknown"]]
    hits = torque_at_limits(result)
    return [WORDING["at_limit"].format(**h) for h in hits] or [WORDING["no_limit"]]


def _balance(result: Result) -> str:
    """Whether the centre of pressure stayed within the foot (every result has a foot: the typed result requires
    one)."""
    key = "balance_within" if result.balance.cop_within_foot else "balance_outside"
    return WORDING[key].format(heel=result.foot.heel_x_m, toe=result.foot.toe_x_m)


def _assist(result: Result) -> list[str]:
    assistance = result.assistance
    if assistance is None or assistance.reduction_pct is None:
        return []
    red = assistance.reduction_pct.person_peak_torque
    return [WORDING["assist"].format(joint=j, value=red[j]) for j in assistance.kinds if j in red]


def _strength_part(result: Result, joint: str) -> str:
    # the scenario is the canonical scenario's JSON object (Result.scenario: dict; its fields: solver/scenario.py)
    scenario = result.scenario
    torque_field, angle_field = STRENGTH_FIELDS[joint]
    torque, angle = scenario.get(torque_field), scenario.get(angle_field)
    pct = scenario.get("strength_pct", 100.0) * (
        scenario.get("knee_strength_pct", 100.0) if joint == "knee" else 100.0
    )
    pct /= 100.0
    limits = result.torque_limits_Nm.get(joint)
    if torque is not None and angle is not None:
        peak = (
            limits.max_Nm if limits is not None else float("nan")
        )  # the solver's own mapping (solver/person.py)
        text = WORDING["strength_measured"].format(joint=joint, torque=torque, angle=angle, peak=peak)
    elif pct != 100.0:
        text = WORDING["strength_pct"].format(joint=joint, pct=pct)
    else:
        text = WORDING["strength_healthy"].format(joint=joint)
    if limits is not None and torque is None:  # a measured strength already says its bound
        text += WORDING["strength_limit"].format(limit=limits.max_Nm)
    return text


def _strength(result: Result) -> str:
    """Which strength the solve used, at the knee and the hip: measured (and what the model made of it), a share of
    the norm's, or the norm's; and which norm (sex and age group)."""
    sex, age = result.scenario.get("sex", "male"), result.scenario.get("age_group", "young")
    norm = f"{'a' if age != 'older' else 'an'} {age} {'man' if sex == 'male' else 'woman'}"
    return WORDING["strength"].format(
        knee=_strength_part(result, "knee"), hip=_strength_part(result, "hip"), norm=norm
    )


def solve_summary(result: Result) -> dict[str, Any]:
    """Sentences (in reading order) and the numbers they were made from."""
    peaks = {j: _peak(result, j) for j in LEG_JOINTS}
    hardest = max(peaks.values(), key=lambda p: float(p["per_kg_leg"]))
    sentences = [WORDING["hardest"].format(**hardest)]
    sentences += [WORDING["peak"].format(**p) for j, p in peaks.items() if j != hardest["joint"]]
    sentences += [s for s in (_literature(result, "knee"), _literature(result, "hip")) if s]
    sentences.append(_seat_off(result))
    sentences += [s for s in (_knee_flexor_early(result),) if s]
    sentences.append(_strength(result))
    sentences += _limits(result)
    sentences += _assist(result)
    sentences.append(_balance(result))
    return {
        "sentences": sentences,
        "hardest_joint": hardest["joint"],
        "peaks": peaks,
        "at_limit": torque_at_limits(result),
    }


def _range(what: str, values: list[float], labels: list[str], fmt: str) -> str:
    lo, hi = min(range(len(values)), key=values.__getitem__), max(range(len(values)), key=values.__getitem__)
    if fmt.format(values[lo]) == fmt.format(values[hi]):
        return WORDING["cmp_same"].format(what=what, value=fmt.format(values[lo]))
    return WORDING["cmp_range"].format(
        what=what,
        lo=fmt.format(values[lo]),
        lo_label=labels[lo],
        hi=fmt.format(values[hi]),
        hi_label=labels[hi],
    )


def compare_summary(results: list[Result]) -> dict[str, Any]:
    """Per solve its own summary; across solves how seat-off, the leg joints' peaks and the GRF differ.

    Labels enter the sentences as they are: text, which the pages show with textContent, never as HTML."""
    labels = [str(r.label or r.scenario_id[:8]) for r in results]
    per_solve = [{"label": lab, **solve_summary(r)} for r, lab in zip(results, labels, strict=True)]
    across: list[str] = []
    if len(results) > 1:
        offs = [(r.phases.seat_off.pct, lab) for r, lab in zip(results, labels, strict=True)]
        known = [(v, lab) for v, lab in offs if v is not None]
        if known:
            across.append(
                _range(
                    "Seat-off", [v for v, _ in known], [lab for _, lab in known], "{:.0f} % of the movement"
                )
            )
        for j in LEG_JOINTS:
            vals = [float(s["peaks"][j]["per_kg_leg"]) for s in per_solve]
            across.append(_range(f"The peak {j} torque", vals, labels, "{:.2f} N·m/kg per leg"))
        grf = [float(r.peaks.grf_vertical_max_bw) for r in results]
        across.append(_range("The peak vertical ground reaction force", grf, labels, "{:.2f} BW"))
        hardest = {s["hardest_joint"] for s in per_solve}
        if len(hardest) > 1:
            which = "; ".join(
                f"{lab}: {s['hardest_joint']}" for s, lab in zip(per_solve, labels, strict=True)
            )
            across.append(WORDING["cmp_hardest"].format(which=which))
    return {"across": across, "solves": per_solve}
