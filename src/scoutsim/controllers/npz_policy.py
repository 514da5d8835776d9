"""The saved policy of the compiled PPO baseline (`scout baseline train --backend jax`):
an `.npz` of the actor's and critic's layers and a JSON metadata header, read and run
with numpy only, so `scout evaluate` plays it (`jaxppo:PATH`) without JAX installed.

Layout of the file (`numpy.savez`, no pickles):

- `metadata`: uint8 bytes of a UTF-8 JSON object — `format` ("scoutsim-jaxppo"),
  `version` (1), `architecture` (inputs, hidden sizes, actions, activation),
  `observation` (layout name, version and size), `training` (the settings) and
  `steps` (environment steps trained), plus whatever the trainer adds.
- `actor/<i>/w`, `actor/<i>/b`, `critic/<i>/w`, `critic/<i>/b`: layer i's weights
  (inputs x outputs) and biases, float32; tanh between layers, none after the last.

The policy is deterministic: the argmax of the logits with the invalid actions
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
VERSION = 1
OBSERVATION_LAYOUT = {"layout": "scoutsim.sim.observation", "version": 1, "size": 102}
"""The observation a saved policy reads; bump `version` when the 102-float layout changes."""
NETWORKS = ("actor", "critic")
MASKED = -1e9
"""The logit of an invalid action (finite, so softmax and entropy stay NaN-free)."""

Layers = list[tuple[np.ndarray, np.ndarray]]


def save_policy(path: str | Path, networks: Mapping[str, Layers], metadata: Mapping[str, Any]) -> Path:
    """Write `networks` ({"actor": [(w, b), ...], "critic": [...]}) and `metadata` to
    `path` (".npz" appended when missing); returns the path written."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    header = {"format": FORMAT, "version": VERSION, "observation": OBSERVATION_LAYOUT, **metadata}
    arrays: dict[str, np.ndarray] = {"metadata": np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)}
    for name in NETWORKS:
        for i, (weight, bias) in enumerate(networks[name]):
            arrays[f"{name}/{i}/w"] = np.asarray(weight, dtype=np.float32)
            arrays[f"{name}/{i}/b"] = np.asarray(bias, dtype=np.float32)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as handle:
        np.savez(handle, **arrays)  # type: ignore[arg-type]  # numpy's stub takes allow_pickle as keyword 2
    return path


class NumpyPolicy:
    """A saved policy's forward pass in numpy; call it as `policy(observation, mask)`."""

    def __init__(self, networks: Mapping[str, Layers], metadata: Mapping[str, Any]) -> None:
        self.networks = dict(networks)
        self.metadata = dict(metadata)

    @staticmethod
    def _forward(layers: Layers, observation: np.ndarray) -> np.ndarray:
        x = np.asarray(observation, dtype=np.float32)
        for i, (weight, bias) in enumerate(layers):
            x = x @ weight + bias
            if i < len(layers) - 1:
                x = np.tanh(x)
        return x

    def logits(self, observation: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """The actor's logits (float32), invalid actions at `MASKED` (none when the mask is all False)."""
        logits = self._forward(self.networks["actor"], observation)
        if mask is not None:
            mask = np.asarray(mask, dtype=bool)
            mask = mask | ~mask.any(axis=-1, keepdims=True)  # an all-False row (an ended operation) masks nothing
            logits = np.where(mask, logits, np.float32(MASKED))
        return logits

    def value(self, observation: np.ndarray) -> np.ndarray:
        return self._forward(self.networks["critic"], observation)[..., 0]

    def __call__(self, observation: np.ndarray, mask: np.ndarray) -> int:
        return int(np.argmax(self.logits(observation, mask)))


def load_policy(path: str | Path) -> NumpyPolicy:
    """Read a policy written by `save_policy`, checking its format and observation layout."""
    path = Path(path)
    if not path.is_file():
        raise ScoutError(f"policy file {str(path)!r} does not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
        metadata = json.loads(arrays.pop("metadata").tobytes().decode())
    except (OSError, ValueError, KeyError) as exc:
        raise ScoutError(f"{path} is not a jaxppo policy (.npz with a metadata header): {exc}") from None
    if not isinstance(metadata, dict) or metadata.get("format") != FORMAT:
        raise ScoutError(f"{path} is not a jaxppo policy (format {FORMAT!r})")
    if metadata.get("version") != VERSION or metadata.get("observation") != OBSERVATION_LAYOUT:
        raise ScoutError(
            f"{path} is a jaxppo policy of version {metadata.get('version')} on observation "
            f"{metadata.get('observation')}; this scoutsim reads version {VERSION} on {OBSERVATION_LAYOUT}"
        )
    networks: dict[str, Layers] = {}
    for name in NETWORKS:
        count = sum(1 for key in arrays if key.startswith(f"{name}/") and key.endswith("/w"))
        try:
            networks[name] = [(arrays[f"{name}/{i}/w"], arrays[f"{name}/{i}/b"]) for i in range(count)]
        except KeyError as exc:
            raise ScoutError(f"{path}: the {name} network lacks {exc}") from None
        if not networks[name]:
            raise ScoutError(f"{path}: no {name} network")
    return NumpyPolicy(networks, metadata)
