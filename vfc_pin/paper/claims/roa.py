"""The region of attraction over q(0) for several ξ and torque limits, beside the exact controller's Ω.

Part of :mod:`vfc_pin.paper.claims` (Remark 10, Secs. V-C and V-D).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..._checks import positive_scalar
from ...control import InverseDynamicsVFC
from ...exceptions import InputError
from ...result import SimulationResult
from ...robot import paper_arm
from ..setup import KR, SAMPLE_TIME, circle, joint_field, robust_controller, simulate_paper
from ..studies._shared import StudyResult, sweep_table, with_flag, write_files
from ..studies.initial import _cell_centres

#: the three ξ of the region-of-attraction map [s]: the paper's smallest and largest, and one beyond
ROA_XIS = (0.025, 0.08, 0.2)
#: the two torque limits of the map [N m]: the paper's, and tight ones (the shoulder barely above gravity)
ROA_LIMITS = {"paper": (200.0, 15.0), "tight": (45.0, 4.0)}
#: a run is captured if, over its last ROA_SETTLE seconds, the tip stays this close to the circle [m]
ROA_BAND, ROA_SETTLE = 0.04, 2.0
#: the length of a run [s]: the slowest approach of the q(0) study (ξ = 25 ms) takes 14 s
ROA_DURATION = 20.0


def roa_run(
    q1_deg: float,
    q2_deg: float,
    xi: float | None,
    limits: str = "paper",
    band: float = ROA_BAND,
    duration: float = ROA_DURATION,
) -> dict[str, Any]:
    """One cell of the map: the paper's plant from q(0) = (q1, q2) [deg] at rest; whether it is captured.

    The controller is the robust VFC with this ξ [s] (None: the exact VFC
    (4), whose region is Ω), both with the torque limits ``limits`` (a key of
    :data:`ROA_LIMITS`) on the plant and in the controller. The run lasts
    ``duration`` [s]; it is *captured* if it does not diverge and the tip
    stays within ``band`` [m] of the circle over its last 2 s: the residual
    set B of Proposition 1, the same for every ξ. (A finite run cannot tell
    "not attracted" from "not yet": 20 s is 1.4 times the slowest approach
    of :func:`~vfc_pin.paper.studies.initial_study`.)

    Returns:
        ``captured``, ``final_distance`` [m], ``max_late_distance`` [m] (over the last 2 s), ``diverged``.
    """
    if limits not in ROA_LIMITS:
        raise InputError(f"limits must be one of {', '.join(ROA_LIMITS)}, got {limits!r}", "limits")
    arm = paper_arm()
    lim = np.asarray(ROA_LIMITS[limits], dtype=float)
    q = np.deg2rad([q1_deg, q2_deg])
    T = positive_scalar(duration, "duration", "s")
    if xi is None:
        ctrl: Any = InverseDynamicsVFC(
            joint_field(arm), arm, Kr=KR, sample_time=SAMPLE_TIME, torque_limits=lim, friction=True
        )
    else:
        ctrl = robust_controller(arm, float(xi), torque_limits=lim)
    return capture(simulate_paper(arm, ctrl, q, duration=T, torque_limits=lim), T, band)


def capture(r: SimulationResult, duration: float, band: float) -> dict[str, Any]:
    """Whether a run of ``duration`` [s] is captured: not diverged, and within ``band`` [m] over its last 2 s.

    Returns:
        ``captured``, ``final_distance`` [m], ``max_late_distance`` [m] (over the last 2 s), ``diverged``.
    """
    last = r.distance[r.t >= r.t[-1] - ROA_SETTLE]
    captured = (not r.diverged) and r.t[-1] >= duration - 1e-9 and bool(np.all(last <= band))
    return {
        "captured": captured,
        "final_distance": float(r.distance[-1]),
        "max_late_distance": float(np.max(last)),
        "diverged": bool(r.diverged),
    }


def roa_study(
    n: int = 6,
    *,
    xis: Sequence[float] = ROA_XIS,
    limits: Sequence[str] = tuple(ROA_LIMITS),
    q1_range: tuple[float, float] = (-180.0, 180.0),
    q2_range: tuple[float, float] = (-180.0, 180.0),
    band: float = ROA_BAND,
    duration: float = ROA_DURATION,
    exact: bool = True,
    executor: Any = None,
    max_workers: int | None = None,
    progress: bool | None = None,
    out: str | Path | None = None,
    figure: bool = True,
) -> StudyResult:
    """The region of attraction on an ``n`` x ``n`` grid of q(0), per ξ and torque limit (:func:`roa_run`).

    The grid is the cell centres of ``q1_range`` x ``q2_range`` [deg]; cells
    where the field is undefined are skipped as in
    :func:`~vfc_pin.paper.studies.initial_study` (tip within 5 cm of the
    centre, or |sin q2| < 0.1). Every ξ and, with ``exact``, the exact
    controller (``xi`` NaN in the table) run on the same cells, for
    ``duration`` [s] each.

    Returns:
        StudyResult ``"roa"``: the table (``q1_deg``, ``q2_deg``, ``xi``,
        ``limits``, ``captured``, ...) and ``info``: ``captured`` (for each
        limit, the count of captured cells per ξ, key ``"exact"`` for Ω),
        ``not_nested`` (for each limit and pair of consecutive ξ, the cells
        captured at the larger ξ but not at the smaller one: the count can
        grow while the set is not a superset), ``cells`` (the cells run).
    """
    arm = paper_arm()
    centre = np.asarray(circle().center, dtype=float)
    cells = []
    for q1 in _cell_centres(*q1_range, int(n)):
        for q2 in _cell_centres(*q2_range, int(n)):
            y = arm.task_position(np.deg2rad([q1, q2]))
            if np.linalg.norm(y - centre) >= 0.05 and abs(math.sin(math.radians(q2))) >= 0.1:
                cells.append((q1, q2))
    if not cells:
        raise InputError("every configuration of the grid was skipped", "n")
    for lim in limits:
        if lim not in ROA_LIMITS:
            raise InputError(f"limits must be among {', '.join(ROA_LIMITS)}, got {lim!r}", "limits")
    xs: list[float | None] = [float(x) for x in xis] + ([None] if exact else [])
    points = [
        {"q1_deg": a, "q2_deg": b, "xi": x, "limits": lim} for lim in limits for x in xs for a, b in cells
    ]
    run = functools.partial(roa_run, band=float(band), duration=float(duration))
    table = with_flag(
        sweep_table(run, points, executor, max_workers=max_workers, progress=progress, seed=None), "captured"
    )
    table["xi"] = table["xi"].astype(float)  # None -> NaN: the exact controller
    counts: dict[str, dict[str, int]] = {}
    nested: dict[str, dict[str, list[list[float]]]] = {}
    order = sorted(float(x) for x in xis)
    for lim in limits:
        t = table[table["limits"] == lim]
        c = {f"{x:g}": int(t[np.isclose(t["xi"], x)]["captured"].sum()) for x in map(float, xis)}
        if exact:
            c["exact"] = int(t[t["xi"].isna()]["captured"].sum())
        counts[lim] = c
        sets = {
            x: {
                (a, b)
                for a, b, k in zip(
                    *(t[np.isclose(t["xi"], x)][col] for col in ("q1_deg", "q2_deg", "captured")), strict=True
                )
                if k
            }
            for x in order
        }
        nested[lim] = {
            f"{big:g} not in {small:g}": [list(cell) for cell in sorted(sets[big] - sets[small])]
            for small, big in zip(order, order[1:], strict=False)
        }
    info: dict[str, Any] = {
        "grid": [int(n), int(n)],
        "cells": len(cells),
        "xis": [float(x) for x in xis],
        "limits": {k: list(ROA_LIMITS[k]) for k in limits},
        "band": float(band),
        "duration": float(duration),
        "captured": counts,
        "not_nested": nested,
        "errors": int((table["error"].astype(str) != "").sum()),
    }

    def draw(png: Path) -> None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(3.0 * len(xs), 2.9 * len(limits)), layout="constrained")
        axes = fig.subplots(len(limits), len(xs), squeeze=False)
        for i, lim in enumerate(limits):
            for j, x in enumerate(xs):
                ax = axes[i][j]
                t = table[
                    (table["limits"] == lim)
                    & (table["xi"].isna() if x is None else np.isclose(table["xi"], x))
                ]
                cap = t["captured"].to_numpy(bool)
                ax.plot(t["q1_deg"][cap], t["q2_deg"][cap], "s", color="C2", ms=6, label="captured")
                ax.plot(t["q1_deg"][~cap], t["q2_deg"][~cap], "x", color="C3", ms=6, label="not captured")
                name = "exact (Ω)" if x is None else f"ξ = {1e3 * x:g} ms"
                ax.set_title(f"{lim} limits, {name}: {int(cap.sum())}/{len(t)}", fontsize=9)
                ax.set_xlim(*q1_range)
                ax.set_ylim(*q2_range)
                ax.set_xlabel("q1(0) [deg]")
                ax.set_ylabel("q2(0) [deg]")
        axes[0][0].legend(fontsize=7, loc="lower left")
        fig.savefig(png, dpi=100)

    paths = write_files("roa", table, info, out, draw, figure)
    return StudyResult("roa", table, info, paths)
