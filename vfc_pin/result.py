"""`SimulationResult`: one closed-loop run as arrays, its metrics, and `.npz` I/O."""

from __future__ import annotations

import json
import math
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ._checks import FloatArray, describe, positive_scalar, real
from ._files import atomic_write, output_path
from .exceptions import InputError, ResultFileError

#: default transient [s] of :meth:`SimulationResult.summary` (or half the run, if shorter)
DEFAULT_TRANSIENT = 5.0
#: default distance [m] that counts as having the curve: a run never within it, or within it and
#: later beyond it, has lost it. An arm that tracks with errors of a few cm (the paper's arm at
#: ξ = 80 ms: 3 cm) has not; one that falls or flails has
LOST_DISTANCE = 0.05
#: the most bytes of arrays :meth:`SimulationResult.load` reads unless given ``max_bytes``
MAX_LOAD_BYTES = 2**31


def _lost_args(reach_tol: Any, lost_distance: Any) -> tuple[float, float]:
    r = positive_scalar(reach_tol, "reach_tol", "m")
    lost = positive_scalar(lost_distance, "lost_distance", "m")
    if lost < r:
        raise InputError(
            f"lost_distance = {lost:g} m must be >= reach_tol = {r:g} m (leaving the curve means going "
            "farther than being on it)",
            "lost_distance",
        )
    return r, lost


@dataclass
class SimulationResult:
    """A sampled closed-loop run: one row per controller sample t_k = k T_s.

    Shapes: N samples, nq = configuration size, nv = tangent size, m = task dim.

    Attributes:
        t: (N,) sample times [s].
        q: (N, nq) true configuration at t_k.
        v: (N, nv) true joint velocity at t_k [rad/s].
        q_measured: (N, nq) configuration the controller saw (encoders, noise).
        v_measured: (N, nv) velocity the controller saw (true or backward difference).
        tau_command: (N, nv) torque the controller asked for [N m].
        tau: (N, nv) torque that acted over [t_k, t_k+1) (after actuator limits) [N m].
        desired_velocity: (N, nv) ϑ(q_k) at the true q [rad/s].
        velocity_error: (N, nv) e_r = ϑ(q) − q̇ at the true state [rad/s].
        task_position: (N, m) y(q_k) [m].
        distance: (N,) distance of y to the field's curve or point [m], NaN if it has none.
        internals: controller internals per sample, e.g. ``{"eta_bar": (N, nv), "w": (N, nv)}``.
        sample_time: T_s [s].
        torque_limits: (nv,) actuator limits of the plant [N m], inf where none.
        robot_name: name of the plant.
        robot_hash: the plant's kinematic identity (:func:`vfc_pin._identity.kinematic_hash`;
            "" if unknown): the viewer refuses to draw the result on a robot with another.
        info: free-form description (controller, field, plant options), each
            entry one short line: ``info["controller"]`` names the controller,
            its scalar gains and its field (:func:`one_line`).
        parameters: the full description behind ``info``:
            ``parameters["controller"]`` is the controller's whole ``repr``
            (M̄ and every gain). Saved in the ``.npz`` metadata, like ``info``.
        diverged: True if the run stopped because it blew up.
        diverged_time: when it did [s] (NaN if not).
        diverged_reason: why ("" if not).
        orientation_error: (N,) the pose field's orientation error [rad] (the angle to the
            held rotation, or between the tool axis and its direction); NaN when the field
            has no orientation part; None if not recorded.
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray
    q_measured: FloatArray
    v_measured: FloatArray
    tau_command: FloatArray
    tau: FloatArray
    desired_velocity: FloatArray
    velocity_error: FloatArray
    task_position: FloatArray
    distance: FloatArray
    sample_time: float
    torque_limits: FloatArray
    internals: dict[str, FloatArray] = field(default_factory=dict)
    robot_name: str = ""
    info: dict[str, Any] = field(default_factory=dict)
    diverged: bool = False
    diverged_time: float = float("nan")
    diverged_reason: str = ""
    orientation_error: FloatArray | None = None
    robot_hash: str = ""
    parameters: dict[str, Any] = field(default_factory=dict)

    _ARRAYS = (
        "t",
        "q",
        "v",
        "q_measured",
        "v_measured",
        "tau_command",
        "tau",
        "desired_velocity",
        "velocity_error",
        "task_position",
        "distance",
        "torque_limits",
    )

    def __len__(self) -> int:
        """Number of samples N."""
        return int(self.t.shape[0])

    @property
    def nq(self) -> int:
        """Configuration size."""
        return int(self.q.shape[1])

    @property
    def nv(self) -> int:
        """Tangent size."""
        return int(self.v.shape[1])

    @property
    def duration(self) -> float:
        """Simulated time covered [s]."""
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0

    def after(self, transient: float) -> np.ndarray:
        """Boolean mask of the samples with t >= ``transient`` [s] (a finite number)."""
        tr = real(transient, "transient", "s")
        return np.asarray(self.t >= self.t[0] + tr) if len(self) else np.zeros(0, dtype=bool)

    def saturated(self) -> np.ndarray:
        """(N, nv) mask of samples where the command exceeded the plant's limits."""
        return np.asarray(np.abs(self.tau_command) > self.torque_limits * (1 + 1e-12))

    # ------------------------------------------------------------------ metrics
    def _distance_or_none(self) -> FloatArray | None:
        """The distance if the run has one at every sample (a curve or point), else None."""
        d = self.distance
        if len(self) == 0 or not np.all(np.isfinite(d)):
            return None
        return d

    def time_to_reach(self, tol: float = 2e-3) -> float:
        """First time [s] the distance to the curve (or point) is below ``tol`` [m]; NaN if never.

        Only the first entry: the run may leave the curve again afterwards.
        :meth:`settle_time` says from when it stays, and ``summary()["lost"]``
        whether it left by more than ``lost_distance``.
        """
        tol = positive_scalar(tol, "tol", "m", allow_zero=True)
        d = self._distance_or_none()
        if d is None:
            return float("nan")
        below = np.nonzero(d < tol)[0]
        return float(self.t[below[0]]) if len(below) else float("nan")

    def settle_time(self, tol: float = 2e-3) -> float:
        """Time [s] from which the distance stays below ``tol`` [m] to the end of the run.

        The first sample of the final stretch within ``tol``; NaN if the last
        sample is not within it (the run ends off the curve), or if the run
        has no curve or point. Compare :meth:`time_to_reach`, the first entry.
        """
        tol = positive_scalar(tol, "tol", "m", allow_zero=True)
        d = self._distance_or_none()
        if d is None or not d[-1] < tol:
            return float("nan")
        outside = np.nonzero(~(d < tol))[0]
        return float(self.t[outside[-1] + 1]) if len(outside) else float(self.t[0])

    def lost(self, reach_tol: float = 2e-3, lost_distance: float = LOST_DISTANCE) -> bool | None:
        """Whether the run lost its curve (or point), judged on the distance [m].

        Lost: never within ``lost_distance``, or within it and farther than
        ``lost_distance`` at some later sample. A run that follows its curve a
        centimetre off is not lost (it has not reached it within ``reach_tol``
        either: :meth:`time_to_reach` and :meth:`settle_time` say that); one
        that falls or flails is. None if the run has no curve or point to be
        on. A diverged run that had a curve is lost.

        Args:
            reach_tol: "on the curve" [m]; only checked (``lost_distance`` must
                not be below it).
            lost_distance: the distance [m] that counts as having the curve.
        """
        reach_tol, lost_distance = _lost_args(reach_tol, lost_distance)
        d = self._distance_or_none()
        if d is None:
            return None if len(self) == 0 or not np.any(np.isfinite(self.distance)) else True
        near = np.nonzero(d < lost_distance)[0]
        if not len(near) or self.diverged:
            return True
        return bool(np.any(d[near[0] :] > lost_distance))

    def _transient(self, transient: float | None) -> float:
        """The transient [s]: finite, >= 0, and shorter than the run unless the run diverged."""
        if transient is None:
            return min(DEFAULT_TRANSIENT, self.duration / 2.0)
        tr = positive_scalar(transient, "transient", "s", allow_zero=True)
        if tr >= self.duration and not self.diverged and len(self):
            raise InputError(
                f"transient = {tr:g} s is not shorter than the run ({self.duration:g} s): no sample would be "
                "left for the metrics after it; pass a shorter transient or simulate longer",
                "transient",
            )
        return tr

    def summary(
        self, transient: float | None = None, reach_tol: float = 2e-3, lost_distance: float = LOST_DISTANCE
    ) -> dict[str, Any]:
        """Metrics of the run.

        Args:
            transient: samples before this time [s] are left out of the
                residual metrics (the approach to the curve); must be finite,
                >= 0 and shorter than the run (a diverged run, cut short, may
                end before it: its residual metrics are then NaN). Default:
                5 s, or half the run if that is shorter.
            reach_tol: distance [m] that counts as "on the curve".
            lost_distance: distance [m] that counts as having the curve: a run
                never within it, or within it and later beyond it, is lost
                (>= ``reach_tol``; default 5 cm).

        Returns:
            A flat dict:

            - ``samples``, ``duration`` [s];
            - ``rms_velocity_error`` (norm over joints), ``rms_velocity_error_{i}``,
              ``max_velocity_error_{i}`` per joint i [rad/s], after the transient;
            - ``max_distance``, ``rms_distance`` [m] after the transient;
            - ``on_curve_fraction``: share of the samples after the transient
              within ``reach_tol``;
            - ``time_to_reach`` [s]: the *first* time within ``reach_tol``
              (the run may leave again); ``settle_time`` [s]: from when it
              stays within ``reach_tol`` to the end (NaN if it ends outside);
            - ``lost``: never within ``lost_distance``, or within it and later
              farther than it (None without a curve or point): a run a
              centimetre off its curve is not lost, but neither reached
              (``time_to_reach``) nor settled at a 2 mm ``reach_tol``;
            - ``saturation_fraction`` (share of samples with any joint
              saturated), ``peak_torque_{i}`` [N m];
            - ``diverged`` (numerical blow-up only: a run can lose the curve
              without diverging), ``diverged_time`` [s] and ``diverged_reason``;
            - with an orientation error recorded (pose fields), also
              ``max_orientation_error`` and ``rms_orientation_error`` [rad]
              after the transient.

            Distance metrics are NaN (``lost`` None) for a run without a
            curve or point.

        Raises:
            InputError: ``transient`` not finite, negative or not shorter than
                the run; ``reach_tol`` or ``lost_distance`` not > 0, or
                ``lost_distance`` < ``reach_tol``.
        """
        reach_tol, lost_distance = _lost_args(reach_tol, lost_distance)
        tr = self._transient(transient)
        out: dict[str, Any] = {
            "samples": len(self),
            "duration": self.duration,
            "diverged": bool(self.diverged),
            "diverged_time": float(self.diverged_time),
            "diverged_reason": self.diverged_reason,
        }
        if len(self) == 0:
            return out
        m = self.after(tr)
        e = self.velocity_error[m]
        ok = e.shape[0] > 0
        nan = float("nan")
        out["rms_velocity_error"] = float(np.sqrt(np.mean(np.sum(e**2, axis=1)))) if ok else nan
        for i in range(self.nv):
            out[f"rms_velocity_error_{i + 1}"] = float(np.sqrt(np.mean(e[:, i] ** 2))) if ok else nan
            out[f"max_velocity_error_{i + 1}"] = float(np.max(np.abs(e[:, i]))) if ok else nan
        d_all = self._distance_or_none()
        d = d_all[m] if d_all is not None and ok else None
        out["max_distance"] = float(np.max(d)) if d is not None else nan
        out["rms_distance"] = float(np.sqrt(np.mean(d**2))) if d is not None else nan
        out["on_curve_fraction"] = float(np.mean(d < reach_tol)) if d is not None else nan
        out["time_to_reach"] = self.time_to_reach(reach_tol)
        out["settle_time"] = self.settle_time(reach_tol)
        out["lost"] = self.lost(reach_tol, lost_distance)
        out["saturation_fraction"] = float(np.mean(np.any(self.saturated(), axis=1)))
        for i in range(self.nv):
            out[f"peak_torque_{i + 1}"] = float(np.max(np.abs(self.tau[:, i])))
        oe = self.orientation_error
        if oe is not None and np.any(np.isfinite(oe)):
            a = oe[m]
            out["max_orientation_error"] = float(np.max(a)) if ok else float("nan")
            out["rms_orientation_error"] = float(np.sqrt(np.mean(a**2))) if ok else float("nan")
        return out

    # ------------------------------------------------------------------ I/O
    _META: ClassVar[dict[str, Any]] = {
        "sample_time": (int, float),
        "robot_name": str,
        "info": dict,
        "diverged": bool,
        "diverged_time": (int, float, type(None)),
        "diverged_reason": str,
        "robot_hash": str,
        "parameters": dict,
    }

    def save(self, path: str | Path) -> Path:
        """Write every array, the internals and the metadata to one ``.npz`` (atomically).

        A name without the ``.npz`` suffix gets it. Raises InputError for a
        path whose folder does not exist, OutputError if it cannot be written.
        """
        out = output_path(path, "path")
        if out.suffix != ".npz":
            out = out.with_name(out.name + ".npz")
        arrays = {k: getattr(self, k) for k in self._ARRAYS}
        arrays.update({f"internal__{k}": v for k, v in self.internals.items()})
        if self.orientation_error is not None:
            arrays["orientation_error"] = self.orientation_error
        meta = {k: getattr(self, k) for k in self._META}
        text = np.array(json.dumps(meta, default=str))

        def write(tmp: Path) -> None:
            with open(tmp, "wb") as f:
                np.savez_compressed(f, __meta__=text, **arrays)

        return atomic_write(out, write, "path")

    @classmethod
    def load(cls, path: str | Path, max_bytes: int = MAX_LOAD_BYTES) -> SimulationResult:
        """Read a result written by :meth:`save`, checking the file before its arrays are read.

        The arrays' headers are read first: each must be numeric, hold the
        data it declares, have the shape its role needs (N samples, nq, nv,
        m consistent across them) and all together at most ``max_bytes``.

        Raises:
            InputError: ``path`` is not a file.
            ResultFileError: the file is not a result (not a zip, a missing or
                malformed array or metadata, inconsistent shapes, more than
                ``max_bytes`` of arrays); the message names the file.
        """
        try:
            p = Path(path).expanduser()
        except TypeError as exc:
            raise InputError(f"path must be a file path, got {describe(path)}", "path") from exc
        if not p.is_file():
            raise InputError(f"path: no result file at {str(p)!r}", "path")
        limit = positive_scalar(max_bytes, "max_bytes", "bytes")
        try:
            shapes = _npz_headers(p)
            _check_layout(shapes, limit)
            with np.load(p, allow_pickle=False) as z:
                meta = json.loads(str(z["__meta__"][()]))
                arrays = {k: np.array(z[k]) for k in shapes if k != "__meta__"}
        except ResultFileError as exc:
            raise ResultFileError(f"{p}: {exc}", "path") from exc
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
            raise ResultFileError(
                f"{p}: not a readable result file ({type(exc).__name__}: {exc})", "path"
            ) from exc
        if not isinstance(meta, dict):
            raise ResultFileError(
                f"{p}: its metadata is {type(meta).__name__}, expected a JSON object", "path"
            )
        kw: dict[str, Any] = {}
        for key, types in cls._META.items():
            if key in meta:
                why = _meta_problem(key, meta[key], types)
                if why:
                    raise ResultFileError(
                        f"{p}: metadata {key!r} = {meta[key]!r} is not valid: {why}, got "
                        f"{type(meta[key]).__name__}",
                        "path",
                    )
                kw[key] = meta[key]
        if "sample_time" not in kw:
            raise ResultFileError(f"{p}: its metadata lacks 'sample_time'", "path")
        if kw.get("diverged_time") is None:
            kw["diverged_time"] = math.nan
        internals = {k[len("internal__") :]: v for k, v in arrays.items() if k.startswith("internal__")}
        core: dict[str, Any] = {k: arrays[k] for k in cls._ARRAYS}
        return cls(**core, internals=internals, orientation_error=arrays.get("orientation_error"), **kw)

    def __repr__(self) -> str:
        """Size, robot and divergence."""
        state = f", diverged at {self.diverged_time:.3f} s ({self.diverged_reason})" if self.diverged else ""
        return (
            f"SimulationResult({self.robot_name!r}, {len(self)} samples, T_s={self.sample_time:g} s{state})"
        )


_META_MEANING = {
    "sample_time": "a finite number > 0 [s]",
    "robot_name": "text",
    "info": "a JSON object",
    "diverged": "true or false",
    "diverged_time": "a number [s] or null",
    "diverged_reason": "text",
    "robot_hash": "text",
    "parameters": "a JSON object",
}

#: the longest value :func:`one_line` keeps in full, and the longest line it returns
_SHORT_VALUE, _SHORT_LINE = 24, 160


def _split_args(text: str) -> list[str]:
    """The top-level comma-separated pieces of ``text`` (brackets and quotes respected)."""
    pieces, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif ch == "," and depth == 0:
            pieces.append(text[start:i].strip())
            start = i + 1
    pieces.append(text[start:].strip())
    return [p for p in pieces if p]


def _short_value(value: str, nested: bool) -> str:
    if len(value) <= _SHORT_VALUE:
        return value
    if value.startswith(("[", "(", "{")):
        return value[0] + "…" + value[-1]
    name, paren, rest = value.partition("(")
    if paren and name.isidentifier() and value.endswith(")"):
        if not nested:
            return f"{name}(…)"
        args = _split_args(rest[:-1])
        first = _short_value(args[0], False) if args else ""
        return f"{name}({first}{', …' if len(args) > 1 else ''})"
    return value[: _SHORT_VALUE - 1] + "…"


def one_line(text: str) -> str:
    """A ``repr`` such as ``RobustVFC(Mbar=[[...]], ..., field=...)`` shortened to one line.

    Short arguments are kept; long lists become ``[…]`` and long nested calls
    ``Name(Inner(…), …)``, so a 7-joint controller's M̄ does not fill the
    line. At most 160 characters.
    """
    flat = " ".join(text.split())
    name, paren, rest = flat.partition("(")
    if not (paren and flat.endswith(")")) or len(flat) <= _SHORT_LINE:
        return flat if len(flat) <= _SHORT_LINE else flat[: _SHORT_LINE - 1] + "…"
    args = []
    for arg in _split_args(rest[:-1]):
        key, eq, value = arg.partition("=")
        if eq and key.isidentifier():
            args.append(f"{key}={_short_value(value, True)}")
        else:
            args.append(_short_value(arg, True))
    short = f"{name}({', '.join(args)})"
    return short if len(short) <= _SHORT_LINE else short[: _SHORT_LINE - 2] + "…)"


def _meta_problem(key: str, value: Any, types: Any) -> str:
    """Why ``value`` cannot be the metadata field ``key`` ("" if it can): its type, then its range.

    ``bool`` is an ``int`` to Python, but ``true`` is not a number of seconds:
    a boolean is accepted only where the field is a boolean.
    """
    expected = f"expected {_META_MEANING.get(key, types)}"
    if isinstance(value, bool) and types is not bool:
        return expected
    if not isinstance(value, types):
        return expected
    if key == "sample_time" and not (math.isfinite(value) and value > 0):
        return expected
    if key == "diverged_time" and value is not None and math.isinf(value):
        return expected
    return ""


def _npz_headers(path: Path) -> dict[str, tuple[tuple[int, ...], np.dtype[Any], int]]:
    """name -> (shape, dtype, bytes the zip member holds) of each array, from the headers alone."""
    out: dict[str, tuple[tuple[int, ...], np.dtype[Any], int]] = {}
    with zipfile.ZipFile(path) as zf:
        for info in zf.infolist():
            if not info.filename.endswith(".npy"):
                raise ResultFileError(
                    f"unexpected member {info.filename!r} (a result holds .npy arrays only)"
                )
            with zf.open(info) as f:
                version = np.lib.format.read_magic(f)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(f)
                elif version == (2, 0):
                    shape, _, dtype = np.lib.format.read_array_header_2_0(f)
                else:
                    raise ResultFileError(
                        f"array {info.filename!r} has the unsupported .npy version {version}"
                    )
                held = int(info.file_size) - f.tell()  # the data bytes after the header
            out[info.filename[: -len(".npy")]] = (tuple(shape), dtype, held)
    return out


def _check_layout(shapes: dict[str, tuple[tuple[int, ...], np.dtype[Any], int]], max_bytes: float) -> None:
    """Raise ResultFileError unless the arrays are those of a result, with consistent, bounded shapes."""
    missing = [k for k in ("__meta__", *SimulationResult._ARRAYS) if k not in shapes]
    if missing:
        raise ResultFileError(f"it lacks the array(s) {', '.join(missing)}: is it a SimulationResult file?")
    total = 0
    for name, (shape, dtype, held) in shapes.items():
        if dtype.hasobject:
            raise ResultFileError(f"array {name!r} holds Python objects (refused: loading them runs code)")
        nbytes = math.prod(shape) * dtype.itemsize
        if nbytes > held:
            raise ResultFileError(f"array {name!r} declares {shape} ({nbytes} bytes) but holds {held} bytes")
        total += nbytes
        if name != "__meta__" and dtype.kind not in "fiub":
            raise ResultFileError(f"array {name!r} has dtype {dtype}, expected numbers")
    if total > max_bytes:
        raise ResultFileError(
            f"its arrays take {total / 1e9:.3g} GB, more than max_bytes = {max_bytes / 1e9:.3g} GB; "
            "pass a larger max_bytes to load it"
        )
    if shapes["__meta__"][0] != () or shapes["__meta__"][1].kind != "U":
        raise ResultFileError("its metadata '__meta__' is not a text scalar")
    t = shapes["t"][0]
    if len(t) != 1:
        raise ResultFileError(f"'t' has shape {t}, expected (N,)")
    n = t[0]
    nq = shapes["q"][0][1] if len(shapes["q"][0]) == 2 else -1
    nv = shapes["v"][0][1] if len(shapes["v"][0]) == 2 else -1
    m = shapes["task_position"][0][1] if len(shapes["task_position"][0]) == 2 else -1
    want = {
        "q": (n, nq),
        "q_measured": (n, nq),
        "v": (n, nv),
        "v_measured": (n, nv),
        "tau_command": (n, nv),
        "tau": (n, nv),
        "desired_velocity": (n, nv),
        "velocity_error": (n, nv),
        "task_position": (n, m),
        "distance": (n,),
        "torque_limits": (nv,),
        "orientation_error": (n,),
    }
    for name, shape in want.items():
        if name in shapes and (
            shapes[name][0] != shape or min(shape) < 0 or (len(shape) == 2 and shape[1] < 1)
        ):
            raise ResultFileError(
                f"array {name!r} has shape {shapes[name][0]}, expected {shape} "
                f"(N = {n} samples, nq = {nq}, nv = {nv}, m = {m})"
            )
    for name, (shape, _, _) in shapes.items():
        if name.startswith("internal__") and (len(shape) < 1 or shape[0] != n):
            raise ResultFileError(
                f"internal {name[len('internal__') :]!r} has shape {shape}, expected (N = {n}, ...)"
            )
