"""Velocity fields: joint-space ϑ(q) and task-space ν(y), one field per module."""

from .base import JointField, TaskField
from .contour import Contour
from .implicit_curve_2d import ImplicitCurve2D, ellipse
from .implicit_curve_3d import Circle3D, Ellipse3D, ImplicitCurve3D, circle_3d, ellipse_3d
from .joint_point_attractor import JointPointAttractor
from .orientation import FixedOrientation, OrientationField, ToolAxis
from .paper_circle import PaperCircle
from .pose import PoseField
from .pose_to_joint import PoseToJointField
from .task_point_attractor import TaskPointAttractor
from .task_to_joint import TaskToJointField, task_to_joint

__all__ = [
    "Circle3D",
    "Contour",
    "FixedOrientation",
    "ImplicitCurve2D",
    "ImplicitCurve3D",
    "JointField",
    "JointPointAttractor",
    "OrientationField",
    "PaperCircle",
    "PoseField",
    "PoseToJointField",
    "TaskField",
    "TaskPointAttractor",
    "TaskToJointField",
    "ToolAxis",
    "circle_3d",
    "ellipse",
    "Ellipse3D",
    "ellipse_3d",
    "task_to_joint",
]
