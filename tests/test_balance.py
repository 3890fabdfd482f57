"""The default model's predictions are ones a person could perform (slow tier): the floor only pushes, the centre
of pressure stays under the foot, and the seat pushes sideways only through friction, on the 12 paper scenarios
and on de Leva bodies across sizes. The paper variant is checked to be what it claims: unconstrained."""

import numpy as np
import pytest

from app.presets import EXPERIMENTS
from solver.body import FLOOR_FRICTION, SEAT_FRICTION

pytestmark = pytest.mark.slow

# The 12 scenarios of the paper's four experiments (9 distinct: the defaults repeat).
PAPER_SCENARIOS = [{field: v} for _, field, values, _ in EXPERIMENTS.values() for v in values]
BODIES = [(50.0, 1.55), (100.0, 1.95), (50.0, 1.95), (100.0, 1.55)]
# Inequalities hold to IPOPT's tolerance (1e-6 on rows in body weights and per foot length), not to the digit.
TOL_BW = 1e-5


def _check_physical(result):
    bw = result["body_weight_N"]
    fy = np.array(result["grf_N"]["y"])
    fx = np.array(result["grf_N"]["x"])
    assert fy.min() >= -TOL_BW * bw, f"the floor pulls: {fy.min():.2f} N"
    # the centre of pressure between heel and toe wherever the feet carry load
    foot = result["foot"]
    cop = np.array([np.nan if c is None else c for c in result["cop_x_m"]])
    loaded = ~np.isnan(cop)
    assert loaded.sum() > 0.9 * len(cop)
    assert np.all(cop[loaded] >= foot["heel_x_m"] - 1e-3), cop[loaded].min()
    assert np.all(cop[loaded] <= foot["toe_x_m"] + 1e-3), cop[loaded].max()
    assert result["balance"]["cop_within_foot"] and result["balance"]["cop_constrained"]
    # floor friction
    assert np.all(np.abs(fx) <= FLOOR_FRICTION * fy + TOL_BW * bw)
    # the seat's horizontal force is friction: within the cone of its normal force at every node and interval
    for series in (result["seat_force_N"], result["seat_force_interval_N"]):
        sx, sy = np.array(series["x"]), np.array(series["y"])
        assert np.all(np.abs(sx) <= SEAT_FRICTION * sy + 1e-9), np.max(np.abs(sx) - SEAT_FRICTION * sy)
        unloaded = sy < 0.01 * bw
        assert np.all(np.abs(sx[unloaded]) <= 0.005 * bw)


@pytest.mark.parametrize("fields", PAPER_SCENARIOS, ids=lambda f: "-".join(f"{k}={v}" for k, v in f.items()))
def test_paper_scenarios_are_physically_possible(solved, fields):
    _check_physical(solved(**fields).to_dict())


@pytest.mark.parametrize("mass, height", BODIES, ids=lambda v: f"{v}")
def test_de_leva_bodies_are_physically_possible(solved, mass, height):
    result = solved(body_mass_kg=mass, body_height_m=height, num_nodes=50).to_dict()
    _check_physical(result)
    # the foot scales with height (Winter: 0.152 H)
    assert result["foot"]["length_m"] == pytest.approx(0.152 * height)


def test_the_checks_can_fail_on_the_paper_variant(solved):
    """The paper's pinned ankle is not held to the floor's conditions, and does break them: the same checks fail."""
    result = solved(model_variant="paper").to_dict()
    assert not result["balance"]["cop_constrained"]
    with pytest.raises(AssertionError):
        _check_physical(result)


def test_feet_set_back_bring_the_mass_over_the_feet(solved):
    """Moving the feet back (a larger shank inclination) is what clinicians instruct: it lowers the effort."""
    under, back = solved(shank_angle_deg=0).to_dict(), solved(shank_angle_deg=20).to_dict()
    assert back["solver"]["objective"] < under["solver"]["objective"]


@pytest.mark.parametrize("variant, words", [("physical", "held there by the model"), ("paper", "not constrained")])
def test_the_cli_states_the_balance_verdict(tmp_path, variant, words):
    """`sts solve` says where the centre of pressure went and whether the model held it there."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    out = tmp_path / "r.json"
    run = subprocess.run(
        [sys.executable, "-m", "worker.cli", "solve", "--num-nodes", "30", "--model-variant", variant, "-o", str(out)],
        capture_output=True,
        text=True,
        cwd=Path(__file__).resolve().parent.parent,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    line = next(ln for ln in run.stdout.splitlines() if ln.startswith("centre of pressure"))
    assert words in line
    result = json.loads(out.read_text())
    assert ("within the foot" in line) == result["balance"]["cop_within_foot"]
    assert f"{result['balance']['min_vertical_grf_bw']:.2f} BW" in line


def test_the_cli_names_the_torque_at_its_limit_as_the_written_result_has_it(tmp_path):
    """`sts solve` with a knee at 35 % of the norm's strength: its line agrees with the result it writes, and the
    limit it names is the strength at that angle and speed, at most the isometric peak."""
    import subprocess
    import sys
    from pathlib import Path

    from solver.result import Result

    out = tmp_path / "r.json"
    cmd = [sys.executable, "-m", "worker.cli", "solve", "--num-nodes", "30", "--knee-strength-pct", "35", "-o", str(out)]
    run = subprocess.run(
        cmd, capture_output=True, text=True, cwd=Path(__file__).resolve().parent.parent, timeout=300
    )
    assert run.returncode == 0, run.stderr
    result = Result.from_json(out.read_text())
    hits = {(h.joint, h.side): h for h in result.torque_at_limits()}
    knee = hits[("knee", "extensor")]
    assert 0 < knee.limit_Nm <= result.torque_limits_Nm["knee"].max_Nm
    assert result.strength_used_pct is not None and result.strength_used_pct["knee"] >= 97
    line = next(ln for ln in run.stdout.splitlines() if "at its limit" in ln)
    assert line.startswith(f"at its limit: knee extensor {knee.limit_Nm:.0f} N m (both legs)"), line
    # the peaks are magnitudes: a joint that never turns flexor reports 0 (it printed -0.0 before)
    peaks = Result.from_json(out.read_text()).peaks.joints
    assert all(pk.max_flexor_torque_Nm >= 0 and pk.max_extensor_torque_Nm >= 0 for pk in peaks.values())
    assert " -0.0" not in run.stdout
