"""The payload study (``vfc-pin sweep payload``): tracking error versus a mass at the tip of the plant."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...robot import paper_arm
from ..setup import DURATION, XIS, paper_run
from ._shared import (
    STABLE_DISTANCE,
    StudyResult,
    collects_warnings,
    is_stable,
    need_positive,
    new_figure,
    study_times,
    sweep_table,
    values,
    warn_unreached,
    write_files,
)


def _elbow_hold_limit() -> float:
    """The payload [kg] whose weight, with the forearm level, needs the elbow's whole torque limit."""
    arm = paper_arm()
    q = np.array([0.0, np.pi / 2])  # q1 + q2 = 90 deg: forearm horizontal, the largest gravity torque
    g2 = float(arm.gravity_torque(q)[1])
    per_kg = float(arm.with_payload(1.0).gravity_torque(q)[1]) - g2
    return (float(arm.torque_limits[1]) - g2) / per_kg


@collects_warnings
def payload_study(
    masses: Sequence[float] | None = None,
    *,
    xi: Sequence[float] = XIS,
    duration: float = DURATION,
    transient: float | None = None,
    stable_distance: float = STABLE_DISTANCE,
    executor: Any = None,
    max_workers: int | None = None,
    progress: bool | None = None,
    out: str | Path | None = None,
    figure: bool = True,
) -> StudyResult:
    """Tracking error versus a payload at the tip (plant ``arm.with_payload(m)``, controller unchanged).

    Args:
        masses: payload masses [kg]; default 0, 0.5, ..., 5.
        xi: observer time constants ξ [s] (one curve each).
        duration: simulated time per run [s].
        transient: [s] left out of the residual metrics, shorter than
            ``duration`` (default: 10 s, or half the run if that is shorter).
        stable_distance: [m] a run *tracks* the circle if it stays this close
            after the transient (column ``stable``).
        executor: as for :func:`vfc_pin.sweep`.
        max_workers: processes of the local pool.
        progress: progress bar.
        out: folder for ``payload_study.csv``, ``.png``, ``.json``.
        figure: draw the PNG.

    Returns:
        StudyResult: the table (``xi``, ``payload``, the metrics, ``stable``)
        and ``info``: ``elbow_hold_limit_kg`` (the payload whose weight with
        the forearm level takes the elbow's whole 15 N m: beyond it the
        saturated elbow cannot follow the whole circle) and per ξ the
        ``heaviest_tracked_kg``, ``lightest_lost_kg`` and the metric lists.
    """
    duration, transient = study_times(duration, transient)
    ms = values(np.linspace(0.0, 5.0, 11) if masses is None else masses, "masses", "kg", strict=False)
    xis = values(xi, "xi", "s")
    run = functools.partial(paper_run, duration=float(duration))
    table = sweep_table(
        run,
        {"xi": xis, "payload": ms},
        executor,
        max_workers=max_workers,
        transient=transient,
        progress=progress,
    )
    table["stable"] = is_stable(table, stable_distance)
    hold = _elbow_hold_limit()
    info: dict[str, Any] = {
        "not_reached": warn_unreached(table, duration),
        "duration": float(duration),
        "transient": float(transient),
        "stable_distance": stable_distance,
        "elbow_hold_limit_kg": hold,
        "per_xi": {},
    }
    for x in xis:
        t = table[table["xi"] == x].sort_values("payload")
        tracked = t.loc[t["stable"], "payload"]
        lost = t.loc[~t["stable"], "payload"]
        info["per_xi"][f"{x:g}"] = {
            "heaviest_tracked_kg": float(tracked.max()) if len(tracked) else None,
            "lightest_lost_kg": float(lost.min()) if len(lost) else None,
            "payload": t["payload"].tolist(),
            "rms_velocity_error_1": t["rms_velocity_error_1"].astype(float).round(6).tolist(),
            "rms_velocity_error_2": t["rms_velocity_error_2"].astype(float).round(6).tolist(),
            "max_distance": t["max_distance"].astype(float).round(6).tolist(),
            "saturation_fraction": t["saturation_fraction"].astype(float).round(4).tolist(),
        }

    def draw(png: Path) -> None:
        cols = ("rms_velocity_error_1", "rms_velocity_error_2", "max_distance")
        for col in cols:  # every panel has a log axis
            need_positive(table[col], col.replace("_", " "))
        fig, axes = new_figure(3, 4.3, 3.8)
        for k, x in enumerate(xis):
            t = table[table["xi"] == x].sort_values("payload")
            m = t["payload"].to_numpy(float)
            st = t["stable"].to_numpy(bool)
            for ax, col in zip(axes, cols, strict=True):
                y = t[col].astype(float).to_numpy() * (1e3 if col == "max_distance" else 1.0)
                ax.plot(m, y, "-", color=f"C{k}", lw=1, alpha=0.6)
                ax.plot(m[st], y[st], "o", color=f"C{k}", ms=5, label=f"ξ = {x * 1e3:g} ms")
                ax.plot(m[~st], y[~st], "o", color=f"C{k}", ms=5, mfc="none")
        for ax in axes:
            ax.axvline(hold, color="0.4", ls=":", lw=1)
            ax.set_xlabel("payload at the tip [kg]")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
        axes[0].set_ylabel(f"RMS $e_{{r,1}}$ after {transient:g} s [rad/s]")
        axes[1].set_ylabel(f"RMS $e_{{r,2}}$ after {transient:g} s [rad/s]")
        axes[2].set_ylabel("max distance to the circle [mm]")
        axes[0].plot([], [], "o", color="0.5", mfc="none", label="off the circle (not tracked)")
        axes[0].plot([], [], ":", color="0.4", label=f"elbow limit holds {hold:.2f} kg level")
        axes[0].legend(fontsize=7)
        fig.suptitle("Tracking error vs payload (plant only; controller unchanged: M̄ = diag(3.0, 0.2))")
        fig.savefig(png, dpi=120)

    paths = write_files("payload", table, info, out, draw, figure)
    return StudyResult("payload", table, info, paths)
