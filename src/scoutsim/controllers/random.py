"""The Random controller: a uniformly random valid action (the thesis's baseline)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from scoutsim.agent.state import AgentState
from scoutsim.controllers.base import ControllerContext, register_controller
from scoutsim.errors import ScoutError


class RandomController:
    name = "random"

    def __init__(self) -> None:
        self._random = np.random.default_rng(0).random

    def setup(self, map_height: int, map_width: int, rng: np.random.Generator) -> None:
        self._random = rng.random

    def select_action(self, actions: Sequence[str], state: AgentState) -> str:
        return actions[int(self._random() * len(actions))]

    def shutdown(self, state_action_rewards: list) -> None:
        pass


@register_controller("random", "uniformly random valid action")
def _make_random(argument: str | None, context: ControllerContext) -> RandomController:
    if argument:
        raise ScoutError("the random controller takes no argument")
    return RandomController()
