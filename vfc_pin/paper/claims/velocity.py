"""The region of attraction over initial *velocity* errors e_r(0) for several ξ (Proposition 1 in (q, e_r)).

Part of :mod:`vfc_pin.paper.claims`. Proposition 1 and Remark 10 are stated
for initial conditions in (q, e_r): the map of :mod:`.roa` starts every run at
rest, so it only samples e_r(0) = ϑ(q(0)). This study fixes q(0) at the
paper's (45°, 90°) and throws the arm with an initial velocity error of a
given size in several directions.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..._checks import integer, positive_scalar, real
from ...exceptions import InputError
from ...robot import paper_arm
from ...sweep import save_table
from ..setup import Q0_DEG, joint_field, robust_controller, simulate_paper
from ..studies._shared import StudyResult, new_figure, sweep_table, values, with_flag, write_files
from .roa import ROA_BAND, ROA_LIMITS, ROA_XIS, capture

#: the sizes |e_r(0)| of the initial joint-velocity error [rad/s]
VELOCITY_SPEEDS = (0.0, 2.0, 5.0, 10.0, 20.0)
#: directions of e_r(0) in the (q̇1, q̇2) plane, evenly spread over the circle
VELOCITY_DIRECTIONS = 8
#: the length of a run [s], as the map over q(0) (:data:`~vfc_pin.paper.claims.ROA_DURATION`): a
#: shorter run cannot tell "not attracted" from "not yet" (8 s runs at ξ = 25 ms capture 1 in 4 throws
#: of 20 rad/s, 20 s runs all of them)
VELOCITY_DURATION = 20.0


def velocity_run(
    xi: float,
    speed: float,
    angle: float,
    limits: str = "paper",
    band: float = ROA_BAND,
    duration: float = VELOCITY_DURATION,
) -> dict[str, Any]:
    """One run: the paper's plant from q(0) = (45°, 90°) with e_r(0) = ``speed`` (cos a, sin a) [rad/s].

    The initial velocity is q̇(0) = ϑ(q(0)) − e_r(0), so ``speed`` is the
    size |e_r(0)| of the initial joint-velocity error [rad/s] and ``angle``
    a [rad] its direction. The controller is the robust VFC with this ξ [s]
    and the torque limits ``limits`` (a key of :data:`~vfc_pin.paper.claims.ROA_LIMITS`),
    which the plant has too. *Captured* as in :func:`~vfc_pin.paper.claims.roa_run`:
    the run does not diverge and the tip stays within ``band`` [m] of the
    circle over its last 2 s.

    Returns:
        ``captured``, ``final_distance`` [m], ``max_late_distance`` [m], ``diverged``.
    """
    if limits not in ROA_LIMITS:
        raise InputError(f"limits must be one of {', '.join(ROA_LIMITS)}, got {limits!r}", "limits")
    s = positive_scalar(speed, "speed", "rad/s", allow_zero=True)
    a = real(angle, "angle", "rad")
    T = positive_scalar(duration, "duration", "s")
    arm = paper_arm()
    lim = np.asarray(ROA_LIMITS[limits], dtype=float)
    q0 = np.deg2rad(Q0_DEG)
    v0 = joint_field(arm).velocity(q0) - s * np.array([math.cos(a), math.sin(a)])
    ctrl = robust_controller(arm, float(xi), torque_limits=lim)
    return capture(simulate_paper(arm, ctrl, q0, v0=v0, duration=T, torque_limits=lim), T, band)


def write_with_summary(
    result: StudyResult, summary: Any, out: str | Path | None, draw: Any, figure: bool
) -> None:
    """Write a study's CSV, JSON and PNG, and before them its summary table as ``<name>.csv``."""
    paths = write_files(result.name, result.table, result.info, out, draw, figure)
    if out is not None:
        paths = save_table(summary, Path(out) / result.name) + paths
    result.paths = paths


def velocity_roa_study(
    speeds: Sequence[float] = VELOCITY_SPEEDS,
    *,
    xis: Sequence[float] = ROA_XIS,
    directions: int = VELOCITY_DIRECTIONS,
    limits: str = "paper",
    band: float = ROA_BAND,
    duration: float = VELOCITY_DURATION,
    executor: Any = None,
    max_workers: int | None = None,
    progress: bool | None = None,
    out: str | Path | None = None,
    figure: bool = True,
) -> StudyResult:
    """The fraction of initial velocity errors captured, per ξ and size |e_r(0)| (:func:`velocity_run`).

    Each size in ``speeds`` [rad/s] is run in ``directions`` directions
    a_j = 2πj/directions, for each ξ in ``xis`` [s].

    Returns:
        StudyResult ``"roa_velocity"``: the table of every run (``xi``,
        ``speed``, ``angle``, ``captured``, ...) and ``info["captured_fraction"]``:
        the summary rows (``xi``, ``speed``, ``captured_fraction``), also
        written as ``roa_velocity.csv`` beside the per-run ``roa_velocity_study.csv``.
    """
    sp = values(speeds, "speeds", "rad/s", strict=False)
    xs = values(xis, "xis", "s")
    nd = integer(directions, "directions", 1)
    angles = [2.0 * math.pi * j / nd for j in range(nd)]
    points = [
        {"xi": x, "speed": s, "angle": a} for x in xs for s in sp for a in (angles if s > 0 else angles[:1])
    ]
    run = functools.partial(velocity_run, limits=limits, band=float(band), duration=float(duration))
    table = with_flag(
        sweep_table(run, points, executor, max_workers=max_workers, progress=progress, seed=None), "captured"
    )
    summary = (
        table.groupby(["xi", "speed"], sort=True)["captured"].mean().rename("captured_fraction").reset_index()
    )
    info: dict[str, Any] = {
        "q0_deg": list(Q0_DEG),
        "limits": list(ROA_LIMITS[limits]),
        "directions": nd,
        "band": float(band),
        "duration": float(duration),
        "captured_fraction": summary.to_dict("records"),
        "errors": int((table["error"].astype(str) != "").sum()),
    }

    def draw(png: Path) -> None:
        fig, (ax,) = new_figure(1, 6.0, 4.2)
        for x in xs:
            t = summary[np.isclose(summary["xi"], x)]
            ax.plot(t["speed"], t["captured_fraction"], "o-", label=f"ξ = {1e3 * x:g} ms")
        ax.set_xlabel("initial joint-speed error |e_r(0)| [rad/s]")
        ax.set_ylabel("captured fraction")
        ax.set_ylim(-0.05, 1.05)
        ax.set_title(f"Region of attraction over e_r(0), q(0) = ({Q0_DEG[0]:g}°, {Q0_DEG[1]:g}°)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.savefig(png, dpi=110)

    result = StudyResult("roa_velocity", table, info)
    write_with_summary(result, summary, out, draw, figure)
    return result
