"""An actuator lag in the plant and the smallest stable ξ as it grows, beside the sampled fast loop's bound.

Part of :mod:`vfc_pin.paper.claims` (Sec. V-D: unmodelled actuator dynamics limit how small ξ can be).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..._checks import gain_matrix, positive_scalar
from ...exceptions import InputError
from ...robot import Robot, paper_arm
from ...tuning.sampled import xi_boundary
from ..compare import circle_configurations, reference
from ..setup import KR, MBAR, SAMPLE_TIME, robust_controller, simulate_paper
from ..studies._shared import StudyResult, new_figure, sweep_table, with_flag, write_files


def fast_mode_xi_min(
    mu: float,
    sample_time: float = SAMPLE_TIME,
    actuator_lag: float = 0.0,
    Kr: float = KR,
    xi_range: tuple[float, float] = (1e-4, 1.0),
) -> float:
    """The smallest ξ [s] for which the sampled fast loop of the robust VFC is stable (linear, frozen q).

    One eigen-direction of M(q)⁻¹M̄ with eigenvalue μ, the field and the slow
    terms frozen: the loop of :func:`vfc_pin.tuning.sampled_loop` (the plant
    q̈ = μ u_a, the backward-difference velocity, the Euler observer (11)–(12),
    the actuator of ``simulate(..., actuator_lag=T_a)``) with A = μ, and its
    boundary :func:`vfc_pin.tuning.xi_boundary` within ``xi_range``
    (``xi_range[1]`` if no ξ in range is stable).
    """
    mu = positive_scalar(mu, "mu")
    Ta = positive_scalar(actuator_lag, "actuator_lag", "s", allow_zero=True)
    return xi_boundary([[[mu]]], sample_time, Kr, Ta, xi_range)


def circle_mu_range(arm: Robot | None = None, Mbar: Any = MBAR, points: int = 180) -> tuple[float, float]:
    """(min, max) eigenvalue of M(q)⁻¹M̄ along the circle (28) on the study's elbow branch."""
    arm = paper_arm() if arm is None else arm
    Mb = gain_matrix(Mbar, arm.nv, "Mbar")
    lo, hi = math.inf, 0.0
    for q in circle_configurations(arm, int(points))[1]:
        ev = np.linalg.eigvals(np.linalg.solve(arm.mass_matrix(q), Mb)).real
        lo, hi = min(lo, float(ev.min())), max(hi, float(ev.max()))
    return lo, hi


#: the lag study's plant: the paper's, but exact encoder positions (velocities still by backward difference)
LAG_PLANT = {"encoder_counts": None}
#: a run oscillates if the RMS sample-to-sample change of the commanded torque exceeds this [N m]
LAG_JITTER = 0.1


def lag_run(
    xi: float, actuator_lag: float, duration: float = 4.0, jitter: float = LAG_JITTER
) -> dict[str, Any]:
    """One run of the lag study: the robust VFC from the start on the circle, with an actuator lag T_a [s].

    Stable means: no divergence, the tip within 20 mm of the circle over the
    second half, and no sustained oscillation of the fast loop: after the
    first half, the RMS of τ_c,k+1 − τ_c,k is below ``jitter`` [N m] on each
    joint. (With encoder quantization the command jitters by ∝ 1/ξ even when
    stable, so the plant here reads exact positions; velocities stay backward
    differences, part of the loop's delay.)

    Returns:
        ``stable``, ``max_jitter`` [N m], ``max_distance`` [m], ``diverged``.
    """
    arm = paper_arm()
    _, q0 = reference(arm)
    ctrl = robust_controller(arm, float(xi))
    lag = float(actuator_lag)
    r = simulate_paper(arm, ctrl, q0, duration=duration, actuator_lag=lag if lag > 0 else None, **LAG_PLANT)
    half = r.t >= duration / 2.0
    dt = np.diff(r.tau_command, axis=0)[half[1:]]
    jit = float(np.max(np.sqrt(np.mean(dt**2, axis=0)))) if len(dt) else math.inf
    dist = float(np.max(r.distance[half])) if half.any() else math.inf
    stable = (not r.diverged) and dist <= 0.02 and jit <= jitter
    return {"stable": bool(stable), "max_jitter": jit, "max_distance": dist, "diverged": bool(r.diverged)}


def bisect_xi(
    run: Any,
    key: str,
    levels: Sequence[float],
    xi_bracket: tuple[float, float],
    bisections: int,
    executor: Any,
    sweep_kw: dict[str, Any],
) -> tuple[Any, dict[float, list[float]]]:
    """The smallest stable ξ per level of ``key``, by bisection in log ξ; all levels of a round run together.

    ``run(xi=..., <key>=level)`` returns a dict with ``stable``. Each level
    starts from ``xi_bracket`` (the smaller end must be unstable and the larger
    stable, else its bracket is NaN) and halves it ``bisections`` times.

    Returns:
        (the table of every run, with ``xi``, ``key``, ``stable`` and ``round``;
        per level, the bracket [largest unstable, smallest stable] ξ [s]).
    """
    import pandas as pd

    lo0, hi0 = (float(x) for x in xi_bracket)
    if not 0 < lo0 < hi0:
        raise InputError(f"xi_bracket must be 0 < min < max [s], got {xi_bracket!r}", "xi_bracket")
    first = [{"xi": x, key: a} for a in levels for x in (lo0, hi0)]
    table = with_flag(sweep_table(run, first, executor, **sweep_kw), "stable")
    table["round"] = 0
    brackets: dict[float, list[float]] = {}
    for a in levels:
        t = table[table[key] == a].set_index("xi")["stable"]
        ok = (not bool(t[lo0])) and bool(t[hi0])
        brackets[a] = [lo0, hi0] if ok else [math.nan, math.nan]
    for r in range(int(bisections)):
        live = [a for a in levels if math.isfinite(brackets[a][0])]
        if not live:
            break
        pts = [{"xi": math.sqrt(brackets[a][0] * brackets[a][1]), key: a} for a in live]
        more = with_flag(sweep_table(run, pts, executor, **sweep_kw), "stable")
        more["round"] = r + 1
        for p, st in zip(pts, more["stable"], strict=True):
            brackets[p[key]][1 if st else 0] = p["xi"]
        table = pd.concat([table, more], ignore_index=True)
    return table, brackets


def lag_study(
    lags: Sequence[float] = (0.0, 2.5e-3, 5e-3, 10e-3, 20e-3, 50e-3),
    *,
    xi_bracket: tuple[float, float] = (1e-3, 0.1),
    bisections: int = 7,
    duration: float = 4.0,
    executor: Any = None,
    max_workers: int | None = None,
    progress: bool | None = None,
    out: str | Path | None = None,
    figure: bool = True,
) -> StudyResult:
    """The smallest stable ξ for each actuator lag T_a [s], by bisection in log ξ (:func:`lag_run`).

    Each lag starts from ``xi_bracket`` (the smaller end must be unstable and
    the larger stable, else that lag's bound is NaN) and halves it
    ``bisections`` times; all lags of a round run together. Beside it, the
    prediction of :func:`fast_mode_xi_min` at the largest eigenvalue of
    M⁻¹M̄ along the circle.

    Returns:
        StudyResult ``"lag"``: the table of every run (``xi``, ``actuator_lag``,
        ``stable``, ``round``) and ``info["bounds"]``: per lag, the bracket
        (largest unstable, smallest stable ξ) [s] and the linear prediction.
    """
    lag_list = [float(x) for x in lags]
    run = functools.partial(lag_run, duration=float(duration))
    kw: dict[str, Any] = dict(max_workers=max_workers, progress=progress, seed=None)
    table, brackets = bisect_xi(run, "actuator_lag", lag_list, xi_bracket, bisections, executor, kw)
    mu_max = circle_mu_range()[1]
    bounds = {
        f"{a:g}": {
            "largest_unstable": brackets[a][0],
            "smallest_stable": brackets[a][1],
            "linear_prediction": fast_mode_xi_min(mu_max, SAMPLE_TIME, a),
        }
        for a in lag_list
    }
    info = {"bounds": bounds, "mu_max_on_circle": mu_max, "duration": float(duration), "jitter": LAG_JITTER}

    def draw(png: Path) -> None:
        fig, (ax,) = new_figure(1, 6.0, 4.2)
        x = np.array([1e3 * a for a in lag_list])
        hi = np.array([1e3 * bounds[f"{a:g}"]["smallest_stable"] for a in lag_list])
        lo = np.array([1e3 * bounds[f"{a:g}"]["largest_unstable"] for a in lag_list])
        lin = np.array([1e3 * bounds[f"{a:g}"]["linear_prediction"] for a in lag_list])
        ax.fill_between(x, lo, hi, color="C0", alpha=0.3, label="simulated bound (bracket)")
        ax.plot(x, hi, "o-", color="C0", label="smallest stable ξ (simulated)")
        ax.plot(x, lin, "s--", color="C3", label=f"sampled fast loop, μ = {mu_max:.2f}")
        ax.set_xlabel("actuator lag T_a [ms]")
        ax.set_ylabel("ξ [ms]")
        ax.set_title("Smallest stable ξ as the actuator lag grows")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.savefig(png, dpi=110)

    paths = write_files("lag", table, info, out, draw, figure)
    return StudyResult("lag", table, info, paths)
