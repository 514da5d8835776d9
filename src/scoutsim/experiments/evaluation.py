"""Evaluation output (thesis 5.4): one CSV row per operation."""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable

from scoutsim.experiments.records import COLUMNS, ResultRow, Row

CSV_COLUMNS = COLUMNS
"""The CSV's columns: a result row's keys, in stored order."""


def rows_csv(rows: Iterable[ResultRow | Row]) -> str:
    """The rows (records or stored dicts) as CSV, one line per operation."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(CSV_COLUMNS), extrasaction="ignore")
    writer.writeheader()
    writer.writerows(row.to_dict() if isinstance(row, ResultRow) else row for row in rows)
    return buffer.getvalue()
