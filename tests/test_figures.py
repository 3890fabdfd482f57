"""The comparison's figures: built in linear time (no per-shape plotly revalidation), decluttered phase marks,
literature bands with their sources, the centre of pressure against the foot, escaped labels."""

from __future__ import annotations

import json

import plotly.graph_objects as go
import pytest

from app import figures
from app.figures import compare_figures
from app.literature import PEAK_EXTENSOR_PER_LEG, SEAT_OFF_PCT
from solver.result import Result
from tests.fake_result import fake_result


def _many(n: int) -> list[Result]:
    return [fake_result(sid=f"{i:064x}", label=f"solve {i}") for i in range(n)]


def test_twelve_solves_never_revalidate_a_figure_per_shape(monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("a per-call plotly method revalidates the whole figure")

    for name in ("add_vline", "add_hline", "add_trace", "add_shape", "add_vrect", "add_hrect"):
        monkeypatch.setattr(go.Figure, name, refuse, raising=True)
    calls = []
    real = figures.make_subplots
    monkeypatch.setattr(figures, "make_subplots", lambda *a, **k: calls.append(k) or real(*a, **k))
    figures._grid_layout_json.cache_clear()
    compare_figures(_many(12))
    compare_figures(_many(4))
    assert len(calls) <= 2  # the joints' grid and the x/y grid, once each


def test_shapes_and_traces_grow_linearly_and_phase_marks_stay_light():
    one, twelve = compare_figures(_many(1))["figures"], compare_figures(_many(12))["figures"]
    for key in ("torque_Nm", "angle_deg", "grf_bw"):
        s1, s12 = len(one[key]["layout"]["shapes"]), len(twelve[key]["layout"]["shapes"])
        assert s12 == 12 * s1
        panels = len([k for k in one[key]["layout"] if k.startswith("xaxis")])
        assert s1 == 3 * panels  # three events per solve and panel...
        full = [s for s in one[key]["layout"]["shapes"] if s["y0"] == 0.0]
        assert len(full) == panels  # ...of which only seat-off crosses the panel; the others are ticks at the top
        assert all(s["y0"] > 0.9 for s in one[key]["layout"]["shapes"] if s not in full)


def test_literature_bands_sit_on_the_knee_and_hip_with_their_source():
    fig = compare_figures(_many(2))["figures"]["torque_Nm_per_kg"]
    bands = [t for t in fig["data"] if t.get("legendgroup") == "literature"]
    by_axis = {t["yaxis"]: t for t in bands if t["x"][0] == 0}
    knee, hip = by_axis["y2"], by_axis["y3"]  # panels in the joints' order: ankle, knee, hip, ...
    assert min(knee["y"]) == pytest.approx(2 * PEAK_EXTENSOR_PER_LEG["knee"].low)  # both legs: doubled
    assert max(hip["y"]) == pytest.approx(2 * PEAK_EXTENSOR_PER_LEG["hip"].high)
    assert "Kotake 1993" in knee["text"] and "per leg" in knee["text"] and "both legs" in knee["text"]
    seat = [t for t in bands if t["x"][0] == SEAT_OFF_PCT.low]
    assert len(seat) == 3 and "Scarborough 2007" in seat[0]["text"]  # the leg joints only
    assert sum(t["showlegend"] for t in bands) == 1
    assert "literature" not in json.dumps(compare_figures(_many(1))["figures"]["angle_deg"]["data"])


def test_the_centre_of_pressure_is_drawn_against_the_foot():
    res = fake_result(heel_toe_m=(-0.06, 0.21))
    fig = compare_figures([res, fake_result(sid="b" * 64, label="other")])["figures"]["cop_x_m"]
    outline = fig["data"][0]
    assert outline["name"].startswith("the foot") and min(outline["y"]) == -0.06 and max(outline["y"]) == 0.21
    assert [t["name"] for t in fig["data"][1:]] == ["fake", "other"]
    assert fig["data"][1]["y"] == res.cop_x_m and fig["data"][1]["x"] == res.time_pct
    assert "shaded: the foot from heel to toe" in fig["layout"]["title"]["text"]


def test_labels_are_escaped_and_text_is_at_least_13_px():
    body = compare_figures([fake_result(label='<img src=x onerror="x()"> & co')])
    assert body["labels"] == ["&lt;img src=x onerror=&#34;x()&#34;&gt; &amp; co"]
    assert "<img" not in json.dumps(body)
    for fig in body["figures"].values():
        assert fig["layout"]["font"]["size"] >= 13
        assert fig["layout"]["legend"]["font"]["size"] >= 13


def test_the_pages_get_the_basic_plotly_bundle_only_at_the_packages_version(monkeypatch, tmp_path):
    from app.api.routes import assets

    full = assets.PLOTLY_JS.read_bytes()
    version = assets.plotly_js_version(full)
    assert version and assets.plotly_js_version(assets.PLOTLY_BASIC_JS.read_bytes()) == version
    assets._plotly_bytes.cache_clear()
    try:
        assert assets._plotly_bytes() == assets.PLOTLY_BASIC_JS.read_bytes()
        other = tmp_path / "plotly-basic.min.js"
        other.write_bytes(b"/**\n* plotly.js (basic - minified) v0.0.1\n*/\n")
        monkeypatch.setattr(assets, "PLOTLY_BASIC_JS", other)
        assets._plotly_bytes.cache_clear()
        assert assets._plotly_bytes() == full  # another version: the package's full bundle
    finally:
        assets._plotly_bytes.cache_clear()


def test_study_plots_start_at_zero_name_fields_in_words_and_draw_the_bands():
    from app.study_figures import study_figures

    joints = ["ankle", "knee", "hip", "lumbar", "thoracic", "neck"]
    points = [
        {"values": {"seat_height_pct": h}, "peak_grf_bw": 1.35 + 0.01 * i, "seat_off_pct": 30 + i,
         "peak_trunk_flexion_deg": 40.0, "peak_torque_Nm": {j: 100.0 for j in joints},
         "peak_torque_Nm_per_kg": {j: 1.5 for j in joints}}
        for i, h in enumerate((80, 100, 120))
    ]
    figs = study_figures({"fields": ["seat_height_pct"], "points": points})
    grf = figs["peak_grf"]["layout"]
    assert grf["yaxis"]["rangemode"] == "tozero"  # 1.35-1.37 BW is not drawn as a dramatic change
    assert grf["xaxis"]["title"]["text"] == "Seat height (% of knee height)"
    seat = [t for t in figs["seat_off_pct"]["data"] if t.get("legendgroup") == "literature"]
    assert len(seat) == 1 and min(seat[0]["y"]) == SEAT_OFF_PCT.low and "Scarborough" in seat[0]["text"]
    bands = [t for t in figs["peak_torque_Nm_per_kg"]["data"] if t.get("legendgroup") == "literature"]
    assert sorted(t["yaxis"] for t in bands) == ["y2", "y3"]  # knee and hip
    assert all(v["rangemode"] == "tozero" for k, v in figs["peak_torque_Nm_per_kg"]["layout"].items()
               if k.startswith("yaxis"))


@pytest.mark.slow
def test_the_figures_of_solved_results_draw_their_own_series(solved):
    """Real solves' stored results (as the worker stores them, read back as the API reads them): every grid's
    curves, the centre of mass path, the centre of pressure and the phase marks are the results' own fields."""
    stored = [solved(num_nodes=50).result(), solved(num_nodes=50, assist_knee_pct=30).result()]
    results = [Result.from_json(json.dumps(r.to_dict(label=False), allow_nan=False)) for r in stored]
    body = compare_figures(results)
    assert body["ids"] == [r.scenario_id for r in results] and body["labels"] == [r.scenario_id[:8] for r in results]
    figs = body["figures"]
    series = {
        "torque_Nm": lambda r: r.torque_Nm,
        "torque_Nm_per_kg": lambda r: r.torque_Nm_per_kg,
        "angle_deg": lambda r: r.angle_deg,
        "angular_velocity_deg_s": lambda r: r.angular_velocity_deg_s,
        "grf_N": lambda r: {"x": r.grf_N.x, "y": r.grf_N.y},
        "grf_bw": lambda r: {"x": r.grf_bw.x, "y": r.grf_bw.y},
        "seat_force_N": lambda r: {"x": r.seat_force_N.x, "y": r.seat_force_N.y},
    }
    for key, read in series.items():
        traces = [t for t in figs[key]["data"] if t.get("legendgroup") != "literature"]
        panels = list(read(results[0]))
        assert len(traces) == len(results) * len(panels), key
        for i, res in enumerate(results):
            for p, sub in enumerate(panels):
                t = traces[i * len(panels) + p]
                assert t["name"] == body["labels"][i] and t["x"] == res.time_pct and t["y"] == read(res)[sub], key
        seat_off = [s["x0"] for s in figs[key]["layout"]["shapes"] if s["y0"] == 0.0]
        assert seat_off == [r.phases.seat_off.pct for r in results for _ in panels], key
    com = [t for t in figs["com_m"]["data"] if t["mode"] == "lines"]
    assert [(t["x"], t["y"]) for t in com] == [(r.com_m.x, r.com_m.y) for r in results]
    cop = figs["cop_x_m"]["data"]
    assert min(cop[0]["y"]) == results[0].foot.heel_x_m and max(cop[0]["y"]) == results[0].foot.toe_x_m
    assert [t["y"] for t in cop[1:]] == [r.cop_x_m for r in results]
