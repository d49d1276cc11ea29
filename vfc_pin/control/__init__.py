"""Controllers: the exact inverse-dynamics VFC (4) and the robust PI/observer VFC (11)–(15)."""

from .base import Controller
from .inverse_dynamics import InverseDynamicsVFC
from .robust import PIVFC, RobustVFC
from .saturation import saturate

__all__ = ["PIVFC", "Controller", "InverseDynamicsVFC", "RobustVFC", "saturate"]
