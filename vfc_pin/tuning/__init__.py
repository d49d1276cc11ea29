"""Tuning the robust VFC (11)–(12): gains for any arm, the PI form (15), Lemma 1, M̄ and ξ.

Equation numbers are the paper's ("A Robust Velocity Field Control"):

- :func:`suggest_gains` gives M̄, K_r, ξ and whether φ̄ needs a model, for
  any arm, from the inertia the field's flow meets, the sample rate and the
  field's own rates, with the reasons, judged on the region the arm visits
  (:func:`flow_region`); :func:`check_gains` warns about gains the sampled
  controller will not run well with, on the same region with the same
  criteria; :func:`check_region` says whether a closed-loop run left it.
- :func:`pi_gains` gives K_P, K_I of the PI form (13)–(15).
- :func:`pid_gains` (and :func:`pid_offset`) give the linear PID that the
  robust controller equals for a joint point attractor (Remarks 3, 6 and 11).
- :func:`lemma1_alpha` evaluates the condition of Lemma 1,
  max_q ‖M(q)⁻¹M̄ − I‖₂ < 1, over the joint range.
- :func:`boundary_layer_rate` certifies the boundary layer (22) for *any*
  symmetric positive-definite M̄: with z = M̄^{1/2} e_η, (22) becomes
  z' = −(M̄^{1/2} M⁻¹ M̄^{1/2}) z, whose matrix is symmetric positive definite.
  Lemma 1 is only sufficient (and conservative): for the paper's own
  M̄ = diag(3.0, 0.2) on the paper's arm its α ≈ 2.84 > 1, yet the boundary
  layer is exponentially stable.
- :func:`suggest_mbar` gives the paper's guideline M̄ (upper bounds of the
  diagonal of M(q), Sec. VI) and the scalar M̄ = c I that minimises Lemma 1's α.
- :func:`min_xi` gives the lower bound on ξ that sampling imposes on the fast
  observer mode.
- :func:`sampled_pi_analysis` (with :func:`sampled_loop`, :func:`xi_boundary`)
  writes the sampled PI loop (Euler observer, backward-difference velocity,
  held torque, an optional actuator lag) as a discrete-time linear map at
  given configurations: its eigenvalues against ξ, and the ξ where they leave
  the unit disc, beside :func:`min_xi`'s Euler bound.

Extrema over the joint range are seeded random samples refined by a pattern
search (:mod:`vfc_pin.tuning._search`); results that are extrema are
:class:`WorstCase` floats carrying the configuration where they were found.
"""

from ._search import DEFAULT_REFINE, DEFAULT_SAMPLES, Lemma1Result, MbarLike, WorstCase  # noqa: F401
from .bounds import MbarSuggestion, boundary_layer_rate, lemma1_alpha, min_xi, suggest_mbar
from .check import GainCheck, GainWarning, RegionCheck, check_gains, check_region
from .pi import PIDGains, pi_gains, pid_gains, pid_offset
from .region import Region, flow_region, joint_range_region
from .sampled import SampledAnalysis, sampled_loop, sampled_pi_analysis, xi_boundary
from .suggest import GainSuggestion, suggest_gains

__all__ = [
    "GainCheck",
    "GainSuggestion",
    "GainWarning",
    "Lemma1Result",
    "MbarLike",
    "MbarSuggestion",
    "PIDGains",
    "Region",
    "RegionCheck",
    "SampledAnalysis",
    "WorstCase",
    "boundary_layer_rate",
    "check_gains",
    "check_region",
    "flow_region",
    "joint_range_region",
    "lemma1_alpha",
    "min_xi",
    "pi_gains",
    "pid_gains",
    "pid_offset",
    "sampled_loop",
    "sampled_pi_analysis",
    "suggest_gains",
    "suggest_mbar",
    "xi_boundary",
]
