"""Reading a URDF: the text (with its encoding), and the checks made before Pinocchio sees it."""

from __future__ import annotations

import io
import math
import os
from collections.abc import Sequence
from pathlib import Path
from xml.etree import ElementTree

from .._description import parse_xml, read_source, read_text, resolve_mesh
from ..exceptions import URDFError, URDFNotFoundError


def _read_text(path: Path, argument: str) -> str:
    """An XML file as text: UTF-8, or the encoding its declaration names; URDFError otherwise."""
    return read_text(path, argument, URDFError)


def _mimic_joints(root: ElementTree.Element) -> dict[str, str]:
    """joint -> the joint it mimics, for each ``<joint><mimic joint="..."/></joint>``."""
    out = {}
    for j in root.iter("joint"):
        m = j.find("mimic")
        if m is not None:
            out[str(j.get("name"))] = str(m.get("joint"))
    return out


def _check_link_masses(root: ElementTree.Element, where: str) -> None:
    """URDFError naming the link whose ``<mass>`` or ``<inertia>`` is not a finite number, or mass < 0."""
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        name = link.get("name")
        mass = inertial.find("mass")
        values = {"mass": mass.get("value") if mass is not None else None}
        inertia = inertial.find("inertia")
        if inertia is not None:
            values.update({k: inertia.get(k) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")})
        for key, text in values.items():
            if text is None:
                continue
            try:
                x = float(text)
            except ValueError:
                x = math.nan
            if not math.isfinite(x) or (key == "mass" and x < 0):
                what = "a finite mass >= 0 [kg]" if key == "mass" else f"a finite {key} [kg m^2]"
                raise URDFError(
                    f"path_or_xml: link {name!r} in {where} has {key} = {text!r}, expected {what}",
                    "path_or_xml",
                )


def _read_urdf(path_or_xml: str | os.PathLike[str]) -> tuple[str, Path | None]:
    """Return (xml text, path or None), with clear errors for missing or malformed input."""
    return read_source(path_or_xml, "URDF", URDFError, URDFNotFoundError)


#: the joint types of an arm (a fixed joint merges two links)
_ARM_JOINTS = ("revolute", "continuous", "prismatic", "fixed")


def _number(text: str | None, default: float) -> float:
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        return math.nan


def _check_joints(root: ElementTree.Element, where: str) -> None:
    """URDFError naming the joint: not an arm joint, a zero axis, negative friction, or no tree.

    The links and joints must form a tree: no joint whose parent is its child, no
    link that is the child of two joints, no loop of joints.
    """
    parent_of: dict[str, tuple[str, str]] = {}  # child link -> (joint, parent link)
    for j in root.findall("joint"):
        name, kind = j.get("name"), j.get("type")
        if kind not in _ARM_JOINTS:
            raise URDFError(
                f"path_or_xml: joint {name!r} of {where} is a {kind} joint; an arm's joints are revolute, "
                "continuous or prismatic (fixed ones merge two links): vfc_pin controls fixed-base arms",
                "path_or_xml",
            )
        axis = j.find("axis")
        if kind != "fixed" and axis is not None:
            try:
                xyz = [float(x) for x in (axis.get("xyz") or "1 0 0").split()]
            except ValueError:
                xyz = [math.nan]
            norm = math.hypot(*xyz) if len(xyz) == 3 else math.nan
            if not (math.isfinite(norm) and norm > 0.0):
                raise URDFError(
                    f"path_or_xml: joint {name!r} of {where} has axis xyz={axis.get('xyz')!r}, expected "
                    "three finite numbers, not all zero (the direction it turns or slides along)",
                    "path_or_xml",
                )
        dyn = j.find("dynamics")
        if dyn is not None:
            for key, unit in (("damping", "N m s/rad"), ("friction", "N m")):
                x = _number(dyn.get(key), 0.0)
                if not (math.isfinite(x) and x >= 0.0):
                    raise URDFError(
                        f"path_or_xml: joint {name!r} of {where} has <dynamics {key}={dyn.get(key)!r}>, "
                        f"expected a finite number >= 0 [{unit}] (a friction coefficient)",
                        "path_or_xml",
                    )
        parent_el, child_el = j.find("parent"), j.find("child")
        parent = parent_el.get("link") if parent_el is not None else None
        child = child_el.get("link") if child_el is not None else None
        if parent is None or child is None:
            continue  # yourdfpy has said so
        if parent == child:
            raise URDFError(
                f"path_or_xml: joint {name!r} of {where} has parent link = child link = {child!r}: "
                "a joint whose parent is its child (a loop)",
                "path_or_xml",
            )
        if child in parent_of:
            raise URDFError(
                f"path_or_xml: link {child!r} of {where} is the child of two joints, {parent_of[child][0]!r} "
                f"and {name!r}: a kinematic loop (a URDF is a tree, each link has at most one parent joint)",
                "path_or_xml",
            )
        parent_of[child] = (str(name), parent)
    for start in parent_of:
        seen = [start]
        link = start
        while link in parent_of:
            link = parent_of[link][1]
            if link in seen:
                loop = seen[seen.index(link) :]
                joints = ", ".join(repr(parent_of[k][0]) for k in loop)
                raise URDFError(
                    f"path_or_xml: the joints {joints} of {where} form a kinematic loop "
                    f"(links {' -> '.join(loop + [link])}); a URDF is a tree",
                    "path_or_xml",
                )
            seen.append(link)


def _validate_urdf(xml: str, where: str) -> dict[str, str]:
    """Parse and validate with ElementTree and yourdfpy before Pinocchio sees it; the mimic joints."""
    root = parse_xml(xml, where, URDFError)
    if root.tag != "robot":
        raise URDFError(
            f"path_or_xml: {where} is not a URDF: its root element is <{root.tag}>, expected <robot>",
            "path_or_xml",
        )
    _check_joints(root, where)  # before yourdfpy and Pinocchio, whose messages would mislead
    import yourdfpy

    try:
        urdf = yourdfpy.URDF.load(
            # bytes: lxml refuses text that carries an <?xml ... encoding="..."?> declaration
            io.BytesIO(xml.encode()),
            build_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as exc:  # yourdfpy raises assorted types on bad URDF
        raise URDFError(f"path_or_xml: invalid URDF in {where}: {exc}", "path_or_xml") from exc
    if not urdf.robot.links:
        raise URDFError(f"path_or_xml: the URDF in {where} has no links", "path_or_xml")
    _check_link_masses(root, where)
    return _mimic_joints(root)


def mesh_search_dirs(path: Path | None, package_dirs: Sequence[str]) -> tuple[str, ...]:
    """The folders ``package://`` mesh paths are looked up in, in order, without repeats.

    First the explicit ``package_dirs``; then the URDF's folder and each of its parents (the ROS
    package layout: ``<pkg>/urdf/arm.urdf`` with ``<pkg>/meshes/...``, the package folder itself or
    a folder that holds it); then the entries of ``ROS_PACKAGE_PATH``; then ``<prefix>/share`` for
    each entry of ``AMENT_PREFIX_PATH`` (ROS 2). :func:`vfc_pin._description.resolve_mesh` tries
    each folder as one that holds the package and as the package itself.
    """
    out = [str(d) for d in package_dirs]
    if path is not None:
        out += [str(p) for p in path.resolve().parents]
    out += [d for d in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if d]
    out += [str(Path(d) / "share") for d in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if d]
    return tuple(dict.fromkeys(out))


def visual_urdf(xml: str, path: Path | None, dirs: tuple[str, ...]) -> tuple[str, list[str]]:
    """The URDF for Pinocchio's visual model: mesh paths made absolute, visuals whose mesh is missing removed.

    Returns:
        The XML text, and the mesh file names (as written in the URDF) that were not found.
    """
    root = parse_xml(xml, str(path) if path is not None else "the XML string", URDFError)
    base = path.parent if path is not None else None
    missing: list[str] = []
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            name = mesh.get("filename") if mesh is not None else None
            if mesh is None or not name:
                continue
            found = resolve_mesh(name, base, dirs)
            if found is None:
                link.remove(visual)
                if name not in missing:
                    missing.append(name)
            else:
                mesh.set("filename", str(found))
    return ElementTree.tostring(root, encoding="unicode"), missing


def missing_meshes_message(missing: list[str], where: str, path: Path | None) -> str:
    """What the warning about meshes that were not found says: the first URI and the fix."""
    first = missing[0]
    more = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
    if first.startswith("package://"):
        pkg = first[len("package://") :].split("/", 1)[0]
        looked = (
            f"package {pkg!r} looked up in package_dirs, the URDF's folder and its parents, "
            "ROS_PACKAGE_PATH and AMENT_PREFIX_PATH/share"
        )
        fix = f"package_dirs=['/path/to/the/folder/holding/{pkg}']"
    else:
        looked = f"relative to {str(path.parent) if path is not None else 'the current folder'}"
        fix = "the mesh's absolute path, or put the mesh there (package_dirs= is for package:// URIs)"
    return (
        f"path_or_xml: the mesh {first!r}{more} of {where} not found ({looked}); the robot loads "
        f"without those visuals (the viewer shows the rest, or a stick figure). To show them, give {fix}"
    )
