"""Controllers: the protocol of appendix B-8, a registry, and the built-in controllers.

The registry loads the built-in controllers (random, the heuristics, scout, policy,
sb3, jaxppo, jaxdqn) the first time it is read; importing this package registers nothing by itself.
"""

from scoutsim.controllers.base import (
    CONTROLLERS,
    Controller,
    ControllerContext,
    ControllerType,
    make_controller,
    register_controller,
)
from scoutsim.controllers.heuristic import HeuristicFH, HeuristicMW
from scoutsim.controllers.random import RandomController

__all__ = [
    "CONTROLLERS",
    "Controller",
    "ControllerContext",
    "ControllerType",
    "HeuristicFH",
    "HeuristicMW",
    "RandomController",
    "make_controller",
    "register_controller",
]
