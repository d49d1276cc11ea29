"""The ξ study (``vfc-pin sweep xi``): the residual error versus ξ and the empirical lower bound on ξ."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ... import tuning
from ..._checks import integer
from ...exceptions import InputError
from ...robot import paper_arm
from ..setup import DURATION, MBAR, SAMPLE_TIME, XIS, paper_run
from ._shared import (
    STABLE_DISTANCE,
    StudyResult,
    collects_warnings,
    finite_or_none,
    is_stable,
    need_positive,
    new_figure,
    study_times,
    sweep_table,
    values,
    warn_unreached,
    write_files,
)

if TYPE_CHECKING:
    import pandas as pd


def _bracket(table: pd.DataFrame) -> tuple[float, float]:
    """(largest unstable ξ, smallest stable ξ above it); NaN where there is none."""
    t = table.sort_values("xi")
    xs = t["xi"].to_numpy(float)
    st = t["stable"].to_numpy(bool)
    unstable = xs[~st]
    lo = float(unstable.max()) if unstable.size else float("nan")
    above = xs[st & (xs > lo)] if unstable.size else xs[st]
    hi = float(above.min()) if above.size else float("nan")
    return lo, hi


@collects_warnings
def xi_study(
    xi: Sequence[float] | None = None,
    *,
    n: int = 17,
    xi_range: tuple[float, float] = (5e-4, 0.1),
    refine: int = 2,
    refine_points: int = 3,
    duration: float = DURATION,
    transient: float | None = None,
    stable_distance: float = STABLE_DISTANCE,
    executor: Any = None,
    max_workers: int | None = None,
    progress: bool | None = None,
    out: str | Path | None = None,
    figure: bool = True,
) -> StudyResult:
    """Residual velocity-field error versus ξ, and the empirical lower bound on ξ.

    Runs :func:`paper_run` for ξ log-spaced over ``xi_range`` plus the
    paper's 25, 50 and 80 ms (or the given values) and classifies each run as
    *stable*: no divergence, no error, and the tip within
    ``stable_distance`` of the circle after the transient (an unstable
    sampled observer either blows up or, held by the torque limits, flails
    the arm far from the circle). Then it refines the boundary: ``refine``
    rounds of ``refine_points`` log-spaced ξ between the largest unstable ξ
    and the smallest stable ξ above it. The empirical bound is that smallest
    stable ξ (every larger ξ of the scan is stable); the true edge lies in
    (``largest_unstable``, ``empirical_bound``].

    Expect the bound to differ from :func:`vfc_pin.tuning.min_xi`: that is
    the worst case over the joint range of the frozen-q Euler observer with
    true velocities, while the run sees M(q) only along its path, velocities
    by backward difference, quantization and saturation. On the paper's arm
    the loop stays on the circle somewhat below min_xi (≈ 2.3 ms vs 3.26 ms),
    but the residual error is smallest just above min_xi and grows sharply
    below it (``smallest_error_xi`` in ``info``).

    Args:
        xi: explicit ξ values [s]; default ``n`` log-spaced over ``xi_range``.
        n: number of log-spaced values.
        xi_range: (smallest, largest) ξ [s].
        refine: rounds of bisection-like refinement of the bound (0: none).
        refine_points: runs per refinement round.
        duration: simulated time per run [s].
        transient: [s] left out of the residual metrics, shorter than
            ``duration`` (default: 10 s, or half the run if that is shorter).
        stable_distance: [m] tolerance of the stability test.
        executor: as for :func:`vfc_pin.sweep` (None: local processes).
        max_workers: processes of the local pool.
        progress: progress bars (None: when stderr is a terminal).
        out: folder for ``xi_study.csv``, ``.png`` and ``.json`` (None: write nothing).
        figure: draw the PNG.

    Returns:
        StudyResult with the table (columns of :func:`vfc_pin.sweep` plus
        ``stable`` and ``stage``, sorted by ξ) and ``info``:
        ``empirical_bound`` and ``largest_unstable`` [s] (None if the scan
        has no stable, resp. no unstable, run), ``min_xi`` [s] and its
        configuration ``min_xi_q_deg``, ``ratio_bound_to_min_xi``, and
        ``paper_xi`` (ξ -> RMS error per link for 0.025, 0.050, 0.080 s when
        scanned).
    """
    import pandas as pd

    duration, transient = study_times(duration, transient)
    refine = integer(refine, "refine", 0)
    refine_points = integer(refine_points, "refine_points", 1)
    if xi is None:
        rng = values(xi_range, "xi_range", "s")
        if len(rng) != 2 or not rng[0] < rng[1]:
            raise InputError(f"xi_range must be 0 < min < max [s], got {xi_range!r}", "xi_range")
        lo, hi = rng
        scan = [float(x) for x in np.geomspace(lo, hi, integer(n, "n", 1, " (log-spaced ξ values)"))]
        xis = sorted(set(scan) | {float(x) for x in XIS if lo <= x <= hi})
    else:
        xis = sorted(values(xi, "xi", "s"))
    run = functools.partial(paper_run, duration=float(duration))
    kw: dict[str, Any] = dict(
        executor=executor, max_workers=max_workers, transient=transient, progress=progress
    )
    table = sweep_table(run, {"xi": xis}, **kw)
    table["stage"] = "scan"
    table["stable"] = is_stable(table, stable_distance)
    for r in range(refine):
        lo_x, hi_x = _bracket(table)
        if not (math.isfinite(lo_x) and math.isfinite(hi_x)) or hi_x / lo_x < 1.01:
            break
        new = [float(x) for x in np.geomspace(lo_x, hi_x, refine_points + 2)[1:-1]]
        more = sweep_table(run, {"xi": new}, **kw)
        more["stage"] = f"refine {r + 1}"
        more["stable"] = is_stable(more, stable_distance)
        table = pd.concat([table, more], ignore_index=True)
    table = table.sort_values("xi", kind="stable").reset_index(drop=True)
    lo_x, hi_x = _bracket(table)
    unreached = warn_unreached(table, duration)

    arm = paper_arm()
    mx = tuning.min_xi(arm, MBAR, SAMPLE_TIME)
    info: dict[str, Any] = {
        "empirical_bound": finite_or_none(hi_x),
        "largest_unstable": finite_or_none(lo_x),
        "min_xi": float(mx),
        "min_xi_q_deg": np.rad2deg(mx.angles_worst).round(3).tolist(),
        "ratio_bound_to_min_xi": finite_or_none(hi_x / float(mx)),
        "stable_distance": stable_distance,
        "duration": float(duration),
        "transient": float(transient),
        "runs": len(table),
        "not_reached": unreached,
        "lost": int((table["lost"] == True).sum()),  # noqa: E712 (None/NaN where not run)
        "paper_xi": {},
    }
    for px in XIS:
        hit = table[np.isclose(table["xi"].to_numpy(float), px, rtol=1e-9, atol=0)]
        if len(hit):
            row = hit.iloc[0]
            info["paper_xi"][f"{px:g}"] = [
                float(row["rms_velocity_error_1"]),
                float(row["rms_velocity_error_2"]),
            ]
    best = table[table["stable"]]
    if len(best):
        b = best.loc[best["rms_velocity_error"].astype(float).idxmin()]
        info["smallest_error_xi"] = float(b["xi"])
        info["smallest_error"] = float(b["rms_velocity_error"])

    def draw(png: Path) -> None:
        t = table
        need_positive(t[["rms_velocity_error_1", "rms_velocity_error_2"]], "RMS velocity-field error")
        fig, (ax,) = new_figure(1, 6.4, 4.4)
        st = t["stable"].to_numpy(bool)
        x = t["xi"].to_numpy(float) * 1e3
        for i, c in ((1, "C0"), (2, "C1")):
            e = t[f"rms_velocity_error_{i}"].to_numpy(float)
            ax.plot(x[st], e[st], "o-", color=c, ms=4, label=f"link {i}: RMS $e_r$ (stable runs)")
            unst = ~st & np.isfinite(e)
            ax.plot(x[unst], e[unst], "x", color=c, ms=7, mew=1.5)
        ymax = ax.get_ylim()[1]
        div = t["diverged"].to_numpy(bool) | (t["error"].astype(str) != "").to_numpy()
        if div.any():
            ax.plot(
                x[div], np.full(div.sum(), ymax), "v", color="k", ms=6, label="diverged (no error to plot)"
            )
        ax.plot([], [], "x", color="gray", label="unstable (far from the circle)")
        if math.isfinite(hi_x):
            ax.axvline(hi_x * 1e3, color="C2", lw=2, label=f"empirical bound {hi_x * 1e3:.2f} ms")
        ax.axvline(float(mx) * 1e3, color="C3", ls="--", label=f"tuning.min_xi {float(mx) * 1e3:.2f} ms")
        for px in XIS:
            ax.axvline(px * 1e3, color="0.7", ls=":", lw=1)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("ξ [ms]  (dotted: the paper's 25, 50, 80 ms)")
        ax.set_ylabel(f"RMS velocity-field error after {transient:g} s [rad/s]")
        ax.set_title("Residual error vs ξ (paper experiment, T_s = 2.5 ms)")
        ax.grid(True, which="both", alpha=0.3)
        if math.isfinite(lo_x):
            ax.axvspan(x.min() / 1.1, lo_x * 1e3, color="C3", alpha=0.06, lw=0)
        ax.legend(fontsize=7, loc="upper right")
        fig.savefig(png, dpi=120)

    paths = write_files("xi", table, info, out, draw, figure)
    return StudyResult("xi", table, info, paths)
