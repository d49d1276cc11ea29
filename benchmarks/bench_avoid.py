"""Cost of ``avoid`` per sample against the field it wraps, on Panda (7 joints), 1 to 8 obstacles.

Run: ``python benchmarks/bench_avoid.py``. Each figure is the minimum over repeats of ``timeit``,
the repeats of all rows interleaved round-robin (``bench_fields.interleaved_best``); the ratio divides
``avoid(field).velocity_and_rate`` by the wrapped ``field.velocity_and_rate`` timed in the same rounds.

Two regimes per obstacle count:
  far   every obstacle out of reach: the clearance check alone (one forward-kinematics pass, the
        cover points and their distances), then the wrapped field's own arrays.
  near  one obstacle in reach of the hand (the others far): the check, one
        ``computeJointJacobiansTimeVariation`` and the compiled push with its exact β.
The target of the issue: <= 2x the wrapped field for up to 8 obstacles.
"""

from __future__ import annotations

import argparse
import platform

import numpy as np
from _cases import Q_REST, panda_circle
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


def main() -> None:
    """Print the table: per-sample time of the wrapped field and of avoid, and their ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30)
    args = parser.parse_args()
    panda, jf = panda_circle()
    q = Q_REST + np.array([0.1, 0.2, -0.1, 0.3, 0.1, -0.2, 0.1])
    v = np.linspace(-0.5, 0.5, 7)
    fields = {}
    for count in (1, 2, 4, 8):
        for near in (False, True):
            f = avoid(jf, panda, obstacles(count, near))
            f.velocity_and_rate(q, v)  # compile (numba caches on disk) and check the regime
            assert (f.last_active > 0) == near, (count, near, f.last_active)
            fields[(count, near)] = f
    fns = {"wrapped": lambda: jf.velocity_and_rate(q, v)}
    fns.update({key: (lambda f=f: f.velocity_and_rate(q, v)) for key, f in fields.items()})
    best = interleaved_best(fns, args.repeat)
    base = best["wrapped"]
    print(f"vfc_pin {vfc.__version__}, Python {platform.python_version()}, {platform.machine()}")
    print(f"Panda, circle_3d + posture (task_to_joint): {1e6 * base:.1f} µs per velocity_and_rate")
    print(f"{'obstacles':>9} {'regime':>6} {'avoid [µs]':>11} {'ratio':>6}")
    for (count, near), _ in fields.items():
        t = best[(count, near)]
        print(f"{count:>9} {'near' if near else 'far':>6} {1e6 * t:>11.1f} {t / base:>6.2f}")


if __name__ == "__main__":
    main()
