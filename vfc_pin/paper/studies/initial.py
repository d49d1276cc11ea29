"""The q(0) study (``vfc-pin sweep initial``): whether and how fast the arm reaches the circle from q(0)."""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..._checks import integer, positive_scalar
from ...exceptions import InputError
from ...robot import paper_arm
from ...sweep._grid import POINT_BYTES, check_points
from ..setup import DURATION, Q0_DEG, XIS, paper_run
from ..setup import circle as paper_circle
from ._shared import (
    StudyResult,
    collects_warnings,
    finite_or_none,
    new_figure,
    study_times,
    sweep_table,
    values,
    warn_unreached,
    write_files,
)


def _cell_centres(lo: float, hi: float, n: int) -> list[float]:
    step = (hi - lo) / n
    return [round(lo + (i + 0.5) * step, 9) for i in range(n)]


@collects_warnings
def initial_study(
    n: int = 12,
    *,
    q1_range: tuple[float, float] = (-180.0, 180.0),
    q2_range: tuple[float, float] = (-180.0, 180.0),
    xi: float = XIS[0],
    duration: float = DURATION,
    transient: float | None = None,
    skip_radius: float = 0.05,
    min_sin_q2: float = 0.1,
    executor: Any = None,
    max_workers: int | None = None,
    progress: bool | None = None,
    out: str | Path | None = None,
    figure: bool = True,
) -> StudyResult:
    """A map over q(0) of whether and how fast the arm reaches the circle.

    q(0) ranges over an ``n`` x ``n`` grid of cell centres of ``q1_range`` x
    ``q2_range`` [deg], q̇(0) = 0. Configurations where the field is not
    defined are skipped (rows with ``skipped`` True, not run): the tip within
    ``skip_radius`` [m] of the circle's centre (∇f = 0 there) or the arm
    nearly stretched or folded (|sin q2| < ``min_sin_q2``, J singular).

    Args:
        n: grid points per joint.
        q1_range: (min, max) of q1(0) [deg].
        q2_range: (min, max) of q2(0) [deg].
        xi: observer time constant ξ [s].
        duration: simulated time per run [s].
        transient: [s] left out of the residual metrics, shorter than
            ``duration`` (default: 10 s, or half the run if that is shorter).
        skip_radius: [m], see above.
        min_sin_q2: see above.
        executor: as for :func:`vfc_pin.sweep`.
        max_workers: processes of the local pool.
        progress: progress bar.
        out: folder for ``initial_study.csv``, ``.png``, ``.json``.
        figure: draw the PNG.

    Returns:
        StudyResult: the table (``q1_deg``, ``q2_deg``, the metrics,
        ``time_to_reach`` NaN when not reached, ``reached``, ``skipped``,
        ``y1_0``, ``y2_0``: the initial tip [m]) and ``info`` (counts and the
        slowest reach).
    """
    import pandas as pd

    n = integer(n, "n", 1, " (grid points per joint)")
    check_points(
        n * n,
        "n",
        f"n = {n} ({n} x {n} = {n * n:.4g} points)",
        lambda budget: f"n = {math.isqrt(budget // POINT_BYTES)} fits",
    )
    r1, r2 = values(q1_range, "q1_range", "deg", None), values(q2_range, "q2_range", "deg", None)
    for r, nm in ((r1, "q1_range"), (r2, "q2_range")):
        if len(r) != 2 or not r[0] < r[1]:
            raise InputError(f"{nm} must be (min, max) with min < max [deg], got {r!r}", nm)
    xi = positive_scalar(xi, "xi", "s")
    duration, transient = study_times(duration, transient)
    arm = paper_arm()
    circle = paper_circle()
    centre = np.asarray(circle.center, dtype=float)
    points, skipped = [], []
    for q1 in _cell_centres(r1[0], r1[1], n):
        for q2 in _cell_centres(r2[0], r2[1], n):
            y = arm.task_position(np.deg2rad([q1, q2]))
            rec = {"q1_deg": q1, "q2_deg": q2}
            if np.linalg.norm(y - centre) < skip_radius or abs(math.sin(math.radians(q2))) < min_sin_q2:
                skipped.append(rec)
            else:
                points.append(rec)
    if not points:
        raise InputError("every configuration of the grid was skipped", "n")
    run = functools.partial(paper_run, xi=float(xi), duration=float(duration))
    table = sweep_table(
        run, points, executor, max_workers=max_workers, transient=transient, progress=progress
    )
    warn_unreached(table, duration)
    table["skipped"] = False
    if skipped:
        sk = pd.DataFrame(skipped)
        sk["skipped"] = True
        sk["ok"] = False
        sk["diverged"] = False
        sk["error"] = ""
        table = pd.concat([table, sk], ignore_index=True)
    table = table.sort_values(["q1_deg", "q2_deg"], kind="stable").reset_index(drop=True)
    table["diverged"] = table["diverged"].astype(bool)
    table["ok"] = table["ok"].astype(bool)
    ys = np.array(
        [arm.task_position(np.deg2rad([a, b])) for a, b in zip(table.q1_deg, table.q2_deg, strict=True)]
    )
    table["y1_0"], table["y2_0"] = ys[:, 0], ys[:, 1]
    ttr = table["time_to_reach"].astype(float)
    table["reached"] = table["ok"] & np.isfinite(ttr)
    ran = table[~table["skipped"]]
    info: dict[str, Any] = {
        "xi": float(xi),
        "duration": float(duration),
        "grid": [int(n), int(n)],
        "runs": int(len(ran)),
        "skipped": int(table["skipped"].sum()),
        "reached": int(ran["reached"].sum()),
        "not_reached": int((~ran["reached"] & ran["ok"]).sum()),
        "diverged": int(ran["diverged"].sum()),
        "errors": int((ran["error"].astype(str) != "").sum()),
        "max_time_to_reach": finite_or_none(np.nanmax(ran["time_to_reach"].astype(float).to_numpy()))
        if ran["reached"].any()
        else None,
        "median_time_to_reach": finite_or_none(np.nanmedian(ran["time_to_reach"].astype(float).to_numpy()))
        if ran["reached"].any()
        else None,
    }

    def draw(png: Path) -> None:
        fig, (a0, a1) = new_figure(2, 5.4, 4.6)
        q1s = np.array(sorted(table.q1_deg.unique()))
        q2s = np.array(sorted(table.q2_deg.unique()))
        Z = np.full((len(q2s), len(q1s)), np.nan)
        for _, r in table.iterrows():
            if r["reached"]:
                Z[np.searchsorted(q2s, r["q2_deg"]), np.searchsorted(q1s, r["q1_deg"])] = r["time_to_reach"]
        d1 = (q1_range[1] - q1_range[0]) / n
        d2 = (q2_range[1] - q2_range[0]) / n
        e1 = np.concatenate([q1s - d1 / 2, [q1s[-1] + d1 / 2]])
        e2 = np.concatenate([q2s - d2 / 2, [q2s[-1] + d2 / 2]])
        a0.set_facecolor("0.85")
        m = a0.pcolormesh(e1, e2, np.ma.masked_invalid(Z), cmap="viridis", shading="flat")
        fig.colorbar(m, ax=a0, label="time to reach the circle [s]")
        masks = (
            (table["skipped"], "+", "0.4", "skipped (singular / centre)"),
            (~table["skipped"] & table["ok"] & ~table["reached"], "o", "r", f"not reached in {duration:g} s"),
            (table["diverged"] | (table["error"].astype(str) != ""), "x", "k", "diverged / error"),
        )
        for mask, mk, col, lab in masks:
            sel = table[mask.to_numpy(bool)]
            if len(sel):
                a0.plot(sel.q1_deg, sel.q2_deg, mk, color=col, ms=5, mfc="none", label=lab)
                a1.plot(sel.y1_0, sel.y2_0, mk, color=col, ms=5, mfc="none", label=lab)
        p0 = Q0_DEG
        a0.plot(*p0, "*", color="w", mec="k", ms=11, label="paper's q(0)")
        a0.set_xlabel("q1(0) [deg]")
        a0.set_ylabel("q2(0) [deg]")
        a0.set_title(f"Reaching the circle from q(0) (ξ = {xi * 1e3:g} ms)")
        a0.legend(fontsize=7, loc="lower left")
        rc = table[table["reached"]]
        sc = a1.scatter(
            rc.y1_0,
            rc.y2_0,
            c=rc.time_to_reach,
            cmap="viridis",
            s=22,
            vmin=m.get_clim()[0],
            vmax=m.get_clim()[1],
        )
        del sc
        th = np.linspace(0, 2 * np.pi, 200)
        a1.plot(centre[0] + circle.radius * np.cos(th), centre[1] + circle.radius * np.sin(th), "C3", lw=2)
        a1.plot(0.9 * np.cos(th), 0.9 * np.sin(th), color="0.6", lw=0.8, ls="--")
        a1.plot(*centre, "C3+", ms=10)
        a1.set_aspect("equal")
        a1.set_xlabel("y1(0) [m]")
        a1.set_ylabel("y2(0) [m]")
        a1.set_title("The same runs at their initial tip position")
        fig.savefig(png, dpi=120)

    paths = write_files("initial", table, info, out, draw, figure)
    return StudyResult("initial", table, info, paths)
