"""The comparison's runs: one controller under one condition, the whole study, its files and its command.

Part of :mod:`vfc_pin.paper.compare` (its docstring describes the study).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..._files import folder_argument
from ...control import CircleTrajectory
from ...exceptions import InputError
from ...result import SimulationResult
from ...robot import Robot, paper_arm
from ..setup import simulate_paper
from .conditions import (
    CONTROLLERS,
    K_THETA,
    RETIME_E0,
    Condition,
    conditions,
    holding_torque,
    make_controller,
    reference,
)
from .figures import errors_figure, paths_figure
from .metrics import findings, path_metrics

if TYPE_CHECKING:
    import pandas as pd

#: simulated time of a run [s]: a lap at c0 takes 2π r0 / c0 = 12.6 s, more when a run falls behind
DURATION = 30.0


@dataclass
class ComparisonRun:
    """One run of the study: condition, controller, result and metrics."""

    condition: str
    controller: str
    result: SimulationResult
    metrics: dict[str, Any]


@dataclass
class Comparison:
    """The study: its runs, the table (one row per run), the findings in words, and the files written.

    Attributes:
        runs: every :class:`ComparisonRun`.
        table: condition, controller and the metrics of :func:`path_metrics`
            in mm and s (``laps`` in turns), plus ``saturation_fraction`` and ``diverged``.
        findings: one sentence per condition, computed from the table.
        conditions: the :class:`Condition` objects by name.
        trajectory: the trackers' reference.
        paths: files written (CSV, markdown, JSON, PNGs).
    """

    runs: list[ComparisonRun]
    table: pd.DataFrame
    findings: list[str]
    conditions: dict[str, Condition]
    trajectory: CircleTrajectory
    paths: list[Path] = field(default_factory=list)

    def run(self, condition: str, controller: str) -> ComparisonRun:
        """The run of this controller under this condition."""
        for r in self.runs:
            if (r.condition, r.controller) == (condition, controller):
                return r
        raise KeyError((condition, controller))

    def row(self, condition: str, controller: str) -> dict[str, Any]:
        """Its table row as a dict."""
        t = self.table
        sel = t[(t["condition"] == condition) & (t["controller"] == controller)]
        if not len(sel):
            raise KeyError((condition, controller))
        return dict(sel.iloc[0])

    def markdown(self) -> str:
        """The table as GitHub markdown, followed by the findings."""
        cols = list(self.table.columns)
        lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for _, r in self.table.iterrows():
            cells = [f"{v:.4g}" if isinstance(v, float) else str(v) for v in r]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines + [""] + [f"- {f}" for f in self.findings]) + "\n"


def run_one(
    condition: Condition,
    controller: str,
    *,
    duration: float = DURATION,
    arm: Robot | None = None,
) -> ComparisonRun:
    """One controller under one condition: the paper's plant, the start on the circle, ``duration`` [s]."""
    arm = paper_arm() if arm is None else arm
    traj, q0 = reference(arm)
    ctrl = make_controller(controller, arm, traj, condition.torque_limits)
    plant = arm.with_payload(condition.payload) if condition.payload > 0 else arm
    res = simulate_paper(
        plant, ctrl, q0, duration=duration, torque_limits=condition.torque_limits, disturbance=condition.push
    )
    res.info["label"] = f"{condition.name}/{controller}"
    m = path_metrics(res, traj)
    row: dict[str, Any] = {"condition": condition.name, "controller": controller}
    for k in ("max_radial", "rms_radial", "mean_radial", "min_radial"):
        row[f"{k}_mm"] = 1e3 * m[k]
    row["saturation_fraction"] = float(np.mean(np.any(res.saturated(), axis=1)))
    row["laps"] = m["laps"]
    row["path_length_error_mm"] = 1e3 * m["path_length_error"]
    row["lap_time_s"] = m["lap_time"]
    row["final_lag_s"] = m["final_lag"]
    row["max_lag_s"] = m["max_lag"]
    row["diverged"] = bool(res.diverged)
    return ComparisonRun(condition.name, controller, res, row)


def compare_study(
    out: str | Path | None = None,
    *,
    duration: float = DURATION,
    conditions_: Sequence[str] | None = None,
    controllers: Sequence[str] = CONTROLLERS,
    figure: bool = True,
    progress: bool | None = None,
) -> Comparison:
    """Run every controller under every condition and tabulate :func:`path_metrics` (``vfc-pin compare``).

    Args:
        out: folder for ``compare.csv``, ``compare.md``, ``compare.json``,
            ``compare_paths.png`` and ``compare_errors.png`` (None: write nothing).
        duration: simulated time per run [s].
        conditions_: names among :func:`conditions` (default: all six).
        controllers: names among :data:`CONTROLLERS`.
        figure: draw the PNGs.
        progress: a progress bar over the runs (None: when stderr is a terminal).

    Returns:
        A :class:`Comparison`.
    """
    import pandas as pd

    arm = paper_arm()
    conds = conditions(arm)
    names = list(conds) if conditions_ is None else list(conditions_)
    for n in names:
        if n not in conds:
            raise InputError(f"conditions must be among {', '.join(conds)}, got {n!r}", "conditions")
    for c in controllers:
        if c not in CONTROLLERS:
            raise InputError(f"controllers must be among {', '.join(CONTROLLERS)}, got {c!r}", "controllers")
    from ...simulate.recorder import progress_bar

    bar = progress_bar(len(names) * len(controllers), progress)
    runs = []
    for n in names:
        for c in controllers:
            runs.append(run_one(conds[n], c, duration=duration, arm=arm))
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    table = pd.DataFrame([r.metrics for r in runs])
    traj, _ = reference(arm)
    comp = Comparison(runs, table, findings(table), {n: conds[n] for n in names}, traj)
    if out is not None:
        comp.paths = write_outputs(comp, Path(out), figure)
    return comp


def write_outputs(comp: Comparison, out: Path, figure: bool = True) -> list[Path]:
    """The table (CSV, markdown), the findings and conditions (JSON) and the two figures."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "compare.csv", out / "compare.md", out / "compare.json"]
    comp.table.to_csv(paths[0], index=False)
    paths[1].write_text(comp.markdown())
    info = {
        "findings": comp.findings,
        "conditions": {n: c.text for n, c in comp.conditions.items()},
        "trajectory": repr(comp.trajectory),
        "K_theta": K_THETA,
        "retime_e0": RETIME_E0,
        "holding_torque": holding_torque()[0],
        "holding_margin": {
            n: c.holding_margin for n, c in comp.conditions.items() if c.holding_margin is not None
        },
    }
    paths[2].write_text(json.dumps(info, indent=2) + "\n")
    if figure:
        for name, draw in (("compare_paths.png", paths_figure), ("compare_errors.png", errors_figure)):
            fig = draw(comp)
            fig.savefig(out / name, dpi=110)
            paths.append(out / name)
    return paths


def register_cli(sub: Any) -> None:
    """Add ``vfc-pin compare`` (``sub``: the ``vfc-pin`` parser's ``add_subparsers``)."""
    p = sub.add_parser(
        "compare", help="timed-trajectory tracking against VFC on the paper's circle (radial reduction)"
    )
    p.add_argument(
        "--out", required=True, type=folder_argument, help="folder for the table, figures and JSON"
    )
    p.add_argument("--duration", type=float, default=DURATION, help="simulated time per run [s]")
    p.add_argument(
        "--conditions",
        nargs="+",
        default=None,
        help="among nominal torque_limit torque_limit_infeasible payload push all",
    )
    p.add_argument("--no-figure", action="store_true", help="skip the PNGs")
    p.add_argument("--claims", action="store_true", help="also run the claims studies (vfc_pin.paper.claims)")
    p.set_defaults(func=_cli)


def _cli(args: Any) -> int:
    comp = compare_study(
        args.out, duration=args.duration, conditions_=args.conditions, figure=not args.no_figure
    )
    print(comp.markdown())  # the CLI lists the files it moves into --out
    if args.claims:
        from ..claims import claims_studies

        claims_studies(args.out, figure=not args.no_figure)
    return 0
