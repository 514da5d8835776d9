"""One registry style: refusal at registration, misses that list the known names,
built-ins loaded on first read, plugins loaded once with a broken one reported."""

from __future__ import annotations

import warnings
from typing import ClassVar, Literal

import numpy as np
import pytest
from pydantic import BaseModel, Field

from scoutsim import registry as registry_module
from scoutsim.agent.sensors import SENSORS, Sensor, register_sensor
from scoutsim.controllers.base import CONTROLLERS, register_controller
from scoutsim.errors import Invalid, RegistrationError, UnknownName
from scoutsim.experiments.backends import BACKENDS
from scoutsim.registry import Registry, check_overrides, hook
from scoutsim.sim.goals import GOALS, Goal, get_goal, register_goal
from scoutsim.world.components import ANOMALIES, MODIFICATIONS, SEEDS
from scoutsim.world.elements import ELEMENTS, ElementType, get_element, register_element
from scoutsim.world.seeds import ElementSeed


def test_a_miss_names_the_kind_and_lists_every_known_name():
    with pytest.raises(UnknownName) as caught:
        GOALS.get("find-cat")
    assert isinstance(caught.value, Invalid)
    assert "unknown goal 'find-cat'" in str(caught.value)
    assert caught.value.known == ["find-human", "map-water", "coverage"]
    with pytest.raises(UnknownName, match="known: random, scout, heuristic-fh"):
        CONTROLLERS.get("wizard")
    with pytest.raises(UnknownName, match="unknown backend 'slurm'; known: local, ray"):
        BACKENDS.get("slurm")


def test_lookups_accept_the_spellings_users_write():
    assert get_element("water_depth").name == "Water Depth"
    assert get_element("WATER DEPTH").name == "Water Depth"
    assert GOALS.key("Map_Water") == "map-water"
    assert SENSORS.get("Decibel").name == "decibel"
    assert "water_depth" in ELEMENTS and "lava" not in ELEMENTS


def test_builtin_controllers_are_listed_in_their_modules_order_whatever_was_imported_first():
    names = [
        "random",
        "scout",
        "heuristic-fh",
        "heuristic-mw",
        "heuristic",
        "policy",
        "sb3",
        "jaxppo",
        "jaxdqn",
        "frontier",
    ]
    assert CONTROLLERS.names() == names
    served = {e.name: e.item.served for e in CONTROLLERS.entries()}
    assert (
        served["scout"] and not served["policy"] and not served["sb3"] and not served["jaxppo"] and not served["jaxdqn"]
    )


def test_a_duplicate_name_is_refused():
    with pytest.raises(RegistrationError, match="already registered"):
        register_goal(type(get_goal("find-human")))


class _NoCompletion(Goal):
    name = "no-completion"
    indicators = ("Decibel",)


class _BadIndicators(Goal):
    name = "bad-indicators"
    indicators = ("Lava",)

    def completion(self, sim) -> float:
        return 0.0


def test_a_goal_without_a_completion_function_is_refused_when_registered():
    with pytest.raises(RegistrationError, match="does not define completion"):
        register_goal(_NoCompletion)
    with pytest.raises(RegistrationError, match="unregistered element types"):
        register_goal(_BadIndicators)
    assert "no-completion" not in GOALS and "bad-indicators" not in GOALS


def test_an_element_needs_its_seed_and_the_pair_is_registered_together():
    element = ElementType("Test Fog", "test_fog", "%", 0.0, 100.0)

    class WrongSeed(ElementSeed):
        element: ClassVar[str] = "Something Else"

        def build_layer(self, height, width, scale, rng):
            return np.zeros((height, width))

    with pytest.raises(RegistrationError, match="must have element = 'Test Fog'"):
        register_element(element, WrongSeed)
    assert "Test Fog" not in ELEMENTS and "Test Fog" not in SEEDS

    class FogSeed(ElementSeed):
        element: ClassVar[str] = "Test Fog"

        def build_layer(self, height, width, scale, rng):
            return np.full((height, width), 5.0)

    register_element(element, FogSeed)
    try:
        assert get_element("test_fog") is element and SEEDS.get("Test Fog") is FogSeed
    finally:
        SEEDS.unregister("Test Fog")
        ELEMENTS.unregister("Test Fog")


def test_a_seed_for_an_unregistered_element_is_refused():
    class Orphan(ElementSeed):
        element: ClassVar[str] = "Nowhere"

        def build_layer(self, height, width, scale, rng):
            return np.zeros((height, width))

    with pytest.raises(RegistrationError, match="no element type 'Nowhere'"):
        SEEDS.register("Nowhere", Orphan)


def test_modifications_and_anomalies_need_their_kind_field_and_hooks():
    class NoKind(BaseModel):
        def modify(self, layers, modified, scale, rng):
            pass

    with pytest.raises(RegistrationError, match="needs a field 'kind'"):
        MODIFICATIONS.register("No Kind", NoKind)

    from scoutsim.world.anomalies import AnomalySpec

    class Lazy(AnomalySpec):
        kind: Literal["Lazy"] = Field("Lazy", alias="anomaly")

    with pytest.raises(RegistrationError, match="does not define cell_count"):
        ANOMALIES.register("Lazy", Lazy)
    assert "Lazy" not in ANOMALIES and "No Kind" not in MODIFICATIONS


def test_a_sensor_of_an_unknown_element_or_under_another_name_is_refused():
    sensor = Sensor(name="sonar", element_type="Water Depth", range=2.0, energy_expense=1.0, hazard=True)
    with pytest.raises(RegistrationError, match="registered as 'echo' but named 'sonar'"):
        SENSORS.register("echo", sensor)
    register_sensor(sensor)
    try:
        assert SENSORS.get("SONAR") is sensor
    finally:
        SENSORS.unregister("sonar")


def test_a_controller_name_with_a_colon_is_refused():
    with pytest.raises(RegistrationError, match="no ':'"):
        register_controller("my:controller", "bad")(lambda argument, context: None)


def test_check_overrides_tells_a_hook_from_an_override():
    class Base:
        @hook
        def run(self):
            raise NotImplementedError

    class Good(Base):
        def run(self):
            return 1

    check_overrides(Good, "run")
    with pytest.raises(RegistrationError, match="Base does not define run"):
        check_overrides(Base, "run")


def test_builtins_load_on_first_read_and_the_version_counts_changes():
    loaded = []
    reg: Registry[int] = Registry("number", builtins=("json",), validate=lambda name, item: loaded.append(name))
    assert reg.version == 0
    reg.register("one", 1)
    assert reg.version == 1 and reg.get("one") == 1 and loaded == ["one"]
    reg.unregister("one")
    assert reg.version == 2 and reg.names() == []


def test_plugins_load_once_and_a_broken_one_is_a_warning_naming_it(monkeypatch):
    calls = []

    class Point:
        def __init__(self, name, target):
            self.name, self.value, self._target = name, f"{name}:register", target

        def load(self):
            return self._target

    def broken():
        raise RuntimeError("boom")

    points = [Point("good", lambda: calls.append("good")), Point("bad", broken)]
    monkeypatch.setattr(registry_module, "entry_points", lambda group: points if group == "scoutsim.plugins" else [])
    monkeypatch.setitem(registry_module._plugin_state, "loaded", False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert registry_module.load_plugins() == ["good"]
    assert calls == ["good"]
    assert [str(w.message) for w in caught if w.category is registry_module.PluginNotLoaded] == [
        "plugin bad (bad:register) not loaded: boom"
    ]
    assert registry_module.load_plugins() == [] and calls == ["good"]
