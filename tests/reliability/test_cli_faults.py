"""Issue #21, the CLI: one error line, exit 2 for usage and 1 for failures, outputs moved into place."""

import subprocess
import sys
from types import SimpleNamespace

import pytest

import vfc_pin.paper
from vfc_pin.cli import main
from vfc_pin.exceptions import InputError


def _one_error_line(err: str, match: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("vfc-pin: error: ") and match in lines[0], err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["paper", "--duration", "0.001"], "--duration must be at least two samples"),  # was: dashes, exit 0
        (["paper", "--duration", "0.1", "--xi", "-1"], "xi must be finite and > 0"),
        (["sweep", "initial", "--n", "0"], "n must be an integer >= 1"),  # was: ZeroDivisionError
        (["sweep", "xi", "--n", "0"], "n must be an integer >= 1"),
        (["sweep", "xi", "--workers", "0", "--xi", "0.03"], "max_workers must be an integer >= 1"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, match):
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == 2
    _one_error_line(capsys.readouterr().err, match)
    assert not out.exists() and list(tmp_path.iterdir()) == []  # nothing half-written


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["paper", "--duration", "abc"], "argument --duration: invalid float value: 'abc'"),
        (["nonsense"], "invalid choice: 'nonsense'"),
        (["sweep", "payload", "--masses", "a", "--out", "x"], "argument --masses: invalid float value"),
    ],
)
def test_usage_errors_are_one_line_and_exit_2(capsys, argv, match):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    _one_error_line(capsys.readouterr().err, match)


def test_a_failure_exits_1_and_leaves_nothing_half_written(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.md").write_text("the previous run's table\n")

    def failing(out_dir, **kw):
        (out_dir / "results.md").write_text("half")
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(vfc_pin.paper, "run_paper", failing)
    assert main(["paper", "--out", str(out), "--duration", "1"]) == 1
    _one_error_line(
        capsys.readouterr().err, "internal error: RuntimeError: disk on fire (--debug shows where)"
    )
    assert (out / "results.md").read_text() == "the previous run's table\n"  # untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporary folder left

    with pytest.raises(RuntimeError, match="disk on fire"):  # --debug: the traceback, anywhere on the line
        main(["paper", "--out", str(out), "--debug", "--duration", "1"])


def test_outputs_are_moved_into_place_on_success(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    (out / "results.md").write_text("old")
    seen = {}

    def fake(out_dir, **kw):
        seen["dir"] = out_dir
        (out_dir / "results.md").write_text("new")
        run = SimpleNamespace(result=SimpleNamespace(info={"engine": "fastn"}))
        return SimpleNamespace(rows=[], lemma1=None, runs=[run])

    monkeypatch.setattr(vfc_pin.paper, "run_paper", fake)
    monkeypatch.setattr(vfc_pin.paper, "markdown_table", lambda rows, lemma1: "TABLE")
    assert main(["paper", "--out", str(out), "--duration", "1"]) == 0
    assert seen["dir"] != out and seen["dir"].parent == out.parent  # written beside, then moved
    assert (out / "results.md").read_text() == "new" and (out / "keep.txt").read_text() == "mine"
    assert f"wrote 1 files to {out}/: results.md" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_out_that_is_a_file_exits_1(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("")
    assert main(["sweep", "initial", "--n", "2", "--out", str(f)]) == 1
    _one_error_line(capsys.readouterr().err, "exists and is not a folder")


def test_debug_shows_the_traceback_of_a_project_error(tmp_path):
    with pytest.raises(InputError, match="n must be an integer >= 1"):
        main(["--debug", "sweep", "initial", "--n", "0", "--out", str(tmp_path / "o")])


def test_interrupt_exits_130(tmp_path, capsys, monkeypatch):
    def interrupted(out_dir, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(vfc_pin.paper, "run_paper", interrupted)
    assert main(["paper", "--out", str(tmp_path / "o"), "--duration", "1"]) == 130
    assert capsys.readouterr().err.strip() == "vfc-pin: interrupted"
    assert list(tmp_path.iterdir()) == []


def test_the_console_script_prints_no_traceback(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "vfc_pin", "sweep", "initial", "--n", "0", "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 2
    _one_error_line(out.stderr, "n must be an integer >= 1")
