"""Issue #31, the soak (scaled down): a sweep on 2 processes with injected failures and a hung run,
under the default timeout, killed with SIGKILL half-way and resumed to the table an unbroken sweep gives.

The full soak (1,000 runs, with its memory figures) is ``benchmarks/soak_sweep.py``.
"""

import functools
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

import vfc_pin as vfc

from ._runs import soak

N = 60
HUNG = (5,)  # one hung run (2 %), early: it is still hanging when the sweep is killed
FAIL_EVERY = 20  # points 7, 27, 47 raise (5 %)
ROOT = str(Path(__file__).resolve().parents[2])


def _status(table):
    return [
        "timed out" if t else ("ok" if o else "error")
        for t, o in zip(table["timed_out"], table["ok"], strict=True)
    ]


def _journal_rows(path):
    if not path.exists():
        return 0
    return max(0, len(path.read_text().splitlines()) - 1)  # the header, then one line per finished run


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL and process groups")
def test_a_killed_soak_resumes_to_the_same_table(tmp_path):
    stem = tmp_path / "soak"
    script = tmp_path / "soak_run.py"
    script.write_text(
        textwrap.dedent(
            f"""
            import functools
            import vfc_pin as vfc
            from tests.reliability._runs import soak
            if __name__ == "__main__":
                run = functools.partial(soak, hung={HUNG!r}, fail_every={FAIL_EVERY})
                vfc.sweep(run, {{"i": list(range({N}))}}, max_workers=2, save={str(stem)!r}, progress=False)
                print("FINISHED")
            """
        )
    )
    t0 = time.monotonic()
    proc = subprocess.Popen(
        [sys.executable, str(script)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": ROOT},
        start_new_session=True,  # its own process group: the workers it leaves behind are ours to end
    )
    journal = stem.with_name("soak.jsonl")
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and _journal_rows(journal) < N // 2 and proc.poll() is None:
            time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()[1][-2000:]
        killed_at = _journal_rows(journal)
        os.kill(proc.pid, signal.SIGKILL)  # the sweep process only, as the OOM killer would
        proc.wait(10)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # its forkserver and workers (the hung one sleeps on)
        except ProcessLookupError:
            pass
    assert proc.returncode == -signal.SIGKILL
    assert N // 2 <= killed_at < N
    assert not stem.with_name("soak.csv").exists()  # killed: no final table, only the journal

    run = functools.partial(soak, hung=HUNG, fail_every=FAIL_EVERY)
    table = vfc.sweep(run, {"i": list(range(N))}, max_workers=2, save=stem, resume=True, progress=False)
    elapsed = time.monotonic() - t0

    # every row accounted for, each with the status its point was built to have
    assert len(table) == N and table["i"].tolist() == list(range(N))
    expected = ["timed out" if i in HUNG else "error" if i % FAIL_EVERY == 7 else "ok" for i in range(N)]
    assert _status(table) == expected
    assert table.attrs["resumed"] >= killed_at - len(HUNG) - (N // FAIL_EVERY)  # kept, not run again
    assert all("timeout='auto'" in e for e in table.loc[table["timed_out"], "error"])
    assert all("injected failure" in e for e in table.loc[~table["ok"] & ~table["timed_out"], "error"])

    # the same table as an unbroken sweep of the points that do not hang (serial, no timeout needed)
    fresh = vfc.sweep(
        functools.partial(soak, fail_every=FAIL_EVERY),
        {"i": [i for i in range(N) if i not in HUNG]},
        "serial",
        progress=False,
    )
    ours = table[~table["timed_out"]].reset_index(drop=True)
    metrics = [c for c in fresh.columns if c not in ("wall_time", "error")]
    pd.testing.assert_frame_equal(ours[metrics], fresh[metrics], check_dtype=False)
    assert ours["error"].tolist() == fresh["error"].tolist()

    # the saved files agree with the returned table
    saved = pd.read_csv(stem.with_name("soak.csv"))
    assert _status(saved) == expected
    lines = [json.loads(x) for x in journal.read_text().splitlines()[1:]]
    assert {json.loads(rec["key"])["i"] for rec in lines} == set(range(N))
    assert elapsed < 120, elapsed


# --------------------------------------------------------------------------- the default timeout
def test_auto_timeout_follows_the_slowest_finished_run():
    import importlib

    from vfc_pin.sweep import _run

    public = importlib.import_module("vfc_pin.sweep")  # the module (vfc.sweep is the function)
    clock = _run.AutoTimeout([])
    assert clock.limit() == public.AUTO_TIMEOUT_FIRST == 3600.0  # nothing finished: the first limit
    clock.observe({"ran": True, "wall_time": 0.2})
    assert clock.limit() == public.AUTO_TIMEOUT_MIN == 10.0  # 10 x 0.2 s is under the floor
    clock.observe({"ran": True, "wall_time": 3.0})
    clock.observe({"ran": False, "wall_time": 50.0})  # a run that raised or timed out does not count
    clock.observe({"ran": True, "wall_time": float("nan")})
    assert clock.limit() == 30.0 == public.AUTO_TIMEOUT_FACTOR * 3.0
    assert "10 x the slowest finished run, 3 s" in clock.explain()
    resumed = _run.AutoTimeout([{"ran": True, "wall_time": 7.5}, {"ran": False, "wall_time": 99.0}])
    assert resumed.limit() == 75.0


def test_a_serial_sweep_with_the_default_timeout_ends_a_hung_run(monkeypatch):
    from vfc_pin.sweep import _run

    from ._runs import hangs

    monkeypatch.setattr(_run, "AUTO_TIMEOUT_MIN", 0.5)  # the floor, shortened for the test
    t0 = time.monotonic()
    t = vfc.sweep(hangs, {"a": [1, 2, 3]}, "serial", progress=False)  # no timeout=: "auto"
    assert time.monotonic() - t0 < 10
    assert t["timed_out"].tolist() == [False, True, False]
    assert "within timeout = 0.5 s (interrupted) (timeout='auto'" in t["error"][1]
    assert t.attrs["timeout"] == "auto"


@pytest.mark.parametrize("bad", ["forever", "Auto", "", -1.0, 0.0, float("nan"), True])
def test_a_bad_timeout_is_refused(bad):
    with pytest.raises(vfc.exceptions.InputError, match="timeout"):
        vfc.sweep(soak, {"i": [0]}, "serial", timeout=bad)


def test_timeout_none_still_means_no_limit():
    t = vfc.sweep(soak, {"i": [0, 7]}, "serial", timeout=None, progress=False)
    assert t["ok"].tolist() == [True, False] and t.attrs["timeout"] is None
