"""The constructors of :class:`~vfc_pin.Robot`: from a URDF, from ``example-robot-data``, from an MJCF."""

from __future__ import annotations

import dataclasses
import os
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from .._checks import describe, flag, names, vector
from .._description import (
    RobotDescription,
    check_mjcf_numbers,
    mjcf_actuators,
    parse_mjcf,
    read_mjcf,
    urdf_description,
)
from ..exceptions import (
    InputError,
    JointNotFoundError,
    MJCFError,
    RobotNotFoundError,
    URDFError,
    VfcWarning,
)
from ._inputs import _parse_task_axes
from ._urdf import (
    _mimic_joints,
    _read_text,
    _read_urdf,
    _validate_urdf,
    mesh_search_dirs,
    missing_meshes_message,
    visual_urdf,
)

if TYPE_CHECKING:
    from . import Robot


class RobotLoaders:
    """The class methods that load a :class:`~vfc_pin.Robot` (a base of ``Robot`` only, never used alone).

    ``cls`` is the class they are called on, so a subclass of ``Robot`` gets instances of itself.
    """

    @classmethod
    def from_urdf(
        cls,
        path_or_xml: str | os.PathLike[str],
        ee_frame: str | None = None,
        task_axes: str = "xyz",
        locked_joints: Sequence[str] = (),
        package_dirs: Sequence[str] | None = None,
        locked_configuration: Any = None,
    ) -> Robot:
        """Load an arm from a URDF file path or URDF XML text.

        Args:
            path_or_xml: a path to a ``.urdf`` file, or the XML text itself.
            ee_frame: frame whose origin gives the task position; default: the
                last frame of the model.
            task_axes: world axes of the task coordinates, e.g. "xz" or "xyz".
            locked_joints: joint names to fix (e.g. gripper fingers), held at
                ``locked_configuration`` (default: the neutral configuration);
                one str is one joint.
            package_dirs: folders to resolve ``package://`` mesh paths for the
                viewer, a sequence of str (or ``os.PathLike``); one str is one
                folder. Each is a folder that holds the package or the package
                itself. They are searched first, then the URDF's folder and its
                parents (the ROS package layout), then ``ROS_PACKAGE_PATH``, then
                ``AMENT_PREFIX_PATH``'s ``share`` folders. Relative mesh paths
                are relative to the URDF's folder. A mesh found nowhere is left
                out of the visual model with one :class:`~vfc_pin.exceptions.VfcWarning`
                naming it and the ``package_dirs=`` that would find it; the
                kinematics and dynamics load all the same.
            locked_configuration: full-model q used for the locked joints.

        Raises:
            URDFNotFoundError: no file at the path.
            URDFError: malformed XML, invalid URDF, or a singular mass matrix;
                a path the system refuses (NUL, a name too long); a joint that
                is not revolute, continuous, prismatic or fixed, a zero axis, a
                negative ``<dynamics>`` coefficient, a joint whose parent is its
                child or a kinematic loop (each names the joint).
            InputError: ``package_dirs`` or ``locked_joints`` not a str or a sequence of str.
            FrameNotFoundError, JointNotFoundError: unknown names (lists valid ones).
        """
        if package_dirs is not None:
            package_dirs = names(package_dirs, "package_dirs", "folder", paths=True)
        xml, path = _read_urdf(path_or_xml)
        where = str(path) if path is not None else "the XML string"
        mimic = _validate_urdf(xml, where)
        try:
            model = pin.buildModelFromXML(xml)
        except Exception as exc:  # Boost/C++ errors become ours
            raise URDFError(f"path_or_xml: Pinocchio could not build {where}: {exc}", "path_or_xml") from exc
        dirs = mesh_search_dirs(path, package_dirs or ())
        visual_xml, missing = visual_urdf(xml, path, dirs)
        if missing:
            warnings.warn(missing_meshes_message(missing, where, path), VfcWarning, stacklevel=2)
        try:
            visual = pin.buildGeomFromUrdfString(model, visual_xml, pin.GeometryType.VISUAL, package_dirs=[])
        except Exception as exc:  # a mesh file the loader cannot read only costs the viewer
            warnings.warn(
                f"path_or_xml: the visual meshes of {where} could not be loaded ({exc}); the robot loads "
                "without them (a stick figure in the viewer)",
                VfcWarning,
                stacklevel=2,
            )
            visual = None
        package_dirs = list(dirs)
        return cls._finish(
            model,
            visual,
            ee_frame,
            task_axes,
            locked_joints,
            locked_configuration,
            name=model.name,
            urdf_path=path,
            package_dirs=package_dirs,
            description=urdf_description(xml, path, tuple(str(d) for d in package_dirs)),
            mimic=mimic,
        )

    @classmethod
    def from_example_robot_data(
        cls,
        name: str,
        ee_frame: str | None = None,
        task_axes: str = "xyz",
        locked_joints: Sequence[str] = (),
        locked_configuration: Any = None,
    ) -> Robot:
        """Load a robot of ``example-robot-data`` by name (offline: the data is installed).

        Example: ``Robot.from_example_robot_data("panda", ee_frame="panda_hand",
        locked_joints=("panda_finger_joint1", "panda_finger_joint2"))``.
        """
        from example_robot_data.robots_loader import ROBOTS

        if not isinstance(name, str):
            raise InputError(
                "name must be a str, the name of an example-robot-data robot (e.g. 'panda'), "
                f"got {describe(name)}",
                "name",
            )
        if name not in ROBOTS:
            raise RobotNotFoundError("robot", str(name), sorted(ROBOTS), "name")
        loader = ROBOTS[name]()
        wrapper = loader.robot
        urdf_path = Path(loader.df_path).resolve()
        package_dirs = [str(Path(loader.model_path).resolve())]
        text = _read_text(urdf_path, "name")
        try:
            mimic = _mimic_joints(ElementTree.fromstring(text.encode()))
        except ElementTree.ParseError:
            mimic = {}
        return cls._finish(
            wrapper.model,
            wrapper.visual_model,
            ee_frame,
            task_axes,
            locked_joints,
            locked_configuration,
            name=name,
            urdf_path=urdf_path,
            package_dirs=package_dirs,
            description=urdf_description(text, urdf_path, tuple(package_dirs)),
            mimic=mimic,
        )

    @classmethod
    def from_mjcf(
        cls,
        path_or_xml: str | os.PathLike[str],
        ee_frame: str | None = None,
        task_axes: str = "xyz",
        locked_joints: Sequence[str] = (),
        locked_configuration: Any = None,
        allow_outside_includes: bool = False,
    ) -> Robot:
        """Load an arm from an MJCF (MuJoCo XML) file path or XML text, e.g. a MuJoCo Menagerie model.

        Pinocchio parses the model (``pinocchio.buildModelFromMJCF``). The
        end-effector frame may be a ``<site>`` or a ``<body>``. What maps where:

        - joint ``damping`` -> :attr:`viscous_friction` [N m s/rad],
          ``frictionloss`` -> :attr:`coulomb_friction` [N m], ``armature`` ->
          ``model.armature`` (part of M(q), as in MuJoCo);
        - :attr:`torque_limits` [N m]: the smaller of the joint's
          ``actuatorfrcrange`` and what its actuators can give (gear ×
          ``forcerange``, and for a ``<motor>`` gear × ``ctrlrange``); inf where
          neither is set.

        Every joint the controller drives must be actuated: each hinge or slide
        joint needs an actuator with a joint transmission, or must be locked
        (``locked_joints``, e.g. the fingers of a gripper driven by a tendon).
        XML text is parsed from a temporary file, so it must not name other
        files by relative path (pass the file's path instead).

        Example::

            arm = vfc.Robot.from_mjcf("ur5e.xml", ee_frame="attachment_site", task_axes="xyz")

        Args:
            path_or_xml: a path to an ``.xml`` MJCF file, or the XML text itself.
            ee_frame: site or body whose origin gives the task position;
                default: the last frame of the model.
            task_axes: world axes of the task coordinates, e.g. "xz" or "xyz".
            locked_joints: joint names to fix, held at ``locked_configuration``
                (default: the neutral configuration).
            locked_configuration: full-model q used for the locked joints.
            allow_outside_includes: read ``<include file>`` files outside the
                model's folder (the current folder for XML text), e.g. an
                absolute path; default False: refused. Whatever it is, includes
                nest at most ``vfc_pin._description.MAX_INCLUDE_DEPTH`` (8)
                levels, ``MAX_INCLUDES`` (1000) in all, within a byte budget
                ``MAX_MJCF_BYTES`` (16 MiB) for the model and its includes.

        Raises:
            MJCFNotFoundError: no file at the path.
            MJCFError: malformed XML, not ``<mujoco>``, a free or ball joint (a
                floating base), no actuated joint, or an unactuated joint; a
                file that is not UTF-8 text; an include outside the folder, too
                deep, too many or too big, or a file that includes itself; an
                attribute that is not finite numbers (``pos="1e999"``), a
                negative mass, damping, friction loss or armature (naming the
                body); an actuator ``gear`` not finite or a ``forcerange`` /
                ``ctrlrange`` not two numbers (naming the actuator).
            FrameNotFoundError, JointNotFoundError: unknown names (lists valid ones).
        """
        outside = flag(allow_outside_includes, "allow_outside_includes")
        text, path = read_mjcf(path_or_xml)
        where = str(path) if path is not None else "the XML string"
        root = parse_mjcf(text, path, outside)
        check_mjcf_numbers(root, where)  # before Pinocchio, which reads 1e999 as inf and mass -1 as 0
        with tempfile.TemporaryDirectory() as tmp:  # Pinocchio reads MJCF from files only
            file = Path(tmp) / "model.xml" if path is None else path
            if path is None:
                file.write_text(text)
            try:
                model = pin.buildModelFromMJCF(str(file))
            except Exception as exc:  # Boost/C++ errors become ours
                raise MJCFError(
                    f"path_or_xml: Pinocchio could not build {where}: {exc}", "path_or_xml"
                ) from exc
            try:
                visual = pin.buildGeomFromMJCF(model, str(file), pin.GeometryType.VISUAL)
            except Exception:  # meshes that cannot be resolved only cost the viewer
                visual = None
        for j in range(1, model.njoints):
            kind = model.joints[j].shortname()
            if "FreeFlyer" in kind or "Spherical" in kind or "Planar" in kind:
                raise MJCFError(
                    f"path_or_xml: joint {model.names[j]!r} of {where} is a {kind} (a free or ball joint); "
                    "vfc_pin controls fixed-base arms of hinge and slide joints",
                    "path_or_xml",
                )
        actuated = mjcf_actuators(root)
        if model.nv == 0 or not actuated:
            raise MJCFError(
                f"path_or_xml: {where} has no actuated joints ({model.nv} hinge or slide joints, "
                f"{len(actuated)} driven by an actuator with joint=...)",
                "path_or_xml",
            )
        try:
            robot = cls._finish(
                model,
                visual,
                ee_frame,
                task_axes,
                locked_joints,
                locked_configuration,
                name=model.name,
                description=RobotDescription("mjcf", text, path),
            )
        except URDFError as exc:  # the inertia checks of __init__, about this MJCF
            raise MJCFError(str(exc), "path_or_xml") from exc
        unactuated = [n for n in robot.joint_names if n not in actuated]
        if unactuated:
            raise MJCFError(
                f"path_or_xml: joint(s) {', '.join(unactuated)} of {where} have no actuator with a joint "
                "transmission; lock them (locked_joints=...) or add e.g. <motor joint=...>",
                "path_or_xml",
            )
        limits = np.array([actuated[n] for n in robot.joint_names])
        robot.torque_limits = np.minimum(robot.torque_limits, limits)
        return robot

    @classmethod
    def _finish(
        cls,
        model: pin.Model,
        visual: pin.GeometryModel | None,
        ee_frame: str | None,
        task_axes: str,
        locked_joints: Sequence[str],
        locked_configuration: Any,
        **kw: Any,
    ) -> Robot:
        _parse_task_axes(task_axes)
        locked_joints = names(locked_joints, "locked_joints", "joint name")
        for jid in range(1, model.njoints):  # from_urdf and from_mjcf said so first, in their terms
            kind = model.joints[jid].shortname()
            if any(k in kind for k in ("FreeFlyer", "Spherical", "Planar", "Composite")):
                raise URDFError(
                    f"model: joint {model.names[jid]!r} is a {kind}, not a joint of a fixed-base arm "
                    "(revolute or prismatic, one degree of freedom)",
                    "model",
                )
        mimic: dict[str, str] = kw.pop("mimic", None) or {}
        free = {j: m for j, m in mimic.items() if j not in locked_joints and model.existJointName(j)}
        if free:  # Pinocchio would make each an independent actuated joint: not the robot
            said = ", ".join(f"{j!r} mimics {m!r}" for j, m in sorted(free.items()))
            raise URDFError(
                f"path_or_xml: {said} (<mimic>): vfc_pin does not couple mimic joints, and driving "
                f"them as independent joints would be another robot; lock them (locked_joints="
                f"{tuple(sorted(free))!r}) or remove the <mimic> tags",
                "locked_joints",
            )
        if locked_joints:
            valid = [model.names[i] for i in range(1, model.njoints)]
            ids = []
            for j in locked_joints:
                if j not in valid:
                    raise JointNotFoundError("joint", str(j), valid, "locked_joints")
                ids.append(model.getJointId(j))
            if len(set(ids)) == len(valid):
                raise InputError(
                    f"locked_joints locks every joint of the model ({', '.join(valid)}): "
                    "leave at least one joint free",
                    "locked_joints",
                )
            q_ref = (
                pin.neutral(model)
                if locked_configuration is None
                else vector(locked_configuration, model.nq, "locked_configuration", "(nq,) of the full model")
            )
            desc = kw.get("description")
            if desc is not None:  # the MuJoCo plant locks the same joints at the same values
                held = tuple(
                    (
                        str(model.names[j]),
                        tuple(q_ref[model.idx_qs[j] : model.idx_qs[j] + model.nqs[j]].tolist()),
                    )
                    for j in ids
                )
                kw["description"] = dataclasses.replace(desc, locked=held)
            if visual is not None:
                model, visual = pin.buildReducedModel(model, visual, ids, q_ref)
            else:
                model = pin.buildReducedModel(model, ids, q_ref)
        robot_class = cast("type[Robot]", cls)  # RobotLoaders is only ever a base of Robot
        return robot_class(model, ee_frame=ee_frame, task_axes=task_axes, visual_model=visual, **kw)
