"""The property tests of tests/reliability/test_properties.py on other Hypothesis seeds.

The suite runs them derandomized (the same examples on every run); a new
Hypothesis version draws other examples. This draws fresh ones, seed by seed,
so that what a future version might find is found first: each failure is
printed with its target, and belongs in ``KNOWN`` of the test module once fixed.

    python benchmarks/property_seeds.py 1 2 3        # seeds; about a minute each
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import seed as hseed
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import tests.reliability.test_properties as tp  # noqa: E402

SKIP = ("viz.record", "sweep")  # a server and worker processes: slow, and covered by their own tests


def check(target: tp.Target, seed: int) -> None:
    """The property of one target on fresh examples of ``seed`` (raises what the property found)."""

    @hseed(seed)
    @settings(
        max_examples=target.examples,
        deadline=None,
        derandomize=False,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(data=st.data())
    def prop(data: st.DataObject) -> None:
        name = data.draw(st.sampled_from(sorted(target.defaults)), label="argument")
        tp.attempt(target, name, data.draw(tp.junk_for(target.defaults[name]), label=name))

    prop()


def run(seed: int) -> list[tuple[str, str]]:
    bad = []
    for target in tp.TARGETS:
        if target.name in SKIP:
            continue
        try:
            check(target, seed)
        except Exception as exc:  # a failure of the property: report it and go on
            bad.append((target.name, f"{type(exc).__name__}: {str(exc)[:300]}"))
            print(f"seed {seed}: {target.name}: {bad[-1][1]}", flush=True)
    return bad


def main() -> None:
    warnings.simplefilter("ignore")
    seeds = [int(s) for s in sys.argv[1:]] or [1]
    failures = sum(len(run(s)) for s in seeds)
    print(f"{failures} failing target(s) over seeds {seeds}")


if __name__ == "__main__":
    main()
