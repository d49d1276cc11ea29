"""Cost of ``avoid`` per sample against the field it wraps, on Panda (7 joints), 1 to 8 obstacles.

Run: ``python benchmarks/bench_avoid.py``. Each figure is the minimum over repeats of ``timeit``,
the repeats of all rows interleaved round-robin (``bench_fields.interleaved_best``); the ratio divides
``avoid(field).velocity_and_rate`` by the wrapped ``field.velocity_and_rate`` timed in the same rounds.

The samples are the field's own flow: 1 s at 1 kHz from q_rest (q_{k+1} = q_k + T ϑ(q_k)), every
call a new configuration as in a closed loop, timed per sample over all 1000. Regimes per obstacle
count:
  far    every obstacle ~1.4 m away: the reach bound (``reach_moved``) proves most samples clear
         without kinematics; a full check (one forward-kinematics pass, the cover points and their
         distances) when the arm has moved more than the slack since the last one.
  edge   the first obstacle 20 mm beyond the influence distance at the flow's closest point: the
         slack is small, so the full check runs at most samples.
  near   one configuration with the first obstacle in reach of the hand (the others far): the check,
         one ``computeJointJacobiansTimeVariation`` and the compiled push with its exact β.
The target of the issue: <= 2x the wrapped field for up to 8 obstacles.

Last, the closed loop: the notebook's Panda circle past a ball and a box, 8 s at 1 kHz with stick-slip
friction and the robust VFC (``simulate``, engine fastn), CPU time with and without ``avoid``, min of 3
interleaved runs: what a whole sample costs where the obstacles are in reach nearly all the time.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
from _cases import Q_REST, load_panda, panda_circle, panda_hand_gains, panda_obstacle_contour
from bench_fields import interleaved_best

import vfc_pin as vfc
from vfc_pin.fields import Box, Capsule, Sphere, avoid


def obstacles(count: int, near: bool) -> list:
    """``count`` obstacles of the three kinds, 1 m above the arm; with ``near`` the first one by the hand."""
    kinds = [
        lambda c: Sphere(c, 0.05),
        lambda c: Box(c, [0.05, 0.04, 0.03]),
        lambda c: Capsule(c - [0.05, 0.0, 0.0], c + [0.05, 0.0, 0.0], 0.03),
    ]
    out = [kinds[i % 3](np.array([0.3 * np.cos(i), 0.3 * np.sin(i), 2.0])) for i in range(count)]
    if near:
        out[0] = Sphere([0.45, 0.1, 0.55], 0.05)
    return out


def flow(jf, q0, n: int = 1000, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """(Q, V) (n, 7): n samples of the field's flow from q0, V the field's velocity at each."""
    Q, V = np.empty((n, q0.size)), np.empty((n, q0.size))
    q = q0.copy()
    for i in range(n):
        Q[i], V[i] = q, jf.velocity_and_rate(q, np.zeros_like(q))[0]
        q = q + dt * V[i]
    return Q, V


def edge_sphere(panda, jf, Q, beyond: float = 0.02) -> Sphere:
    """A ball above the flow's hand whose smallest clearance along Q is margin + influence + beyond."""
    top = panda.task_position(Q[0]) + [0.0, 0.0, 0.3]
    s = Sphere(top, 0.05)
    for _ in range(3):  # clearance moves ~1:1 with the height: a few secant steps
        f = avoid(jf, panda, [s])
        gap = float(f.clearances(Q).min()) - (f.margin + f.influence + beyond)
        top = top - [0.0, 0.0, gap]
        s = Sphere(top, 0.05)
    return s


def loop(f, Q, V):
    """One pass over the rows: the per-sample cost is its time / len(Q)."""

    def run() -> None:
        for i in range(Q.shape[0]):
            f.velocity_and_rate(Q[i], V[i])

    return run


def full_checks(f, Q, V) -> int:
    """How many samples of one pass over the rows ran the full check (counted on the instance, untimed)."""
    calls = [0]
    inner = f._clearances

    def counted(*a, **k):
        calls[0] += 1
        return inner(*a, **k)

    f._clearances = counted
    try:
        loop(f, Q, V)()
    finally:
        del f._clearances
    return calls[0]


def main() -> None:
    """Print the table: per-sample time of the wrapped field and of avoid, and their ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30)
    args = parser.parse_args()
    panda, jf = panda_circle()
    q = Q_REST + np.array([0.1, 0.2, -0.1, 0.3, 0.1, -0.2, 0.1])
    v = np.linspace(-0.5, 0.5, 7)
    Q, V = flow(jf, Q_REST)
    ball = edge_sphere(panda, jf, Q)
    fields, fns = {}, {}
    for count in (1, 2, 4, 8):
        for regime in ("far", "edge", "near"):
            obs = obstacles(count, regime == "near")
            if regime == "edge":
                obs[0] = ball
            f = avoid(jf, panda, obs)
            if regime == "near":
                f.velocity_and_rate(q, v)  # compile (numba caches on disk) and check the regime
                assert f.last_active > 0, (count, f.last_active)
                fns[(count, regime)] = lambda f=f: f.velocity_and_rate(q, v)
            else:
                loop(f, Q, V)()
                assert f.last_active == 0 and float(f.clearances(Q).min()) > f.margin + f.influence
                fns[(count, regime)] = loop(f, Q, V)
            fields[(count, regime)] = f
    fns["wrapped"] = lambda: jf.velocity_and_rate(q, v)
    fns["wrapped flow"] = loop(jf, Q, V)
    best = interleaved_best(fns, args.repeat)
    print(f"vfc_pin {vfc.__version__}, Python {platform.python_version()}, {platform.machine()}")
    base, base_flow = best["wrapped"], best["wrapped flow"] / Q.shape[0]
    print(
        f"Panda, circle_3d + posture (task_to_joint): {1e6 * base_flow:.1f} µs per velocity_and_rate "
        f"along the flow, {1e6 * base:.1f} µs at the near configuration"
    )
    print(f"{'obstacles':>9} {'regime':>6} {'avoid [µs]':>11} {'ratio':>6} {'full checks':>12}")
    for (count, regime), f in fields.items():
        if regime == "near":
            t, b, checks = best[(count, regime)], base, "every call"
        else:
            t, b = best[(count, regime)] / Q.shape[0], base_flow
            checks = f"{full_checks(f, Q, V)} / {Q.shape[0]}"
        print(f"{count:>9} {regime:>6} {1e6 * t:>11.1f} {t / b:>6.2f} {checks:>12}")
    closed_loop()


def closed_loop() -> None:
    """CPU time of the notebook's Panda contour with and without avoid (min of 3, interleaved)."""
    panda = load_panda()
    plain, shapes = panda_obstacle_contour(panda)
    safe = avoid(plain, panda, shapes, margin=0.05)

    def run(field):
        ctrl = vfc.control.RobustVFC(field, **panda_hand_gains(panda))
        t = time.process_time()
        res = vfc.simulate(panda, ctrl, Q_REST, duration=8.0, friction=True, torque_limits=True)
        return time.process_time() - t, res

    best = {"plain": np.inf, "avoid": np.inf}
    for _ in range(4):  # the first round compiles
        for name, field in (("plain", plain), ("avoid", safe)):
            t, res = run(field)
            best[name] = min(best[name], t)
    reach = float(np.mean(safe.clearances(res.q) < safe.margin + safe.influence))
    print(
        f"closed loop, 8000 samples ({res.info['engine']}): {1e6 * best['plain'] / 8000:.1f} µs per sample "
        f"without avoid, {1e6 * best['avoid'] / 8000:.1f} with ({best['avoid'] / best['plain']:.2f}x), "
        f"{100 * reach:.0f} % of the samples in reach"
    )


if __name__ == "__main__":
    main()
