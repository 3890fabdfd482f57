"""Every constant of solver/ that can change a result is either in the one settings object (solver/settings.py,
hashed into every scenario id) or a named part of the model (whose change needs a new MODEL_VERSION). A numeric
constant added to a solver module fails here until it is placed: in SETTINGS if it steers the search or IPOPT, or
in one of the lists below with its reason."""

import ast
import dataclasses
from pathlib import Path

from solver.settings import SETTINGS
from solver.version import SOLVER_SETTINGS

SOLVER = Path(__file__).resolve().parent.parent / "solver"

# The model: bodies, the seat, bounds, strength, the transcription's scaling. They change results, and they are
# the model itself: a change of any of them is a new MODEL_VERSION (solver/version.py), which is in every id.
MODEL = {
    "body.py": {
        "N_LINKS",
        "GRAVITY_M_S2",
        "_TRUNK_K",
        "_TRUNK_C",
        "_DE_LEVA_HEIGHT_M",
        "_ARMS_MASS_FRACTION",
        "_FEET_MASS_FRACTION",
        "_ARMS_POSITION_ON_UPPER_TORSO",
        "FOOT_LENGTH_PER_HEIGHT",
        "ANKLE_HEIGHT_PER_HEIGHT",
        "ANKLE_FROM_HEEL_SHARE",
        "FOOT_COM_FROM_HEEL_SHARE",
        "FLOOR_FRICTION",
        "SEAT_FRICTION",
    },
    "conditions.py": {
        "PAPER_TORQUE_LOWER_NM",
        "PAPER_TORQUE_UPPER_NM",
        "EXTENSOR_SIGN",
        "ANGLE_LOWER_DEG",
        "ANGLE_UPPER_DEG",
        "COST_SCALE",
    },
    "dynamics.py": {
        "SEAT_ALPHA_PER_M",
        "SEAT_BETA_NS_M",
        "SEAT_FORCE_CAP_N",
        "SEAT_X_STIFFNESS_N_M",
        "SEAT_X_DAMPING_NS_M",
        "SEAT_FRICTION_SMOOTH_N",
        "SEAT_X_PAPER_SATURATION_M",
        "SEAT_FAR_M",
        "SEAT_FORCE_SMOOTH_N",
        "STRENGTH_ROW_SCALE_NM",
    },
    "problem.py": {"U_SCALE_NM", "MAX_PENETRATION_M"},
    "scenario.py": {"PAPER_SUBJECT_MASS_KG", "PAPER_SUBJECT_HEIGHT_M"},
    "strength_norm.py": {
        "U_EXTENSOR_SIGN",
        "GRAVITY_M_S2",
        "FLOOR_SHARE",
        "SMOOTHING",
        "TRUNK_EXTENSOR_NM_PER_KG_YOUNG_MALE",
        "TRUNK_FLEXOR_SHARE",
        "NECK_EXTENSOR_NM_YOUNG_MALE",
        "NECK_REFERENCE_BODY",
        "NECK_FLEXOR_SHARE",
    },
    # how a result is read off the optimum (events, verdicts): part of the model's definitions (docs/model.md)
    "solution.py": {"SEAT_OFF_SHARE_OF_BW", "END_OF_EXTENSION_SHARE", "LOADED_FOOT_N", "COP_TOLERANCE_M"},
    "result.py": {"AT_LIMIT_REL", "AT_LIMIT_ABS_NM", "AT_LIMIT_REL_AVAILABLE"},
}
# Not a result of a solve: limits on requests, time budgets, progress shares, caches, the sensitivity and
# capability questions' own steps (they are answers of their own, reported with what they used).
NOT_A_RESULT = {
    "scenario.py": {
        "LABEL_MAX_CHARS",
        "PROFILE_PCT_RANGE",
        "PROFILE_TORQUE_RANGE_NM",
        "PROFILE_LIMIT_MAX_NM",
        "PROFILE_POINTS_RANGE",
    },
    "capability.py": {
        "SEAT_STEP_PCT",
        "ASSIST_STEP_PCT",
        "PROFILE_SCALE_STEP",
        "PROFILE_SCALE_MAX",
        "DURATION_STEP_S",
        "DEFAULT_PROBE_TIME_LIMIT_S",
        "MAX_PROBES",
    },
    "conditions.py": {"_SHARED_MAX"},
    "ipopt.py": {"IPOPT_WALL_CAP_S"},
    "sensitivity.py": {"DELTA", "NLP_STEP", "SIZEABLE", "AGREE_WITHIN"},
    "solve.py": {"SEARCH_SHARE"},
    "time_limit.py": {"DEFAULT_TIME_LIMIT_S", "TIMEOUT_MARGIN_S"},
}


def _numeric(node: ast.AST) -> bool:
    if isinstance(node, ast.Constant):
        return isinstance(node.value, int | float) and not isinstance(node.value, bool)
    if isinstance(node, ast.UnaryOp):
        return _numeric(node.operand)
    if isinstance(node, ast.BinOp):
        return _numeric(node.left) and _numeric(node.right)
    if isinstance(node, ast.Tuple | ast.List):
        return bool(node.elts) and all(_numeric(e) for e in node.elts)
    if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "array":
        return bool(node.args) and _numeric(node.args[0])
    return False


def numeric_constants() -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for path in sorted(SOLVER.glob("*.py")):
        for st in ast.parse(path.read_text()).body:
            target = st.targets[0] if isinstance(st, ast.Assign) else getattr(st, "target", None)
            value = getattr(st, "value", None)
            if isinstance(target, ast.Name) and value is not None and _numeric(value):
                out.setdefault(path.name, set()).add(target.id)
    return out


def test_every_numeric_constant_of_the_solver_is_placed():
    unplaced = {
        module: sorted(names - MODEL.get(module, set()) - NOT_A_RESULT.get(module, set()))
        for module, names in numeric_constants().items()
    }
    unplaced = {m: n for m, n in unplaced.items() if n}
    assert not unplaced, (
        f"numeric constants outside solver/settings.py's SETTINGS: {unplaced}; a constant that steers the search "
        "or IPOPT belongs in SETTINGS (it then enters every scenario id); a model constant needs a MODEL_VERSION "
        "bump when changed and a line in tests/test_settings_source.py"
    )


def test_the_lists_name_only_constants_that_exist():
    found = numeric_constants()
    for listing in (MODEL, NOT_A_RESULT):
        for module, names in listing.items():
            assert names <= found.get(module, set()), (module, names - found.get(module, set()))


def test_the_settings_object_is_frozen_typed_and_reported_whole():
    assert dataclasses.is_dataclass(SETTINGS) and SETTINGS.__dataclass_params__.frozen  # type: ignore[attr-defined]
    for f in dataclasses.fields(SETTINGS):
        assert f.type not in (None, "Any"), f.name
        value = getattr(SETTINGS, f.name)
        assert SOLVER_SETTINGS[f.name] == (list(value) if isinstance(value, tuple) else value), f.name
