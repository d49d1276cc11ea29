"""What a user meets around the runs: warnings once with their count, --quiet, file modes, short info."""

import os
import warnings

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin import cli
from vfc_pin._files import atomic_write
from vfc_pin.result import one_line
from vfc_pin.tuning import GainWarning


class _Noisy(UserWarning):
    pass


def warn_run(x, seed=None):
    """A run that warns: the same text for every point, and one whose number differs per point."""
    warnings.warn("the same for every run", _Noisy, stacklevel=1)
    warnings.warn(f"x = {x:g} is below the bound", GainWarning, stacklevel=1)
    return {"value": float(x)}


@pytest.mark.parametrize("executor", ["serial", "processes"])
def test_a_sweep_shows_each_kind_of_warning_once_with_its_count(executor):
    kw = {"max_workers": 2} if executor == "processes" else {}
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        table = vfc.sweep(warn_run, {"x": [1.0, 2.0, 3.0]}, executor, progress=False, **kw)
    shown = [(w.category, str(w.message)) for w in got]
    assert len(shown) == 2, shown  # not 6
    assert (_Noisy, "the same for every run [3 of 3 runs]") in shown
    (gain,) = [m for c, m in shown if c is GainWarning]
    assert gain.startswith("x = 1 is below the bound [3 of 3 runs, with 3 sets of numbers")
    kinds = table.attrs["warnings"]
    assert [k["runs"] for k in kinds] == [3, 3] and len(kinds[1]["messages"]) == 3
    assert table["ok"].all()


def test_warn_false_records_only():
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        table = vfc.sweep(warn_run, {"x": [1.0, 2.0]}, "serial", progress=False, warn=False)
    assert not got
    assert {k["category"].rsplit(".", 1)[-1] for k in table.attrs["warnings"]} == {"_Noisy", "GainWarning"}
    with pytest.raises(vfc.exceptions.InputError, match="warn"):
        vfc.sweep(warn_run, {"x": [1.0]}, "serial", warn="yes")


def _study(argv, capsys, tmp_path):
    rc = cli.main(
        [
            *argv,
            "sweep",
            "xi",
            "--xi",
            "0.001",
            "0.0015",
            "0.025",
            "--refine",
            "0",
            "--duration",
            "0.05",
            "--workers",
            "1",
            "--no-figure",
            "--out",
            str(tmp_path / "xi"),
        ]
    )
    assert rc == 0
    return capsys.readouterr().err


def test_a_study_prints_a_warning_once_and_quiet_silences_it(capsys, tmp_path):
    err = _study([], capsys, tmp_path)
    lines = [ln for ln in err.splitlines() if "below the sampling bound" in ln]
    assert len(lines) == 1, err  # two runs below min_xi, one line
    assert lines[0].startswith("vfc-pin: warning: xi = 1 ms") and "[2 of 3 runs, with 2 sets" in lines[0]
    info = (tmp_path / "xi" / "xi_study.json").read_text()
    assert '"warnings"' in info and '"runs": 2' in info
    assert _study(["--quiet"], capsys, tmp_path) == ""


@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_written_files_follow_the_umask(tmp_path, mask, mode):
    old = os.umask(mask)
    try:
        arm = vfc.paper_arm()
        field = vfc.fields.task_to_joint(vfc.fields.PaperCircle(), arm)
        ctrl = vfc.control.InverseDynamicsVFC(field, arm, Kr=6.6)
        res = vfc.simulate(arm, ctrl, np.deg2rad([45.0, 90.0]), duration=0.01, sample_time=0.0025)
        paths = [
            res.save(tmp_path / "run.npz"),
            atomic_write(tmp_path / "a.txt", lambda p: p.write_text("x"), "p"),
        ]
    finally:
        os.umask(old)
    for p in paths:
        assert os.stat(p).st_mode & 0o777 == mode, p


def test_info_controller_is_one_short_line_and_the_file_keeps_it_all(tmp_path, panda):
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    circle = vfc.fields.circle_3d(panda.task_position(q) + [0.0, 0.1, 0.0], radius=0.1)
    field = vfc.fields.task_to_joint(
        circle, panda, nullspace=vfc.fields.JointPointAttractor(q, 1.0, robot=panda)
    )
    ctrl = vfc.control.RobustVFC(field, panda.mass_matrix(q), 20.0, 0.02, 0.001)  # M̄, K_r, ξ, T_s
    res = vfc.simulate(panda, ctrl, q, duration=0.005)
    short, full = res.info["controller"], res.parameters["controller"]
    assert full == repr(ctrl) and len(full) > 1000  # the 7 x 7 M̄
    assert "\n" not in short and len(short) <= 160
    assert short.startswith("RobustVFC(") and "xi=0.02" in short and "TaskToJointField(" in short
    back = vfc.SimulationResult.load(res.save(tmp_path / "run.npz"))
    assert back.parameters["controller"] == full and back.info["controller"] == short


def test_one_line_keeps_short_reprs_and_shortens_long_ones():
    assert (
        one_line("PIVFC(K_P=[46.6, 46.6], sample_time=0.0025)")
        == "PIVFC(K_P=[46.6, 46.6], sample_time=0.0025)"
    )
    long = (
        "C(M="
        + repr(np.eye(7).tolist())
        + ", xi=0.1, name='a, b', f=F(G(x=1, y=["
        + "1, " * 50
        + "1]), z=2))"
    )
    short = one_line(long)
    assert short == "C(M=[…], xi=0.1, name='a, b', f=F(G(…), …))"
    assert one_line("x" * 500).endswith("…") and len(one_line("x" * 500)) == 160


def test_a_study_warns_at_its_callers_line():
    from vfc_pin.paper.studies import xi_study

    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        xi_study([0.001, 0.025], duration=0.05, executor="serial", figure=False)
    assert {w.category.__name__ for w in got} == {"GainWarning", "StudyWarning"}
    assert {w.filename for w in got} == {__file__}
