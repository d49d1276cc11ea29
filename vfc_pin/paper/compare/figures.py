"""The comparison's figures: the traced paths over the circle, the radial error and the lag over time.

Part of :mod:`vfc_pin.paper.compare`; matplotlib is imported when a figure is drawn.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .metrics import unwrapped_angle

if TYPE_CHECKING:
    from .study import Comparison

#: plot labels
LABELS = {
    "vfc_exact": "VFC exact (4)",
    "vfc_robust": "VFC robust (11)-(12)",
    "vfc_passive": "passive VFC (Li-Horowitz)",
    "computed_torque": "computed torque",
    "pid": "PID (same M̄, ξ)",
}


def _grid(ncols: int, nrows: int, w: float, h: float) -> tuple[Any, Any]:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w * ncols, h * nrows), layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False)


def paths_figure(comp: Comparison) -> Any:
    """One panel per condition: the traced paths of every controller over the circle (dashed)."""
    conds = list(comp.conditions)
    fig, axes = _grid(len(conds), 1, 3.6, 3.8)
    tr = comp.trajectory
    th = np.linspace(0.0, 2.0 * math.pi, 400)
    for ax, cond in zip(axes[0], conds, strict=True):
        ax.plot(tr.center[0] + tr.radius * np.cos(th), tr.center[1] + tr.radius * np.sin(th), "k--", lw=1)
        for r in comp.runs:
            if r.condition == cond:
                Y = r.result.task_position
                ax.plot(Y[:, 0], Y[:, 1], lw=1.1, label=LABELS[r.controller])
        y0 = tr.position(0.0)
        ax.plot(y0[0], y0[1], "ko", ms=4)
        half = 2.2 * tr.radius  # the circle's neighbourhood: paths that leave it are cut at the frame
        ax.set_xlim(tr.center[0] - half, tr.center[0] + half)
        ax.set_ylim(tr.center[1] - half, tr.center[1] + half)
        ax.set_aspect("equal")
        off = [
            LABELS[r.controller]
            for r in comp.runs
            if r.condition == cond and r.metrics["max_radial_mm"] > 1e3 * (half - tr.radius)
        ]
        if off:  # one name a line, boxed: inside the panel (on one line it ran past it)
            ax.text(
                0.03,
                0.03,
                "leave the frame:\n" + "\n".join(off),
                transform=ax.transAxes,
                fontsize=6,
                va="bottom",
                ha="left",
                bbox={"boxstyle": "round,pad=0.3", "fc": "white", "ec": "0.7", "alpha": 0.85},
                clip_on=True,
            )
        ax.set_title(cond)
        ax.set_xlabel("$y_1$ [m]")
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("$y_2$ [m]")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), len(conds) + 1), fontsize=8)
    return fig


def errors_figure(comp: Comparison) -> Any:
    """Per condition: the radial error ρ − r0 [mm] (top) and the time lag [s] (bottom) of every controller."""
    conds = list(comp.conditions)
    fig, axes = _grid(len(conds), 2, 3.6, 2.8)
    tr = comp.trajectory
    for j, cond in enumerate(conds):
        for r in comp.runs:
            if r.condition != cond:
                continue
            res = r.result
            d = res.task_position - tr.center
            rho = np.hypot(d[:, 0], d[:, 1])
            phi = unwrapped_angle(res, tr)
            lag = (tr.start_angle + tr.omega * res.t - phi) / tr.omega
            axes[0][j].plot(res.t, 1e3 * (rho - tr.radius), lw=1, label=LABELS[r.controller])
            axes[1][j].plot(res.t, lag, lw=1)
        axes[0][j].set_title(cond)
        axes[1][j].set_xlabel("t [s]")
        for a in (axes[0][j], axes[1][j]):
            a.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("radial error ρ − r0 [mm]")
    axes[1][0].set_ylabel("time lag [s]")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), len(conds) + 1), fontsize=8)
    return fig
