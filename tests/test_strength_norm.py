"""solver/strength_norm.py: a person's joint strength by angle, velocity, body, sex and age (issue 23)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from solver import strength_norm as sn

DEG = np.pi / 180.0
REPO = Path(__file__).resolve().parent.parent
NORMS = [(sex, age) for sex in sn.SEXES for age in sn.AGE_GROUPS]
EXERTIONS = [(joint, d) for joint in sn.JOINTS for d in sn.DIRECTIONS]
# The model's anatomical angle bounds, deg (solver.conditions.ANGLE_LOWER_DEG/UPPER; checked below).
ANGLE_LOWER_DEG = np.array([-30.0, -5.0, -20.0, -30.0, -25.0, -60.0])
ANGLE_UPPER_DEG = np.array([45.0, 150.0, 140.0, 60.0, 45.0, 60.0])


def test_the_module_imports_without_casadi():
    tops = {
        (node.module if isinstance(node, ast.ImportFrom) else alias.name).split(".")[0]
        for node in ast.walk(ast.parse((REPO / "solver" / "strength_norm.py").read_text()))
        if isinstance(node, ast.Import | ast.ImportFrom)
        for alias in node.names
        if isinstance(node, ast.Import) or node.module
    }
    assert tops <= {"__future__", "collections", "dataclasses", "types", "typing", "numpy"}, tops
    code = "import sys; import solver.strength_norm; assert 'casadi' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], cwd=REPO, check=True)


def test_the_joints_signs_and_angle_bounds_are_the_models():
    from solver.body import JOINTS
    from solver.conditions import ANGLE_LOWER_DEG as LO
    from solver.conditions import ANGLE_UPPER_DEG as HI
    from solver.conditions import EXTENSOR_SIGN

    assert sn.JOINTS == JOINTS
    assert np.array_equal(np.array(sn.U_EXTENSOR_SIGN), EXTENSOR_SIGN)
    assert np.array_equal(ANGLE_LOWER_DEG, LO) and np.array_equal(ANGLE_UPPER_DEG, HI)


def test_every_norm_has_every_joint_and_direction_with_a_source():
    assert set(sn.STRENGTH_NORMS) == set(NORMS)
    for key in NORMS:
        norm = sn.STRENGTH_NORMS[key]
        assert (norm.sex, norm.age_group) == key
        for exertion in EXERTIONS:
            c = norm[exertion]
            assert c.c1 > 0 and c.source and c.confidence in "ESCDR"


def test_the_table_is_anderson_table3_as_transcribed():
    """Spot checks against the transcription (RBDL Anderson2007Table3Mean): first, a middle and the last row."""
    c = sn.coefficients("hip", "extensor", "male", "young")
    assert (c.c1, c.c2, c.c3, c.c4, c.c5, c.c6) == (0.161, 0.958, 0.932, 1.578, 3.190, 0.242)
    c = sn.coefficients("knee", "extensor", "male", "young")  # also in an independent MATLAB file
    assert (c.c1, c.c2, c.c3, c.c4, c.c5, c.c6) == (0.163, 1.258, 1.133, 1.517, 3.952, 0.095)
    c = sn.coefficients("ankle", "flexor", "female", "older")
    assert (c.c1, c.c2, c.c3, c.c4, c.c5, c.c6) == (0.022, 1.096, -0.369, 0.458, 1.242, 1.401)


def test_c4_and_c5_are_the_velocities_of_75_and_50_percent():
    for sex, age in NORMS:
        for joint, d in EXERTIONS:
            c = sn.coefficients(joint, d, sex, age)
            assert sn.velocity_factor(c, c.c4) == pytest.approx(0.75, abs=1e-12)
            assert sn.velocity_factor(c, c.c5) == pytest.approx(0.5, abs=1e-12)


def test_knee_extensor_peak_of_a_young_man_is_2_5_to_3_5_Nm_per_kg_per_leg():
    peak = sn.isometric_peak_Nm_per_kg("knee", "extensor", "male", "young")
    assert 2.5 <= peak <= 3.5
    # the model's torque at the best angle, still, for a 70 kg man: the same number (floor and smoothing negligible)
    c = sn.coefficients("knee", "extensor")
    t = sn.max_torque_per_leg_Nm("knee", "extensor", c.c3, 0.0, 70.0)
    assert t == pytest.approx(70.0 * peak, rel=1e-4)
    # Kotake 1993: a natural rise needs 0.9 N m/kg at the knee, 30 % of the maximum: 3.0 N m/kg
    assert peak == pytest.approx(0.9 / 0.30, rel=0.1)


def test_a_rise_at_180_deg_s_is_weaker_by_a_plausible_share_and_eccentric_is_stronger():
    c = sn.coefficients("knee", "extensor")
    iso = sn.max_torque_per_leg_Nm("knee", "extensor", c.c3, 0.0, 70.0)
    # knee extending at 180 deg/s: flexion decreasing, the extensors shortening
    concentric = sn.max_torque_per_leg_Nm("knee", "extensor", c.c3, -180.0 * DEG, 70.0)
    eccentric = sn.max_torque_per_leg_Nm("knee", "extensor", c.c3, +180.0 * DEG, 70.0)
    assert 0.4 < concentric / iso < 0.75
    assert 1.0 < eccentric / iso <= 1.4
    for sex, age in NORMS:
        for joint, d in EXERTIONS:
            k = sn.coefficients(joint, d, sex, age)
            f = [float(sn.velocity_factor(k, w)) for w in (-6.0, -3.0, -1.0, 0.0, 1.0, 3.0, 6.0)]
            assert f[3] == 1.0
            assert all(a > b for a, b in zip(f[3:], f[4:], strict=False)), (
                joint,
                d,
                sex,
                age,
                f,
            )  # falls concentric
            assert all(1.0 < x <= k.eccentric_plateau for x in f[:3]), (joint, d, sex, age, f)


def test_older_are_weaker_than_young_and_women_than_men():
    for sex in sn.SEXES:
        young = sn.isometric_peak_Nm_per_kg("knee", "extensor", sex, "young")
        assert sn.isometric_peak_Nm_per_kg("knee", "extensor", sex, "older") < young
    for age in sn.AGE_GROUPS:
        same_height = [
            sn.isometric_peak_Nm_per_kg("knee", "extensor", s, age, height_m=1.7) for s in sn.SEXES
        ]
        assert same_height[1] < same_height[0]
    # typical bodies (75 kg 1.75 m, 62 kg 1.62 m): every joint, both directions, in N m
    for joint, d in EXERTIONS:
        for age in sn.AGE_GROUPS:
            man = 75.0 * sn.isometric_peak_Nm_per_kg(joint, d, "male", age)
            woman = 62.0 * sn.isometric_peak_Nm_per_kg(joint, d, "female", age)
            assert woman < man, (joint, d, age)
    # older are weaker everywhere but at the ankle's plantarflexors, which Anderson's older men and women (per body
    # weight x height) had stronger than the young
    for sex in sn.SEXES:
        (y_lo, y_hi), (o_lo, o_hi) = (sn.isometric_bounds_Nm(70.0, sex, age) for age in ("young", "older"))
        assert np.all(o_hi < y_hi) and np.all(o_lo[1:] > y_lo[1:]) and o_lo[0] < y_lo[0]


def test_torque_scales_with_mass_and_height():
    args = ("hip", "extensor", 70 * DEG, -1.0)
    t70 = sn.max_torque_per_leg_Nm(*args, 70.0)
    assert sn.max_torque_per_leg_Nm(*args, 140.0) == pytest.approx(2.0 * t70, rel=1e-12)
    assert sn.max_torque_per_leg_Nm(*args, 36.0) == pytest.approx(36.0 / 70.0 * t70, rel=1e-12)
    assert sn.max_torque_per_leg_Nm(*args, 70.0, height_m=1.925) == pytest.approx(1.1 * t70, rel=1e-12)


def test_bounds_are_both_legs_in_the_sign_of_u():
    r = np.array([15.0, 60.0, 70.0, 10.0, 5.0, 0.0]) * DEG
    zero = np.zeros(6)
    lower, upper = sn.joint_torque_limits_Nm(r, zero, 70.0)
    assert np.all(lower < 0.0) and np.all(upper > 0.0)
    per_leg = {
        (j, d): sn.max_torque_per_leg_Nm(j, d, r[i], 0.0, 70.0)
        for i, j in enumerate(sn.JOINTS)
        for d in sn.DIRECTIONS
    }
    # knee extension is +u, both legs
    assert upper[1] == pytest.approx(2 * per_leg[("knee", "extensor")])
    assert lower[1] == pytest.approx(-2 * per_leg[("knee", "flexor")])
    # ankle plantarflexion, hip extension are -u, both legs; trunk and neck extension -u, single
    assert lower[0] == pytest.approx(-2 * per_leg[("ankle", "extensor")])
    assert upper[0] == pytest.approx(2 * per_leg[("ankle", "flexor")])
    assert lower[2] == pytest.approx(-2 * per_leg[("hip", "extensor")])
    assert lower[3] == pytest.approx(-per_leg[("lumbar", "extensor")])
    assert upper[5] == pytest.approx(per_leg[("neck", "flexor")])
    # a person of 70 kg is of the order of the model's old constants (400 N m knee and hip extension, both legs)
    iso_lo, iso_hi = sn.isometric_bounds_Nm(70.0)
    assert 300.0 < iso_hi[1] < 450.0 and 300.0 < -iso_lo[2] < 450.0


def test_a_knee_extending_fast_has_less_than_a_still_one():
    r = np.array([15.0, 60.0, 70.0, 10.0, 5.0, 0.0]) * DEG
    still = sn.joint_torque_limits_Nm(r, np.zeros(6), 70.0)
    rate = np.array([0.0, -180.0, -100.0, 0.0, 0.0, 0.0]) * DEG  # knee and hip extending
    rising = sn.joint_torque_limits_Nm(r, rate, 70.0)
    assert rising[1][1] < 0.75 * still[1][1]  # knee extensors
    assert -rising[0][2] < -still[0][2]  # hip extensors
    assert rising[0][1] < still[0][1]  # knee flexors are lengthening: stronger (more negative bound)


def test_floor_keeps_bounds_positive_everywhere():
    for sex, age in NORMS:
        for i, joint in enumerate(sn.JOINTS):
            angles = np.linspace(ANGLE_LOWER_DEG[i] - 20, ANGLE_UPPER_DEG[i] + 20, 57) * DEG
            rates = np.linspace(-40.0, 40.0, 81)
            a, w = np.meshgrid(angles, rates)
            for d in sn.DIRECTIONS:
                t = sn.max_torque_per_leg_Nm(joint, d, a, w, 70.0, sex, age)
                peak = 70.0 * sn.isometric_peak_Nm_per_kg(joint, d, sex, age)
                assert np.all(np.isfinite(t))
                assert np.all(t >= sn.FLOOR_SHARE * peak)
                assert np.all(t <= 1.5 * peak)


def test_the_cosine_never_wraps_within_the_models_angle_bounds():
    for sex, age in NORMS:
        for i, joint in enumerate(sn.JOINTS):
            for d in sn.DIRECTIONS:
                c = sn.coefficients(joint, d, sex, age)
                ends = c.c2 * (np.array([ANGLE_LOWER_DEG[i], ANGLE_UPPER_DEG[i]]) * DEG - c.c3)
                assert np.all(np.abs(ends) < np.pi), (joint, d, sex, age, ends)


def _symbolic_limits(sex="male", age="young"):
    r, v = ca.SX.sym("r", 6), ca.SX.sym("v", 6)
    lower, upper = sn.joint_torque_limits_Nm(r, v, 70.0, sex, age, xp=ca)
    out = ca.vertcat(lower, upper)
    return ca.Function("limits", [r, v], [out, ca.jacobian(out, ca.vertcat(r, v))])


@pytest.mark.parametrize(("sex", "age"), NORMS)
def test_numpy_and_casadi_agree(sex, age):
    f = _symbolic_limits(sex, age)
    rng = np.random.default_rng(23)
    r = rng.uniform(ANGLE_LOWER_DEG, ANGLE_UPPER_DEG, size=(40, 6)).T * DEG
    v = rng.uniform(-8.0, 8.0, size=(40, 6)).T
    lower, upper = sn.joint_torque_limits_Nm(r, v, 70.0, sex, age)
    for k in range(r.shape[1]):
        sym = np.asarray(f(r[:, k], v[:, k])[0]).ravel()
        assert np.allclose(sym, np.concatenate([lower[:, k], upper[:, k]]), rtol=1e-12, atol=1e-9)
    # a 6 x N matrix of symbols gives a 6 x N bound
    rm, vm = ca.MX.sym("r", 6, 5), ca.MX.sym("v", 6, 5)
    lo, hi = sn.joint_torque_limits_Nm(rm, vm, 70.0, sex, age, xp=ca)
    assert lo.shape == (6, 5) and hi.shape == (6, 5)
    g = ca.Function("g", [rm, vm], [lo])
    assert np.allclose(np.asarray(g(r[:, :5], v[:, :5])), lower[:, :5], rtol=1e-12)


def test_smooth_gradients_are_finite_and_continuous():
    """Finite everywhere in range, and no jump across zero velocity (the two branches' slopes match) nor at the
    floor (reached smoothly)."""
    f = _symbolic_limits()
    rng = np.random.default_rng(7)
    for _ in range(300):
        r = rng.uniform(ANGLE_LOWER_DEG, ANGLE_UPPER_DEG) * DEG
        v = rng.uniform(-30.0, 30.0, 6)
        value, jac = (np.asarray(x) for x in f(r, v))
        assert np.all(np.isfinite(value)) and np.all(np.isfinite(jac))
    r = np.array([15.0, 60.0, 70.0, 10.0, 5.0, 0.0]) * DEG
    for h in (1e-6, 1e-9):
        left = np.asarray(f(r, np.full(6, -h))[1])
        right = np.asarray(f(r, np.full(6, h))[1])
        scale = np.max(np.abs(left)) + 1.0
        assert np.max(np.abs(left - right)) < 1e-4 * scale
    # across the floor: a knee far beyond the extensors' range, through their fading share
    c = sn.coefficients("knee", "extensor")
    w = np.linspace(10.0, 30.0, 2001)  # concentric, through omega_max = 20 rad/s where the factor reaches 0
    t = sn.max_torque_per_leg_Nm("knee", "extensor", c.c3, -w, 70.0)
    slope = np.diff(t) / np.diff(w)
    assert np.max(np.abs(np.diff(slope))) < 0.05 * np.max(np.abs(slope))


def test_age_groups_for_ages():
    assert [sn.age_group_for(a) for a in (20, 39, 40, 64, 65, 90)] == [
        "young",
        "young",
        "middle",
        "middle",
        "older",
        "older",
    ]


def test_peak_table_matches_the_peaks():
    table = sn.peak_table_Nm_per_kg("female", "older")
    for joint, d in EXERTIONS:
        iso, fast = table[(joint, d)]
        assert iso == pytest.approx(sn.isometric_peak_Nm_per_kg(joint, d, "female", "older"), rel=1e-4)
        assert fast < iso
