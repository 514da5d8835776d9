"""Every answer the route tests see is one the OpenAPI document declares: `watch`
puts a hook on a test client that checks each response's status against the
document of the client's own app, and records what it saw (`OBSERVED`)."""

from __future__ import annotations

import re
from collections import defaultdict
from typing import Any

import httpx

OBSERVED: dict[tuple[str, str], set[int]] = defaultdict(set)
"""(method, documented path) → the statuses the tests saw."""


def _operations(document: dict[str, Any]) -> list[tuple[re.Pattern[str], str, str, set[int]]]:
    found = []
    for path, item in document["paths"].items():
        regex = re.compile("^" + re.sub(r"\{[^}]+\}", "[^/]+", path) + "$")
        for method, op in item.items():
            found.append((regex, path, method, {int(s) for s in op["responses"]}))
    return found


def watch(client: Any) -> Any:
    """`client` (a TestClient), checking every answer against its app's document."""
    operations = _operations(client.app.openapi())

    def check(response: httpx.Response) -> None:
        path, method = response.request.url.path, response.request.method.lower()
        for regex, documented, verb, statuses in operations:
            if verb == method and regex.match(path):
                OBSERVED[(verb, documented)].add(response.status_code)
                assert response.status_code in statuses, (
                    f"{method.upper()} {path} answered {response.status_code}, "
                    f"which the document does not declare ({sorted(statuses)})"
                )
                return

    client.event_hooks = {"request": [], "response": [check]}
    return client
