"""Matplotlib figures of the paper (Figs. 2–4) and of any run (matplotlib imported here only)."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import FloatArray
from ..exceptions import InputError, OptionalDependencyError
from ..result import SimulationResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..fields.base import TaskField

#: size of the written PNGs [inch] and resolution [dpi]: 960 x 720 pixels
FIGSIZE = (6.4, 4.8)
DPI = 150


def _plt() -> Any:
    try:
        # The backend is left as set (inline in Jupyter; headless falls back to Agg).
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - matplotlib is a dependency
        raise OptionalDependencyError("matplotlib", "dev", "figures") from exc
    return plt


def _legend_label(label: str, xi: float | None = None) -> str:
    """A legend entry with ξ and its unit: "xi=0.025" -> "ξ = 0.025 s"; "exact" -> "exact controller (4)"."""
    if xi is not None:
        return f"ξ = {xi:g} s"
    m = re.fullmatch(r"xi\s*=\s*([0-9.eE+-]+)\s*(s)?", label.strip())
    if m:
        return f"ξ = {float(m.group(1)):g} s"
    return "exact controller (4)" if label.strip() == "exact" else label


def _runs(runs: Sequence[Any]) -> list[tuple[str, SimulationResult]]:
    """(legend label, result) of each run: a SimulationResult or a paper run (label, xi, result)."""
    out = []
    for r in runs:
        if isinstance(r, SimulationResult):
            out.append((_legend_label(str(r.info.get("label", r.robot_name))), r))
        else:
            out.append((_legend_label(r.label, getattr(r, "xi", None)), r.result))
    if not out:
        raise InputError("runs must contain at least one result", "runs")
    return out


def _direction_arrows(ax: Any, field: TaskField, C: FloatArray, n: int = 4) -> list[Any]:
    """Arrowheads on the desired curve C along the field's direction of travel ν (tangential on the curve)."""
    span = float(np.ptp(C, axis=0).max()) or 1.0
    arrows = []
    for k in range(n):
        p = C[(k * (len(C) - 1)) // n]
        nu = field.velocity(p)
        speed = float(np.hypot(nu[0], nu[1]))
        if not np.isfinite(speed) or speed == 0.0:
            continue
        tip = p + 0.06 * span * nu / speed
        arrows.append(
            ax.annotate(
                "",
                xy=(tip[0], tip[1]),
                xytext=(p[0], p[1]),
                arrowprops={"arrowstyle": "-|>", "color": "0.15", "lw": 1.5, "mutation_scale": 16},
            )
        )
    return arrows


def contour_figure(result: SimulationResult, field: TaskField, title: str = "") -> Figure:
    """Fig. 2: the traced contour y(t) against the desired curve in the (y1, y2) plane.

    Lines: [0] desired curve, [1] traced contour, [2] start point marker. Arrowheads on the desired curve
    (annotations, not lines) point along the field ν(y), the direction of travel.
    """
    plt = _plt()
    from matplotlib.lines import Line2D

    if result.task_position.shape[1] != 2:
        raise InputError(
            f"result has a {result.task_position.shape[1]}-D task, expected a planar one", "result"
        )
    fig, ax = plt.subplots(figsize=FIGSIZE)
    extra = []
    if field.has_curve():
        C = field.curve_points(400)
        C = np.vstack([C, C[:1]])
        ax.plot(C[:, 0], C[:, 1], "--", color="0.3", lw=1.5, label="desired contour")
        if _direction_arrows(ax, field, C):
            extra.append(
                Line2D(
                    [],
                    [],
                    color="0.15",
                    marker=r"$\rightarrow$",
                    markersize=14,
                    ls="none",
                    label="direction of travel",
                )
            )
    Y = result.task_position
    ax.plot(Y[:, 0], Y[:, 1], color="tab:blue", lw=1.2, label="traced contour")
    ax.plot(Y[:1, 0], Y[:1, 1], "o", color="tab:red", label="start")
    ax.set_xlabel("$y_1$ [m]")
    ax.set_ylabel("$y_2$ [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + extra, loc="best")
    ax.set_title(title or "Traced contour (Fig. 2)")
    fig.tight_layout()
    return fig


def velocity_error_figure(
    runs: Sequence[Any],
    joint: int,
    title: str = "",
    *,
    transient: float | None = None,
    reference: Any = None,
) -> Figure:
    """Figs. 3–4: the velocity-field error of one joint (0-based) over time, one line per run.

    Args:
        runs: SimulationResults or paper runs (with ``label``, ``xi``, ``result``); the legend says ξ in s.
        joint: the joint, 0-based.
        title: the axes' title (default "Velocity field error, link i").
        transient: [s] shade [0, transient], the samples the residual metrics leave out.
        reference: a run drawn as a black dashed reference curve, e.g. the exact controller (4) of Remark 8.

    Lines: one per run in order, then the reference's (if any).
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=FIGSIZE, layout="constrained")
    items = _runs(runs)
    ref = _runs([reference])[0] if reference is not None else None
    for _, res in items + ([ref] if ref else []):
        if not 0 <= joint < res.nv:
            raise InputError(f"joint must be in [0, {res.nv}), got {joint}", "joint")
    if transient is not None:
        t_end = float(max(res.t[-1] for _, res in items))
        ax.axvspan(
            0.0,
            min(float(transient), t_end),
            color="0.88",
            zorder=0,
            label=f"transient (first {float(transient):g} s, not in the table)",
        )
    for label, res in items:
        ax.plot(res.t, res.velocity_error[:, joint], lw=0.9, label=label)
    if ref is not None:
        label, res = ref
        ax.plot(res.t, res.velocity_error[:, joint], "--", color="k", lw=1.0, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(rf"$\vartheta_{joint + 1}(q) - \dot q_{joint + 1}$ [rad/s]")
    ax.grid(True, alpha=0.3)
    # below the axes, where no data is: inside, "best" covered the peaks where a joint sticks
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, fontsize=8, frameon=False)
    ax.set_title(title or f"Velocity field error, link {joint + 1}")
    return fig


def save(fig: Figure, path: Path) -> Path:
    """Write a PNG of FIGSIZE at DPI and close the figure."""
    plt = _plt()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def paper_figures(
    runs: Sequence[Any], circle: TaskField, out: Path, transient: float = 10.0, reference: Any = None
) -> dict[str, Path]:
    """fig2_contour.png (first run), fig3/fig4 velocity errors of links 1/2 (all runs).

    Figs. 3–4 shade the first ``transient`` seconds [s] (left out of the table) and draw ``reference``
    (the exact controller's run, if given) as a dashed reference curve.
    """
    items = _runs(runs)
    label0, res0 = items[0]
    kw = {"transient": transient, "reference": reference}
    files = {
        "fig2_contour.png": save(
            contour_figure(res0, circle, f"Traced contour, {label0} (Fig. 2)"), out / "fig2_contour.png"
        ),
        "fig3_velocity_error_link1.png": save(
            velocity_error_figure(runs, 0, "Velocity field error, link 1 (Fig. 3)", **kw),
            out / "fig3_velocity_error_link1.png",
        ),
        "fig4_velocity_error_link2.png": save(
            velocity_error_figure(runs, 1, "Velocity field error, link 2 (Fig. 4)", **kw),
            out / "fig4_velocity_error_link2.png",
        ),
    }
    return files
