"""The comparison's metrics: radial error, time lag, lap time and path length of a run, and the findings.

Part of :mod:`vfc_pin.paper.compare` (its docstring describes the study).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ...control import CircleTrajectory
from ...result import SimulationResult

if TYPE_CHECKING:
    import pandas as pd

#: a path "shrinks" (radial reduction) if its mean radius is below r0 by more than this [m]
SHRINK = 2e-3
#: a path "cuts inside" if it comes this far inside the circle at some time [m]
CUT = 10e-3


def unwrapped_angle(result: SimulationResult, trajectory: CircleTrajectory) -> np.ndarray:
    """The tip's polar angle φ(t) about y_c [rad], unwrapped and within π of the trajectory's φ0 at t = 0."""
    d = result.task_position - trajectory.center
    phi = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return phi - 2.0 * math.pi * np.round((phi[0] - trajectory.start_angle) / (2.0 * math.pi))


def path_metrics(result: SimulationResult, trajectory: CircleTrajectory) -> dict[str, float]:
    """Radial error, time lag, lap time and path-length error of a run around the circle.

    With ρ = |y − y_c| and φ the unwrapped polar angle of the tip about y_c:

    - radial error ρ − r0 [m]: ``max_radial`` (max |ρ − r0|), ``rms_radial``,
      ``mean_radial`` (the mean radius minus r0: < 0 is radial reduction) and
      ``min_radial``, over the whole run;
    - time lag (φ_d(t) − φ(t)) / ω [s] behind the nominal clock
      φ_d = φ0 + ω t (ω = ±c0 / r0): ``final_lag`` and ``max_lag``;
    - ``lap_time`` [s]: when φ has first advanced by 2π from its start
      (interpolated; NaN if the run ends before), 2π r0 / c0 = 12.57 s for the
      trajectory; ``path_length_error`` [m]: the length of the path traced in
      that lap minus 2π r0 (NaN without a lap);
    - ``laps``: the angle the tip advanced about y_c over the whole run, in
      turns (the trajectory makes duration / 12.57 s of them). Radial error
      alone rewards a controller that stalls on the contour; laps say how far
      it got.

    Returns:
        The metrics above as floats, in SI units.
    """
    Y = result.task_position
    d = Y - trajectory.center
    rho = np.hypot(d[:, 0], d[:, 1])
    rad = rho - trajectory.radius
    phi = unwrapped_angle(result, trajectory)
    w = trajectory.omega
    lag = (trajectory.start_angle + w * result.t - phi) / w
    s = 1.0 if w > 0 else -1.0
    adv = s * (phi - phi[0])
    done = np.nonzero(adv >= 2.0 * math.pi)[0]
    seg = np.hypot(*np.diff(Y, axis=0).T) if len(Y) > 1 else np.zeros(0)
    if len(done):
        k = int(done[0])
        a0, a1 = adv[k - 1], adv[k]
        frac = (2.0 * math.pi - a0) / (a1 - a0) if a1 > a0 else 1.0
        lap_time = float(result.t[k - 1] + frac * (result.t[k] - result.t[k - 1]))
        length = float(seg[: k - 1].sum() + frac * seg[k - 1])
        length_err = length - 2.0 * math.pi * trajectory.radius
    else:
        lap_time = length_err = math.nan
    return {
        "max_radial": float(np.max(np.abs(rad))),
        "rms_radial": float(np.sqrt(np.mean(rad**2))),
        "mean_radial": float(np.mean(rad)),
        "min_radial": float(np.min(rad)),
        "final_lag": float(lag[-1]),
        "max_lag": float(np.max(lag)),
        "lap_time": lap_time,
        "path_length_error": length_err,
        "laps": float(adv[-1] / (2.0 * math.pi)),
    }


def findings(table: pd.DataFrame, shrink: float = SHRINK, cut: float = CUT) -> list[str]:
    """One sentence per condition, in numbers: whose path shrinks or cuts inside the circle, and the lag kept.

    A path *shrinks* (radial reduction) if its mean radius is below r0 by
    more than ``shrink`` [m]; it *cuts inside* if it comes more than ``cut``
    [m] inside the circle at some time.
    """
    out = []
    for cond in dict.fromkeys(table["condition"]):
        t = table[table["condition"] == cond].set_index("controller")
        shrunk = [c for c in t.index if t.loc[c, "mean_radial_mm"] < -1e3 * shrink]
        inside = [c for c in t.index if t.loc[c, "min_radial_mm"] < -1e3 * cut]
        parts = []
        for c in t.index:
            r = t.loc[c]
            parts.append(
                f"{c} mean radius {r['mean_radial_mm']:+.1f} mm, "
                f"{max(0.0, -r['min_radial_mm']):.1f} mm inside at most, max |ρ − r0| "
                f"{r['max_radial_mm']:.1f} mm, {r['laps']:.2f} laps, saturated "
                f"{100 * r['saturation_fraction']:.0f} % of the time, "
                f"{r['final_lag_s']:.2f} s behind at the end"
            )
        verdict = (
            f"radial reduction (mean radius < r0 − {1e3 * shrink:g} mm) for {', '.join(shrunk) or 'none'}; "
            f"more than {1e3 * cut:g} mm inside the circle: {', '.join(inside) or 'none'}"
        )
        out.append(f"{cond}: {verdict}. " + "; ".join(parts) + ".")
    return out
