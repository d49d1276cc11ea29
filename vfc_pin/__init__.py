"""vfc_pin: velocity field control (VFC) of robot manipulators on Pinocchio.

Implements "A Robust Velocity Field Control": velocity fields ϑ(q), the exact
inverse-dynamics VFC (4) and the robust PI/observer VFC (11)–(12), a closed-loop
simulator with a realistic plant, and the paper's experiment.
"""

from . import control, exceptions, fields, hardware, tuning, viz  # viz imports meshcat only when used
from ._compiled import law
from .exceptions import VfcError
from .result import SimulationResult
from .robot import Robot, bundled_urdf_path, paper_arm
from .simulate import simulate
from .sweep import sweep

__version__ = "0.1.0"

__all__ = [
    "control",
    "Robot",
    "SimulationResult",
    "simulate",
    "sweep",
    "VfcError",
    "bundled_urdf_path",
    "exceptions",
    "fields",
    "hardware",
    "law",
    "paper_arm",
    "tuning",
    "viz",
    "__version__",
]
