"""`avoid` for a Panda point attractor whose straight path meets an obstacle, and the price for a contour.

Run: ``python benchmarks/avoid_attractors.py`` (about 3 minutes; ``--duration`` for shorter runs).

The setups: the hand goes 0.45 m sideways from q_rest (``TaskPointAttractor``, 2 /s, 0.25 m/s, the
posture ``JointPointAttractor(q_rest, 1)`` in the null space); half way, a ball (r 35 mm), a cube (half
30 mm) or a vertical capsule (r 30 mm, 60 mm long) is centred on the straight path or 30 mm off it
in x and z (9 positions x 3 shapes = 27 setups). The plant: stick-slip friction, torque limits, the
robust VFC at 1 kHz, with the hand gains of ``tests/test_avoid_loop.py`` (M̄ = M(q_rest), K_r = 20,
ξ = 20 ms) and with ``suggest_gains``. Each row: how many setups end within 5 mm of the goal after
``--duration`` s, the worst final distance, the smallest link-obstacle clearance (margin 50 mm), how
close any joint came to its limits, and in how many the controller's constructor gave a ``GainWarning``.

Then the notebook's contour (the Panda circle past a ball and a box, 8 s): the largest distance to
the circle after 3 s and the smallest clearance, for the same options: why a contour keeps the
yield and the circulation off.
"""

from __future__ import annotations

import argparse
import itertools
import platform
import warnings

import numpy as np
from _cases import Q_REST, load_panda, panda_hand_gains, panda_obstacle_contour

import vfc_pin as vfc
from vfc_pin.fields import Box, Capsule, Sphere, avoid

OPTIONS = {
    "neither (σ = 0, ψ = 0)": {"null_yield": 0.0, "circulation": 0.0},
    "yield (σ = 1, ψ = 0)": {"null_yield": 1.0, "circulation": 0.0},
    "both (σ = 1, ψ = 0.25)": {"null_yield": 1.0, "circulation": 0.25},
}


def run(panda, field, duration, tuned):
    """The closed loop (hand gains, the tests', or suggest_gains) and whether the constructor warned."""
    if tuned:
        kwargs = vfc.tuning.suggest_gains(panda, 0.001, field, Q_REST).controller_kwargs()
    else:
        kwargs = panda_hand_gains(panda)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", vfc.tuning.GainWarning)
        ctrl = vfc.control.RobustVFC(field, **kwargs)
    res = vfc.simulate(panda, ctrl, Q_REST, duration=duration, friction=True, torque_limits=True)
    return res, bool(caught)


def setups(start, goal):
    """The 27 obstacles: three shapes at nine positions around the path's middle."""
    for dx, dz, shape in itertools.product(
        (-0.03, 0.0, 0.03), (-0.03, 0.0, 0.03), ("ball", "cube", "capsule")
    ):
        c = 0.5 * (start + goal) + [dx, 0.0, dz]
        yield {
            "ball": Sphere(c, 0.035),
            "cube": Box(c, [0.03, 0.03, 0.03]),
            "capsule": Capsule(c - [0.0, 0.0, 0.03], c + [0.0, 0.0, 0.03], 0.03),
        }[shape]


def main() -> None:
    """Print both tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=6.0)
    args = parser.parse_args()
    panda = load_panda()
    posture = vfc.fields.JointPointAttractor(Q_REST, 1.0, robot=panda)
    start = panda.task_position(Q_REST)
    goal = start + [0.0, 0.45, 0.0]
    attractor = vfc.fields.TaskPointAttractor(goal, 2.0, max_speed=0.25)
    plain = vfc.fields.task_to_joint(attractor, panda, nullspace=posture)
    print(f"vfc_pin {vfc.__version__}, Python {platform.python_version()}, {platform.machine()}")
    print(f"\nPoint attractor, 27 setups, {args.duration:g} s:\n")
    lo, hi = panda.model.lowerPositionLimit, panda.model.upperPositionLimit
    print(
        "| gains | option | within 5 mm | worst final [mm] | smallest clearance [mm] "
        "| closest to a joint limit [rad] | constructor warned |"
    )
    print("|---|---|---|---|---|---|---|")
    for tuned in (False, True):
        for name, kw in OPTIONS.items():
            final, clear, inside, warned = [], [], [], 0
            for obstacle in setups(start, goal):
                field = avoid(plain, panda, obstacle, **kw)
                res, w = run(panda, field, args.duration, tuned)
                final.append(res.distance[-1])
                clear.append(field.clearances(res.q).min())
                inside.append(np.minimum(res.q - lo, hi - res.q).min())
                warned += w
            final, clear = 1e3 * np.array(final), 1e3 * np.array(clear)
            gains = "suggest_gains" if tuned else "hand (the tests')"
            print(
                f"| {gains} | {name} | {int((final < 5.0).sum())} / {final.size} | {final.max():.1f} "
                f"| {clear.min():.1f} | {min(inside):.2f} | {warned} / {final.size} |"
            )
    contour, shapes = panda_obstacle_contour(panda)
    print("\nThe notebook's contour past a ball and a box, 8 s, hand gains:\n")
    print("| option | largest distance after 3 s [mm] | smallest clearance [mm] |")
    print("|---|---|---|")
    for name, kw in {**OPTIONS, "circulation alone (σ = 0, ψ = 0.25)": {"circulation": 0.25}}.items():
        field = avoid(contour, panda, shapes, **kw)
        res, _ = run(panda, field, 8.0, False)
        far = 1e3 * res.distance[res.t > 3.0].max()
        print(f"| {name} | {far:.1f} | {1e3 * field.clearances(res.q).min():.1f} |")


if __name__ == "__main__":
    main()
