"""Evaluation output (thesis 5.4): one CSV row per operation."""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable

from scoutsim.experiments.records import COLUMNS, ResultRow, Row

CSV_COLUMNS = COLUMNS
"""The CSV's columns: a result row's keys, in stored order."""


def rows_csv(rows: Iterable[ResultRow | Row]) -> str:
    """The rows (records or stored dicts) as CSV, one line per operation; with a
    `replicate` column when a replicated SCOUt is among them."""
    dicts = [row.to_dict() if isinstance(row, ResultRow) else row for row in rows]
    columns = list(CSV_COLUMNS) + (["replicate"] if any(d.get("replicate") for d in dicts) else [])
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore", restval=0)
    writer.writeheader()
    writer.writerows(dicts)
    return buffer.getvalue()
