"""Plotly figures of a study's summary curves and of actuator requirements (torque-velocity points).

Labels are text, never HTML: every name and title we take from a client is escaped (app.figures' rule).
"""

from __future__ import annotations

import html
import json
from typing import Any

import plotly.graph_objects as go
from plotly.subplots import make_subplots

from app.figures import FONT, _band_trace, _colors
from app.literature import PEAK_EXTENSOR_PER_LEG, SEAT_OFF_PCT
from app.names import friendly
from solver.scenario import RANGES


def _esc(text: Any) -> str:
    return html.escape(str(text), quote=False).replace('"', "&#34;").replace("'", "&#39;")


def axis_title(field: str) -> str:
    """The friendly name with its unit (app/names.py); the API's field name is in the page's dropdown."""
    unit = RANGES[field][2] if field in RANGES else ""
    return f"{friendly(field)} ({unit})" if unit else friendly(field)


def _groups(summary: dict[str, Any]) -> list[tuple[str, list[dict[str, Any]]]]:
    """Curves along the first field: one group per value of the second field (or one group)."""
    fields = summary["fields"]
    pts = summary["points"]
    if len(fields) == 1:
        return [(fields[0], sorted(pts, key=lambda p: p["values"][fields[0]]))]
    second = fields[1]
    out: dict[float, list[dict[str, Any]]] = {}
    for p in pts:
        out.setdefault(p["values"][second], []).append(p)
    return [
        (f"{second} = {v:g}", sorted(g, key=lambda p: p["values"][fields[0]])) for v, g in sorted(out.items())
    ]


def _layout(fig: go.Figure, title: str, x_title: str, y_title: str, height: int = 420) -> None:
    fig.update_layout(
        title={"text": title},
        template="plotly_white",
        height=height,
        legend={"orientation": "h", "x": 0, "xanchor": "left", "yanchor": "top", "y": -0.22, "font": FONT},
        margin={"t": 70, "b": 110, "l": 60, "r": 20},
        font=FONT,
    )
    fig.update_xaxes(title_text=x_title)
    # from zero: an autoscaled 1.35-1.39 BW made a 3 % change look dramatic (issue 12)
    fig.update_yaxes(title_text=y_title, rangemode="tozero")


def _scalar(summary: dict[str, Any], key: str, title: str, unit: str) -> go.Figure:
    x_field = summary["fields"][0]
    fig = go.Figure()
    for (name, pts), color in zip(_groups(summary), _colors(len(_groups(summary))), strict=True):
        fig.add_trace(
            go.Scatter(
                x=[p["values"][x_field] for p in pts],
                y=[p[key] for p in pts],
                mode="lines+markers",
                name=_esc(name),
                line={"color": color},
                hovertemplate=f"%{{x:g}}: %{{y:.4g}} {_esc(unit)}<extra>%{{fullData.name}}</extra>",
            )
        )
    _layout(fig, title, axis_title(x_field), unit)
    xs = [p["values"][x_field] for p in summary["points"]]
    if key == "seat_off_pct" and xs:
        lo, hi, b = min(xs), max(xs), SEAT_OFF_PCT
        fig.add_trace(
            _band_trace(0, [lo, hi, hi, lo, lo], [b.low, b.low, b.high, b.high, b.low], b, b.text(), True)
        )
    fig.update_layout(showlegend=len(_groups(summary)) > 1 or key == "seat_off_pct")
    return fig


def _per_joint(summary: dict[str, Any], key: str, title: str, unit: str) -> go.Figure:
    x_field = summary["fields"][0]
    groups = _groups(summary)
    joints = list(summary["points"][0][key]) if summary["points"] else []
    fig = make_subplots(rows=2, cols=3, subplot_titles=joints, horizontal_spacing=0.07, vertical_spacing=0.14)
    for gi, ((name, pts), color) in enumerate(zip(groups, _colors(len(groups)), strict=True)):
        for k, j in enumerate(joints):
            fig.add_trace(
                go.Scatter(
                    x=[p["values"][x_field] for p in pts],
                    y=[p[key][j] for p in pts],
                    mode="lines+markers",
                    name=_esc(name),
                    legendgroup=f"g{gi}",
                    showlegend=k == 0,
                    line={"color": color},
                    hovertemplate=f"{j} %{{x:g}}: %{{y:.4g}} {_esc(unit)}<extra>%{{fullData.name}}</extra>",
                ),
                row=k // 3 + 1,
                col=k % 3 + 1,
            )
    xs = [p["values"][x_field] for p in summary["points"]]
    if key == "peak_torque_Nm_per_kg" and xs:
        lo, hi = min(xs), max(xs)
        for k, j in enumerate(joints):
            band = PEAK_EXTENSOR_PER_LEG.get(j)
            if band is not None:  # both legs in the model: the per-leg band doubled
                y0, y1 = 2 * band.low, 2 * band.high
                note = f"{band.text()}, drawn for both legs: {band.text(2).replace(' per leg', '')}"
                fig.add_trace(_band_trace(k, [lo, hi, hi, lo, lo], [y0, y0, y1, y1, y0], band, note, k == 1))
    _layout(fig, title, axis_title(x_field), unit, height=620)
    fig.update_xaxes(
        title_text=None, row=1
    )  # the lower row's titles do; the upper would hide the panel titles
    fig.update_layout(showlegend=len(groups) > 1)
    return fig


def study_figures(summary: dict[str, Any], label: str | None = None) -> dict[str, Any]:
    """Plotly JSON by name; x axis the first swept field, one curve per value of the second."""
    head = f"{_esc(label)}: " if label else ""
    figs = {
        "peak_torque_Nm": _per_joint(summary, "peak_torque_Nm", f"{head}Peak |joint torque|", "N·m"),
        "peak_torque_Nm_per_kg": _per_joint(
            summary, "peak_torque_Nm_per_kg", f"{head}Peak |joint torque| per body mass", "N·m/kg"
        ),
        "peak_grf": _scalar(summary, "peak_grf_bw", f"{head}Peak vertical ground reaction force", "BW"),
        "seat_off_pct": _scalar(summary, "seat_off_pct", f"{head}Seat-off", "% of movement"),
        "peak_trunk_flexion_deg": _scalar(
            summary, "peak_trunk_flexion_deg", f"{head}Peak trunk flexion", "deg"
        ),
    }
    return {name: json.loads(fig.to_json()) for name, fig in figs.items()}


def torque_velocity_figure(tables: list[dict[str, Any]], names: list[str], title: str) -> dict[str, Any]:
    """Torque against velocity (in the torque's sense) per joint; one trace per table; power > 0 in I and III."""
    joints = list(tables[0]["joints"]) if tables else []
    fig = make_subplots(rows=2, cols=3, subplot_titles=joints, horizontal_spacing=0.07, vertical_spacing=0.14)
    for i, (tab, name, color) in enumerate(zip(tables, names, _colors(len(tables)), strict=True)):
        for k, j in enumerate(joints):
            tv = tab["joints"][j]["torque_velocity"]
            fig.add_trace(
                go.Scatter(
                    x=tv["extension_velocity_rad_s"],
                    y=tv["torque_Nm"],
                    customdata=tv["power_W"],
                    mode="markers",
                    marker={"color": color, "size": 5},
                    name=_esc(name),
                    legendgroup=f"t{i}",
                    showlegend=k == 0,
                    hovertemplate=f"{j}: %{{x:.3g}} rad/s, %{{y:.4g}} N·m, %{{customdata:.4g}} W"
                    "<extra>%{fullData.name}</extra>",
                ),
                row=k // 3 + 1,
                col=k % 3 + 1,
            )
    _layout(
        fig,
        f"{_esc(title)}<br><sup>velocity in the torque's sense (extension +, ankle plantarflexion +): "
        "quadrants I and III are motoring (power > 0)</sup>",
        "rad/s",
        "N·m",
        height=640,
    )
    fig.update_layout(margin={"t": 100, "b": 110, "l": 60, "r": 20})
    return json.loads(fig.to_json())
