"""Controllers: the protocol of appendix B-8, a registry, and the built-in controllers."""

from scoutsim.controllers import heuristic as _heuristic  # noqa: F401 (registers)
from scoutsim.controllers import policy as _policy  # noqa: F401 (registers policy, sb3)
from scoutsim.controllers import scout as _scout  # noqa: F401  (registers scout)
from scoutsim.controllers.base import CONTROLLERS, Controller, ControllerContext, make_controller, register_controller
from scoutsim.controllers.heuristic import HeuristicFH, HeuristicMW
from scoutsim.controllers.random import RandomController

__all__ = [
    "CONTROLLERS",
    "Controller",
    "ControllerContext",
    "HeuristicFH",
    "HeuristicMW",
    "RandomController",
    "make_controller",
    "register_controller",
]
