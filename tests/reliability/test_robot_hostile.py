"""Issue #31, robot models: hostile MJCF and URDF input, and the Robot helpers' arguments.

Each class of input is shown with inputs of its kind other than the ones the issue lists.
"""

import pyexpat
import time
from pathlib import Path

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin import _description
from vfc_pin.exceptions import InputError, MJCFError, NonFiniteError, URDFError, URDFNotFoundError

from ..test_mjcf import PAPER_MJCF, _mjcf
from .test_robot_faults import arm, link, load

ACTUATED = _mjcf('<motor joint="j1"/><motor joint="j2"/>')


def mjcf(**replace):
    """The two-joint MJCF with each ``old=new`` text replacement (keys are placeholders below)."""
    xml = ACTUATED
    for old, new in replace.values():
        assert old in xml, old
        xml = xml.replace(old, new, 1)
    return xml


# ============================================================================ MJCF: <include>
def _chain(folder: Path, levels: int, fanout: int = 1) -> Path:
    """inc0.xml includes inc1.xml ``fanout`` times, ..., down to inc{levels}.xml (a <size/>)."""
    for k in range(levels):
        (folder / f"inc{k}.xml").write_text(
            "<mujoco>" + f'<include file="inc{k + 1}.xml"/>' * fanout + "</mujoco>"
        )
    (folder / f"inc{levels}.xml").write_text("<mujoco><size/></mujoco>")
    main = folder / "arm.xml"
    main.write_text(ACTUATED.replace("<worldbody>", '<include file="inc0.xml"/><worldbody>'))
    return main


def test_includes_nested_deeper_than_the_limit_are_refused(tmp_path):
    assert _description.MAX_INCLUDE_DEPTH == 8
    with pytest.raises(MJCFError, match=r"nested more than MAX_INCLUDE_DEPTH = 8 levels deep"):
        vfc.Robot.from_mjcf(_chain(tmp_path, 11))
    assert vfc.Robot.from_mjcf(_chain(tmp_path, 5), ee_frame="tip").nv == 2  # a reasonable nesting loads


def test_an_include_bomb_is_refused_quickly(tmp_path):
    main = _chain(tmp_path, 6, fanout=4)  # 4^6 = 4096 includes, each level within the depth limit
    t0 = time.perf_counter()
    with pytest.raises(MJCFError, match=r"more than MAX_INCLUDES = 1000 <include>s in the model"):
        vfc.Robot.from_mjcf(main)
    assert time.perf_counter() - t0 < 5.0


def test_the_byte_budget_of_a_model_and_its_includes(tmp_path):
    budget = _description.MAX_MJCF_BYTES
    assert budget == 16 * 2**20
    (tmp_path / "big.xml").write_text("<mujoco><!--" + "x" * 2**20 + "--></mujoco>")  # 1 MiB
    main = tmp_path / "arm.xml"
    main.write_text(ACTUATED.replace("<worldbody>", '<include file="big.xml"/>' * 17 + "<worldbody>"))
    with pytest.raises(
        MJCFError, match=rf"would pass MAX_MJCF_BYTES = {budget} bytes \(16 MiB, each included"
    ):
        vfc.Robot.from_mjcf(main)
    huge = tmp_path / "huge.xml"
    huge.write_text(ACTUATED.replace("<worldbody>", "<!--" + "y" * budget + "--><worldbody>"))
    with pytest.raises(MJCFError, match=rf"huge.xml' has \d+ bytes, more than the {budget} bytes \(16 MiB\)"):
        vfc.Robot.from_mjcf(huge)


@pytest.mark.parametrize("name", ["../outside.xml", "sub/../../outside.xml", "{abs}"])
def test_includes_outside_the_models_folder_need_permission(tmp_path, name):
    body, actuators = PAPER_MJCF.split("<actuator>")
    (tmp_path / "outside.xml").write_text("<mujoco><actuator>" + actuators)
    model = tmp_path / "model"
    (model / "sub").mkdir(parents=True)
    name = name.format(abs=tmp_path / "outside.xml")
    main = model / "arm.xml"
    main.write_text(body + f'<include file="{name}"/>\n</mujoco>\n')
    with pytest.raises(MJCFError, match=r"outside the model's folder .*allow_outside_includes=True"):
        vfc.Robot.from_mjcf(main, ee_frame="tip")
    r = vfc.Robot.from_mjcf(main, ee_frame="tip", allow_outside_includes=True)
    np.testing.assert_array_equal(r.torque_limits, vfc.paper_arm().torque_limits)


def test_allow_outside_includes_is_a_flag(tmp_path):
    with pytest.raises(InputError, match="allow_outside_includes must be True or False, got 'yes'"):
        vfc.Robot.from_mjcf(ACTUATED, allow_outside_includes="yes")


def test_a_file_that_includes_itself_says_so(tmp_path):
    (tmp_path / "model.xml").write_text(
        ACTUATED.replace("<worldbody>", '<include file="./model.xml"/><worldbody>')
    )
    with pytest.raises(MJCFError, match=r"model.xml includes itself \(model.xml -> model.xml\)"):
        vfc.Robot.from_mjcf(tmp_path / "model.xml")
    (tmp_path / "a.xml").write_text(ACTUATED.replace("<worldbody>", '<include file="b.xml"/><worldbody>'))
    (tmp_path / "b.xml").write_text('<mujoco><include file="a.xml"/></mujoco>')
    with pytest.raises(MJCFError, match=r"a.xml includes itself \(a.xml -> b.xml -> a.xml\)"):
        vfc.Robot.from_mjcf(tmp_path / "a.xml")


def test_an_include_that_is_missing_or_has_no_file(tmp_path):
    with pytest.raises(MJCFError, match=r"<include file=None> in the XML string: no file= given"):
        vfc.Robot.from_mjcf(ACTUATED.replace("<worldbody>", "<include/><worldbody>"))
    main = tmp_path / "arm.xml"
    main.write_text(ACTUATED.replace("<worldbody>", '<include file="gone.xml"/><worldbody>'))
    with pytest.raises(MJCFError, match=r"<include file='gone.xml'> in .*arm.xml: not found"):
        vfc.Robot.from_mjcf(main)


# ============================================================================ MJCF: numbers
@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        (
            'mass="2"',
            'mass="-2.5"',
            r"<inertial> of body 'a' in the XML string has mass='-2.5': expected .* >= 0",
        ),
        ('mass="1"', 'mass="-0.001"', r"<inertial> of body 'b' .* has mass='-0.001'"),
        (
            'pos="0 0 -0.4"',
            'pos="0 -1e999 0"',
            r"body 'b' in the XML string has pos='0 -1e999 0': '-1e999' is not a",
        ),
        ('pos="0 0 -0.3"', 'pos="inf 0 0"', r"<site name='tip'> of body 'b' .* has pos='inf 0 0'"),
        (
            'diaginertia="0.1 0.1 0.02"',
            'diaginertia="0.1 NaN 0.02"',
            r"body 'a' .* diaginertia='0.1 NaN 0.02'",
        ),
        ('pos="0 0 -0.2"', 'pos="0 0 -0.2x"', r"'-0.2x' is not a number"),
        (
            '<joint name="j2" axis="0 1 0"/>',
            '<joint name="j2" axis="0 1 0" damping="-0.5"/>',
            r"<joint name='j2'> of",
        ),
        (
            '<joint name="j1" axis="0 1 0"/>',
            '<joint name="j1" axis="0 1 0" armature="-1e-3"/>',
            r"armature='-1e-3'",
        ),
        ('<joint name="j1" axis="0 1 0"/>', '<joint name="j1" axis="0 1e400 0"/>', r"axis='0 1e400 0'"),
        (
            "<worldbody>",
            '<default><default class="heavy"><geom mass="-3"/></default></default><worldbody>',
            r"<geom> of default class 'heavy' in the XML string has mass='-3'",
        ),
    ],
)
def test_mjcf_numbers_that_are_not_finite_or_negative_are_refused(old, new, match):
    with pytest.raises(MJCFError, match=match):
        vfc.Robot.from_mjcf(mjcf(a=(old, new)), ee_frame="tip")


@pytest.mark.parametrize(
    ("motor", "match"),
    [
        (
            '<motor name="m1" joint="j1" gear="inf" forcerange="-1 1"/>',
            r"actuator 'm1' \(<motor joint='j1'>\) .*gear='inf'",
        ),
        (
            '<motor joint="j1" gear="-nan"/>',
            r"actuator <motor joint='j1'> .*gear='-nan': '-nan' is not a finite",
        ),
        ('<motor joint="j1" gear="1e309 0 0 0 0 0"/>', r"gear='1e309 0 0 0 0 0'"),
        (
            '<motor name="m1" joint="j1" forcerange="3"/>',
            r"actuator 'm1' .*forcerange='3': expected two numbers",
        ),
        ('<general joint="j1" forcerange="-1 0 1" forcelimited="true"/>', r"<general joint='j1'>.*'-1 0 1'"),
        ('<motor joint="j1" ctrlrange="7"/>', r"ctrlrange='7': expected two numbers 'lower upper'"),
        (
            '<motor joint="j1" gear="1e200" forcerange="-1e200 1e200"/>',
            r"actuator <motor joint='j1'>: its torque limit gear × range .* overflows float64",
        ),
    ],
)
def test_actuators_without_a_finite_torque_limit_are_named(motor, match):
    with pytest.raises(MJCFError, match=match):
        vfc.Robot.from_mjcf(_mjcf(motor + '<motor joint="j2"/>'), ee_frame="tip")


def test_an_actuator_default_class_with_a_bad_gear_is_named():
    xml = PAPER_MJCF.replace('ctrlrange="-7.5 7.5" gear="2"', 'ctrlrange="-7.5 7.5" gear="NaN"')
    with pytest.raises(MJCFError, match=r"<motor> of default class 'elbow_drive' .*gear='NaN'"):
        vfc.Robot.from_mjcf(xml, ee_frame="tip")


# ============================================================================ MJCF and URDF: text and paths
def test_an_mjcf_that_is_not_utf8(tmp_path):
    latin = tmp_path / "latin1.xml"
    latin.write_bytes(ACTUATED.replace('model="two"', 'model="\xe9paule"').encode("cp1252"))
    with pytest.raises(MJCFError, match=r"latin1.xml' is not utf-8 text .*save it as UTF-8"):
        vfc.Robot.from_mjcf(latin)
    wide = tmp_path / "utf16.xml"
    wide.write_bytes(ACTUATED.encode("utf-16"))
    with pytest.raises(MJCFError, match=r"utf16.xml' is not utf-8 text"):
        vfc.Robot.from_mjcf(wide)
    (tmp_path / "inc.xml").write_bytes("<mujoco><!-- \xb0C --></mujoco>".encode("latin-1"))
    main = tmp_path / "main.xml"
    main.write_text(ACTUATED.replace("<worldbody>", '<include file="inc.xml"/><worldbody>'))
    with pytest.raises(MJCFError, match=r"inc.xml' is not utf-8 text"):
        vfc.Robot.from_mjcf(main)
    declared = tmp_path / "declared.xml"
    declared.write_bytes(('<?xml version="1.0" encoding="cp1252"?>\n' + ACTUATED).encode("cp1252"))
    assert vfc.Robot.from_mjcf(declared, ee_frame="tip").nv == 2  # a declared encoding is honoured


@pytest.mark.parametrize(
    ("source", "match"),
    [
        ("arm\x00.urdf", r"'arm\\x00.urdf' contains a NUL character \(U\+0000\): not a file path"),
        (Path("models") / "a\x00b", r"contains a NUL character"),
        ("x" * 400, r"\(400 characters\) is not a usable file path: File name too long"),
        (
            "/tmp/" + "d" * 256 + "/arm.urdf",
            r"\(270 characters\) is not a usable file path: File name too long",
        ),
        ("~no_such_user_31/arm.urdf", r"is not a usable file path"),
    ],
)
@pytest.mark.parametrize("loader", ["urdf", "mjcf"])
def test_paths_the_system_refuses_are_project_errors(source, match, loader):
    error = URDFError if loader == "urdf" else MJCFError
    with pytest.raises(error, match=match) as info:
        getattr(vfc.Robot, f"from_{loader}")(source)
    assert not isinstance(info.value, FileNotFoundError) and info.value.argument == "path_or_xml"


def test_xml_text_with_nul_or_lone_surrogates_is_malformed():
    with pytest.raises(URDFError, match="malformed XML in the XML string"):
        load(arm().replace("<link", "<link\x00", 1))
    with pytest.raises(MJCFError, match="malformed XML in the XML string"):
        vfc.Robot.from_mjcf(ACTUATED.replace('model="two"', 'model="\udc80"'))


def test_a_directory_or_unreadable_file_is_a_project_error(tmp_path):
    with pytest.raises(URDFNotFoundError, match="no URDF file at"):
        load(tmp_path)  # a folder is not a file
    locked = tmp_path / "locked.urdf"
    locked.write_text(arm())
    locked.chmod(0)
    try:
        with locked.open("rb"):
            pytest.skip("running as root: every file is readable")
    except PermissionError:
        with pytest.raises(URDFError, match=r"cannot read .*locked.urdf'"):
            load(locked)
    finally:
        locked.chmod(0o644)


# ============================================================================ expat
@pytest.mark.parametrize("version", [(2, 3, 0), (2, 2, 10), (1, 95, 8)])
def test_an_expat_without_entity_expansion_limits_is_refused(monkeypatch, version):
    assert tuple(pyexpat.version_info) >= _description.MIN_EXPAT  # this machine's, so the tests run
    monkeypatch.setattr(pyexpat, "version_info", version)
    have = ".".join(map(str, version))
    with pytest.raises(MJCFError, match=rf"refusing to parse XML with expat {have} .*needs expat >= 2.4.0"):
        vfc.Robot.from_mjcf(ACTUATED)
    with pytest.raises(URDFError, match=rf"expat {have} \(pyexpat.version_info\).*billion laughs"):
        load(arm())


def test_entity_expansion_is_refused_by_expat():
    entities = "".join(f'<!ENTITY e{i + 1} "{f"&e{i};" * 9}">' for i in range(9))
    bomb = f'<?xml version="1.0"?><!DOCTYPE r [<!ENTITY e0 "lol">{entities}]><mujoco model="&e9;"/>'
    with pytest.raises(MJCFError, match="malformed XML .*amplification"):
        vfc.Robot.from_mjcf(bomb)
    with pytest.raises(URDFError, match="malformed XML .*amplification"):
        load(bomb.replace("mujoco", "robot"))


# ============================================================================ URDF: joints
def _j2(xml, before='<joint name="j2" type="revolute">', after=None):
    return xml.replace(before, after, 1)


@pytest.mark.parametrize(
    ("dynamics", "match"),
    [
        (
            '<dynamics damping="-0.001"/>',
            r"joint 'j2' .*<dynamics damping='-0.001'>, expected a finite number >= 0",
        ),
        ('<dynamics damping="0.1" friction="-3"/>', r"joint 'j2' .*<dynamics friction='-3'>.*\[N m\]"),
        ('<dynamics friction="nan"/>', r"<dynamics friction='nan'>"),
        ('<dynamics damping="inf"/>', r"<dynamics damping='inf'>"),
    ],
)
def test_negative_or_non_finite_joint_friction_is_refused_at_load(dynamics, match):
    with pytest.raises(URDFError, match=match):
        load(_j2(arm(), '<joint name="j2" type="revolute">', '<joint name="j2" type="revolute">' + dynamics))


def test_negative_friction_of_a_bare_model_is_named():
    model = vfc.paper_arm().model.copy()
    model.friction = np.array([0.0, -1.5])
    with pytest.raises(URDFError, match=r"joint 'elbow' has Coulomb friction -1.5 N m, expected a finite"):
        vfc.Robot(model, ee_frame="tip")
    model.damping = np.array([np.nan, 0.0])
    with pytest.raises(URDFError, match=r"joint 'shoulder' has viscous friction \(damping\) nan"):
        vfc.Robot(model, ee_frame="tip")


@pytest.mark.parametrize("kind", ["floating", "planar", "spherical", "ball"])
def test_joints_that_are_not_arm_joints_are_refused(kind):
    with pytest.raises(
        URDFError, match=rf"joint 'j1' of the XML string is a {kind} joint; an arm's joints are"
    ):
        load(arm().replace('<joint name="j1" type="revolute">', f'<joint name="j1" type="{kind}">'))
    assert load(arm(n=3)).nv == 3  # revolute, and the fixed tip joint, load


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (  # l2 -> base closes base -> l1 -> l2
            '<joint name="back" type="revolute"><parent link="l2"/><child link="base"/><axis xyz="0 1 0"/>'
            '<limit effort="1" velocity="1" lower="-1" upper="1"/></joint>',
            r"the joints .*'back'.* form a kinematic loop",
        ),
        (  # a second parent for l2
            '<joint name="again" type="fixed"><parent link="base"/><child link="l2"/></joint>',
            r"link 'l2' of the XML string is the child of two joints, 'j2' and 'again': a kinematic loop",
        ),
        (
            '<link name="l9"/><joint name="self" type="fixed"><parent link="l9"/><child link="l9"/></joint>',
            r"joint 'self' of the XML string has parent link = child link = 'l9': a joint whose parent is",
        ),
    ],
)
def test_a_kinematic_loop_is_named(extra, match):
    with pytest.raises(URDFError, match=match) as info:
        load(arm().replace("</robot>", extra + "</robot>"))
    assert "no body named" not in str(info.value)


J2_AXIS = '<child link="l2"/><origin xyz="0 0 -0.2"/><axis xyz="0 1 0"/>'


@pytest.mark.parametrize("xyz", ["0.0 -0.0 0", "0 0 0e5", "nan 0 1", "1 0", "x y z"])
def test_a_zero_or_unreadable_joint_axis_is_refused(xyz):
    with pytest.raises(
        URDFError, match=rf"joint 'j2' of the XML string has axis xyz='{xyz}', expected three"
    ):
        load(arm().replace(J2_AXIS, J2_AXIS.replace('xyz="0 1 0"', f'xyz="{xyz}"')))
    assert load(arm().replace('<axis xyz="0 1 0"/>', '<axis xyz="0 1e-9 0"/>')).nv == 2  # tiny is a direction


# ======================================================================== URDF: package_dirs, locked_joints
def test_one_package_dir_string_is_one_folder(tmp_path):
    r = load(arm(), package_dirs=str(tmp_path))
    assert r.package_dirs == [str(tmp_path)] and r.description.package_dirs == (str(tmp_path),)
    assert load(arm(), package_dirs=[tmp_path, "pkgs"]).package_dirs == [str(tmp_path), "pkgs"]


@pytest.mark.parametrize(
    ("value", "shown"),
    [
        (3.5, r"3.5 \(float\)"),
        (float("inf"), r"inf \(float\)"),
        (b"meshes", "bytes"),
        ({"a"}, "set"),
        (["ok", 7], r"7 \(int\) in"),
        ([None], "None"),
    ],
)
def test_package_dirs_must_be_strings(value, shown):
    with pytest.raises(
        InputError, match=rf"package_dirs must be a folder or a sequence of folders \(str\), got .*{shown}"
    ) as info:
        load(arm(), package_dirs=value)
    assert info.value.argument == "package_dirs"


@pytest.mark.parametrize("value", [float("inf"), 2, [1], (b"j2",), {"j2": 1}])
def test_locked_joints_must_be_strings(value):
    with pytest.raises(
        InputError, match=r"locked_joints must be a joint name or a sequence of joint names"
    ) as info:
        load(arm(n=3), locked_joints=value)
    assert info.value.argument == "locked_joints"
    assert load(arm(n=3), locked_joints="j2").joint_names == ["j1", "j3"]  # one str is one joint


def test_locked_joints_of_an_mjcf_are_checked_too():
    with pytest.raises(InputError, match="locked_joints must be a joint name"):
        vfc.Robot.from_mjcf(ACTUATED, locked_joints=0.5)


# ============================================================================ the other Robot helpers
@pytest.mark.parametrize("name", ["../urdf/cicese_2dof.urdf", "/etc/hostname", "", "cicese_2dof", 3, None])
def test_bundled_urdf_path_takes_only_bundled_names(name):
    with pytest.raises(
        URDFNotFoundError, match=r"is not a bundled URDF; the bundled ones are: cicese_2dof.urdf"
    ):
        vfc.bundled_urdf_path(name)
    assert vfc.bundled_urdf_path().name == "cicese_2dof.urdf"


@pytest.mark.parametrize("name", [("panda",), None, 7, b"panda"])
def test_from_example_robot_data_wants_a_name(name):
    with pytest.raises(
        InputError, match=r"name must be a str, the name of an example-robot-data robot"
    ) as info:
        vfc.Robot.from_example_robot_data(name)
    assert info.value.argument == "name"


@pytest.mark.parametrize("rng", [None, 7, "seed", np.random.RandomState(0)])
def test_random_configuration_wants_a_generator(rng):
    with pytest.raises(
        InputError, match=r"rng must be a numpy.random.Generator \(e.g. np.random.default_rng"
    ) as info:
        vfc.paper_arm().random_configuration(rng)
    assert info.value.argument == "rng"


@pytest.mark.parametrize(
    ("margin", "match"),
    [
        (float("-inf"), "margin must be a finite number"),
        (-0.1, "margin must be >= 0"),
        ("0.1", "margin must be a"),
        (None, "margin must be a"),
        (3.5, r"margin = 3.5 rad leaves no room in joint 'shoulder'"),
    ],
)
def test_random_configuration_checks_the_margin(margin, match):
    with pytest.raises(InputError, match=match) as info:
        vfc.paper_arm().random_configuration(np.random.default_rng(0), margin=margin)
    assert info.value.argument == "margin"
    q = vfc.paper_arm().random_configuration(np.random.default_rng(0), margin=0.5)
    assert np.all(np.abs(q) <= np.pi - 0.5)


@pytest.mark.parametrize(
    ("l2", "match"),
    [
        (
            link("l2", ixx="1e200", iyy="1e200", izz="1e200"),
            r"inertia has an entry 1e\+200 kg m\^2, more than MAX_INERTIA",
        ),
        (link("l2", mass="1e160"), r"mass 1e\+160 kg is more than MAX_INERTIA = 1e\+150"),
        (
            link("l2").replace('xyz="0 0 -0.1"', 'xyz="0 0 -1e100"'),
            r"the mass matrix M\(q\) has an entry .*MAX_INERTIA",
        ),
    ],
)
def test_huge_but_finite_inertias_are_refused_at_load(l2, match):
    with pytest.raises(URDFError, match=match) as info:
        load(arm(l2=l2))
    assert not isinstance(info.value, np.linalg.LinAlgError)


def test_a_huge_payload_is_refused():
    with pytest.raises(InputError, match="more than MAX_INERTIA"):
        vfc.paper_arm().with_payload(1e151)
    assert vfc.paper_arm().with_payload(1e3).nv == 2


# --------------------------------------------------------------- #31: the robot's remaining public methods
def test_a_start_beyond_the_joint_limits_is_refused_naming_the_joint():
    arm = vfc.paper_arm()
    jf = vfc.fields.task_to_joint(vfc.fields.PaperCircle(), arm)
    ctrl = vfc.control.RobustVFC(jf, np.diag([3.0, 0.2]), check_gains=False)
    for q0, i, joint in (([10.0, 0.0], 0, "shoulder"), ([0.5, -3.5], 1, "elbow")):
        with pytest.raises(InputError, match=rf"q0\[{i}\] = .* is beyond joint '{joint}''s limits"):
            vfc.simulate(arm, ctrl, q0, duration=0.01)
    assert not vfc.simulate(arm, ctrl, [-np.pi, 1.0], duration=0.01).diverged  # on a limit: accepted


@pytest.mark.parametrize("bad", ["5", "1.5", b"2", None, [1.0, "x"]])
def test_friction_given_as_text_is_never_coerced(bad):
    arm = vfc.paper_arm()
    if bad is None:  # None keeps the current values
        assert np.array_equal(arm.with_friction(coulomb=bad).coulomb_friction, arm.coulomb_friction)
        return
    with pytest.raises(InputError, match="coulomb must be"):
        arm.with_friction(coulomb=bad)


@pytest.mark.parametrize("tau", [[1e308, 1e308], [1e308, -1e308], [1e200, 0.0]])
def test_forward_dynamics_that_overflows_is_an_error_not_nan(tau):
    arm = vfc.paper_arm()
    try:
        a = arm.forward_dynamics([0.1, 0.2], [0.0, 0.0], tau)
    except NonFiniteError as exc:
        assert "forward_dynamics overflows" in str(exc)
    else:
        assert np.all(np.isfinite(a))
