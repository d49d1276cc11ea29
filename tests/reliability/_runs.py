"""Module-level make_runs for the sweep tests (worker processes import them by name)."""

import math
import os
import re
import time
from pathlib import Path


def quick(a):
    return {"y": float(a)}


def hangs(a):
    """Point 2 hangs in Python code."""
    if a == 2:
        time.sleep(1000)
    return {"y": float(a)}


def hangs_in_c(a):
    """Point 2 hangs inside compiled code (catastrophic regex backtracking: no signal gets in)."""
    if a == 2:
        re.match(r"(a+)+$", "a" * 64 + "b")
    return {"y": float(a)}


def nan_metric(a):
    return {"y": math.nan if a == 2 else float(a), "time_to_reach": math.nan}


def logged(a, log):
    """Appends a to the file ``log`` (which runs happened), then returns it."""
    with open(log, "a") as f:
        f.write(f"{a}\n")
    if a == 3 and os.environ.get("VFC_TEST_INTERRUPT") == "1":
        raise KeyboardInterrupt
    return {"y": float(a)}


def ran(log):
    return [int(x) for x in Path(log).read_text().split()] if Path(log).exists() else []


def soak(i, hung=(), fail_every=20, duration=0.25):
    """Point i of the soak sweep: hangs if i is in ``hung``, raises if i % fail_every == 7, else a short run.

    The run is the paper's experiment, ``duration`` [s] of it, with ξ set by i (so rows differ).
    """
    if i in hung:
        time.sleep(10**6)
    if i % fail_every == 7:
        raise RuntimeError(f"injected failure at point {i}")
    from vfc_pin.paper.setup import paper_run

    return paper_run(xi=0.02 + 0.001 * (i % 40), duration=duration)
