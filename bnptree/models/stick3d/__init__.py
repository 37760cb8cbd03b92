"""The 3-D stick-figure model (docs/model.md section 10)."""

from .model import StickFigure3DModel
from .moves import Rotations3D
from .state import Stick3DState

__all__ = ["Rotations3D", "Stick3DState", "StickFigure3DModel"]
