"""Issue #31, files, sizes and the CLI: special files are never replaced, sizes are checked against
memory before they are allocated, metadata is type-checked on load, bad usage is one line."""

import json
import os
import socket
import stat
import zipfile

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin import _budget
from vfc_pin._files import atomic_write, special_kind
from vfc_pin.cli import main
from vfc_pin.exceptions import InputError, OutputError, ResultFileError
from vfc_pin.paper.setup import circle, paper_run
from vfc_pin.sweep import save_table


@pytest.fixture(scope="module")
def result():
    return paper_run(duration=0.05)


@pytest.fixture(scope="module")
def arm():
    return vfc.paper_arm()


def _fifo(tmp_path, name):
    path = tmp_path / name
    os.mkfifo(path)
    return path


# --------------------------------------------------------------------------- 1. special files
def _special_paths(tmp_path):
    """A FIFO, a symlink to a FIFO, a symlink to /dev/null, a Unix socket: none a regular file."""
    fifo = _fifo(tmp_path, "pipe.npz")
    link = tmp_path / "link.npz"
    link.symlink_to(fifo)
    null_link = tmp_path / "null.npz"
    null_link.symlink_to(os.devnull)
    sock_path = tmp_path / "sock.npz"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    return sock, {
        "a FIFO": fifo,
        "a link to a FIFO": link,
        "a link to /dev/null": null_link,
        "a socket": sock_path,
    }


def test_special_kind_names_what_a_path_is(tmp_path):
    sock, paths = _special_paths(tmp_path)
    try:
        assert special_kind(paths["a FIFO"]) == "a FIFO (named pipe)"
        assert special_kind(paths["a link to a FIFO"]) == "a FIFO (named pipe)"
        assert special_kind(paths["a link to /dev/null"]) == "a character device"
        assert special_kind(paths["a socket"]) == "a socket"
        assert special_kind(tmp_path) == "a folder"
        regular = tmp_path / "plain.txt"
        regular.write_text("x")
        assert special_kind(regular) is None
        assert special_kind(tmp_path / "missing") is None
    finally:
        sock.close()


def test_result_save_never_replaces_a_special_file(result, tmp_path):
    sock, paths = _special_paths(tmp_path)
    try:
        for what, path in paths.items():
            before = os.lstat(path)
            with pytest.raises(OutputError, match="not a regular file: refusing to replace it") as info:
                result.save(path)
            assert str(path) in str(info.value), what
            after = os.lstat(path)
            assert (before.st_mode, before.st_ino) == (after.st_mode, after.st_ino), what
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in paths.values())
    finally:
        sock.close()


def test_export_html_onto_dev_null_keeps_the_device(result, arm):
    pytest.importorskip("meshcat")
    with pytest.raises(OutputError, match=r"'/dev/null' is a character device"):
        vfc.viz.export_html(result, arm, os.devnull, fps=5)
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode)  # as root, the old code made it a regular file


def test_export_html_onto_a_fifo_refuses_without_blocking(result, arm, tmp_path):
    pytest.importorskip("meshcat")
    fifo = _fifo(tmp_path, "replay.html")
    with pytest.raises(OutputError, match="is a FIFO"):
        vfc.viz.export_html(result, arm, fifo, fps=5)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_save_table_and_a_sweep_journal_onto_a_fifo(tmp_path):
    import pandas as pd

    _fifo(tmp_path, "table.csv")
    with pytest.raises(OutputError, match="is a FIFO"):
        save_table(pd.DataFrame({"a": [1]}), tmp_path / "table")
    _fifo(tmp_path, "run.jsonl")  # opening it for writing would block for ever
    with pytest.raises(OutputError, match=r"run\.jsonl is a FIFO"):
        vfc.sweep(_quick, {"a": [1]}, executor="serial", save=tmp_path / "run")


def _quick(a):
    return {"y": float(a)}


def test_atomic_write_still_replaces_regular_files_and_their_links(tmp_path):
    target = tmp_path / "t.txt"
    target.write_text("old")
    link = tmp_path / "l.txt"
    link.symlink_to(target)
    atomic_write(target, lambda tmp: tmp.write_text("new"), "path")
    assert target.read_text() == "new"
    atomic_write(link, lambda tmp: tmp.write_text("via link"), "path")
    assert link.read_text() == "via link"


# --------------------------------------------------------------------------- 2. size guards
@pytest.fixture
def small_budget(monkeypatch):
    """Pretend 64 MiB are available (so the budget is 32 MiB) and say where that came from."""
    monkeypatch.setattr(_budget, "available_memory", lambda: (64 * 2**20, "psutil"))
    return 32 * 2**20


def test_the_budget_comes_from_available_memory_or_a_stated_fallback(monkeypatch):
    avail, source = _budget.available_memory()
    assert avail > 0 and source in ("psutil", "sysconf", "fallback")
    b = _budget.memory_budget()
    assert b.bytes == int(_budget.MEMORY_SHARE * b.available)
    import builtins

    real_import = builtins.__import__

    def no_psutil(name, *a, **k):
        if name == "psutil":
            raise ImportError("no psutil here")
        return real_import(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_psutil)
    monkeypatch.setattr(os, "sysconf", lambda name: (_ for _ in ()).throw(ValueError(name)))
    assert _budget.available_memory() == (_budget.FALLBACK_AVAILABLE_BYTES, "fallback")
    assert "assumed" in _budget.memory_budget().describe()


def _refusal(exc, argument):
    msg = str(exc.value)
    assert exc.value.argument == argument
    assert "needs about" in msg or "would take about" in msg, msg
    assert "more than the budget of" in msg and "at most" in msg, msg
    return msg


@pytest.mark.parametrize("samples", [10**9, 3 * 10**7, 10**12 + 7])
def test_suggest_gains_samples_is_checked_before_sampling(arm, samples):
    with pytest.raises(InputError) as exc:
        vfc.tuning.suggest_gains(arm, 0.0025, samples=samples)
    _refusal(exc, "samples")


def test_the_largest_value_offered_fits(arm, small_budget):
    with pytest.raises(InputError) as exc:
        vfc.tuning.min_xi(arm, 0.5, 0.0025, samples=10**6)
    msg = _refusal(exc, "samples")
    fit = int(msg.split("at most samples = ")[1].split(" ")[0])
    assert 0 < fit < 10**6
    assert "32 MiB (half of 64 MiB available now)" in msg
    from vfc_pin.tuning._search import sample_bytes

    assert fit * sample_bytes(arm) <= small_budget < (fit + 1) * sample_bytes(arm)


def test_a_sweep_grid_product_is_checked_before_it_is_built():
    with pytest.raises(InputError) as exc:
        vfc.sweep(_quick, {"a": range(10**5), "b": range(10**5), "c": [1, 2]}, executor="serial")
    msg = _refusal(exc, "grid")
    assert "100000 x 100000 x 2 = 2e+10 points" in msg


def test_sweep_initial_n_is_checked_before_its_grid(capsys):
    for n in ("100000", "40000"):
        assert main(["sweep", "initial", "--n", n, "--out", "never"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"n = {n} ({n} x {n}" in err and "at most n = " in err, err
    assert not os.path.exists("never")


@pytest.mark.parametrize(
    ("kw", "argument", "why"),
    [
        ({"fps": 1e9}, "fps", "memory"),
        ({"fps": 3e7}, "fps", "memory"),
        ({"grid": 10**5}, "grid", "memory"),
        ({"grid": 30_000}, "grid", "memory"),
        ({"grid": 2_000}, "grid", "would take"),  # 4e6 arrows: ~1 h
    ],
)
def test_export_html_frames_and_arrows_are_checked(result, arm, kw, argument, why):
    pytest.importorskip("meshcat")
    with pytest.raises(InputError) as exc:
        vfc.viz.export_html(result, arm, None, circle(), **kw)
    assert why in _refusal(exc, argument)


def test_frames_that_fit_in_memory_may_still_take_too_long(result, arm, monkeypatch):
    pytest.importorskip("meshcat")
    monkeypatch.setattr(_budget, "available_memory", lambda: (2**40, "psutil"))  # a 1 TiB machine
    with pytest.raises(InputError) as exc:
        vfc.viz.export_html(result, arm, None, fps=2e7)  # 1e6 frames: 33 GiB, ~1 h
    msg = _refusal(exc, "fps")
    assert "would take about" in msg and "TIME_BUDGET" in msg


def test_export_html_fps_offered_fits(result, arm, small_budget):
    pytest.importorskip("meshcat")
    with pytest.raises(InputError) as exc:
        vfc.viz.export_html(result, arm, None, fps=1e6)
    msg = _refusal(exc, "fps")
    fps = float(msg.split("at most fps = ")[1].split(" ")[0])
    assert 0 < fps < 1e6
    # a huge grid without arrows allocates nothing: allowed
    text = vfc.viz.export_html(result, arm, None, circle(), fps=5, grid=10**6, arrows=False)
    assert len(text) > 1000


@pytest.mark.parametrize("n", [10**9, 10**10, 2 * 10**8])
def test_curve_points_is_checked_before_allocating(n):
    from vfc_pin.fields import Contour

    th = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    contour = Contour.from_points(np.c_[0.3 * np.cos(th), 0.3 * np.sin(th)], speed=0.05)
    for field in (circle(), contour):
        with pytest.raises(InputError) as exc:
            field.curve_points(n)
        _refusal(exc, "n")
    assert contour.curve_points(7.0).shape == (7, 2)


# --------------------------------------------------------------------------- 4. metadata on load
def _with_meta(src, dst, **changes):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "__meta__.npy":
                import io

                meta = json.loads(str(np.load(io.BytesIO(data))[()]))
                meta.update(changes)
                buf = io.BytesIO()
                np.save(buf, np.array(json.dumps(meta)))
                data = buf.getvalue()
            zout.writestr(info.filename, data)
    return dst


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("sample_time", True),
        ("sample_time", False),
        ("sample_time", "0.0025"),
        ("sample_time", float("inf")),
        ("sample_time", [0.0025]),
        ("diverged", 1),
        ("diverged", "false"),
        ("diverged_time", True),
        ("diverged_time", float("-inf")),
        ("robot_name", 7),
        ("robot_hash", None),
        ("diverged_reason", False),
        ("info", [1, 2]),
    ],
)
def test_every_metadata_field_is_type_checked_on_load(result, tmp_path, key, value):
    saved = result.save(tmp_path / "ok.npz")
    bad = _with_meta(saved, tmp_path / "bad.npz", **{key: value})
    with pytest.raises(ResultFileError, match=f"metadata '{key}' = .* is not valid: expected"):
        vfc.SimulationResult.load(bad)


def test_valid_metadata_still_loads(result, tmp_path):
    saved = result.save(tmp_path / "ok.npz")
    again = _with_meta(saved, tmp_path / "again.npz", sample_time=0.0025, diverged_time=None)
    loaded = vfc.SimulationResult.load(again)
    assert loaded.sample_time == 0.0025 and np.isnan(loaded.diverged_time)


# --------------------------------------------------------------------------- 4-5. the CLI
def _one_line(err, match):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vfc-pin: error: ") and match in lines[0], err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--bogus"], "unrecognized arguments: --bogus"),  # was: "arguments are required: command"
        (["--debug", "--frobnicate=3"], "unrecognized arguments: --frobnicate=3"),
        ([], "a command is required: one of paper, demo, sweep"),
        (["--debug"], "a command is required"),
        (["paper", "--out", ""], "argument --out: expected a folder name, got ''"),
        (["paper", "--out", "   "], "expected a folder name"),
        (["sweep", "xi", "--out", ""], "expected a folder name"),
        (["sweep", "payload", "--out", "\t"], "expected a folder name"),
        (["compare", "--out", ""], "expected a folder name"),
        (["sweep", "initial", "--out", "x", "--n", "1.5"], "invalid int value: '1.5'"),
        (["demo", "--q", "1", "2", "3"], "unrecognized arguments: 3"),
        (["sweep", "bogus"], "invalid choice: 'bogus'"),
    ],
)
def test_bad_usage_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys, argv, match):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    _one_line(capsys.readouterr().err, match)
    assert list(tmp_path.iterdir()) == []  # nothing written into the current folder


@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", "xi", "--duration", "0.001", "--xi", "0.03"],
        ["sweep", "xi", "--duration", "0.004"],
        ["sweep", "payload", "--duration", "0.0001", "--masses", "1"],
        ["sweep", "initial", "--duration", "0.002", "--n", "2"],
    ],
)
def test_a_study_too_short_to_judge_is_an_error_not_made_up_numbers(tmp_path, capsys, argv):
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == 2
    _one_line(capsys.readouterr().err, "is shorter than two samples")
    assert not out.exists()
