"""A task field of your own, compiled: its one body written once, with ``vfc_pin.law``.

Shows: the extension point of the fast path. A field subclass implements its
one public law method, ``velocity_and_jacobian(y)``; writing the arithmetic as
a plain function on float arrays and decorating it with ``vfc_pin.law``
compiles it (numba), and the method calls it. The simulator's compiled loop
(``engine="fastn"``) evaluates every field through that public method, so the
field runs there with its own body, compiled. Here: a limit cycle of the
Hopf form around a point of the paper's workspace, ν = k(r² − |d|²) d + ω J d
with d = y − c, and its exact Jacobian, checked against finite differences;
then the paper's arm follows it with the robust VFC.

Dependencies: vfc_pin (numba comes with it).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import vfc_pin as vfc


@vfc.law
def hopf(y, c, r, k, w, nu, D):
    """ν = k(r² − |d|²) d + w [−d1, d0] and Dν = k(r² − |d|²) I − 2k d dᵀ + w [[0, −1], [1, 0]], d = y − c."""
    d0, d1 = y[0] - c[0], y[1] - c[1]
    g = k * (r * r - d0 * d0 - d1 * d1)
    nu[0] = g * d0 - w * d1
    nu[1] = g * d1 + w * d0
    D[0, 0] = g - 2.0 * k * d0 * d0
    D[0, 1] = -2.0 * k * d0 * d1 - w
    D[1, 0] = -2.0 * k * d1 * d0 + w
    D[1, 1] = g - 2.0 * k * d1 * d1


class HopfCycle(vfc.fields.TaskField):
    """A circle of radius r [m] around c [m], attracting at rate k [1/(m² s)], travelled at ω [rad/s]."""

    dim = 2

    def __init__(self, center, radius, k=40.0, omega=0.5):
        self.c, self.r, self.k, self.w = (
            np.asarray(center, dtype=float),
            float(radius),
            float(k),
            float(omega),
        )

    def velocity_and_jacobian(self, y):
        """(ν [m/s], Dν [1/s]) at y [m]: the compiled body :func:`hopf`."""
        nu, D = np.empty(2), np.empty((2, 2))
        hopf(y, self.c, self.r, self.k, self.w, nu, D)
        return nu, D


def main() -> None:
    """Check Dν, time the body compiled and as Python, and run the paper's arm on the cycle."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    args = parser.parse_args()

    field = HopfCycle(center=(0.4, 0.25), radius=0.12)
    y = np.array([0.45, 0.3])
    _, D = field.velocity_and_jacobian(y)
    h = 1e-6
    fd = np.column_stack(
        [(field.velocity(y + h * e) - field.velocity(y - h * e)) / (2 * h) for e in np.eye(2)]
    )
    print(f"Dν against central differences: max error {np.max(np.abs(D - fd)):.2e} 1/s")

    # the same body as Python (what would run without numba) against the compiled one, per call
    buf = (np.empty(2), np.empty((2, 2)))
    for name, fn in (("compiled", hopf), ("as Python", hopf.py_func)):
        fn(y, field.c, field.r, field.k, field.w, *buf)
        t0 = time.perf_counter()
        for _ in range(2000):
            fn(y, field.c, field.r, field.k, field.w, *buf)
        print(f"body {name}: {(time.perf_counter() - t0) / 2000 * 1e6:.2f} µs per call")

    arm = vfc.paper_arm()
    ctrl = vfc.control.RobustVFC(
        vfc.fields.task_to_joint(field, arm),
        Mbar=np.diag([3.0, 0.2]),
        Kr=6.6,
        xi=0.025,
        sample_time=0.0025,
        torque_limits=arm.torque_limits,
    )
    res = vfc.simulate(arm, ctrl, np.deg2rad([45.0, 90.0]), duration=args.duration, friction=True)
    radius = np.linalg.norm(res.task_position - field.c, axis=1)
    tail = radius[len(radius) // 2 :]
    print(
        f"engine {res.info['engine']!r}; radius over the second half of the run: "
        f"{tail.min() * 1e3:.1f} to {tail.max() * 1e3:.1f} mm (the cycle: {field.r * 1e3:.0f} mm)"
    )


if __name__ == "__main__":
    main()
