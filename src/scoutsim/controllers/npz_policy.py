"""The saved policies of the compiled baselines (`scout baseline train --backend jax`):
an `.npz` of MLP layers and a JSON metadata header, read and run with numpy only, so
`scout evaluate` plays them (`jaxppo:PATH`, `jaxdqn:PATH`) without JAX installed.

Layout of the file (`numpy.savez`, no pickles):

- `metadata`: uint8 bytes of a UTF-8 JSON object — `format` ("scoutsim-jaxppo" or
  "scoutsim-jaxdqn"), `version` (1), `architecture` (inputs, hidden sizes, actions,
  activation: "tanh" or "relu"), `observation` (layout name, version and size),
  `training` (the settings) and `steps` (environment steps trained), plus whatever
  the trainer adds.
- `<network>/<i>/w`, `<network>/<i>/b`: layer i's weights (inputs x outputs) and
  biases, float32; the activation between layers, none after the last. PPO's file
  holds `actor` and `critic`, DQN's holds `q`.

The policy is deterministic and the same computation for both: the argmax of the
first network's outputs (PPO's logits, DQN's Q values) with the invalid actions
masked out.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from scoutsim.errors import ScoutError

FORMAT = "scoutsim-jaxppo"
DQN_FORMAT = "scoutsim-jaxdqn"
FORMATS = {FORMAT: ("actor", "critic"), DQN_FORMAT: ("q",)}
"""Each format's networks; the first is the one whose masked argmax is the action."""
VERSION = 1
OBSERVATION_LAYOUT = {"layout": "scoutsim.sim.observation", "version": 1, "size": 102}
"""The observation a saved policy reads; bump `version` when the 102-float layout changes."""
NETWORKS = FORMATS[FORMAT]
ACTIVATIONS = ("tanh", "relu")
MASKED = -1e9
"""The logit of an invalid action (finite, so softmax and entropy stay NaN-free)."""

Layers = list[tuple[np.ndarray, np.ndarray]]


def save_policy(
    path: str | Path, networks: Mapping[str, Layers], metadata: Mapping[str, Any], format: str = FORMAT
) -> Path:
    """Write `networks` (PPO's {"actor": [(w, b), ...], "critic": [...]}, DQN's {"q": [...]})
    and `metadata` to `path` (".npz" appended when missing); returns the path written."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    header = {"format": format, "version": VERSION, "observation": OBSERVATION_LAYOUT, **metadata}
    arrays: dict[str, np.ndarray] = {"metadata": np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)}
    for name in FORMATS[format]:
        for i, (weight, bias) in enumerate(networks[name]):
            arrays[f"{name}/{i}/w"] = np.asarray(weight, dtype=np.float32)
            arrays[f"{name}/{i}/b"] = np.asarray(bias, dtype=np.float32)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as handle:
        np.savez(handle, **arrays)  # type: ignore[arg-type]  # numpy's stub takes allow_pickle as keyword 2
    return path


def _relu(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, np.float32(0.0))


class NumpyPolicy:
    """A saved policy's forward pass in numpy; call it as `policy(observation, mask)`."""

    def __init__(self, networks: Mapping[str, Layers], metadata: Mapping[str, Any]) -> None:
        self.networks = dict(networks)
        self.metadata = dict(metadata)
        self.head = FORMATS[self.metadata.get("format", FORMAT)][0]
        """The network whose masked argmax is the action (actor or q)."""
        activation = self.metadata.get("architecture", {}).get("activation", "tanh")
        self._activation = np.tanh if activation == "tanh" else _relu

    def _forward(self, layers: Layers, observation: np.ndarray) -> np.ndarray:
        x = np.asarray(observation, dtype=np.float32)
        for i, (weight, bias) in enumerate(layers):
            x = x @ weight + bias
            if i < len(layers) - 1:
                x = self._activation(x)
        return x

    def logits(self, observation: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """The head network's outputs (PPO's logits, DQN's Q values; float32), invalid
        actions at `MASKED` (none when the mask is all False)."""
        logits = self._forward(self.networks[self.head], observation)
        if mask is not None:
            mask = np.asarray(mask, dtype=bool)
            mask = mask | ~mask.any(axis=-1, keepdims=True)  # an all-False row (an ended operation) masks nothing
            logits = np.where(mask, logits, np.float32(MASKED))
        return logits

    q_values = logits
    """DQN's masked Q values (the same computation as `logits`)."""

    def value(self, observation: np.ndarray) -> np.ndarray:
        """PPO's critic."""
        return self._forward(self.networks["critic"], observation)[..., 0]

    def __call__(self, observation: np.ndarray, mask: np.ndarray) -> int:
        return int(np.argmax(self.logits(observation, mask)))


def _kind(format: str | None) -> str:
    return " or ".join(name.removeprefix("scoutsim-") for name in ([format] if format else FORMATS))


def load_policy(path: str | Path, format: str | None = None) -> NumpyPolicy:
    """Read a policy written by `save_policy` (of `format`, or any of `FORMATS`),
    checking its format, observation layout and activation."""
    path = Path(path)
    if not path.is_file():
        raise ScoutError(f"policy file {str(path)!r} does not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
        metadata = json.loads(arrays.pop("metadata").tobytes().decode())
    except (OSError, ValueError, KeyError) as exc:
        raise ScoutError(f"{path} is not a {_kind(format)} policy (.npz with a metadata header): {exc}") from None
    found = metadata.get("format") if isinstance(metadata, dict) else None
    if found not in FORMATS:
        raise ScoutError(f"{path} is not a {_kind(format)} policy (format {' or '.join(map(repr, FORMATS))})")
    if format is not None and found != format:
        raise ScoutError(f"{path} is a {_kind(found)} policy, not {_kind(format)}: run it as {_kind(found)}:PATH")
    if metadata.get("version") != VERSION or metadata.get("observation") != OBSERVATION_LAYOUT:
        raise ScoutError(
            f"{path} is a {_kind(found)} policy of version {metadata.get('version')} on observation "
            f"{metadata.get('observation')}; this scoutsim reads version {VERSION} on {OBSERVATION_LAYOUT}"
        )
    activation = metadata.get("architecture", {}).get("activation", "tanh")
    if activation not in ACTIVATIONS:
        raise ScoutError(f"{path}: unknown activation {activation!r} (known: {', '.join(ACTIVATIONS)})")
    networks: dict[str, Layers] = {}
    for name in FORMATS[found]:
        count = sum(1 for key in arrays if key.startswith(f"{name}/") and key.endswith("/w"))
        try:
            networks[name] = [(arrays[f"{name}/{i}/w"], arrays[f"{name}/{i}/b"]) for i in range(count)]
        except KeyError as exc:
            raise ScoutError(f"{path}: the {name} network lacks {exc}") from None
        if not networks[name]:
            raise ScoutError(f"{path}: no {name} network")
    return NumpyPolicy(networks, metadata)
