"""The controller protocol (thesis appendix B-8) and the controller registry.

A controller sees only the valid actions and the AgentState, never the world.
`setup` receives the map size and a random generator derived from the operation's
seed, so a controller that draws random numbers is reproducible.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from scoutsim.agent.state import AgentState
from scoutsim.errors import ScoutError


@runtime_checkable
class Controller(Protocol):
    name: str

    def setup(self, map_height: int, map_width: int, rng: np.random.Generator) -> None: ...

    def select_action(self, actions: Sequence[str], state: AgentState) -> str: ...

    def shutdown(self, state_action_rewards: list) -> None: ...


@dataclass(frozen=True)
class ControllerContext:
    """What a factory may know when it builds a controller: the operation's goal and
    the sensors' names. A controller still sees only actions and states."""

    goal: str = "find-human"
    sensors: tuple[str, ...] = ()


ControllerFactory = Callable[[str | None, ControllerContext], Controller]
CONTROLLERS: dict[str, tuple[ControllerFactory, str]] = {}


def register_controller(name: str, description: str):
    """Register a factory `f(argument, context) -> Controller`; `argument` is the text
    after the colon in a controller spec such as 'scout:memory.scoutmem' (None when
    absent)."""

    def decorate(factory: ControllerFactory) -> ControllerFactory:
        if name in CONTROLLERS:
            raise ValueError(f"controller {name!r} is already registered")
        CONTROLLERS[name] = (factory, description)
        return factory

    return decorate


def make_controller(spec: str, context: ControllerContext | None = None) -> Controller:
    """A controller from a spec 'name' or 'name:argument'."""
    name, _, argument = spec.partition(":")
    key = name.strip().lower()
    if key not in CONTROLLERS:
        raise ScoutError(f"unknown controller {spec!r}; known controllers: {', '.join(CONTROLLERS)}")
    return CONTROLLERS[key][0](argument or None, context or ControllerContext())
