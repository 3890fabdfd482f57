"""The scenario: validation messages name field, value and range; canonical form and id are stable."""

import math

import pytest
from pydantic import ValidationError

from solver.scenario import RANGES, Scenario


def _message(**fields):
    with pytest.raises(ValidationError) as info:
        Scenario(**fields)
    err = info.value.errors()[0]
    return err["loc"][0], err["msg"]


@pytest.mark.parametrize("name", [n for n in RANGES])
def test_out_of_range_names_field_value_and_range(name):
    lo, hi, _, _ = RANGES[name]
    bad = hi + 1 if name != "num_nodes" else int(hi) + 1
    loc, msg = _message(**{name: bad})
    assert loc == name
    assert name in msg and f"{bad:g}" in msg and f"{lo:g} to {hi:g}" in msg


@pytest.mark.parametrize("value", [True, "1.8", math.nan, math.inf, -math.inf, None, 10**400])
def test_non_numbers_are_rejected(value):
    # 10**400: a JSON integer beyond the float range (math.isfinite raised on it: a 500 before)
    loc, msg = _message(duration_s=value)
    assert loc == "duration_s" and "duration_s" in msg


def test_unknown_field_and_fractional_nodes_and_long_label():
    assert _message(speed=1)[0] == "speed"
    assert _message(num_nodes=100.5)[0] == "num_nodes"
    assert _message(label="x" * 81)[0] == "label"


def test_canonical_form_fills_defaults_and_ignores_label():
    a = Scenario()
    b = Scenario(duration_s=1.8, seat_height_pct=100, label="anything", num_nodes=100.0)
    assert a.canonical_json() == b.canonical_json()
    assert a.scenario_id() == b.scenario_id()
    assert Scenario(duration_s=1.3).scenario_id() != a.scenario_id()
    assert len(a.scenario_id()) == 64


def test_body_fields_select_the_scaled_body():
    assert Scenario().body_model == "paper_table1"
    s = Scenario(body_mass_kg=80)
    assert s.body_model == "de_leva_1996" and s.body_height_m == 1.75


def test_model_version_enters_the_id(monkeypatch):
    import solver.scenario as sc

    before = Scenario().scenario_id()
    monkeypatch.setattr(sc, "MODEL_VERSION", "other")
    assert Scenario().scenario_id() != before


# The default scenario's id at MODEL_VERSION 3.0.0 with solver/settings.py's SETTINGS (model_variant and
# shank_angle_deg in the canonical form): an optional field such as assist_profile must not move any existing
# scenario's cache key.
DEFAULT_ID = "376908d76386a6705f7b29fd07e7bf930df82612b8fb0fdd7914ccca7c56c6d0"
KNEE_PROFILE = {"knee": {"points": [[0, 0], [20, 40], [60, 40], [100, 0]], "limit_Nm": 30}}


def test_assist_profile_leaves_existing_ids_alone():
    assert Scenario().scenario_id() == DEFAULT_ID
    assert "assist_profile" not in Scenario().canonical()
    # null, and an object naming no joint, are no device: the same scenario
    for none in (None, {}, {"knee": None, "hip": None}):
        assert Scenario(assist_profile=none).scenario_id() == DEFAULT_ID
    s = Scenario(assist_profile=KNEE_PROFILE)
    assert s.scenario_id() != DEFAULT_ID and s.assisted
    assert s.canonical()["assist_profile"] == {
        "knee": {"points": [[0.0, 0.0], [20.0, 40.0], [60.0, 40.0], [100.0, 0.0]], "limit_Nm": 30.0}
    }
    # the canonical form is a scenario again, with the same id; so is a changed copy's
    assert Scenario(**s.canonical()).scenario_id() == s.scenario_id()
    assert s.with_changes(label="x").scenario_id() == s.scenario_id()
    assert s.with_changes(assist_profile=None).scenario_id() == DEFAULT_ID
    other = {"knee": dict(KNEE_PROFILE["knee"], limit_Nm=31)}
    assert Scenario(assist_profile=other).scenario_id() != s.scenario_id()


def _profile_message(profile, **fields):
    with pytest.raises(ValidationError) as info:
        Scenario(assist_profile=profile, **fields)
    err = info.value.errors()[0]
    return err["loc"], err["msg"].removeprefix("Value error, ")


def _knee(points=((0, 0), (20, 40), (60, 40), (100, 0)), limit=30, **extra):
    return {"knee": {"points": [list(p) for p in points], "limit_Nm": limit, **extra}}


@pytest.mark.parametrize(
    "profile, message",
    [
        (
            _knee(points=[(0, 0), (20, 40), (30, 250)]),
            "assist_profile.knee.points.2 = [30, 250]: torque_Nm 250 is outside the allowed range -200 to 200 N m",
        ),
        (
            {"hip": {"points": [[0, 0], [120, 40]], "limit_Nm": 30}},
            "assist_profile.hip.points.1 = [120, 40]: pct 120 is outside the allowed range 0 to 100 %",
        ),
        (
            _knee(points=[(0, 0), (20, 40), (20, 10)]),
            "assist_profile.knee.points.2 = [20, 10]: pct 20 must be greater than the previous point's 20 "
            "(strictly increasing, 0 to 100 %)",
        ),
        (_knee(points=[(0, 0)]), "assist_profile.knee.points has 1 point; allowed 2 to 21"),
        (
            _knee(points=[(k, 0) for k in range(22)]),
            "assist_profile.knee.points has 22 points; allowed 2 to 21",
        ),
        (
            _knee(limit=0),
            "assist_profile.knee.limit_Nm = 0 is outside the allowed range above 0 up to 200 N m",
        ),
        (
            _knee(limit=250),
            "assist_profile.knee.limit_Nm = 250 is outside the allowed range above 0 up to 200 N m",
        ),
        (
            _knee(limit=True),
            "assist_profile.knee.limit_Nm must be a number (above 0 up to 200 N m), got bool",
        ),
        (_knee(points=[(0, "1"), (1, 2)]), "assist_profile.knee.points.0: torque_Nm must be a number"),
        (
            _knee(points=[(0, math.nan), (1, 2)]),
            "assist_profile.knee.points.0: torque_Nm = nan is not a finite",
        ),
        (_knee(points=[(0, 1, 2), (1, 2)]), "assist_profile.knee.points.0 must be a pair [pct, torque_Nm]"),
        (
            _knee(points=[(0, 10**400), (1, 2)]),
            "assist_profile.knee.points.0: torque_Nm = 1000000000",  # beyond the float range
        ),
        (_knee(gain=2), "assist_profile.knee.gain is not a profile field; allowed: points, limit_Nm"),
        ({"knee": {"points": [[0, 0], [1, 1]]}}, "assist_profile.knee.limit_Nm is required"),
        (
            {"ankle": _knee()["knee"]},
            "assist_profile.ankle is not a joint a device can assist; allowed: knee, hip",
        ),
        ({"knee": 5}, "assist_profile.knee must be an object {points, limit_Nm} or null"),
        ([1, 2], "assist_profile must be an object with a profile per joint (knee, hip) or null"),
    ],
)
def test_assist_profile_messages_name_field_value_and_range(profile, message):
    loc, msg = _profile_message(profile)
    assert loc == ("assist_profile",)
    assert msg.startswith(message), msg


def test_a_joint_has_a_share_or_a_profile_not_both():
    _, msg = _profile_message(KNEE_PROFILE, assist_knee_pct=30)
    assert msg.startswith("assist_knee_pct = 30 and assist_profile.knee both assist the knee"), msg
    # a share at one joint and a profile at the other is allowed
    assert Scenario(assist_profile=KNEE_PROFILE, assist_hip_pct=30).assisted


def test_assist_profile_is_documented_in_the_schema():
    schema = Scenario.model_json_schema()
    prop = schema["properties"]["assist_profile"]
    assert "extensor positive" in prop["description"] and "held" in prop["description"]
    joint = schema["$defs"]["JointProfile"]
    assert (
        joint["additionalProperties"] is False
        and schema["$defs"]["AssistProfile"]["additionalProperties"] is False
    )
    points = joint["properties"]["points"]
    assert (points["minItems"], points["maxItems"]) == (2, 21)
    pct, torque = points["items"]["prefixItems"]
    assert (pct["minimum"], pct["maximum"], torque["minimum"], torque["maximum"]) == (0, 100, -200, 200)
    assert joint["properties"]["limit_Nm"]["exclusiveMinimum"] == 0


def test_model_variant_and_feet_placement():
    default = Scenario()
    assert default.model_variant == "physical" and default.balanced
    assert default.shank_angle == 10.0 and default.canonical()["shank_angle_deg"] == 10.0
    paper = Scenario(model_variant="paper")
    assert not paper.balanced and paper.shank_angle == 0.0
    # null is the variant's own placement: the same scenario (and id) as naming it; a change of variant takes the
    # new variant's own placement
    assert Scenario(shank_angle_deg=10).scenario_id() == default.scenario_id()
    assert default.with_changes(model_variant="paper").scenario_id() == paper.scenario_id()
    assert Scenario(model_variant="paper", shank_angle_deg=10).scenario_id() != paper.scenario_id()
    assert paper.scenario_id() != default.scenario_id()


@pytest.mark.parametrize(
    "fields, words",
    [
        ({"model_variant": "pinned"}, ["model_variant", "'pinned'", '"physical", "paper"']),
        ({"model_variant": 1}, ["model_variant", "1", '"physical", "paper"']),
        ({"model_variant": None}, ["model_variant", "None", '"physical", "paper"']),
        ({"shank_angle_deg": 45}, ["shank_angle_deg", "45", "-10 to 30 deg"]),
    ],
)
def test_model_fields_are_validated_with_field_value_and_range(fields, words):
    with pytest.raises(ValueError) as err:
        Scenario(**fields)
    for w in words:
        assert w in str(err.value)
