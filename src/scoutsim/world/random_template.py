"""Random environment templates (thesis 3.6.1: "for a random environment, the user
inputs the name and size of the environment and all other variables are set by the
server").

The template is a pure function of (name, height, width, seed). It always holds the
four elements the sensors measure, a Human, and a random mix of hills, valleys,
pools and streams whose coverage sums to at most `MAX_TOTAL_COVERAGE` percent, so
the builder can place every feature and the Human on dry, unmodified ground. Each
range below is a named parameter; the template it returns is an ordinary template,
so it can be edited in the forms, saved and rebuilt like any other.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scoutsim.world.template import TemplateBase, parse_template

ELEVATION_AVERAGE_FT = (-50.0, 50.0)
ELEVATION_DEVIATION_FT = (0.05, 0.5)
TEMPERATURE_AVERAGE_F = (30.0, 90.0)
TEMPERATURE_DEVIATION_F = (0.2, 2.0)
DECIBEL_AVERAGE_DB = (5.0, 40.0)
HILLS = (1, 3)
"""Fewest and most Elevation Modifications (hills or valleys)."""
HILL_HEIGHT_FT = (5.0, 40.0)
POOLS = (1, 2)
POOL_DEPTH_FT = (5.0, 40.0)
STREAMS = (0, 1)
FEATURE_COVERAGE_PERCENT = (3.0, 12.0)
MAX_TOTAL_COVERAGE = 45.0
"""Most of the world the modifications together may cover (percent)."""
MIN_CELLS_FOR_FEATURES = 16
"""Smaller worlds get no terrain modifications (they would leave no room for the Human)."""


def _uniform(rng: np.random.Generator, bounds: tuple[float, float], digits: int = 2) -> float:
    return round(float(rng.uniform(*bounds)), digits)


def random_template(name: str, height: int, width: int, seed: int = 0) -> TemplateBase:
    """A validated random template of the given size; raises TemplateError for a bad
    name or size (the same checks as any template)."""
    rng = np.random.default_rng([int(seed), 0x5C0])
    modifications: list[dict[str, Any]] = []
    coverage_left = MAX_TOTAL_COVERAGE if height * width >= MIN_CELLS_FOR_FEATURES else 0.0

    def coverage() -> float | None:
        nonlocal coverage_left
        share = _uniform(rng, FEATURE_COVERAGE_PERCENT, 1)
        if share > coverage_left:
            return None
        coverage_left -= share
        return share

    for _ in range(int(rng.integers(HILLS[0], HILLS[1] + 1))):
        share = coverage()
        if share is not None:
            sign = 1.0 if rng.random() < 0.6 else -1.0
            modifications.append(
                {
                    "terrain-modification": "Elevation Modification",
                    "Modification": sign * _uniform(rng, HILL_HEIGHT_FT, 1),
                    "Coverage": share,
                    "Slope": _uniform(rng, (30.0, 90.0), 0),
                }
            )
    for _ in range(int(rng.integers(POOLS[0], POOLS[1] + 1))):
        share = coverage()
        if share is not None:
            modifications.append(
                {
                    "terrain-modification": "Water Pool Modification",
                    "Max Depth": _uniform(rng, POOL_DEPTH_FT, 1),
                    "Coverage": share,
                    "Slope": _uniform(rng, (40.0, 90.0), 0),
                }
            )
    scale_ft = 10.0
    side_ft = min(height, width) * scale_ft
    if coverage_left > 0 and side_ft >= 80 and int(rng.integers(STREAMS[0], STREAMS[1] + 1)):
        modifications.append(
            {
                "terrain-modification": "Water Stream Modification",
                "Depth": _uniform(rng, (5.0, 25.0), 1),
                "Width": round(max(scale_ft, side_ft * float(rng.uniform(0.05, 0.15))), 1),
                "Length": round(side_ft * float(rng.uniform(0.5, 1.2)), 1),
            }
        )
    data = {
        "name": name,
        "height": height,
        "width": width,
        "scale": scale_ft,
        "elements": ["Elevation", "Water Depth", "Temperature", "Decibel"],
        "seeds": {
            "Elevation": {
                "Average": _uniform(rng, ELEVATION_AVERAGE_FT, 1),
                "Deviation": _uniform(rng, ELEVATION_DEVIATION_FT),
            },
            "Water Depth": {},
            "Temperature": {
                "Average": _uniform(rng, TEMPERATURE_AVERAGE_F, 1),
                "Deviation": _uniform(rng, TEMPERATURE_DEVIATION_F),
            },
            "Decibel": {"Average": _uniform(rng, DECIBEL_AVERAGE_DB, 1)},
        },
        "terrain-modifications": modifications,
        "anomalies": [{"anomaly": "Human"}],
    }
    return parse_template(data)
