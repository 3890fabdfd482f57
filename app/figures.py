"""Comparison figures (Plotly JSON) overlaying several finished solves; x axis = % of the movement.

Built as plain dicts, in time linear in the number of solves: each grid's empty layout (axes, domains, subplot
titles, template) is made once by plotly's make_subplots and kept; traces and shapes are appended as dicts, never
through Figure.add_trace/add_vline (each of which revalidated the whole figure: 21 s for 8 solves).

Labels are text, never HTML: every trace name is html.escape()d.
"""

from __future__ import annotations

import copy
import html
import json
from collections.abc import Callable
from functools import lru_cache
from typing import Any

from plotly.colors import qualitative
from plotly.subplots import make_subplots

from app.literature import LEGS, PEAK_EXTENSOR_PER_LEG, SEAT_OFF_PCT, Band
from solver.result import XY, PhaseEvent, Phases, Result

PHASES = {
    "seat_off": ("seat-off", "dot"),
    "max_dorsiflexion": ("max dorsiflexion", "dash"),
    "end_of_extension": ("end of extension", "dashdot"),
}
_PHASE_NOTE = (
    "dotted: seat-off; top ticks: max dorsiflexion (dashed), end of extension (dash-dot); grey: literature"
)
PCT_AXIS = "% of movement"
FONT = {"size": 14}
BAND_FILL = "rgba(120, 120, 120, 0.13)"
LEG_PANELS = ("ankle", "knee", "hip", "x", "y")  # the seat-off band: the leg joints and the force plots
TICK = 0.07  # the height of a phase tick at the top of a panel, as a share of the panel
# Axis options that spare plotly.js work on every draw (issue 12, bench/RESULTS.md): no automargin (the template's
# default: once the tick labels are measured, a margin that grows redraws the whole figure), and tick labels never
# hidden at the div's edge ("hide past div", the default, measures every label's box on every draw; none reaches
# the edge inside these margins). What is shown stays the same: the fixed margins below are those automargin
# arrived at for these figures (left: the widest tick labels and the title, right: the last x tick label).
FAST_AXIS = {"automargin": False, "ticklabeloverflow": "allow"}
GRID_MARGIN = {"t": 100, "b": 118, "l": 76, "r": 24}  # b: the one-row legend under the panels


# A grid's series per solve: panel name -> the curve (a per-joint map, or the x and y of a vector series)
Series = Callable[[Result], dict[str, list[float]]]


def legend_label(result: Result) -> str:
    """The label HTML-escaped; quotes as numeric references, the only form Plotly decodes back to the character."""
    label = result.label or f"{result.scenario_id[:8]}"
    return html.escape(str(label), quote=False).replace('"', "&#34;").replace("'", "&#39;")


def _colors(n: int) -> list[str]:
    palette = qualitative.Plotly
    return [palette[i % len(palette)] for i in range(n)]


@lru_cache(maxsize=16)
def _grid_layout_json(titles: tuple[str, ...], cols: int, rows: int) -> str:
    fig = make_subplots(
        rows=rows,
        cols=cols,
        subplot_titles=list(titles),
        shared_xaxes=True,
        vertical_spacing=0.1,
        horizontal_spacing=0.07,
    )
    fig.update_layout(template="plotly_white")
    layout = fig.to_plotly_json()["layout"]
    _fast_axes(layout["template"])
    return json.dumps(layout)


def _fast_axes(template: dict[str, Any]) -> dict[str, Any]:
    """The template with FAST_AXIS for every x and y axis (the axes take their defaults from it)."""
    for axis in ("xaxis", "yaxis"):
        template["layout"][axis] = {**template["layout"].get(axis, {}), **FAST_AXIS}
    return template


def _axis(p: int) -> str:
    return "" if p == 0 else str(p + 1)


def _events(phases: Phases) -> list[tuple[str, PhaseEvent]]:
    """The phase events in PHASES' order, by name."""
    return [
        ("seat_off", phases.seat_off),
        ("max_dorsiflexion", phases.max_dorsiflexion),
        ("end_of_extension", phases.end_of_extension),
    ]


def _xy(series: XY) -> dict[str, list[float]]:
    return {"x": series.x, "y": series.y}


def _phase_shapes(result: Result, color: str, n_panels: int) -> list[dict[str, Any]]:
    """Seat-off as a dotted line across each panel; the other events as short ticks at its top."""
    shapes = []
    for key, event in _events(result.phases):
        dash = PHASES[key][1]
        pct = event.pct
        if pct is None:
            continue
        y0 = 0.0 if key == "seat_off" else 1.0 - TICK
        for p in range(n_panels):
            a = _axis(p)
            shapes.append(
                {
                    "type": "line",
                    "xref": f"x{a}",
                    "yref": f"y{a} domain",
                    "x0": pct,
                    "x1": pct,
                    "y0": y0,
                    "y1": 1.0,
                    "line": {"dash": dash, "color": color, "width": 1.5 if key != "seat_off" else 1},
                    "opacity": 0.7,
                }
            )
    return shapes


def _band_trace(
    p: int, xs: list[float], ys: list[float], band: Band, note: str, first: bool
) -> dict[str, Any]:
    """A grey band in data coordinates whose hover names the source (shapes have no hover)."""
    a = _axis(p)
    return {
        "type": "scatter",
        "x": xs,
        "y": ys,
        "xaxis": f"x{a}",
        "yaxis": f"y{a}",
        "fill": "toself",
        "fillcolor": BAND_FILL,
        "line": {"width": 0},
        "mode": "lines",
        "hoveron": "fills",
        "hoverinfo": "text",
        "text": html.escape(band.hover(note)),
        "name": "literature range",
        "legendgroup": "literature",
        "showlegend": first,
    }


def _bands(key: str, panels: list[str], data: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Peak knee and hip extensor torque per kg (doubled: the plot is both legs); seat-off on the force plots."""
    out: list[dict[str, Any]] = []
    if key == "torque_Nm_per_kg":
        for p, joint in enumerate(panels):
            band = PEAK_EXTENSOR_PER_LEG.get(joint)
            if band is not None:
                lo, hi = LEGS * band.low, LEGS * band.high
                note = band.both_legs_note()
                out.append(_band_trace(p, [0, 100, 100, 0, 0], [lo, lo, hi, hi, lo], band, note, not out))
    if key in ("torque_Nm", "torque_Nm_per_kg", "grf_bw", "grf_N", "seat_force_N"):
        for p, sub in enumerate(panels):
            if sub not in LEG_PANELS:
                continue
            a = _axis(p)
            ys = [y for t in data if t.get("yaxis") == f"y{a}" for y in t["y"] if y is not None]
            if not ys:
                continue
            lo, hi = min(ys), max(ys)
            pad = 0.02 * (hi - lo or 1.0)
            lo, hi = lo - pad, hi + pad
            x0, x1 = SEAT_OFF_PCT.low, SEAT_OFF_PCT.high
            out.append(
                _band_trace(
                    p, [x0, x1, x1, x0, x0], [lo, lo, hi, hi, lo], SEAT_OFF_PCT, SEAT_OFF_PCT.text(), not out
                )
            )
    return out


# About 60 lines, kept whole: one figure grid assembled as plain dicts in one pass (what made the comparison
# fast, bench/RESULTS.md "Comparison").
def _grid(
    results: list[Result],
    labels: list[str],
    title: str,
    key: str,
    unit: str,
    panels: list[tuple[str, str]],
    series: Series,
) -> dict[str, Any]:
    """One panel per (series name, panel title); a trace per solve in each; legend grouped per solve. `key` names
    the figure (and its literature bands), `series` reads its curves from a result."""
    cols = 3 if len(panels) > 2 else len(panels)
    rows = (len(panels) + cols - 1) // cols
    layout = json.loads(_grid_layout_json(tuple(t for _, t in panels), cols, rows))
    data: list[dict[str, Any]] = []
    shapes: list[dict[str, Any]] = []
    hover = f"%{{x:.0f}} %%: %{{y:.3g}} {html.escape(unit)}<extra>%{{fullData.name}}</extra>"
    for i, (res, name, color) in enumerate(zip(results, labels, _colors(len(results)), strict=True)):
        curves = series(res)
        for p, (sub, _) in enumerate(panels):
            a = _axis(p)
            data.append(
                {
                    "type": "scatter",
                    "x": res.time_pct,
                    "y": curves[sub],
                    "xaxis": f"x{a}",
                    "yaxis": f"y{a}",
                    "mode": "lines",
                    "name": name,
                    "legendgroup": f"s{i}",
                    "showlegend": p == 0,
                    "line": {"color": color},
                    "hovertemplate": hover,
                }
            )
        shapes += _phase_shapes(res, color, len(panels))
    data = _bands(key, [s for s, _ in panels], data) + data
    for p in range(len(panels)):
        a = _axis(p)
        if p >= len(panels) - cols:
            layout[f"xaxis{a}"]["title"] = {"text": PCT_AXIS}
        if p % cols == 0:
            layout[f"yaxis{a}"]["title"] = {"text": unit}
    height = 290 * rows + 200
    layout.update(
        title={"text": f"{title}<br><sup>{_PHASE_NOTE}</sup>"},
        # the legend under the plots, across: the panels keep the width (tablets)
        legend={
            "title": {"text": "solve"},
            "orientation": "h",
            "x": 0,
            "xanchor": "left",
            "yanchor": "top",
            "y": -75 / (height - 200),
            "font": FONT,
        },
        font=FONT,
        height=height,
        shapes=shapes,
        margin=dict(GRID_MARGIN),
    )
    return {"data": data, "layout": layout}


def _nearest(values: list[float], at: float) -> int:
    return min(range(len(values)), key=lambda j: abs(values[j] - at))


@lru_cache(maxsize=1)
def _template_json() -> str:
    from plotly.io import templates

    return json.dumps(templates["plotly_white"].to_plotly_json())


def _template() -> dict[str, Any]:
    return _fast_axes(copy.deepcopy(json.loads(_template_json())))


def _com_path(results: list[Result], labels: list[str]) -> dict[str, Any]:
    data: list[dict[str, Any]] = []
    for res, name, color in zip(results, labels, _colors(len(results)), strict=True):
        com = res.com_m
        data.append(
            {
                "type": "scatter",
                "x": com.x,
                "y": com.y,
                "mode": "lines",
                "name": name,
                "line": {"color": color},
                "customdata": res.time_pct,
                "hovertemplate": "x %{x:.3f} m, y %{y:.3f} m at %{customdata:.0f} %<extra></extra>",
            }
        )
        pct = res.time_pct
        for key, event in _events(res.phases):
            text, at = PHASES[key][0], event.pct
            if at is None:
                continue
            k = _nearest(pct, float(at))
            data.append(
                {
                    "type": "scatter",
                    "x": [com.x[k]],
                    "y": [com.y[k]],
                    "mode": "markers",
                    "marker": {"color": color, "size": 9, "symbol": "diamond"},
                    "name": f"{name}: {text}",
                    "showlegend": False,
                    "hovertemplate": "%{fullData.name}<extra></extra>",
                }
            )
    layout = {
        "title": {"text": "Centre of mass path<br><sup>diamonds: phase events</sup>"},
        "xaxis": {"title": {"text": "x forward of the ankle (m)"}, "constrain": "domain"},
        "yaxis": {"title": {"text": "y up (m)"}, "scaleanchor": "x"},
        "template": _template(),
        "font": FONT,
        "height": 520,
        "legend": {"orientation": "h", "x": 0, "xanchor": "left", "yanchor": "top", "y": -0.2, "font": FONT},
        "margin": {"t": 90, "b": 120, "l": 60, "r": 20},
    }
    return {"data": data, "layout": layout}


def _cop(results: list[Result], labels: list[str]) -> dict[str, Any]:
    """The centre of pressure over the movement against the foot (heel to toe): the first result's foot (every
    result has one: the typed result requires it)."""
    heel, toe = results[0].foot.heel_x_m, results[0].foot.toe_x_m
    data: list[dict[str, Any]] = [
        {
            "type": "scatter",
            "x": [0, 100, 100, 0, 0],
            "y": [heel, heel, toe, toe, heel],
            "fill": "toself",
            "fillcolor": "rgba(46, 134, 193, 0.12)",
            "line": {"width": 1, "color": "rgba(46, 134, 193, 0.6)"},
            "mode": "lines",
            "hoveron": "fills",
            "hoverinfo": "text",
            "text": f"the foot: heel {heel:.3f} m to toe {toe:.3f} m forward of the ankle",
            "name": "the foot (heel to toe)",
        }
    ]
    for res, name, color in zip(results, labels, _colors(len(results)), strict=True):
        data.append(
            {
                "type": "scatter",
                "x": res.time_pct,
                "y": res.cop_x_m,
                "mode": "lines",
                "name": name,
                "line": {"color": color},
                "hovertemplate": "%{x:.0f} %: %{y:.3f} m<extra>%{fullData.name}</extra>",
            }
        )
    note = "shaded: the foot from heel to toe; gaps: under 1 N on the feet, no centre of pressure"
    layout = {
        "title": {"text": f"Centre of pressure (forward of the ankle)<br><sup>{note}</sup>"},
        "xaxis": {"title": {"text": PCT_AXIS}, "range": [0, 100]},
        "yaxis": {"title": {"text": "m forward of the ankle"}},
        "template": _template(),
        "font": FONT,
        "height": 460,
        "legend": {"orientation": "h", "x": 0, "xanchor": "left", "yanchor": "top", "y": -0.22, "font": FONT},
        "margin": {"t": 90, "b": 120, "l": 76, "r": 24},
    }
    return {"data": data, "layout": layout}


def compare_figures(results: list[Result]) -> dict[str, Any]:
    labels = [legend_label(r) for r in results]
    joint_panels = [(j, j) for j in results[0].joints]
    xy = [("x", "horizontal (x, forward +)"), ("y", "vertical (y, up +)")]
    figs = {
        "torque_Nm": _grid(
            results,
            labels,
            "Joint torques, both legs (extensor +, ankle plantarflexor +)",
            "torque_Nm",
            "N·m",
            joint_panels,
            lambda r: r.torque_Nm,
        ),
        "torque_Nm_per_kg": _grid(
            results,
            labels,
            "Joint torques per body mass, both legs (extensor +)",
            "torque_Nm_per_kg",
            "N·m/kg",
            joint_panels,
            lambda r: r.torque_Nm_per_kg,
        ),
        "angle_deg": _grid(
            results,
            labels,
            "Joint angles (flexion +, ankle dorsiflexion +)",
            "angle_deg",
            "deg",
            joint_panels,
            lambda r: r.angle_deg,
        ),
        "angular_velocity_deg_s": _grid(
            results,
            labels,
            "Joint angular velocities (flexion +)",
            "angular_velocity_deg_s",
            "deg/s",
            joint_panels,
            lambda r: r.angular_velocity_deg_s,
        ),
        "grf_N": _grid(results, labels, "Ground reaction force", "grf_N", "N", xy, lambda r: _xy(r.grf_N)),
        "grf_bw": _grid(
            results,
            labels,
            "Ground reaction force (body weights)",
            "grf_bw",
            "BW",
            xy,
            lambda r: _xy(r.grf_bw),
        ),
        "seat_force_N": _grid(
            results, labels, "Seat force", "seat_force_N", "N", xy, lambda r: _xy(r.seat_force_N)
        ),
        "com_m": _com_path(results, labels),
        "cop_x_m": _cop(results, labels),
    }
    return {"ids": [r.scenario_id for r in results], "labels": labels, "figures": figs}
