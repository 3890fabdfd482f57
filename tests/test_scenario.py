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


@pytest.mark.parametrize("value", [True, "1.8", math.nan, math.inf, -math.inf, None])
def test_non_numbers_are_rejected(value):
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
