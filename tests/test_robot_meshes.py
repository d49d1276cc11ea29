"""Issue #27: a URDF by path gets its meshes (package:// and relative paths), or one warning says the fix."""

import warnings
from pathlib import Path

import pytest

import vfc_pin as vfc
from vfc_pin.exceptions import VfcWarning

STL = """solid t
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0.1 0 0
vertex 0 0.1 0
endloop
endfacet
endsolid t
"""


def urdf(mesh_a, mesh_b="meshes/b.stl"):
    """A two-link arm whose links show the meshes ``mesh_a`` and ``mesh_b`` (file names as written)."""
    link = (
        '<link name="{n}"><visual><geometry><mesh filename="{m}"/></geometry></visual>'
        '<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>'
        "</inertial></link>"
    )
    joint = (
        '<joint name="j{i}" type="revolute"><parent link="{p}"/><child link="{c}"/>'
        '<origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>'
        '<limit lower="-3" upper="3" effort="10" velocity="2"/></joint>'
    )
    return (
        '<robot name="two">'
        '<link name="base"/>'
        + link.format(n="a", m=mesh_a)
        + link.format(n="b", m=mesh_b)
        + joint.format(i=1, p="base", c="a")
        + joint.format(i=2, p="a", c="b")
        + "</robot>"
    )


@pytest.fixture(autouse=True)
def no_ros_paths(monkeypatch):
    """The tests set the ROS search paths themselves."""
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)


def write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def meshes(robot):
    """The absolute mesh files of the robot's visual model."""
    return [Path(g.meshPath) for g in robot.visual_model.geometryObjects]


def load(path, **kw):
    """from_urdf, failing on any warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", VfcWarning)
        return vfc.Robot.from_urdf(path, ee_frame="b", task_axes="xz", **kw)


def test_an_example_robot_data_urdf_by_path_gets_its_meshes():
    from example_robot_data.robots_loader import ROBOTS

    loader = ROBOTS["ur5"]()  # package://example-robot-data/robots/ur_description/meshes/...
    with warnings.catch_warnings():
        warnings.simplefilter("error", VfcWarning)
        arm = vfc.Robot.from_urdf(loader.df_path)
    assert arm.visual_model is not None
    assert arm.visual_model.ngeoms == loader.robot.visual_model.ngeoms == 7
    files = meshes(arm)
    assert all(f.is_file() and f.suffix == ".dae" for f in files)
    expected = {Path(g.meshPath).resolve() for g in loader.robot.visual_model.geometryObjects}
    assert {f.resolve() for f in files} == expected


def test_package_uris_from_the_urdf_parents_and_relative_paths(tmp_path):
    # the ROS layout: my_arm/urdf/arm.urdf, its meshes in my_arm/meshes, and a relative one beside the URDF
    pkg = tmp_path / "ws" / "src" / "my_arm"
    write(pkg / "meshes" / "a.stl", STL)
    write(pkg / "urdf" / "meshes" / "b.stl", STL)
    f = write(pkg / "urdf" / "arm.urdf", urdf("package://my_arm/meshes/a.stl"))
    arm = load(f)
    assert meshes(arm) == [pkg / "meshes" / "a.stl", pkg / "urdf" / "meshes" / "b.stl"]
    # a parent that holds the package (not named after it): ws/urdf/arm.urdf beside ws/my_arm
    g = write(tmp_path / "ws" / "src" / "urdf" / "arm.urdf", urdf("package://my_arm/meshes/a.stl", "a.stl"))
    write(g.parent / "a.stl", STL)
    assert meshes(load(g))[0] == pkg / "meshes" / "a.stl"


def test_ros_package_path_and_ament_share_folders(tmp_path, monkeypatch):
    write(tmp_path / "pkgs" / "my_arm" / "meshes" / "a.stl", STL)
    write(tmp_path / "install" / "share" / "other" / "b.stl", STL)
    f = write(
        tmp_path / "elsewhere" / "arm.urdf", urdf("package://my_arm/meshes/a.stl", "package://other/b.stl")
    )
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "pkgs"))
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "nothing") + ":" + str(tmp_path / "install"))
    assert meshes(load(f)) == [
        tmp_path / "pkgs" / "my_arm" / "meshes" / "a.stl",
        tmp_path / "install" / "share" / "other" / "b.stl",
    ]


def test_explicit_package_dirs_come_first(tmp_path):
    pkg = tmp_path / "my_arm"
    write(pkg / "meshes" / "a.stl", STL)
    write(pkg / "meshes" / "b.stl", STL)
    mine = tmp_path / "mine"
    write(mine / "my_arm" / "meshes" / "a.stl", STL)
    f = write(
        pkg / "urdf" / "arm.urdf", urdf("package://my_arm/meshes/a.stl", "package://my_arm/meshes/b.stl")
    )
    assert meshes(load(f)) == [pkg / "meshes" / "a.stl", pkg / "meshes" / "b.stl"]
    assert meshes(load(f, package_dirs=[str(mine)])) == [
        mine / "my_arm" / "meshes" / "a.stl",
        pkg / "meshes" / "b.stl",
    ]


def test_missing_meshes_warn_once_with_the_uri_and_the_fix_and_the_arm_loads(tmp_path):
    f = write(
        tmp_path / "arm.urdf", urdf("package://lost_arm/meshes/a.stl", "package://lost_arm/meshes/b.stl")
    )
    with pytest.warns(VfcWarning) as record:
        arm = vfc.Robot.from_urdf(f, ee_frame="b", task_axes="xz")
    ours = [w for w in record if issubclass(w.category, VfcWarning)]
    assert len(ours) == 1
    msg = str(ours[0].message)
    assert "'package://lost_arm/meshes/a.stl' and 1 more" in msg and str(f) in msg
    assert "package_dirs=['/path/to/the/folder/holding/lost_arm']" in msg
    assert arm.nv == 2 and arm.visual_model.ngeoms == 0  # the kinematics load; the viewer draws sticks
    # one mesh found, one not: the found one is kept
    write(tmp_path / "meshes" / "b.stl", STL)
    g = write(tmp_path / "arm2.urdf", urdf("package://lost_arm/meshes/a.stl"))
    with pytest.warns(VfcWarning, match="'package://lost_arm/meshes/a.stl' of"):
        arm = vfc.Robot.from_urdf(g, ee_frame="b", task_axes="xz")
    assert meshes(arm) == [tmp_path / "meshes" / "b.stl"]
    # then the package_dirs the message names finds it
    write(tmp_path / "found" / "lost_arm" / "meshes" / "a.stl", STL)
    assert len(meshes(load(g, package_dirs=[str(tmp_path / "found")]))) == 2
