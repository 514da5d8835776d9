"""Evaluation output (thesis 5.4): one CSV row per operation."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

CSV_COLUMNS = (
    "controller",
    "goal",
    "template",
    "world_index",
    "operation_index",
    "world_seed",
    "seed",
    "goal_completion",
    "actions",
    "remaining_health",
    "remaining_energy",
    "end_reason",
)


def rows_csv(rows: Sequence[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(CSV_COLUMNS), extrasaction="ignore")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()
