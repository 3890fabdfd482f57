"""Sensitivities: central differences over warm-started re-solves and the NLP's parametric sensitivity agree."""

import numpy as np
import pytest

pytestmark = pytest.mark.slow


def test_the_two_methods_agree_within_five_percent(solved):
    """On the paper variant from a high seat, where no inequality that the outputs depend on is active (on the
    physical one the floor's active constraints, and from lower seats the person's strength, make some outputs
    one-sided in the parameters: the methods then differ by design)."""
    from solver.sensitivity import disagreement, sensitivities

    sol = solved(num_nodes=30, duration_s=1.5, model_variant="paper", seat_height_pct=120)
    res = sensitivities(sol)
    assert res["max_relative_disagreement"] < 0.05
    assert disagreement(res["differences"], res["nlp"]) == res["max_relative_disagreement"]
    # physically expected signs: a heavier upper torso asks for more knee and hip torque and more GRF
    nlp = res["nlp"]["mass:upper_torso"]
    assert nlp["peak_torque_Nm:knee"] > 0.1 and nlp["peak_torque_Nm:hip"] > 0.1 and nlp["peak_grf_N"] > 0.1
    # a costlier knee (Eq. 11) lowers the knee's peak and raises the hip's
    w = res["nlp"]["knee_effort_weight"]
    assert w["peak_torque_Nm:knee"] < 0 < w["peak_torque_Nm:hip"]
    ranked = res["ranking"]["peak_torque_Nm:knee"]
    assert abs(ranked[0]["sensitivity"]) >= abs(ranked[-1]["sensitivity"])
    assert len(res["parameters"]) == 28
    # every entry is judged; the opposite-sign ones are never counted as agreement
    ag = res["agreement"]
    assert ag["entries"] == 28 * len(res["outputs"]) == ag["agreeing"] + ag["disagreeing"]
    for name, row in res["nlp"].items():
        for key, v in row.items():
            d = res["differences"][name][key]
            if v is not None and d is not None and v * d < 0 and max(abs(v), abs(d)) >= 0.02:
                assert ag["marks"][name][key]["agree"] is False


def test_disagreement_can_fail():
    from solver.sensitivity import disagreement

    a = {"p": {"y": 0.5, "z": 0.001}}
    assert disagreement(a, {"p": {"y": 0.5, "z": 0.0}}) == 0.0  # tiny entries are not compared
    assert np.isclose(disagreement(a, {"p": {"y": 0.4, "z": 0.001}}), 0.2)
