"""Registries of the thesis's "traits": element seeds, terrain modifications, anomalies.

A component is a pydantic model (its parameters, their bounds and JSON Schema come
from one definition) with a class attribute naming it. Registering a new one makes
it available to templates, the schema, the CLI and the web forms with no other edit.
"""

from __future__ import annotations

from typing import Generic, TypeVar

from pydantic import BaseModel

T = TypeVar("T", bound=type[BaseModel])


class Registry(Generic[T]):
    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._items: dict[str, T] = {}
        self.version = 0  # bumped on every registration, so cached schemas know to rebuild

    def register(self, name: str):
        def decorate(cls: T) -> T:
            if name in self._items:
                raise ValueError(f"{self.kind} {name!r} is already registered")
            self._items[name] = cls
            self.version += 1
            return cls

        return decorate

    def unregister(self, name: str) -> None:
        self.get(name)
        del self._items[name]
        self.version += 1

    def get(self, name: str) -> T:
        try:
            return self._items[name]
        except KeyError:
            raise KeyError(f"unknown {self.kind} {name!r}; known: {', '.join(self._items)}") from None

    def names(self) -> list[str]:
        return list(self._items)

    def items(self) -> list[tuple[str, T]]:
        return list(self._items.items())

    def __contains__(self, name: object) -> bool:
        return name in self._items


SEEDS: Registry = Registry("element seed")
MODIFICATIONS: Registry = Registry("terrain modification")
ANOMALIES: Registry = Registry("anomaly")
