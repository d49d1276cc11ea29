"""``vfc-pin virtual-arm`` and ``vfc-pin run-controller`` as a user runs them: two processes, one chain."""

import json
import os
import re
import select
import subprocess
import sys
from pathlib import Path

import vfc_pin as vfc
from vfc_pin.cli import main

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _cli(*args):
    return [sys.executable, "-m", "vfc_pin", *args]


def test_two_terminals_show_the_whole_chain(tmp_path, capsys):
    arm = subprocess.Popen(
        _cli("virtual-arm", "--robot", "paper", "--port", "0", "--realtime", "10"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=ENV,
        text=True,
    )
    try:
        ready, _, _ = select.select([arm.stdout], [], [], 120)
        assert ready, "the virtual arm did not start"
        line = arm.stdout.readline()
        match = re.search(r"listening on (127\.0\.0\.1:\d+)", line)
        assert match, line + arm.stderr.read() if arm.poll() is not None else line
        out = tmp_path / "run"
        # the second terminal, in this process (main() is the console script's entry point)
        rc = main(
            [
                "run-controller",
                "--address",
                match.group(1),
                "--duration",
                "1",
                "--out",
                str(out),
                "--realtime",
                "10",
            ]
        )
        assert rc == 0
        printed = capsys.readouterr().out
        assert "400 samples at 400 Hz" in printed, printed
        res = vfc.SimulationResult.load(out / "run.npz")
        assert len(res) == 400 and res.info["engine"] == "hardware"
        summary = json.loads((out / "summary.json").read_text())
        assert summary["timing"]["samples"] == 400
        # a remote address needs --allow-remote: one line, exit status 2
        assert main(["run-controller", "--address", "10.1.2.3:5005", "--duration", "1"]) == 2
        assert "not a loopback address" in capsys.readouterr().err
    finally:
        arm.terminate()
        arm.wait(10)
