"""The `sts` command.

- `sts solve` runs the solver in this process (no server needed);
- `sts serve` brings the whole service up on this machine (Redis unless STS_REDIS_URL is set, workers, the API);
- `sts worker` starts workers that join an existing Redis (STS_REDIS_URL): how to scale out to more machines.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

from solver.result import PhaseEvent, Result
from solver.scenario import DEFAULT_MODEL_VARIANT, MODEL_VARIANTS, RANGES, Scenario
from solver.strength import STRENGTH_RANGES

# What a null default means, for the help text of the fields whose default is null.
RANGE_NULL_DEFAULTS = {"shank_angle_deg": "the model variant's own"}


def _add_scenario_flags(parser: argparse.ArgumentParser) -> None:
    for name, (lo, hi, unit, default) in RANGES.items():
        kind = int if name == "num_nodes" else float
        shown = default if default is not None else RANGE_NULL_DEFAULTS.get(name, "the paper's subject")
        parser.add_argument(
            "--" + name.replace("_", "-"),
            dest=name,
            type=kind,
            default=None,
            # argparse %-formats help text: a literal % (the unit "% of knee height") must be doubled
            help=f"{lo:g} to {hi:g} {unit} (default {shown})".replace("  ", " ").replace("%", "%%"),
        )
    parser.add_argument(
        "--model-variant",
        dest="model_variant",
        choices=list(MODEL_VARIANTS),
        default=None,
        help=f"the formulation (default {DEFAULT_MODEL_VARIANT}): "
        + "; ".join(f"{k} = {v}" for k, v in MODEL_VARIANTS.items()),
    )
    parser.add_argument(
        "--assist-profile",
        dest="assist_profile",
        type=_json_object,
        default=None,
        metavar="JSON",
        help='a device playing a torque profile, e.g. \'{"knee": {"points": [[0, 0], [20, 40], [60, 40], '
        '[100, 0]], "limit_Nm": 30}}\' (pct of the movement, N m extensor positive; default none)',
    )
    for name, (lo, hi, unit) in STRENGTH_RANGES.items():
        parser.add_argument(
            "--" + name.replace("_", "-"),
            dest=name,
            type=float,
            default=None,
            help=f"{lo:g} to {hi:g} {unit}",
        )
    parser.add_argument("--label", default=None, help="a name for the result (at most 80 characters)")


def _json_object(text: str) -> Any:
    """argparse type of --assist-profile: JSON text; the scenario checks what it says."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not valid JSON ({exc})") from exc


def _balance_line(result: Result) -> str:
    """Whether the feet could do what the rise asks of the floor (model 2.0's balance verdict)."""
    bal, foot = result.balance, result.foot
    where = (
        "within the foot"
        if bal.cop_within_foot
        else f"outside the foot (up to {100 * max(bal.cop_beyond_heel_max_m, bal.cop_beyond_toe_max_m):.1f} cm)"
    )
    held = "held there by the model" if bal.cop_constrained else "not constrained (paper variant)"
    return (
        f"centre of pressure {where}, heel {100 * foot.heel_x_m:+.1f} cm to toe {100 * foot.toe_x_m:+.1f} cm "
        f"of the ankle, {held}; least vertical floor force {bal.min_vertical_grf_bw:.2f} BW"
    )


def _limits_line(result: Result) -> str:
    """Where the person's own torque sits at its limit (the joint cannot do more; the others make up for it)."""
    hits = result.torque_at_limits()
    if not hits:
        return "no joint torque at its limit"
    return "at its limit: " + "; ".join(
        f"{h.joint} {h.side_name} {h.limit_Nm:.0f} N m (both legs) for {h.share_pct:.0f} % of the movement "
        f"({h.start_pct:.0f}-{h.end_pct:.0f} %)"
        for h in hits
    )


def _coarse_runs(runs: list[str]) -> int:
    """The coarse grids' runs among a strategy's runs ('name'; refinements and probes are 'name@N...'): a long
    rise's six starts on each of its two coarse grids are twelve."""
    return sum("@" not in run for run in runs)


def _count(k: int, noun: str) -> str:
    return f"{k} {noun}" + ("" if k == 1 else "s")


def _summary(result: Result) -> str:
    peaks, solver, strategy = result.peaks, result.solver, result.solver.strategy
    lines = [
        f"scenario {result.scenario_id[:12]}  body {result.body.name}  {result.body.total_mass_kg:.1f} kg",
        f"{'joint':<10}{'peak |torque| N m':>19}{'N m/kg':>8}{'extensor':>10}{'flexor':>9}"
        f"{'peak deg/s':>12}{'ROM deg':>9}",
    ]
    for joint, pk in peaks.joints.items():
        lines.append(
            f"{joint:<10}{pk.peak_abs_torque_Nm:>19.1f}{pk.peak_abs_torque_Nm_per_kg:>8.2f}"
            f"{pk.max_extensor_torque_Nm:>10.1f}{pk.max_flexor_torque_Nm:>9.1f}"
            f"{pk.peak_abs_velocity_deg_s:>12.1f}{pk.range_of_motion_deg:>9.1f}"
        )

    def pct(event: PhaseEvent) -> str:
        return "n/a" if event.pct is None else f"{event.pct:.0f} %"

    ph = result.phases
    lines += [
        f"GRF peak {peaks.grf_vertical_max_N:.0f} N ({peaks.grf_vertical_max_bw:.2f} BW); "
        f"trunk flexion peak {peaks.trunk_flexion_max_deg:.1f} deg",
        f"seat-off {pct(ph.seat_off)} (seat force after it {ph.seat_force_after_seat_off_max_N:.0f} N), "
        f"max dorsiflexion {pct(ph.max_dorsiflexion)}, "
        f"end of extension {pct(ph.end_of_extension)}",
        _balance_line(result),
        _limits_line(result),
        f"solver {solver.status}: {solver.iterations} iterations over "
        f"{_count(_coarse_runs(strategy.starts), 'start')} and the refinements, chosen "
        f"{strategy.chosen.start} on {strategy.chosen.num_nodes} nodes, "
        f"objective {solver.objective:.1f}, spread {100 * strategy.objective_spread:.1f} %, "
        f"{solver.wall_time_s:.2f} s",
    ]
    assist = result.assistance
    if assist:
        for joint, kind in assist.kinds.items():
            line = (
                f"device at the {joint} ({kind}): person's peak {assist.person_peak_torque_Nm[joint]:.1f} N m"
            )
            if assist.reduction_pct is not None:
                red = assist.reduction_pct
                line += (
                    f", {red.person_peak_torque[joint]:.1f} % below unassisted; person's {joint} effort "
                    f"{red.person_effort_by_joint[joint]:.1f} % lower"
                )
            if kind == "profile" and assist.limit_Nm is not None and assist.saturated_pct is not None:
                line += (
                    f"; limit {assist.limit_Nm[joint]:g} N m, saturated {assist.saturated_pct[joint]:.0f} %"
                )
            lines.append(line)
    return "\n".join(lines)


def _cmd_solve(args: argparse.Namespace) -> int:
    from pydantic import ValidationError

    names = (*RANGES, *STRENGTH_RANGES, "model_variant", "assist_profile", "label")
    fields = {name: getattr(args, name) for name in names if getattr(args, name) is not None}
    try:
        scenario = Scenario.model_validate(fields)
    except ValidationError as exc:
        for err in exc.errors():
            print(f"error: {err['msg'].removeprefix('Value error, ')}", file=sys.stderr)
        return 2
    from solver.api import solve
    from solver.exceptions import SolveFailed
    from worker.settings import WorkerSettings

    try:  # STS_SOLVER_TIME_LIMIT_S holds here as in the worker (the solver itself reads no environment)
        solution = solve(scenario, time_limit_s=WorkerSettings().solver_time_limit_s)
    except SolveFailed as exc:
        print(f"solve failed ({exc.kind}): {exc.message}", file=sys.stderr)
        return 1
    result = solution.result()
    print(_summary(result))
    if args.output:
        with open(args.output, "w") as fh:
            json.dump(result.to_dict(), fh, allow_nan=False)
        print(f"result written to {args.output}")
    return 0


def _capability_summary(out: dict[str, Any]) -> str:
    from solver.capability import ANSWER_KEYS

    key = ANSWER_KEYS[out["question"]]
    lines = [
        f"{out['answer_text']}",
        f"{key} = {out[key]}  (certain: {out['certain']}, bracket {out['bracket']})",
    ]
    if out.get("least_profile_scale") is not None:
        lines.append(f"least_profile_scale = {out['least_profile_scale']}")
    for joint, spec in (out.get("actuator") or {}).items():
        lines.append(
            f"device at the {joint}: peak {spec['peak_torque_Nm']:.1f} N m, {spec['peak_power_W']:.1f} W, "
            f"{spec['peak_speed_deg_s']:.0f} deg/s"
        )
    if out.get("strength_used_pct"):
        used = out["strength_used_pct"]
        lines.append("strength used at the answer: " + ", ".join(f"{j} {v:.0f} %" for j, v in used.items()))
    ev = out.get("evidence")
    if ev:
        lines.append(f"below it: {ev['text']}")
    lines.append(f"{'value':>8}  verdict")
    for p in out["probes"]:
        lines.append(
            f"{p['value']:>8g}  {p['verdict_text']}  ({p['wall_s']:.1f} s{', warm' if p['warm_started'] else ''})"
        )
    lines.append(f"{out['solves']} solves, {out['wall_s']:.1f} s")
    return "\n".join(lines)


def _cmd_capability(args: argparse.Namespace) -> int:
    from pydantic import ValidationError

    names = (*RANGES, *STRENGTH_RANGES, "model_variant", "assist_profile", "label")
    fields = {name: getattr(args, name) for name in names if getattr(args, name, None) is not None}
    try:
        scenario = Scenario.model_validate(fields)
    except ValidationError as exc:
        for err in exc.errors():
            print(f"error: {err['msg'].removeprefix('Value error, ')}", file=sys.stderr)
        return 2
    from solver import capability

    evaluate = capability.solve_in_process(args.probe_time_limit_s)

    def progress(p: dict[str, Any]) -> None:
        last = p["last_probe"]
        print(
            f"probe {p['probes_done']}: {last['value']:g} -> {last['verdict_text']}",
            file=sys.stderr,
            flush=True,
        )

    common = {"evaluate": evaluate, "progress": progress, "max_probes": args.max_probes}
    if args.question == "lowest-seat":
        out = capability.lowest_seat(scenario, **common)
    elif args.question == "least-assistance":
        out = capability.least_assistance(scenario, joints=args.joints, profile=args.profile, **common)
    else:
        out = capability.best_duration(scenario, goal=args.goal, **common)
    print(_capability_summary(out))
    if args.output:
        with open(args.output, "w") as fh:
            json.dump(out, fh, allow_nan=False)
        print(f"answer written to {args.output}")
    return 0


def _add_capability_parser(sub: Any) -> None:
    from solver.capability import (
        ASSIST_JOINTS,
        DEFAULT_PROBE_TIME_LIMIT_S,
        DURATION_GOALS,
        MAX_PROBES,
        QUESTION_NAMES,
    )

    p = sub.add_parser(
        "capability",
        help="what can this person do: the lowest seat, the least assistance, the best duration (solved here)",
        description="Search over solves in this process. The answer is printed and, with --output, written as "
        "JSON whose top level carries lowest_seat_height_pct, least_assist_pct or best_duration_s.",
    )
    p.add_argument("question", choices=list(QUESTION_NAMES), help="the question")
    _add_scenario_flags(p)
    p.add_argument(
        "--joints",
        choices=list(ASSIST_JOINTS),
        default="knee",
        help="least-assistance: where the device helps",
    )
    p.add_argument(
        "--profile",
        type=_json_object,
        default=None,
        metavar="JSON",
        help="least-assistance: scale this torque profile instead of a share, e.g. "
        '\'{"knee": {"points": [[0, 0], [50, 40], [100, 0]], "limit_Nm": 200}}\'',
    )
    p.add_argument(
        "--goal", choices=list(DURATION_GOALS), default="least_effort", help="best-duration: what is best"
    )
    p.add_argument("--max-probes", type=int, default=MAX_PROBES, help=f"most solves (default {MAX_PROBES})")
    p.add_argument(
        "--probe-time-limit-s",
        type=float,
        default=DEFAULT_PROBE_TIME_LIMIT_S,
        help=f"each probe's time limit, s (default {DEFAULT_PROBE_TIME_LIMIT_S:g}); beyond it: not found",
    )
    p.add_argument("--output", "-o", default=None, help="write the answer JSON to this file")
    p.set_defaults(func=_cmd_capability)


def _cmd_worker(args: argparse.Namespace) -> int:
    if args.redis_url:
        os.environ["STS_REDIS_URL"] = args.redis_url
    count = args.count or os.cpu_count() or 1
    if count == 1:
        from worker.runner import run_worker

        return run_worker(prepare=not args.no_prepare, burst=args.burst)
    from worker.serve import workers_only

    return workers_only(count, prepare=not args.no_prepare)


def _cmd_serve(args: argparse.Namespace) -> int:
    from worker.serve import serve

    return serve(args.host, args.port, args.workers or os.cpu_count() or 1, data_dir=args.data_dir)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sts", description="Sit-to-stand optimal control.")
    sub = parser.add_subparsers(dest="command", required=True)
    p_solve = sub.add_parser("solve", help="solve one scenario in this process and print a summary")
    _add_scenario_flags(p_solve)
    p_solve.add_argument("--output", "-o", default=None, help="write the result JSON to this file")
    p_solve.set_defaults(func=_cmd_solve)

    _add_capability_parser(sub)

    p_serve = sub.add_parser("serve", help="run the whole service here: Redis, workers and the API")
    p_serve.add_argument("--host", default="127.0.0.1", help="address the API listens on (default 127.0.0.1)")
    p_serve.add_argument("--port", type=int, default=8000, help="API port (default 8000)")
    p_serve.add_argument("--workers", type=int, default=None, help="worker processes (default: one per core)")
    p_serve.add_argument(
        "--data-dir",
        default=None,
        help="keep the private Redis's data (AOF) here; default: ephemeral, in a temporary dir",
    )
    p_serve.set_defaults(func=_cmd_serve)

    p_worker = sub.add_parser("worker", help="start workers that join an existing Redis (STS_REDIS_URL)")
    p_worker.add_argument("--redis-url", default=None, help="Redis to join (default: STS_REDIS_URL)")
    p_worker.add_argument(
        "--count", type=int, default=1, help="worker processes (0 = one per core; default 1)"
    )
    p_worker.add_argument("--burst", action="store_true", help="exit when the queue is empty")
    p_worker.add_argument(
        "--no-prepare", action="store_true", help="do not build the default node count at start"
    )
    p_worker.set_defaults(func=_cmd_worker)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
