"""What the agent knew at each event, as the API answers it.

`scoutsim.compose.replay.knowledge` gives, per sensed element, the event that first
revealed each cell as a (height, width) grid of ints. For a world of the thesis's
size the API sends that grid as it is (nested lists). For a world of more than
`DENSE_KNOWLEDGE_CELLS` cells, where a grid of mostly -1 would be tens of MB of JSON,
each element holds only its known cells:

    {"encoding": "sparse", "shape": [height, width], "elements": [...], "events": n,
     "first_known": {element: {"index": [row * width + col, ...], "event": [k, ...]}}}

A team's knowledge (`compose.replay.team_knowledge`) holds the team's merged grids
and one set per agent in `agents`; `compact_team` sends all of them sparse once the
team's grids together pass `DENSE_KNOWLEDGE_CELLS` cells.

Replaying a big operation takes as long as running it, so the knowledge of a saved
operation is kept (a few, in memory) under a digest of its stored text: viewing an
operation just run, or viewing it again, does not replay it again.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from typing import Any

import numpy as np

DENSE_KNOWLEDGE_CELLS = 65_536
"""Most cells a world may have for its knowledge to be sent as grids (the same bound
as a world file's list layers); a bigger world's is sparse."""
KEPT = 8
"""How many saved operations' knowledge the server keeps."""

_kept: OrderedDict[str, dict[str, Any]] = OrderedDict()
_lock = threading.Lock()


def compact(knowledge: dict[str, Any], height: int, width: int) -> dict[str, Any]:
    """`knowledge` as the API sends it: unchanged for a small world, sparse for a big one."""
    if height * width <= DENSE_KNOWLEDGE_CELLS:
        return knowledge
    return _sparse(knowledge, height, width)


def compact_team(knowledge: dict[str, Any], height: int, width: int) -> dict[str, Any]:
    """A team's `knowledge` as the API sends it: every part as grids while the merged
    map and the agents' maps together have at most `DENSE_KNOWLEDGE_CELLS` cells, else
    every part sparse."""
    agents = knowledge.get("agents") or []
    if height * width * (len(agents) + 1) <= DENSE_KNOWLEDGE_CELLS:
        return knowledge
    return {**_sparse(knowledge, height, width), "agents": [_sparse(agent, height, width) for agent in agents]}


def _sparse(knowledge: dict[str, Any], height: int, width: int) -> dict[str, Any]:
    """Each element's known cells only: {"index": [row * width + col, ...], "event": [k, ...]}."""
    first_known = {}
    for element, grid in knowledge["first_known"].items():
        first = np.asarray(grid, dtype=np.int64).reshape(-1)
        index = np.flatnonzero(first >= 0)
        first_known[element] = {"index": index.tolist(), "event": first[index].tolist()}
    return {**knowledge, "encoding": "sparse", "shape": [height, width], "first_known": first_known}


def digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def kept(text: str) -> dict[str, Any] | None:
    """The knowledge kept for the stored log `text`, if any."""
    key = digest(text)
    with _lock:
        if key in _kept:
            _kept.move_to_end(key)
            return _kept[key]
    return None


def keep(text: str, knowledge: dict[str, Any]) -> None:
    """Keep `knowledge` (as sent) for the stored log `text`; the oldest goes past `KEPT`."""
    key = digest(text)
    with _lock:
        _kept[key] = knowledge
        _kept.move_to_end(key)
        while len(_kept) > KEPT:
            _kept.popitem(last=False)
