"""The sensors: encoder quantization, seeded noise, and the velocity estimate."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._checks import FloatArray, choice, per_joint
from .._checks import seed as check_seed
from .._compiled import law
from ..exceptions import InputError
from ..robot import Robot


@law
def encoder_reading(
    a: FloatArray,
    step: FloatArray,
    inv_step: FloatArray,
    quantize: bool,
    noise: FloatArray,
    q_prev: FloatArray,
    inv_Ts: float,
    backward: bool,
    v: FloatArray,
    qm: FloatArray,
    vm: FloatArray,
) -> None:
    """The sensors' one body: encoder counts, noise and the velocity estimate, into ``qm`` and ``vm``.

    Joint coordinates a (nv,) [rad or m]: qm = Δ round(a / Δ) + n with the
    encoder step Δ = 2π / counts [rad/count] (``quantize``; round half to
    even, as NumPy) and the drawn noise n [rad]; vm = (qm − q_prev) / T_s
    [rad/s] (``backward``, with ``inv_Ts`` = 1 / T_s), else the true v.
    """
    for i in range(a.shape[0]):
        x = a[i]
        if quantize:
            x = step[i] * np.rint(x * inv_step[i])
        x = x + noise[i]
        qm[i] = x
        vm[i] = (x - q_prev[i]) * inv_Ts if backward else v[i]


class Sensors:
    """Encoders (quantization), seeded Gaussian noise, and the velocity estimate."""

    def __init__(
        self,
        robot: Robot,
        encoder_counts: Any,
        noise_std: Any,
        velocity: str,
        seed: int | None,
        sample_time: float,
    ) -> None:
        nv = robot.nv
        if encoder_counts is None:
            self.step: FloatArray | None = None
        else:
            counts = per_joint(encoder_counts, nv, "encoder_counts", "counts per revolution")
            if np.any(counts < 1):  # below one count per turn an encoder measures nothing
                raise InputError(
                    f"encoder_counts must be > 0 and at least 1 count per revolution, got {counts.tolist()}",
                    "encoder_counts",
                )
            self.step = 2.0 * np.pi / counts  # [rad/count]
            self.inv_step = counts / (2.0 * np.pi)
        self._ones = np.ones(nv)
        sd = np.zeros(nv) if noise_std is None else per_joint(noise_std, nv, "noise_std", "[rad]")
        if np.any(sd < 0):
            raise InputError(f"noise_std must be >= 0 [rad], got {sd.tolist()}", "noise_std")
        self.noise = sd if np.any(sd > 0) else None
        choice(velocity, ("true", "backward_difference"), "velocity")
        self.backward = velocity == "backward_difference"
        self.exact = self.step is None and self.noise is None
        self.rng = np.random.default_rng(check_seed(seed))
        self.robot = robot
        self.Ts = sample_time
        self.inv_Ts = 1.0 / sample_time
        self.neutral = robot.neutral()
        self.vector_space = robot.nq == robot.nv
        self.q_prev: FloatArray | None = None

    def measure(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(measure_q(q), measure_v(·, v)): on a vector space one call of :func:`encoder_reading`."""
        if self.exact or not self.vector_space or (self.backward and self.q_prev is None):
            q_meas = self.measure_q(q)
            return q_meas, self.measure_v(q_meas, v)
        qm, vm = np.empty_like(q), np.empty_like(v)
        prev = q if self.q_prev is None else self.q_prev  # (unread without the backward difference)
        encoder_reading(
            q, *self._counts(), self._noise(q.shape[0]), prev, self.inv_Ts, self.backward, v, qm, vm
        )
        return qm, vm

    def _counts(self) -> tuple[FloatArray, FloatArray, bool]:
        """(Δ, 1/Δ, quantize) for :func:`encoder_reading`."""
        if self.step is None:
            return self._ones, self._ones, False
        return self.step, self.inv_step, True

    def _noise(self, n: int) -> FloatArray:
        """This sample's drawn noise [rad] (zeros without noise; one draw of the seeded generator)."""
        if self.noise is None:
            return np.zeros(n)
        return self.noise * self.rng.standard_normal(n)

    def measure_q(self, q: FloatArray) -> FloatArray:
        """Encoder angles (rounded to the count) plus noise; q itself with ideal sensors."""
        if self.exact:
            return q
        a = q if self.vector_space else self.robot.difference(self.neutral, q)
        out, unused = np.empty_like(a), np.empty_like(a)
        encoder_reading(a, *self._counts(), self._noise(a.shape[0]), a, 0.0, False, a, out, unused)
        return out if self.vector_space else self.robot.integrate(self.neutral, out)

    def measure_v(self, q_meas: FloatArray, v_true: FloatArray) -> FloatArray:
        """The true velocity, or (q_k − q_{k−1}) / T_s of the measured positions."""
        if not self.backward:
            return v_true
        assert self.q_prev is not None
        if self.vector_space:
            q_again, v = np.empty_like(q_meas), np.empty_like(v_true)
            zero = np.zeros(q_meas.shape[0])
            encoder_reading(
                q_meas, zero, zero, False, zero, self.q_prev, self.inv_Ts, True, v_true, q_again, v
            )
            return v
        return self.robot.difference(self.q_prev, q_meas) * self.inv_Ts

    def start(self, q_meas: FloatArray, v0: FloatArray) -> None:
        """The sample before t = 0, consistent with the initial velocity v0."""
        self.q_prev = self.robot.integrate(q_meas, -self.Ts * v0)
