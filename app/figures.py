"""Comparison figures (Plotly JSON) overlaying several finished solves; x axis = % of the movement.

Labels are text, never HTML: every trace name is html.escape()d.
"""

from __future__ import annotations

import html
import json
from typing import Any

import plotly.graph_objects as go
from plotly.colors import qualitative
from plotly.subplots import make_subplots

PHASES = {
    "seat_off": ("seat-off", "dot"),
    "max_dorsiflexion": ("max dorsiflexion", "dash"),
    "end_of_extension": ("end of extension", "dashdot"),
}
_PHASE_NOTE = "phase events: dotted = seat-off, dashed = max dorsiflexion, dash-dot = end of extension"
PCT_AXIS = "% of movement"


def legend_label(result: dict[str, Any]) -> str:
    """The label HTML-escaped; quotes as numeric references, the only form Plotly decodes back to the character."""
    label = result.get("label") or f"{result['scenario_id'][:8]}"
    return html.escape(str(label), quote=False).replace('"', "&#34;").replace("'", "&#39;")


def _colors(n: int) -> list[str]:
    palette = qualitative.Plotly
    return [palette[i % len(palette)] for i in range(n)]


def _mark_phases(fig: go.Figure, result: dict[str, Any], color: str, rows: int, cols: int) -> None:
    for key, (_, dash) in PHASES.items():
        pct = result["phases"][key]["pct"]
        if pct is None:
            continue
        for r in range(1, rows + 1):
            for c in range(1, cols + 1):
                fig.add_vline(
                    x=pct, line_dash=dash, line_color=color, line_width=1, opacity=0.6, row=r, col=c
                )


def _grid(
    results: list[dict[str, Any]],
    labels: list[str],
    title: str,
    key: str,
    unit: str,
    panels: list[tuple[str, str]],
) -> go.Figure:
    """One panel per (sub-key, panel title); a trace per solve in each; legend grouped per solve."""
    cols = 3 if len(panels) > 2 else len(panels)
    rows = (len(panels) + cols - 1) // cols
    fig = make_subplots(
        rows=rows,
        cols=cols,
        subplot_titles=[t for _, t in panels],
        shared_xaxes=True,
        vertical_spacing=0.1,
        horizontal_spacing=0.07,
    )
    for i, (res, name, color) in enumerate(zip(results, labels, _colors(len(results)), strict=True)):
        for p, (sub, _) in enumerate(panels):
            r, c = p // cols + 1, p % cols + 1
            fig.add_trace(
                go.Scatter(
                    x=res["time_pct"],
                    y=res[key][sub],
                    mode="lines",
                    name=name,
                    legendgroup=f"s{i}",
                    showlegend=p == 0,
                    line={"color": color},
                    hovertemplate=f"%{{x:.0f}} %%: %{{y:.3g}} {html.escape(unit)}<extra>%{{fullData.name}}</extra>",
                ),
                row=r,
                col=c,
            )
        _mark_phases(fig, res, color, rows, cols)
    fig.update_xaxes(title_text=PCT_AXIS, row=rows)
    fig.update_yaxes(title_text=unit, col=1)
    height = 290 * rows + 200
    fig.update_layout(
        title={"text": f"{title}<br><sup>{_PHASE_NOTE}</sup>"},
        # the legend under the plots, across: the panels keep the width (tablets)
        legend={
            "title": {"text": "solve"},
            "orientation": "h",
            "x": 0,
            "xanchor": "left",
            "yanchor": "top",
            "y": -75 / (height - 200),
        },
        template="plotly_white",
        height=height,
        margin={"t": 100, "b": 110, "l": 60, "r": 20},
    )
    return fig


def _nearest(values: list[float], at: float) -> int:
    return min(range(len(values)), key=lambda j: abs(values[j] - at))


def _com_path(results: list[dict[str, Any]], labels: list[str]) -> go.Figure:
    fig = go.Figure()
    for res, name, color in zip(results, labels, _colors(len(results)), strict=True):
        fig.add_trace(
            go.Scatter(
                x=res["com_m"]["x"],
                y=res["com_m"]["y"],
                mode="lines",
                name=name,
                line={"color": color},
                customdata=res["time_pct"],
                hovertemplate="x %{x:.3f} m, y %{y:.3f} m at %{customdata:.0f} %<extra></extra>",
            )
        )
        pct = res["time_pct"]
        for key, (text, _) in PHASES.items():
            at = res["phases"][key]["pct"]
            if at is None:
                continue
            k = _nearest(pct, float(at))
            fig.add_trace(
                go.Scatter(
                    x=[res["com_m"]["x"][k]],
                    y=[res["com_m"]["y"][k]],
                    mode="markers",
                    marker={"color": color, "size": 9, "symbol": "diamond"},
                    name=f"{name}: {text}",
                    showlegend=False,
                    hovertemplate="%{fullData.name}<extra></extra>",
                )
            )
    fig.update_layout(
        title={"text": "Centre of mass path<br><sup>diamonds: phase events</sup>"},
        xaxis_title="x forward (m)",
        yaxis_title="y up (m)",
        template="plotly_white",
        xaxis={"constrain": "domain"},
        yaxis={"scaleanchor": "x"},
        height=520,
        legend={"orientation": "h", "x": 0, "xanchor": "left", "yanchor": "top", "y": -0.2},
        margin={"t": 90, "b": 120, "l": 60, "r": 20},
    )
    return fig


def compare_figures(results: list[dict[str, Any]]) -> dict[str, Any]:
    labels = [legend_label(r) for r in results]
    joints = results[0]["joints"]
    joint_panels = [(j, j) for j in joints]
    xy = [("x", "horizontal (x)"), ("y", "vertical (y)")]
    figs = {
        "torque_Nm": _grid(results, labels, "Joint torques", "torque_Nm", "N·m", joint_panels),
        "torque_Nm_per_kg": _grid(
            results, labels, "Joint torques per body mass", "torque_Nm_per_kg", "N·m/kg", joint_panels
        ),
        "angle_deg": _grid(
            results,
            labels,
            "Joint angles (flexion +, ankle dorsiflexion +)",
            "angle_deg",
            "deg",
            joint_panels,
        ),
        "angular_velocity_deg_s": _grid(
            results, labels, "Joint angular velocities", "angular_velocity_deg_s", "deg/s", joint_panels
        ),
        "grf_N": _grid(results, labels, "Ground reaction force", "grf_N", "N", xy),
        "grf_bw": _grid(results, labels, "Ground reaction force (body weights)", "grf_bw", "BW", xy),
        "seat_force_N": _grid(results, labels, "Seat force", "seat_force_N", "N", xy),
        "com_m": _com_path(results, labels),
    }
    return {
        "ids": [r["scenario_id"] for r in results],
        "labels": labels,
        "figures": {name: json.loads(fig.to_json()) for name, fig in figs.items()},
    }
