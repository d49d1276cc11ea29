"""Extrema over a set of configurations: the search shared by the tuning helpers.

Extrema over the joint range are found by seeded random sampling of the
configuration space (:meth:`vfc_pin.Robot.random_configuration`, which respects
the joint limits) followed by a shrinking pattern search, within the limits,
started from the best few samples. They are numerical estimates from inside
the range: a maximum may be slightly under-estimated, a minimum slightly
over-estimated (by far less than 1e-6 relative for smooth M(q)). Over a given
set of configurations (the region a field's flow visits, see
:mod:`vfc_pin.tuning.region`) the extremum is the best sample, without
refinement. Results that are extrema are :class:`WorstCase` objects, floats
that also carry the configuration where the extremum was found.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from .._budget import check_memory
from .._checks import FloatArray, gain_matrix
from .._linalg import symmetric_from_upper
from ..exceptions import InputError
from ..robot import Robot

MbarLike = Any
"""A constant M̄ (scalar, (n,) diagonal or (n, n) matrix) or a callable q -> (n, n) matrix."""

_Objective = Callable[[FloatArray, FloatArray], FloatArray]
"""f(Ms, Qs) -> values: Ms (k, n, n) mass matrices, Qs (k, nq) configurations, values (k,)."""

DEFAULT_SAMPLES = 2000
"""Joint configurations sampled (seeded) by the worst-case searches (Lemma 1's α, ``min_xi``)."""
DEFAULT_REFINE = 4
"""Local refinements of the worst sample found by those searches."""


# --------------------------------------------------------------------------- results
class WorstCase(float):
    """A float (the extremum's value) that also carries where it was found.

    Behaves as a plain float in arithmetic, comparisons, formatting and
    ``float(...)``; the extra attributes say where in the joint range the
    extremum is.

    Attributes:
        value: the extremum as a plain float.
        q_worst: the configuration q (nq,) where it was found.
        angles_worst: the same point as joint angles/displacements (nv,) [rad or m].
    """

    q_worst: FloatArray
    angles_worst: FloatArray

    def __new__(cls, value: float, q_worst: Any = None, angles_worst: Any = None) -> WorstCase:
        """Build from the value and the point (q and its joint angles)."""
        obj = super().__new__(cls, value)
        obj.q_worst = np.array([] if q_worst is None else q_worst, dtype=float)
        obj.angles_worst = np.array([] if angles_worst is None else angles_worst, dtype=float)
        return obj

    @property
    def value(self) -> float:
        """The extremum as a plain float."""
        return float(self)

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle with the point (for process pools and Dask)."""
        return (type(self), (float(self), self.q_worst, self.angles_worst))

    def __repr__(self) -> str:
        """Value and point."""
        return f"{type(self).__name__}({float(self)!r}, q_worst={np.round(self.q_worst, 6).tolist()})"


class Lemma1Result(WorstCase):
    """α = max_q ‖M(q)⁻¹M̄ − I‖₂ of Lemma 1, a float carrying the worst configuration.

    ``float(res)``, ``res < 1``, ``res == pytest.approx(2.84)`` all work as for
    a float.

    Attributes:
        alpha: α as a plain float (dimensionless).
        q_worst: configuration where ‖M⁻¹M̄ − I‖₂ is largest.
        satisfied: whether Lemma 1's condition α < 1 holds.
    """

    @property
    def alpha(self) -> float:
        """α as a plain float."""
        return float(self)

    @property
    def satisfied(self) -> bool:
        """Lemma 1's condition α < 1 (sufficient, not necessary, for stability of (22))."""
        return float(self) < 1.0

    def __repr__(self) -> str:
        """α, the worst configuration and whether the condition holds."""
        return (
            f"Lemma1Result(alpha={float(self)!r}, q_worst={np.round(self.q_worst, 6).tolist()}, "
            f"satisfied={self.satisfied})"
        )


# --------------------------------------------------------------------------- argument checks
def _check_robot(robot: Any) -> Robot:
    if not isinstance(robot, Robot):
        raise InputError(f"robot must be a vfc_pin.Robot, got {type(robot).__name__}", "robot")
    return robot


def _check_int(x: Any, name: str, minimum: int) -> int:
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or int(x) < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {x!r}", name)
    return int(x)


def sample_bytes(robot: Robot) -> int:
    """Memory [bytes] one sampled configuration of a search takes, with its mass matrix.

    The configuration and its angles, each a NumPy array (~112 bytes of
    header) before they are stacked, and the stacked (k, nq), (k, nv) and
    (k, nv, nv) arrays with the ~8 (k, nv, nv) temporaries of the criteria.
    """
    nq, nv = robot.nq, robot.nv
    return 2 * (112 + 8 * nq) + 2 * (112 + 8 * nv) + 8 * (nq + nv) + 8 * 8 * nv * nv + 64


def _check_samples(robot: Robot, samples: Any) -> int:
    """``samples`` random configurations: an integer >= 1 whose search fits in memory."""
    samples = _check_int(samples, "samples", 1)
    per = sample_bytes(robot)
    check_memory(
        "samples",
        samples,
        samples * per,
        lambda budget: budget // per,
        f"{samples:.3g} configurations of nq = {robot.nq} and their mass matrices, ~{per} bytes each",
        "use fewer samples (the default is 2000)",
    )
    return samples


def _rng(seed: Any) -> np.random.Generator:
    """A ``numpy.random.Generator`` as given, or seeded by an int >= 0."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(_check_int(seed, "seed", 0))


class _MbarStack:
    """M̄ as a checked SPD (n, n) matrix, constant (checked once) or q -> M̄(q) (checked per q)."""

    def __init__(self, Mbar: MbarLike, n: int) -> None:
        self.n = n
        self.fn: Callable[[FloatArray], Any] | None = None
        self.const: FloatArray | None = None
        if callable(Mbar):
            self.fn = Mbar
        else:
            self.const = gain_matrix(Mbar, n, "Mbar")

    def __call__(self, Qs: FloatArray) -> FloatArray:
        """M̄ at each configuration of Qs (k, nq), as (k, n, n)."""
        if self.const is not None:
            return np.broadcast_to(self.const, (len(Qs), self.n, self.n))
        assert self.fn is not None
        out = np.empty((len(Qs), self.n, self.n))
        for k, q in enumerate(Qs):
            try:
                val = self.fn(q.copy())
            except Exception as exc:
                raise InputError(
                    f"Mbar(q) raised {type(exc).__name__} at q = {q.tolist()}: {exc}", "Mbar"
                ) from exc
            out[k] = gain_matrix(val, self.n, "Mbar(q)")
        return out


# --------------------------------------------------------------------------- search over the joint range
def _angle_bounds(robot: Robot) -> tuple[FloatArray, FloatArray]:
    """Bounds (nv,) of the joint angles that ``random_configuration`` samples from."""
    model = robot.model
    lo_q = np.maximum(
        np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi), -np.pi
    )
    hi_q = np.minimum(np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi), np.pi)
    lo, hi = np.empty(robot.nv), np.empty(robot.nv)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        for i in range(jm.nv):
            if jm.nq == jm.nv:
                lo[jm.idx_v + i], hi[jm.idx_v + i] = lo_q[jm.idx_q + i], hi_q[jm.idx_q + i]
            else:  # continuous joint: (cos, sin) in q, an unbounded angle in v
                lo[jm.idx_v + i], hi[jm.idx_v + i] = -np.pi, np.pi
    return lo, hi


class _Search:
    """Configurations (random in the joint range, or given) shared by several extremum searches."""

    def __init__(self, robot: Robot, samples: Any, seed: Any, refine: Any) -> None:
        self.robot = _check_robot(robot)
        samples = _check_samples(self.robot, samples)
        self.refine = _check_int(refine, "refine", 0)
        rng = _rng(seed)
        self._set(np.stack([robot.random_configuration(rng) for _ in range(samples)]))

    @classmethod
    def over(cls, robot: Robot, Qs: FloatArray) -> _Search:
        """A search over the given configurations Qs (k, nq) only: the best sample, no refinement."""
        self = cls.__new__(cls)
        self.robot = _check_robot(robot)
        self.refine = 0
        self._set(np.asarray(Qs, dtype=float))
        return self

    def _set(self, Qs: FloatArray) -> None:
        robot = self.robot
        self.lo, self.hi = _angle_bounds(robot)
        self._q0 = robot.neutral()
        self.Qs = Qs
        self.angles = np.stack([robot.difference(self._q0, q) for q in Qs])
        self.Ms = self._mass(Qs)

    def values(self, f: _Objective) -> FloatArray:
        """f at every configuration of the search, (k,)."""
        return np.asarray(f(self.Ms, self.Qs), dtype=float)

    def _mass(self, Qs: FloatArray) -> FloatArray:
        model, data = self.robot.model, self.robot.data
        out = np.empty((len(Qs), self.robot.nv, self.robot.nv))
        for k, q in enumerate(Qs):
            out[k] = pin.crba(model, data, q)  # upper triangle filled
        return symmetric_from_upper(out)

    def _configs(self, angles: FloatArray) -> FloatArray:
        return np.stack([np.asarray(pin.integrate(self.robot.model, self._q0, a)) for a in angles])

    def extremum(self, f: _Objective, maximize: bool, cls: type[WorstCase] = WorstCase) -> WorstCase:
        """Max (or min) of f: the best sample, then a pattern search from the best ``refine`` ones."""
        sign = 1.0 if maximize else -1.0
        vals = sign * self.values(f)
        if not np.all(np.isfinite(vals)):
            k = int(np.argmax(~np.isfinite(vals)))
            raise InputError(f"the criterion is not finite at q = {self.Qs[k].tolist()}", "Mbar")
        order = np.argsort(-vals)
        best_v, best_a = float(vals[order[0]]), self.angles[order[0]].copy()
        best_q = self.Qs[order[0]].copy()
        span = self.hi - self.lo
        n = self.robot.nv
        eye = np.eye(n)
        for k in order[: self.refine]:
            a, v = self.angles[k].copy(), float(vals[k])
            h = 0.02 * span
            for _ in range(400):
                if np.all(h < 1e-9 * np.maximum(span, 1.0)):
                    break
                cand = np.concatenate([a + h * eye, a - h * eye])
                cand = np.clip(cand, self.lo, self.hi)
                Qc = self._configs(cand)
                vc = sign * np.asarray(f(self._mass(Qc), Qc), dtype=float)
                vc = np.where(np.isfinite(vc), vc, -np.inf)
                j = int(np.argmax(vc))
                if vc[j] > v:
                    a, v = cand[j], float(vc[j])
                    h = h * 1.5  # expand after a success (keeps long moves cheap)
                else:
                    h = h * 0.5
            if v > best_v:
                best_v, best_a = v, a
                best_q = np.asarray(pin.integrate(self.robot.model, self._q0, a))
        return cls(sign * best_v, best_q, best_a)


# --------------------------------------------------------------------------- criteria on stacks
def _lemma1_norm(mbar: _MbarStack) -> _Objective:
    def f(Ms: FloatArray, Qs: FloatArray) -> FloatArray:
        A = np.linalg.solve(Ms, mbar(Qs))
        A -= np.eye(Ms.shape[-1])
        return np.asarray(np.linalg.norm(A, ord=2, axis=(1, 2)))

    return f


def _similar_eigs(mbar: _MbarStack, which: int) -> _Objective:
    """Eigenvalue ``which`` (0 = smallest, -1 = largest) of M̄^{1/2} M⁻¹ M̄^{1/2} ~ M⁻¹M̄.

    Uses M̄ = L Lᵀ (Cholesky): Lᵀ M⁻¹ L is similar to M⁻¹M̄ and, like
    M̄^{1/2} M⁻¹ M̄^{1/2}, symmetric positive definite with the same eigenvalues.
    """

    def f(Ms: FloatArray, Qs: FloatArray) -> FloatArray:
        L = np.linalg.cholesky(mbar(Qs))
        S = np.swapaxes(L, -1, -2) @ np.linalg.solve(Ms, L)
        S = 0.5 * (S + np.swapaxes(S, -1, -2))
        return np.asarray(np.linalg.eigvalsh(S)[:, which])

    return f


def _mass_eig(which: int) -> _Objective:
    def f(Ms: FloatArray, Qs: FloatArray) -> FloatArray:
        return np.asarray(np.linalg.eigvalsh(Ms)[:, which])

    return f


def _mass_diag(i: int) -> _Objective:
    def f(Ms: FloatArray, Qs: FloatArray) -> FloatArray:
        return np.asarray(Ms[:, i, i])

    return f
