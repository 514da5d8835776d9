"""Controllers: the protocol of appendix B-8, a registry, and the built-in controllers."""

from scoutsim.controllers.base import CONTROLLERS, Controller, ControllerContext, make_controller, register_controller
from scoutsim.controllers.random import RandomController

__all__ = ["CONTROLLERS", "Controller", "ControllerContext", "RandomController", "make_controller", "register_controller"]
