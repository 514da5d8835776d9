"""The Random controller: a uniformly random valid action (the thesis's baseline)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from scoutsim.agent.state import AgentState
from scoutsim.controllers.base import ControllerContext, register_controller
from scoutsim.errors import ScoutError
from scoutsim.sim.rules2018 import biased_index


def _unseeded() -> float:
    raise ScoutError("the random controller draws from its operation's stream: call setup() first")


class RandomController:
    """A uniformly random valid action; with `biased` (rule A1 of scout-2018), index
    round(U·(n − 1)), so the first and last valid actions are half as likely."""

    name = "random"

    def __init__(self, biased: bool = False) -> None:
        self._random = _unseeded
        self.biased = biased

    def setup(self, map_height: int, map_width: int, rng: np.random.Generator) -> None:
        self._random = rng.random

    def select_action(self, actions: Sequence[str], state: AgentState) -> str:
        if self.biased:
            return actions[biased_index(self._random(), len(actions))]
        return actions[int(self._random() * len(actions))]

    def shutdown(self, state_action_rewards: list) -> None:
        pass


@register_controller("random", "uniformly random valid action")
def _make_random(argument: str | None, context: ControllerContext) -> RandomController:
    if argument:
        raise ScoutError("the random controller takes no argument")
    return RandomController(biased=context.rules.on("A1"))
