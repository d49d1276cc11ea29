"""The paper's claims that the experiment of Sec. VI does not show, as studies on the paper's arm.

- :func:`roa_study`: a region-of-attraction map over q(0) for several ξ,
  with the paper's and with tight torque limits, beside the exact
  controller's region Ω (Remark 10, Secs. V-C and V-D: the smaller ξ, the
  larger the region; under bounded torque it tends to Ω as ξ → 0).
- :func:`eta_study`: the observation error e_η = η − η̄ of the closed loop
  (16)–(22) against the rate that the boundary layer (22) certifies.
- :func:`lag_study`: a first-order actuator lag in the plant
  (``simulate(..., actuator_lag=T_a)``) and the smallest stable ξ as the lag
  grows (Sec. V-D: unmodelled actuator dynamics limit how small ξ can be),
  beside the prediction of the sampled fast loop, :func:`fast_mode_xi_min`.
- :func:`velocity_roa_study`: the region of attraction over initial
  *velocity* errors e_r(0) (Proposition 1 is stated in (q, e_r); the map of
  :func:`roa_study` starts at rest): the fraction captured per ξ and |e_r(0)|
  (``roa_velocity.csv``).
- :func:`noise_study`: encoder noise and the smallest stable ξ as it grows
  (Sec. V-D: measurement noise limits how small ξ can be; ``noise_xi.csv``).

One module per claim (:mod:`.roa`, :mod:`.eta`, :mod:`.lag`, :mod:`.velocity`,
:mod:`.noise`); :func:`claims_studies` runs the five with their defaults
(``vfc-pin compare --claims``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..studies._shared import json_default, new_figure
from .eta import EtaStudy, eta_study, true_eta
from .lag import LAG_JITTER, LAG_PLANT, bisect_xi, circle_mu_range, fast_mode_xi_min, lag_run, lag_study
from .noise import NOISE_BAND, NOISE_LEVELS, NOISE_SATURATION, noise_run, noise_study
from .roa import ROA_BAND, ROA_DURATION, ROA_LIMITS, ROA_SETTLE, ROA_XIS, roa_run, roa_study
from .velocity import (
    VELOCITY_DIRECTIONS,
    VELOCITY_DURATION,
    VELOCITY_SPEEDS,
    velocity_roa_study,
    velocity_run,
)

__all__ = [
    "EtaStudy",
    "LAG_JITTER",
    "LAG_PLANT",
    "NOISE_BAND",
    "NOISE_LEVELS",
    "NOISE_SATURATION",
    "ROA_BAND",
    "ROA_DURATION",
    "ROA_LIMITS",
    "ROA_SETTLE",
    "ROA_XIS",
    "VELOCITY_DIRECTIONS",
    "VELOCITY_DURATION",
    "VELOCITY_SPEEDS",
    "bisect_xi",
    "circle_mu_range",
    "claims_studies",
    "eta_study",
    "fast_mode_xi_min",
    "lag_run",
    "lag_study",
    "noise_run",
    "noise_study",
    "roa_run",
    "roa_study",
    "true_eta",
    "velocity_roa_study",
    "velocity_run",
]


def claims_studies(out: str | Path, figure: bool = True, executor: Any = None) -> list[Path]:
    """The five claims studies with their defaults, written to ``out``.

    :func:`roa_study`, :func:`lag_study`, :func:`velocity_roa_study`
    (``roa_velocity.csv``), :func:`noise_study` (``noise_xi.csv``) and
    :func:`eta_study`, each with a CSV, a JSON and a PNG.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = list(roa_study(out=out, figure=figure, executor=executor).paths)
    paths += lag_study(out=out, figure=figure, executor=executor).paths
    paths += velocity_roa_study(out=out, figure=figure, executor=executor).paths
    paths += noise_study(out=out, figure=figure, executor=executor).paths
    e = eta_study()
    info = {
        "xi": e.xi,
        "certified_rate": e.rate,
        "measured_rate": e.measured_rate,
        "decay_time": e.decay_time,
        "residual": e.residual,
    }
    js = out / "eta_study.json"
    js.write_text(json.dumps(info, indent=2, default=json_default) + "\n")
    paths.append(js)
    if figure:
        fig, (ax,) = new_figure(1, 6.0, 4.2)
        t = e.result.t
        ax.semilogy(t, e.z, label="|M̄^½ e_η(t)| (simulated)")
        ax.semilogy(t, e.bound(), "--", label=f"z(0) e^(−λt/ξ) + residual, λ/ξ = {e.rate:.1f} s⁻¹")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("[rad/s²] (M̄-weighted)")
        ax.set_title(f"Observation error e_η = η − η̄, ξ = {1e3 * e.xi:g} ms")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        png = out / "eta_study.png"
        fig.savefig(png, dpi=110)
        paths.append(png)
    return paths
