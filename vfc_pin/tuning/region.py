"""The configurations where gains are judged: the region a field's flow visits, or the joint range.

A constant M̄ only has to match M(q) where the arm goes. For a joint field ϑ
started at q0 the arm goes, roughly, along the flow q̇ = ϑ(q): the ideal
closed loop (e_r = 0) follows it exactly, the real one stays near it. So the
region is the flow integrated from q0 (explicit Euler on the configuration
manifold, q ⊕ h ϑ(q) with ``Robot.integrate``), plus one random neighbour of
each point within ``spread`` [rad] per joint, for the transients that leave
the flow. Without a field it is the whole joint range (seeded random
configurations within the limits).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .._checks import FloatArray, positive_scalar
from ..exceptions import InputError
from ..fields.base import JointField, TaskField
from ..robot import Robot
from ._search import _check_int, _check_robot, _check_samples, _rng

#: largest joint motion per Euler step of the flow [rad]
FLOW_MAX_STEP = 0.02
#: largest time step of the flow [s]
FLOW_DT = 0.01
#: at most this many Euler steps (a fast flow over a long horizon)
FLOW_MAX_STEPS = 20000


@dataclass(frozen=True)
class Region:
    """A set of configurations where M(q), g(q) and the field are evaluated.

    Attributes:
        path: (k, nq) points of the flow from q0, evenly spaced in time
            (for the joint range: the random configurations themselves).
        samples: (m, nq) every configuration evaluated: the path and one
            random neighbour of each of its points, or the random
            configurations of the joint range.
        kind: "flow" or "joint range".
        q0: the flow's start (nq,), or None.
        flow_time: time of flow covered [s] (0 for the joint range).
        spread: half-width of the neighbours' box [rad] (0 for the joint range).
        outside_limits: share of the path's points (and visited states) outside the joint limits.
        visited: closed-loop states added to the samples (``with_states``), 0 if none.
        visited_text: what those states are ("" if none).
    """

    path: FloatArray
    samples: FloatArray
    kind: str
    q0: FloatArray | None
    flow_time: float
    spread: float
    outside_limits: float
    visited: int = 0
    visited_text: str = ""

    def describe(self) -> str:
        """One line: what was sampled."""
        if self.kind == "flow":
            text = (
                f"the flow of the field from q0 over {self.flow_time:g} s ({len(self.path)} points) "
                f"and a neighbour of each within ±{self.spread:g} rad"
            )
            if self.visited:
                text += f", and {self.visited} states {self.visited_text}"
            if self.outside_limits > 0:
                text += f"; {100 * self.outside_limits:.0f} % of the flow is outside the joint limits"
            return text
        return f"{len(self.samples)} random configurations within the joint limits"

    def with_states(self, robot: Robot, Q: FloatArray, what: str) -> Region:
        """This region and the configurations Q (k, nq) the closed loop visited (``what`` says which)."""
        Q = np.asarray(Q, dtype=float)
        return replace(
            self,
            samples=np.vstack([self.samples, Q]),
            visited=self.visited + len(Q),
            visited_text=what,
            outside_limits=max(self.outside_limits, _outside(robot, Q)),
        )

    def distance(self, robot: Robot, q: FloatArray) -> float:
        """Largest joint offset [rad] from q to the nearest configuration of the region (∞-norm)."""
        dq = np.stack([robot.difference(p, q) for p in self.samples])
        return float(np.min(np.max(np.abs(dq), axis=1)))


# The region suggest_gains judged for a field, kept with the field (weakly) so that the
# constructor's check judges the same configurations (one judgement of gains).
_REGIONS: weakref.WeakKeyDictionary[Any, tuple[Robot, Region]] = weakref.WeakKeyDictionary()


def remember_region(field: Any, robot: Robot, region: Region) -> None:
    """Keep ``region`` as the one gains for ``field`` on ``robot`` were judged on."""
    try:
        _REGIONS[field] = (robot, region)
    except TypeError:  # a field that cannot be weakly referenced: nothing kept
        pass


def remembered_region(field: Any, robot: Robot) -> Region | None:
    """The region last judged for ``field`` on a robot of ``robot``'s size, or None."""
    try:
        kept = _REGIONS.get(field)
    except TypeError:
        return None
    if kept is None or (kept[0].nq, kept[0].nv) != (robot.nq, robot.nv):
        return None
    return kept[1]


def check_field(field: Any, robot: Robot) -> JointField:
    """``field`` as a joint field of ``robot``'s size, or a clear error."""
    if isinstance(field, TaskField):
        raise InputError(
            "field must be a joint-space field (vfc_pin.fields.JointField), got a TaskField; "
            "map it first: vfc_pin.fields.task_to_joint(field, robot)",
            "field",
        )
    if not isinstance(field, JointField):
        raise InputError(f"field must be a vfc_pin.fields.JointField, got {type(field).__name__}", "field")
    if (field.nq, field.nv) != (robot.nq, robot.nv):
        raise InputError(
            f"field is for (nq, nv) = {(field.nq, field.nv)}, but the robot has {(robot.nq, robot.nv)}",
            "field",
        )
    return field


def _outside(robot: Robot, Q: FloatArray) -> float:
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    out = np.any((Q < lo - 1e-9) | (Q > hi + 1e-9), axis=1)
    return float(np.mean(out)) if len(Q) else 0.0


def flow_region(
    robot: Robot,
    field: JointField,
    q0: Any,
    horizon: float = 20.0,
    spread: float = 0.1,
    points: int = 200,
    seed: Any = 0,
) -> Region:
    """The configurations the flow of ``field`` visits from q0, and some around them.

    Integrates q̇ = ϑ(q) by explicit Euler, q_{k+1} = q_k ⊕ h_k ϑ(q_k), with
    h_k = min(0.01 s, 0.02 rad / max_i |ϑ_i(q_k)|), for ``horizon`` seconds
    (or until ϑ vanishes, or 20 000 steps), keeps ``points`` of it evenly
    spaced in time, and adds one random neighbour q ⊕ δ of each,
    δ uniform in [−spread, spread]^nv.

    Args:
        robot: the arm (its ``integrate`` moves along the flow).
        field: the joint field ϑ (``field.velocity(q)``).
        q0: the start (nq,).
        horizon: time of flow [s], > 0 (cover the approach and one lap).
        spread: neighbours' half-width [rad], >= 0.
        points: points kept along the flow, >= 2.
        seed: seed (int >= 0) or ``numpy.random.Generator`` of the neighbours.

    Returns:
        Region of kind "flow".

    Raises:
        InputError: a bad argument, or ϑ not finite along the flow.
    """
    robot = _check_robot(robot)
    field = check_field(field, robot)
    q = robot.check_q(q0, "q0").copy()
    horizon = positive_scalar(horizon, "horizon", "s")
    spread = positive_scalar(spread, "spread", "rad", allow_zero=True)
    points = _check_int(points, "points", 2)
    rng = _rng(seed)
    Q, T = [q], [0.0]
    t = 0.0
    for _ in range(FLOW_MAX_STEPS):
        if t >= horizon:
            break
        theta = field.velocity(q)
        top = float(np.max(np.abs(theta)))
        if not np.isfinite(top):
            raise InputError(f"the field's velocity is not finite at q = {q.tolist()} on its flow", "field")
        if top < 1e-12:  # at rest: the flow stays here
            break
        h = min(FLOW_DT, FLOW_MAX_STEP / top, horizon - t)
        q = robot.integrate(q, h * theta)
        t += h
        Q.append(q)
        T.append(t)
    Qa, Ta = np.array(Q), np.array(T)
    idx = np.unique(np.searchsorted(Ta, np.linspace(0.0, Ta[-1], points)).clip(0, len(Ta) - 1))
    path = Qa[idx]
    near = np.stack([robot.integrate(p, rng.uniform(-spread, spread, robot.nv)) for p in path])
    return Region(
        path=path,
        samples=np.vstack([path, near]) if spread > 0 else path,
        kind="flow",
        q0=Qa[0].copy(),
        flow_time=float(Ta[-1]),
        spread=spread,
        outside_limits=_outside(robot, path),
    )


def joint_range_region(robot: Robot, samples: int = 2000, seed: Any = 0) -> Region:
    """``samples`` seeded random configurations within the joint limits (±π where unbounded)."""
    robot = _check_robot(robot)
    samples = _check_samples(robot, samples)
    rng = _rng(seed)
    Q = np.stack([robot.random_configuration(rng) for _ in range(samples)])
    return Region(
        path=Q, samples=Q, kind="joint range", q0=None, flow_time=0.0, spread=0.0, outside_limits=0.0
    )


__all__ = ["Region", "flow_region", "joint_range_region", "remember_region", "remembered_region"]
