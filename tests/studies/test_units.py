"""Pure parts: actuator numerics against a hand-computed case, the OpenSim writers, the study plan and its 422s."""

from __future__ import annotations

import hashlib
import json
import math

import pytest

from app import actuators, opensim, study_plan
from app.errors import Problem
from app.study_schemas import STUDY_MAX_POINTS, StudyCreate, SweepField
from solver.result import Result
from solver.scenario import RANGES
from solver.version import MODEL_VERSION, SOLVER_SETTINGS
from tests.fake_result import as_result
from tests.studies.opensim_reader import read_storage


def _peaks(ext: float, flex: float, per_kg: float, vel: float, rom: float) -> dict[str, float]:
    return {
        "max_extensor_torque_Nm": ext,
        "max_flexor_torque_Nm": flex,
        "peak_abs_torque_Nm": max(ext, flex),
        "peak_abs_torque_Nm_per_kg": per_kg,
        "peak_abs_velocity_deg_s": vel,
        "range_of_motion_deg": rom,
    }


def _result_data() -> dict:
    """Three nodes, 1 s apart; one joint 'knee' and an ankle, numbers chosen to be checked by hand."""
    return {
        "scenario_id": "ab" * 32,
        "label": "hand",
        "body": {"total_mass_kg": 50.0},
        "time_s": [0.0, 1.0, 2.0],
        "time_pct": [0.0, 50.0, 100.0],
        "joints": ["ankle", "knee"],
        "angle_names": {"ankle": "ankle_dorsiflexion", "knee": "knee_flexion"},
        "angle_deg": {"ankle": [10.0, 15.0, 5.0], "knee": [90.0, 45.0, 0.0]},
        # degrees per second: 180/pi deg/s = 1 rad/s
        "angular_velocity_deg_s": {
            "ankle": [0.0, 180 / math.pi, -180 / math.pi],
            "knee": [0.0, -2 * 180 / math.pi, 0.0],
        },
        "torque_Nm": {"ankle": [1.0, -1.0, 1.0], "knee": [30.0, 40.0, -10.0]},
        "torque_Nm_per_kg": {"ankle": [0.02, -0.02, 0.02], "knee": [0.6, 0.8, -0.2]},
        "grf_N": {"x": [1.0, 2.0, 3.0], "y": [600.0, 700.0, 650.0]},
        "seat_force_N": {"x": [0.0, 0.0, 0.0], "y": [300.0, 0.0, 0.0]},
        "cop_x_m": [None, 0.05, 0.06],
        # the result's own peaks (Solution.peaks), by hand: the actuator table takes them as they are
        "peaks": {
            "joints": {
                "ankle": _peaks(1.0, 1.0, 1.0 / 50, 180 / math.pi, 10.0),
                "knee": _peaks(40.0, 10.0, 40.0 / 50, 2 * 180 / math.pi, 90.0),
            }
        },
        "joint_positions_m": {
            "x": [[0, 0.4, 0.5, 0, 0, 0, 0]] * 3,
            "y": [[0, 0.5, 0.45, 0, 0, 0, 0]] * 3,
            "points": ["ankle", "knee", "hip", "lumbar", "thoracic", "neck", "head_top"],
        },
    }


def _result() -> Result:
    """_result_data as a typed result (the fields these tests do not read filled in by as_result)."""
    return as_result(_result_data())


def test_actuator_numbers_match_a_hand_computation():
    tab = actuators.actuator_table(_result())
    knee, ankle = tab["joints"]["knee"], tab["joints"]["ankle"]
    assert tab["body_mass_kg"] == 50.0
    assert knee["peak_abs_torque_Nm"] == 40.0 and knee["peak_abs_torque_Nm_per_kg"] == pytest.approx(0.8)
    assert knee["max_extensor_torque_Nm"] == 40.0 and knee["max_flexor_torque_Nm"] == 10.0
    # RMS, trapezoidal: integral of tau^2 = 0.5*(900+1600) + 0.5*(1600+100) = 2100 over 2 s -> sqrt(1050)
    assert knee["rms_torque_Nm"] == pytest.approx(math.sqrt(1050))
    # power = -tau * omega(rad/s): knee [0, -40*-2, 0] = [0, 80, 0]: extending under an extensor torque, motoring
    assert knee["peak_positive_power_W"] == pytest.approx(80.0)
    assert knee["peak_negative_power_W"] == 0.0
    assert knee["positive_work_J"] == pytest.approx(80.0)  # two triangles of 0.5*1*80
    assert knee["peak_abs_angular_velocity_rad_s"] == pytest.approx(2.0)
    assert knee["peak_abs_angular_velocity_deg_s"] == pytest.approx(360 / math.pi)
    assert knee["range_of_motion_deg"] == 90.0
    # ankle: power = -[1*0, -1*1, 1*-1] = [0, 1, 1]; RMS of +-1 is 1
    assert ankle["rms_torque_Nm"] == pytest.approx(1.0)
    assert ankle["peak_positive_power_W"] == pytest.approx(1.0) and ankle["peak_negative_power_W"] == 0.0
    assert ankle["range_of_motion_deg"] == 10.0
    tv = knee["torque_velocity"]
    assert tv["extension_velocity_rad_s"] == pytest.approx([0.0, 2.0, 0.0])
    assert tv["power_W"] == pytest.approx(
        [t * v for t, v in zip(tv["torque_Nm"], tv["extension_velocity_rad_s"], strict=True)]
    )


def test_envelope_takes_the_worst_case_and_says_where():
    a = actuators.actuator_table(_result(), points=False)
    r2 = _result_data()
    r2["torque_Nm"]["knee"] = [0.0, -50.0, 0.0]
    r2["peaks"]["joints"]["knee"] = _peaks(0.0, 50.0, 1.0, 2 * 180 / math.pi, 90.0)
    b = actuators.actuator_table(as_result(r2), points=False)
    env = actuators.envelope([a, b], ["a", "b"])
    assert env["knee"]["peak_abs_torque_Nm"] == {"value": 50.0, "at": "b"}
    assert env["knee"]["peak_negative_power_W"]["value"] == pytest.approx(-100.0)
    assert env["knee"]["peak_negative_power_W"]["at"] == "b"
    assert env["knee"]["peak_positive_power_W"] == {"value": pytest.approx(80.0), "at": "a"}


def test_storage_files_follow_opensims_format():
    res = _result()
    sto = read_storage(opensim.states_sto(res, name="states"))
    assert sto.name == "states" and sto.header["inDegrees"] == "yes"
    assert sto.labels == [
        "time",
        "ankle_dorsiflexion",
        "knee_flexion",
        "ankle_dorsiflexion_u",
        "knee_flexion_u",
    ]
    assert sto.column("knee_flexion") == [90.0, 45.0, 0.0]
    ctl = read_storage(opensim.controls_sto(res))
    assert ctl.header["inDegrees"] == "no" and ctl.column("knee_torque") == [30.0, 40.0, -10.0]
    mot = read_storage(opensim.forces_mot(res))
    for prefix in ("ground_", "seat_"):
        for suffix in (
            "force_vx",
            "force_vy",
            "force_vz",
            "force_px",
            "force_py",
            "force_pz",
            "torque_x",
            "torque_y",
            "torque_z",
        ):
            assert prefix + suffix in mot.labels
    assert mot.column("ground_force_vy") == [600.0, 700.0, 650.0]
    assert mot.column("ground_force_px") == [0.05, 0.05, 0.06]  # the missing centre of pressure filled
    assert mot.column("seat_force_px") == [0.5] * 3 and mot.column("seat_force_py") == [0.45] * 3
    with pytest.raises(ValueError):
        opensim.storage("x", [("t", [1.0])], in_degrees=False)


def test_sweep_fields_are_the_scenario_fields():
    assert set(SweepField.__args__) == set(RANGES)


def _plan(body: dict) -> study_plan.Plan:
    return study_plan.plan(StudyCreate.model_validate(body))


def test_the_study_id_is_canonical():
    a = _plan(
        {"base": {"num_nodes": 30}, "sweep": [{"field": "seat_height_pct", "values": [130, 70, 100, 70.0]}]}
    )
    b = _plan(
        {
            "base": {"num_nodes": 30, "seat_height_pct": 90, "label": "x"},
            "sweep": [{"field": "seat_height_pct", "start": 70, "stop": 130, "num": 3}],
            "label": "other",
        }
    )
    assert a.id == b.id and len(a.points) == 3
    assert [p["values"]["seat_height_pct"] for p in a.points] == [70.0, 100.0, 130.0]
    assert [s.num_nodes for s in a.scenarios] == [30, 30, 30]
    c = _plan({"base": {"num_nodes": 40}, "sweep": [{"field": "seat_height_pct", "values": [70, 100, 130]}]})
    assert c.id != a.id
    two = _plan(
        {"sweep": [{"field": "duration_s", "values": [1, 2]}, {"field": "num_nodes", "values": [20, 40]}]}
    )
    assert len(two.points) == 4 and {s.num_nodes for s in two.scenarios} == {20, 40}


@pytest.mark.parametrize(
    ("body", "field", "text"),
    [
        ({"sweep": [{"field": "seat_height_pct", "values": [70, 150]}]}, "sweep.0.values.1", "40 to 140"),
        ({"sweep": [{"field": "duration_s", "start": 0.5, "stop": 2, "num": 3}]}, "sweep.0", "0.8 to 4 s"),
        ({"sweep": [{"field": "num_nodes", "values": [20.5]}]}, "sweep.0.values.0", "whole number"),
        ({"sweep": [{"field": "seat_height_pct", "values": [True]}]}, "sweep.0.values.0", "must be a number"),
        ({"sweep": [{"field": "seat_height_pct", "values": [float("nan")]}]}, "sweep.0.values.0", "finite"),
        (
            {
                "sweep": [
                    {"field": "duration_s", "start": 1, "stop": 2, "num": 8},
                    {"field": "seat_height_pct", "start": 70, "stop": 130, "num": 7},
                ]
            },
            "sweep",
            "at most 50",
        ),
    ],
)
def test_every_generated_scenario_is_validated(body, field, text):
    with pytest.raises(Problem) as exc:
        _plan(body)
    assert exc.value.status == 422
    errs = exc.value.extra["errors"]
    assert errs[0]["field"] == field and text in errs[0]["message"], errs


def test_a_range_ends_exactly_where_it_was_sent():
    # schemathesis found it: 4 + (0.8 - 4) * 2 / 2 is 0.7999999999999998, which was refused as below 0.8 s
    down = _plan({"sweep": [{"field": "duration_s", "start": 4.0, "stop": 0.8, "num": 3}]})
    assert [p["values"]["duration_s"] for p in down.points] == [0.8, 2.4, 4.0]
    up = _plan({"sweep": [{"field": "seat_height_pct", "start": 65, "stop": 140, "num": 7}]})
    assert max(p["values"]["seat_height_pct"] for p in up.points) == 140.0


def test_the_cap():
    ok = _plan({"sweep": [{"field": "duration_s", "start": 1, "stop": 2, "num": STUDY_MAX_POINTS}]})
    assert len(ok.points) == STUDY_MAX_POINTS


def test_seeds_chain_outward_from_the_middle_point():
    # one axis of 5: the middle (index 2) is the anchor; 1 <- 2, 0 <- 1, 3 <- 2, 4 <- 3
    assert study_plan.seed_parents([5]) == [1, 2, None, 2, 3]
    assert study_plan.seed_parents([4]) == [1, None, 1, 2]  # the lower middle for an even count
    assert study_plan.seed_parents([1]) == [None]
    # 3 x 3, row-major: the centre (4) anchors its row (3, 5); every other point steps along the second axis
    assert study_plan.seed_parents([3, 3]) == [1, 4, 1, 4, None, 4, 7, 4, 7]
    # the second axis fresh (a seat height): each column's middle is an anchor, chains run along the first axis
    assert study_plan.seed_parents([3, 3], [True, False]) == [3, 4, 5, None, None, None, 3, 4, 5]
    assert study_plan.seed_parents([5], [False]) == [None] * 5
    for shape in ([5], [4], [3, 3], [2, 5], [7, 1]):
        parents = study_plan.seed_parents(shape)
        order = study_plan.submission_order(parents)
        assert sorted(order) == list(range(len(parents)))
        seen: set[int] = set()
        for i in order:  # every seed is submitted before the points that start from it
            assert parents[i] is None or parents[i] in seen
            seen.add(i)
        assert sum(p is None for p in parents) == 1


def test_warm_starts_only_along_fields_where_they_help():
    body = {"base": {"num_nodes": 50}, "sweep": [{"field": "duration_s", "values": [1.3, 1.8, 2.3]}]}
    warm = _plan(body)
    cold = _plan({**body, "warm_start": False})
    assert warm.id != cold.id and warm.parents == [1, None, 1] and warm.warm_start
    assert cold.parents == [None] * 3 and not cold.warm_start
    # without warm starts the study id is the one it had before they existed (no warm_start key in it)
    assert cold.id == _plan_id_without_warm_start_key(cold)
    # the seat height is swept with fresh solves either way (measured: warm starts cost more than they save there)
    assert "seat_height_pct" in study_plan.FRESH_FIELDS
    seat = {"base": {"num_nodes": 50}, "sweep": [{"field": "seat_height_pct", "values": [70, 100, 130]}]}
    assert _plan(seat).parents == [None] * 3 and _plan(seat).id == _plan({**seat, "warm_start": False}).id
    both = _plan({**seat, "sweep": seat["sweep"] + [{"field": "duration_s", "values": [1.3, 1.8]}]})
    assert both.parents == [None, 0, None, 2, None, 4]  # each seat height anchors its own duration chain


def _plan_id_without_warm_start_key(p: study_plan.Plan) -> str:
    payload = json.dumps(
        {"base": p.base, "sweep": p.sweep, "model_version": MODEL_VERSION, "solver": SOLVER_SETTINGS},
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(payload.encode()).hexdigest()


@pytest.mark.parametrize(
    "text, why",
    [
        ("x\nversion=1\nnRows=1\nnColumns=2\ninDegrees=no\n0.0\t1.0\ntime\ta\n", "endheader"),
        ("x\nversion=1\nnRows=1\nnColumns=2\ninDegrees=no\nDataType=Vec3\nendheader\ntime\ta\n0\t1\n", "Vec3"),
        ("x\nversion=1\n0.0\t1.0\nendheader\ntime\ta\n0\t1\n", "missing end of header"),
        ("x\nversion=1\nnRows=1\nnColumns=2\ninDegrees=no\nendheader\nt\ta\n0\t1\n", "first label"),
        ("x\nversion=1\nnRows=2\nnColumns=2\ninDegrees=no\nendheader\ntime\ta\n0\t1\n0\t2\n", "strictly"),
        ("x\nversion=1\nnRows=1\nnColumns=2\ninDegrees=no\nendheader\ntime\ta\n0\t1\t2\n", "cells"),
    ],
)
def test_the_reader_rejects_what_opensims_parser_rejects(text: str, why: str):
    with pytest.raises(AssertionError, match=why):
        read_storage(text)
    assert read_storage(" endheader ".join(["x\nversion=1\nnRows=1\nnColumns=2\ninDegrees=no\n", "\ntime\ta\n0\t1\n"]))
