"""JSON replies."""

from __future__ import annotations

import json
from typing import Any

from fastapi.responses import Response


def json_response(body: Any, status: int = 200) -> Response:
    """JSON without FastAPI's per-element encoder (worlds hold up to 65,536 floats per layer)."""
    return Response(
        json.dumps(body, separators=(",", ":"), allow_nan=False), status_code=status, media_type="application/json"
    )
