"""The controller protocol (thesis appendix B-8) and the controller registry.

A controller sees only the valid actions and the AgentState, never the world.
`setup` receives the map size and a random generator derived from the operation's
seed, so a controller that draws random numbers is reproducible.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from scoutsim.agent.body import default_agent
from scoutsim.agent.state import AgentState
from scoutsim.controllers.behaviour import BehaviourLayer, Body
from scoutsim.errors import ScoutError
from scoutsim.registry import Registry
from scoutsim.rules import THESIS_RULES, Rules

if TYPE_CHECKING:
    from scoutsim.agent.body import AgentSpec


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
    rules: Rules = THESIS_RULES
    """The operation's rule set (a controller switch such as A1 or C6 acts on it)."""
    any_memory_rules: bool = False
    """Let a SCOUt memory trained under other rules run under these (off: refused)."""
    behaviour: tuple[str, ...] = ()
    """Behaviour rules (thesis 6.1.1, `controllers.behaviour`) every controller of the
    operation runs behind."""
    agent: AgentSpec | None = None
    """The agent's body (its durabilities and mobility, which behaviour rules read)."""
    scale: float | None = None
    """The map's scale in feet per cell (None: not known yet)."""


ControllerFactory = Callable[[str | None, ControllerContext], Controller]


@dataclass(frozen=True)
class ControllerType:
    """A registered controller: its factory `f(argument, context) -> Controller` and
    whether the web API may run it (`served`; a controller that loads code or files
    the caller names stays on the command line). `argument` tells what the text after
    the colon of a spec holds ("" when it takes none)."""

    factory: ControllerFactory
    served: bool = True
    argument: str = ""


def _check_controller(name: str, kind: ControllerType) -> None:
    if not isinstance(kind, ControllerType) or not callable(kind.factory):
        raise TypeError("register a factory function f(argument, context) -> Controller")
    if ":" in name or name != name.strip().lower():
        raise TypeError("a controller name is lower-case with no ':'")


CONTROLLERS: Registry[ControllerType] = Registry(
    "controller",
    builtins=(
        "scoutsim.controllers.random",
        "scoutsim.controllers.scout",
        "scoutsim.controllers.heuristic",
        "scoutsim.controllers.policy",
        "scoutsim.controllers.frontier",
    ),
    module_of=lambda kind: kind.factory.__module__,
    normalize=lambda name: name.strip().lower(),
    validate=_check_controller,
)


def register_controller(
    name: str, description: str, *, served: bool = True, argument: str = ""
) -> Callable[[ControllerFactory], ControllerFactory]:
    """Register a factory `f(argument, context) -> Controller` (a decorator);
    `argument` is the text after the colon in a controller spec such as
    'scout:memory.scoutmem' (None when absent)."""

    def decorate(factory: ControllerFactory) -> ControllerFactory:
        CONTROLLERS.register(name, ControllerType(factory, served, argument), description=description)
        return factory

    return decorate


def make_controller(spec: str, context: ControllerContext | None = None) -> Controller:
    """A controller from a spec 'name' or 'name:argument', behind the context's
    behaviour rules when it names any."""
    name, _, argument = spec.partition(":")
    context = context or ControllerContext()
    controller = CONTROLLERS.get(name).factory(argument or None, context)
    return behind_rules(controller, context.behaviour, context)


def behind_rules(controller: Controller, names: Sequence[str], context: ControllerContext) -> Controller:
    """`controller` behind the behaviour rules `names` (itself when there are none)."""
    if not names:
        return controller

    if context.scale is None:
        raise ScoutError(
            f"behaviour rules ({', '.join(names)}) need the map's scale: give ControllerContext(scale=...) "
            "(the world's feet per cell), or run the controller through scout run / scout evaluate"
        )
    agent = context.agent if context.agent is not None else default_agent()
    return BehaviourLayer(controller, names, Body(agent, float(context.scale), context.rules.on("A3")))


def served_controllers() -> list[str]:
    """Controllers the web API runs (the registry's `served` flag). `policy:` and `sb3:`
    load Python code or files named by the caller, so they stay on the command line."""
    return [e.name for e in CONTROLLERS.entries() if e.item.served]
