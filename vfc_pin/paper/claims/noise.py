"""Encoder noise and the smallest stable ξ as the noise grows (Sec. V-D: measurement noise limits ξ).

Part of :mod:`vfc_pin.paper.claims`. The velocity is the backward difference
of the measured positions, so position noise of standard deviation σ [rad]
reaches the velocity as ≈ √2 σ / T_s and the command as
M̄(1/ξ + K_r) times that: the smaller ξ, the larger the torque noise, until
it saturates the actuators and throws the arm off the contour.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..._checks import positive_scalar
from ...robot import paper_arm
from ..compare import reference
from ..setup import SAMPLE_TIME, robust_controller, simulate_paper
from ..studies._shared import StudyResult, new_figure, values
from .lag import bisect_xi, circle_mu_range, fast_mode_xi_min
from .velocity import write_with_summary

#: the noise levels σ of the study [rad] (the paper's encoders step by 6.1e-6 and 9.6e-6 rad)
NOISE_LEVELS = (0.0, 1e-4, 3e-4, 1e-3)
#: a run is stable if over its second half the tip stays this close to the circle [m] ...
NOISE_BAND = 0.02
#: ... and the torque saturates in at most this fraction of those samples
NOISE_SATURATION = 0.05


def noise_run(
    xi: float, noise_std: float, duration: float = 4.0, seed: int = 1, band: float = NOISE_BAND
) -> dict[str, Any]:
    """One run: the robust VFC from the start on the circle, the paper's plant, position noise σ [rad].

    The paper's encoders, then Gaussian noise of standard deviation
    ``noise_std`` (seeded by ``seed``) on each measured position; velocities
    by backward difference. *Stable*: no divergence and, over the second half
    of the run, the tip within ``band`` [m] of the circle and the torque
    saturated in at most :data:`NOISE_SATURATION` of the samples (a loop that
    oscillates, by noise or by its own sampled instability, saturates).

    Returns:
        ``stable``, ``max_distance`` [m], ``saturation_fraction``, ``diverged``.
    """
    sd = positive_scalar(noise_std, "noise_std", "rad", allow_zero=True)
    T = positive_scalar(duration, "duration", "s")
    arm = paper_arm()
    _, q0 = reference(arm)
    ctrl = robust_controller(arm, float(xi))
    r = simulate_paper(arm, ctrl, q0, duration=T, noise_std=sd if sd > 0 else None, seed=int(seed))
    half = r.t >= T / 2.0
    dist = float(np.max(r.distance[half])) if half.any() else float("inf")
    sat = float(np.mean(np.any(r.saturated(), axis=1)[half])) if half.any() else 1.0
    stable = (
        (not r.diverged) and r.t[-1] >= T - SAMPLE_TIME - 1e-9 and dist <= band and sat <= NOISE_SATURATION
    )
    return {
        "stable": bool(stable),
        "max_distance": dist,
        "saturation_fraction": sat,
        "diverged": bool(r.diverged),
    }


def noise_study(
    noise_levels: Sequence[float] = NOISE_LEVELS,
    *,
    xi_bracket: tuple[float, float] = (1e-3, 0.2),
    bisections: int = 7,
    duration: float = 4.0,
    executor: Any = None,
    max_workers: int | None = None,
    progress: bool | None = None,
    out: str | Path | None = None,
    figure: bool = True,
) -> StudyResult:
    """The smallest stable ξ for each noise level σ [rad], by bisection in log ξ (:func:`noise_run`).

    As :func:`~vfc_pin.paper.claims.lag_study`: each level starts from
    ``xi_bracket`` [s] (the smaller end must be unstable, the larger stable,
    else its ξ_min is NaN) and halves it ``bisections`` times. Beside it, the
    noise-free bound of the sampled loop, :func:`~vfc_pin.paper.claims.fast_mode_xi_min`
    at the largest eigenvalue of M⁻¹M̄ along the circle.

    Returns:
        StudyResult ``"noise_xi"``: the table of every run (``xi``,
        ``noise_std``, ``stable``, ``round``, ...) and ``info["xi_min"]``:
        rows (``noise_std`` [rad], ``xi_min`` [s], the smallest stable ξ
        found, and ``largest_unstable``), also written as ``noise_xi.csv``.
    """
    import pandas as pd

    levels = values(noise_levels, "noise_levels", "rad", strict=False)
    run = functools.partial(noise_run, duration=float(duration))
    kw: dict[str, Any] = dict(max_workers=max_workers, progress=progress, seed=None)
    table, brackets = bisect_xi(run, "noise_std", levels, xi_bracket, bisections, executor, kw)
    summary = pd.DataFrame(
        {
            "noise_std": levels,
            "xi_min": [brackets[a][1] for a in levels],
            "largest_unstable": [brackets[a][0] for a in levels],
        }
    )
    mu_max = circle_mu_range()[1]
    info: dict[str, Any] = {
        "xi_min": summary.to_dict("records"),
        "noise_free_linear_bound": fast_mode_xi_min(mu_max, SAMPLE_TIME),
        "band": NOISE_BAND,
        "saturation": NOISE_SATURATION,
        "duration": float(duration),
    }

    def draw(png: Path) -> None:
        fig, (ax,) = new_figure(1, 6.0, 4.2)
        pos = summary[summary["noise_std"] > 0]
        ax.loglog(pos["noise_std"], 1e3 * pos["xi_min"], "o-", label="smallest stable ξ (simulated)")
        ax.fill_between(
            pos["noise_std"], 1e3 * pos["largest_unstable"], 1e3 * pos["xi_min"], alpha=0.3, label="bracket"
        )
        ax.axhline(
            1e3 * info["noise_free_linear_bound"], color="C3", ls="--", label="noise-free sampled loop"
        )
        zero = summary[summary["noise_std"] == 0]
        if len(zero):
            ax.axhline(1e3 * float(zero["xi_min"].iloc[0]), color="0.4", ls=":", label="simulated, no noise")
        ax.set_xlabel("position noise σ [rad]")
        ax.set_ylabel("ξ [ms]")
        ax.set_title("Smallest stable ξ as the encoder noise grows")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.savefig(png, dpi=110)

    result = StudyResult("noise_xi", table, info)
    write_with_summary(result, summary, out, draw, figure)
    return result
