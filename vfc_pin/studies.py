"""Ready-made sweep studies on the paper's arm and their ``vfc-pin sweep`` subcommands.

Every study runs the paper's closed loop (:func:`paper_run`: field (28), the
robust VFC (11)–(12) with M̄ = diag(3.0, 0.2), K_r = 6.6, T_s = 2.5 ms, a plant
with friction, encoder quantization, backward-difference velocities and torque
limits) over a grid with :func:`vfc_pin.sweep`, writes a CSV table (and
Parquet when pyarrow is installed) and a PNG figure, and returns a
:class:`StudyResult`.

- :func:`xi_study` (``vfc-pin sweep xi``): the residual velocity-field error
  versus ξ, from where the sampled loop is unstable up to 0.1 s. It reports
  the *empirical* lower bound on ξ beside :func:`vfc_pin.tuning.min_xi`, the
  bound of the frozen-q explicit-Euler observer with true velocities; the
  simulated loop (backward-difference velocities, quantization, saturation,
  q moving along the circle) need not agree with it, and the study says by
  how much.
- :func:`initial_study` (``vfc-pin sweep initial``): a map over q(0) of
  whether and how fast the arm reaches the circle (the semiglobal claim).
- :func:`payload_study` (``vfc-pin sweep payload``): tracking error versus a
  payload at the tip (plant ``arm.with_payload(m)``, controller unchanged).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import paper, tuning
from .control import RobustVFC
from .exceptions import InputError
from .fields import PaperCircle, task_to_joint
from .result import SimulationResult
from .robot import paper_arm
from .simulate import simulate
from .sweep import save_table, sweep

if TYPE_CHECKING:
    import pandas as pd

#: Residual metrics leave out the samples before this time [s] (as ``vfc-pin paper``).
TRANSIENT = paper.TRANSIENT

#: A run counts as stable if, after the transient, the tip stays this close to the circle [m] (r0 / 2).
STABLE_DISTANCE = 0.1


# --------------------------------------------------------------------------- one run
def paper_run(
    xi: float = 0.025,
    q1_deg: float = paper.Q0_DEG[0],
    q2_deg: float = paper.Q0_DEG[1],
    payload: float = 0.0,
    duration: float = paper.DURATION,
    Kr: float = paper.KR,
    noise_std: float = 0.0,
    seed: int = 0,
) -> SimulationResult:
    """One closed-loop run of the paper's experiment (module level, so sweeps can pickle it).

    Field (28) with the paper's constants, the robust VFC (11)–(12) with
    M̄ = diag(3.0, 0.2) and T_s = 2.5 ms on a plant with friction, the paper's
    encoders (1 024 000 and 655 360 counts/rev), backward-difference
    velocities and torque limits (200, 15) N m; q̇(0) = 0. The arm and the
    field are built afresh for every run, so a run does not depend on what
    the process ran before.

    Args:
        xi: observer time constant ξ [s].
        q1_deg: initial shoulder angle q1(0) [deg] from the downward vertical.
        q2_deg: initial elbow angle q2(0) [deg].
        payload: mass at the tip [kg] added to the *plant* only (0: none).
        duration: simulated time [s].
        Kr: velocity-loop gain K_r [1/s].
        noise_std: Gaussian noise on the measured positions [rad] (0: none).
        seed: seed of that noise.

    Returns:
        The :class:`~vfc_pin.SimulationResult` (``summary()`` gives the metrics).
    """
    arm = paper_arm()
    field = task_to_joint(PaperCircle(), arm)
    ctrl = RobustVFC(
        field, Mbar=paper.MBAR, Kr=Kr, xi=xi, sample_time=paper.SAMPLE_TIME, torque_limits=arm.torque_limits
    )
    plant = arm.with_payload(payload) if payload > 0 else arm
    q0 = np.deg2rad([q1_deg, q2_deg])
    return simulate(
        plant,
        ctrl,
        q0,
        duration=duration,
        noise_std=noise_std if noise_std > 0 else None,
        seed=seed,
        progress=False,
        **paper.plant_options(),
    )


# --------------------------------------------------------------------------- results
@dataclass
class StudyResult:
    """A study's table, its headline numbers and the files written.

    Attributes:
        name: "xi", "initial" or "payload".
        table: one row per run (:func:`vfc_pin.sweep` columns plus the study's).
        info: the headline numbers (for the ξ study: ``empirical_bound``,
            ``largest_unstable``, ``min_xi``, ...), JSON-serialisable.
        paths: CSV (and Parquet), PNG and JSON summary written, if ``out`` was given.
    """

    name: str
    table: pd.DataFrame
    info: dict[str, Any]
    paths: list[Path] = field(default_factory=list)


_METRICS = (
    "rms_velocity_error",
    "rms_velocity_error_1",
    "rms_velocity_error_2",
    "max_distance",
    "time_to_reach",
    "saturation_fraction",
)


def _sweep(*args: Any, **kwargs: Any) -> pd.DataFrame:
    """:func:`vfc_pin.sweep`, with the metric columns the studies use present even if every run failed."""
    table = sweep(*args, **kwargs)
    for col in _METRICS:
        if col not in table:
            table[col] = np.nan
    return table


def _stable(table: pd.DataFrame, stable_distance: float) -> Any:
    """Not diverged, no error, and within ``stable_distance`` [m] of the circle after the transient."""
    dist = table["max_distance"].astype(float)
    return table["ok"] & np.isfinite(dist) & (dist <= stable_distance)


def _write(
    name: str,
    table: pd.DataFrame,
    info: dict[str, Any],
    out: str | Path | None,
    draw: Callable[[Path], None],
    figure: bool,
) -> list[Path]:
    if out is None:
        return []
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = save_table(table, out / f"{name}_study")
    js = out / f"{name}_study.json"
    js.write_text(json.dumps(info, indent=2, default=_json_default) + "\n")
    paths.append(js)
    if figure:
        png = out / f"{name}_study.png"
        draw(png)
        paths.append(png)
    return paths


def _json_default(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def _finite_or_none(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _figure(ncols: int, width: float = 5.2, height: float = 4.0) -> tuple[Any, Any]:
    """A matplotlib Figure without pyplot (no global backend is touched)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width * ncols, height), layout="constrained")
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    return fig, axes


# --------------------------------------------------------------------------- the ξ study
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


def xi_study(
    xi: Sequence[float] | None = None,
    *,
    n: int = 17,
    xi_range: tuple[float, float] = (5e-4, 0.1),
    refine: int = 2,
    refine_points: int = 3,
    duration: float = paper.DURATION,
    transient: float = TRANSIENT,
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
        transient: [s] left out of the residual metrics.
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

    if xi is None:
        lo, hi = (float(x) for x in xi_range)
        if not 0 < lo < hi:
            raise InputError(f"xi_range must be 0 < min < max [s], got {xi_range!r}", "xi_range")
        scan = [float(x) for x in np.geomspace(lo, hi, int(n))]
        xis = sorted(set(scan) | {float(x) for x in paper.XIS if lo <= x <= hi})
    else:
        xis = sorted(float(x) for x in xi)
        if not xis or min(xis) <= 0:
            raise InputError(f"xi must be a non-empty list of positive values [s], got {xi!r}", "xi")
    run = functools.partial(paper_run, duration=float(duration))
    kw: dict[str, Any] = dict(
        executor=executor, max_workers=max_workers, transient=transient, progress=progress
    )
    table = _sweep(run, {"xi": xis}, **kw)
    table["stage"] = "scan"
    table["stable"] = _stable(table, stable_distance)
    for r in range(int(refine)):
        lo_x, hi_x = _bracket(table)
        if not (math.isfinite(lo_x) and math.isfinite(hi_x)) or hi_x / lo_x < 1.01:
            break
        new = [float(x) for x in np.geomspace(lo_x, hi_x, int(refine_points) + 2)[1:-1]]
        more = _sweep(run, {"xi": new}, **kw)
        more["stage"] = f"refine {r + 1}"
        more["stable"] = _stable(more, stable_distance)
        table = pd.concat([table, more], ignore_index=True)
    table = table.sort_values("xi", kind="stable").reset_index(drop=True)
    lo_x, hi_x = _bracket(table)

    arm = paper_arm()
    mx = tuning.min_xi(arm, paper.MBAR, paper.SAMPLE_TIME)
    info: dict[str, Any] = {
        "empirical_bound": _finite_or_none(hi_x),
        "largest_unstable": _finite_or_none(lo_x),
        "min_xi": float(mx),
        "min_xi_q_deg": np.rad2deg(mx.angles_worst).round(3).tolist(),
        "ratio_bound_to_min_xi": _finite_or_none(hi_x / float(mx)),
        "stable_distance": stable_distance,
        "duration": float(duration),
        "transient": float(transient),
        "runs": len(table),
        "paper_xi": {},
    }
    for px in paper.XIS:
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
        fig, (ax,) = _figure(1, 6.4, 4.4)
        t = table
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
        for px in paper.XIS:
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

    paths = _write("xi", table, info, out, draw, figure)
    return StudyResult("xi", table, info, paths)


# --------------------------------------------------------------------------- the q(0) map
def _cell_centres(lo: float, hi: float, n: int) -> list[float]:
    step = (hi - lo) / n
    return [round(lo + (i + 0.5) * step, 9) for i in range(n)]


def initial_study(
    n: int = 12,
    *,
    q1_range: tuple[float, float] = (-180.0, 180.0),
    q2_range: tuple[float, float] = (-180.0, 180.0),
    xi: float = paper.XIS[0],
    duration: float = paper.DURATION,
    transient: float = TRANSIENT,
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
        transient: [s] left out of the residual metrics.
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

    arm = paper_arm()
    circle = PaperCircle()
    centre = np.asarray(circle.center, dtype=float)
    points, skipped = [], []
    for q1 in _cell_centres(*q1_range, int(n)):
        for q2 in _cell_centres(*q2_range, int(n)):
            y = arm.task_position(np.deg2rad([q1, q2]))
            rec = {"q1_deg": q1, "q2_deg": q2}
            if np.linalg.norm(y - centre) < skip_radius or abs(math.sin(math.radians(q2))) < min_sin_q2:
                skipped.append(rec)
            else:
                points.append(rec)
    if not points:
        raise InputError("every configuration of the grid was skipped", "n")
    run = functools.partial(paper_run, xi=float(xi), duration=float(duration))
    table = _sweep(run, points, executor, max_workers=max_workers, transient=transient, progress=progress)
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
        "max_time_to_reach": _finite_or_none(np.nanmax(ran["time_to_reach"].astype(float).to_numpy()))
        if ran["reached"].any()
        else None,
        "median_time_to_reach": _finite_or_none(np.nanmedian(ran["time_to_reach"].astype(float).to_numpy()))
        if ran["reached"].any()
        else None,
    }

    def draw(png: Path) -> None:
        fig, (a0, a1) = _figure(2, 5.4, 4.6)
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
        p0 = paper.Q0_DEG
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

    paths = _write("initial", table, info, out, draw, figure)
    return StudyResult("initial", table, info, paths)


# --------------------------------------------------------------------------- payload
def _elbow_hold_limit() -> float:
    """The payload [kg] whose weight, with the forearm level, needs the elbow's whole torque limit."""
    arm = paper_arm()
    q = np.array([0.0, np.pi / 2])  # q1 + q2 = 90 deg: forearm horizontal, the largest gravity torque
    g2 = float(arm.gravity_torque(q)[1])
    per_kg = float(arm.with_payload(1.0).gravity_torque(q)[1]) - g2
    return (float(arm.torque_limits[1]) - g2) / per_kg


def payload_study(
    masses: Sequence[float] | None = None,
    *,
    xi: Sequence[float] = paper.XIS,
    duration: float = paper.DURATION,
    transient: float = TRANSIENT,
    stable_distance: float = STABLE_DISTANCE,
    executor: Any = None,
    max_workers: int | None = None,
    progress: bool | None = None,
    out: str | Path | None = None,
    figure: bool = True,
) -> StudyResult:
    """Tracking error versus a payload at the tip (plant ``arm.with_payload(m)``, controller unchanged).

    Args:
        masses: payload masses [kg]; default 0, 0.5, ..., 5.
        xi: observer time constants ξ [s] (one curve each).
        duration: simulated time per run [s].
        transient: [s] left out of the residual metrics.
        stable_distance: [m] a run *tracks* the circle if it stays this close
            after the transient (column ``stable``).
        executor: as for :func:`vfc_pin.sweep`.
        max_workers: processes of the local pool.
        progress: progress bar.
        out: folder for ``payload_study.csv``, ``.png``, ``.json``.
        figure: draw the PNG.

    Returns:
        StudyResult: the table (``xi``, ``payload``, the metrics, ``stable``)
        and ``info``: ``elbow_hold_limit_kg`` (the payload whose weight with
        the forearm level takes the elbow's whole 15 N m: beyond it the
        saturated elbow cannot follow the whole circle) and per ξ the
        ``heaviest_tracked_kg``, ``lightest_lost_kg`` and the metric lists.
    """
    ms = [float(m) for m in (np.linspace(0.0, 5.0, 11) if masses is None else masses)]
    if not ms or min(ms) < 0:
        raise InputError(f"masses must be a non-empty list of values >= 0 [kg], got {masses!r}", "masses")
    xis = [float(x) for x in xi]
    run = functools.partial(paper_run, duration=float(duration))
    table = _sweep(
        run,
        {"xi": xis, "payload": ms},
        executor,
        max_workers=max_workers,
        transient=transient,
        progress=progress,
    )
    table["stable"] = _stable(table, stable_distance)
    hold = _elbow_hold_limit()
    info: dict[str, Any] = {
        "duration": float(duration),
        "transient": float(transient),
        "stable_distance": stable_distance,
        "elbow_hold_limit_kg": hold,
        "per_xi": {},
    }
    for x in xis:
        t = table[table["xi"] == x].sort_values("payload")
        tracked = t.loc[t["stable"], "payload"]
        lost = t.loc[~t["stable"], "payload"]
        info["per_xi"][f"{x:g}"] = {
            "heaviest_tracked_kg": float(tracked.max()) if len(tracked) else None,
            "lightest_lost_kg": float(lost.min()) if len(lost) else None,
            "payload": t["payload"].tolist(),
            "rms_velocity_error_1": t["rms_velocity_error_1"].astype(float).round(6).tolist(),
            "rms_velocity_error_2": t["rms_velocity_error_2"].astype(float).round(6).tolist(),
            "max_distance": t["max_distance"].astype(float).round(6).tolist(),
            "saturation_fraction": t["saturation_fraction"].astype(float).round(4).tolist(),
        }

    def draw(png: Path) -> None:
        fig, axes = _figure(3, 4.3, 3.8)
        cols = ("rms_velocity_error_1", "rms_velocity_error_2", "max_distance")
        for k, x in enumerate(xis):
            t = table[table["xi"] == x].sort_values("payload")
            m = t["payload"].to_numpy(float)
            st = t["stable"].to_numpy(bool)
            for ax, col in zip(axes, cols, strict=True):
                y = t[col].astype(float).to_numpy() * (1e3 if col == "max_distance" else 1.0)
                ax.plot(m, y, "-", color=f"C{k}", lw=1, alpha=0.6)
                ax.plot(m[st], y[st], "o", color=f"C{k}", ms=5, label=f"ξ = {x * 1e3:g} ms")
                ax.plot(m[~st], y[~st], "o", color=f"C{k}", ms=5, mfc="none")
        for ax in axes:
            ax.axvline(hold, color="0.4", ls=":", lw=1)
            ax.set_xlabel("payload at the tip [kg]")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
        axes[0].set_ylabel(f"RMS $e_{{r,1}}$ after {transient:g} s [rad/s]")
        axes[1].set_ylabel(f"RMS $e_{{r,2}}$ after {transient:g} s [rad/s]")
        axes[2].set_ylabel("max distance to the circle [mm]")
        axes[0].plot([], [], "o", color="0.5", mfc="none", label="off the circle (not tracked)")
        axes[0].plot([], [], ":", color="0.4", label=f"elbow limit holds {hold:.2f} kg level")
        axes[0].legend(fontsize=7)
        fig.suptitle("Tracking error vs payload (plant only; controller unchanged: M̄ = diag(3.0, 0.2))")
        fig.savefig(png, dpi=120)

    paths = _write("payload", table, info, out, draw, figure)
    return StudyResult("payload", table, info, paths)


# --------------------------------------------------------------------------- CLI
def _common_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The study keywords from the options that :func:`_common` adds."""
    if args.scheduler:
        executor, workers = args.scheduler, None
    elif args.workers == 1:
        executor, workers = "serial", None
    else:
        executor, workers = None, args.workers
    return dict(
        duration=args.duration,
        transient=args.transient,
        executor=executor,
        max_workers=workers,
        out=args.out,
        figure=not args.no_figure,
    )


def _common(p: argparse.ArgumentParser, duration: float) -> None:
    p.add_argument("--out", required=True, type=Path, help="folder for the CSV, PNG and JSON")
    p.add_argument("--duration", type=float, default=duration, help="simulated time per run [s]")
    p.add_argument("--transient", type=float, default=TRANSIENT, help="left out of residual metrics [s]")
    p.add_argument(
        "--workers", type=int, default=None, help="local processes (default: all cores; 1: serial)"
    )
    p.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786"
    )
    p.add_argument("--no-figure", action="store_true", help="skip the PNG")


def _print(res: StudyResult) -> int:
    print(json.dumps(res.info, indent=2, default=_json_default))
    for p in res.paths:
        print(f"wrote {p}")
    return 0


def _cli_xi(args: argparse.Namespace) -> int:
    res = xi_study(
        args.xi,
        n=args.n,
        xi_range=(args.xi_min, args.xi_max),
        refine=args.refine,
        **_common_kwargs(args),
    )
    cols = [
        "xi",
        "stage",
        "stable",
        "diverged",
        "rms_velocity_error_1",
        "rms_velocity_error_2",
        "max_distance",
    ]
    print(res.table[cols].to_string(index=False, float_format=lambda v: f"{v:.5g}"))
    return _print(res)


def _cli_initial(args: argparse.Namespace) -> int:
    res = initial_study(
        args.n,
        xi=args.xi,
        **_common_kwargs(args),
    )
    return _print(res)


def _cli_payload(args: argparse.Namespace) -> int:
    res = payload_study(
        args.masses,
        xi=args.xi,
        **_common_kwargs(args),
    )
    cols = [
        "xi",
        "payload",
        "stable",
        "rms_velocity_error_1",
        "rms_velocity_error_2",
        "max_distance",
        "saturation_fraction",
    ]
    print(res.table[cols].to_string(index=False, float_format=lambda v: f"{v:.5g}"))
    return _print(res)


def register_cli(sub: Any) -> None:
    """Add ``vfc-pin sweep {xi,initial,payload}`` (``sub``: the ``vfc-pin`` parser's ``add_subparsers``)."""
    sp = sub.add_parser("sweep", help="sweep studies on the paper's arm (CSV + PNG)")
    studies = sp.add_subparsers(dest="study", required=True)

    x = studies.add_parser("xi", help="residual error vs ξ and the empirical ξ bound beside tuning.min_xi")
    _common(x, paper.DURATION)
    x.add_argument("--xi", type=float, nargs="+", default=None, help="explicit ξ values [s]")
    x.add_argument("--n", type=int, default=17, help="log-spaced ξ values")
    x.add_argument("--xi-min", type=float, default=5e-4, help="[s]")
    x.add_argument("--xi-max", type=float, default=0.1, help="[s]")
    x.add_argument("--refine", type=int, default=2, help="refinement rounds of the bound")
    x.set_defaults(func=_cli_xi)

    i = studies.add_parser("initial", help="map over q(0) of the time to reach the circle")
    _common(i, paper.DURATION)
    i.add_argument("--n", type=int, default=12, help="grid points per joint")
    i.add_argument("--xi", type=float, default=paper.XIS[0], help="[s]")
    i.set_defaults(func=_cli_initial)

    p = studies.add_parser("payload", help="tracking error vs payload mass at the tip")
    _common(p, paper.DURATION)
    p.add_argument("--masses", type=float, nargs="+", default=None, help="[kg] (default 0, 0.5, ..., 5)")
    p.add_argument("--xi", type=float, nargs="+", default=list(paper.XIS), help="[s]")
    p.set_defaults(func=_cli_payload)


__all__ = ["StudyResult", "initial_study", "paper_run", "payload_study", "register_cli", "xi_study"]
