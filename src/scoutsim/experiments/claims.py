"""The thesis's findings as checkable claims (chapter 5 and the conclusion), read
from `scoutsim/data/claims.toml` (the file's header says its format).

Each claim names what it compares, in which stored experiment of the study, on
which measure and difficulty, and which way the thesis says it goes:

- `Paired`: controller A against controller B on the identical operations (the
  same experiment, or two experiments with the same seed, goal and templates, whose
  operations are identical): A − B, paired;
- `Across`: one contrast at two difficulties (e.g. the heuristic's lead over Random
  on EASY minus that on HARD), the two sides on different worlds;
- `Curve`: a training's iteration-test curve (SCOUt − Random): its level over the
  last third of training, or its growth (last third minus first third);
- `CurveVs`: two trainings' curves against each other over the last third (the
  replicates of two trainings share their iteration tests' operations).

`direction` is +1 (A more than B, or the statistic above 0), −1 (less), or 0 (the
thesis says the two are about the same: within `margin`). Published numbers are
those the thesis (or the study of its 2018 software, docs/rules.md) printed; most of
chapter 5's findings are printed as words and bars only, so `published` is empty
for them and the claim's text carries what the thesis said.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from typing import Any, Literal

Measure = Literal["goal_completion", "actions", "remaining_health", "remaining_energy", "steps", "coverage"]
GC: Measure = "goal_completion"
ACTIONS: Measure = "actions"
HEALTH: Measure = "remaining_health"
ENERGY: Measure = "remaining_energy"
STEPS: Measure = "steps"
"""A team operation's steps (its actions to the goal; docs/teams.md)."""
COVERAGE: Measure = "coverage"
"""A team operation's coverage: the share of cells some agent explored (%)."""
TEMPLATES = ("EASY", "MEDIUM", "HARD")

PUBLISHED_EXPERIMENT_1 = {
    ("find-human", "Random"): (25.7, 16.3, 4.8),
    ("find-human", "HeuristicFH"): (41.5, 23.4, 6.9),
    ("find-human", "SCOUt-FH"): (66.1, 50.5, 16.5),
    ("map-water", "Random"): (25.4, 17.8, 8.7),
    ("map-water", "HeuristicMW"): (36.8, 24.6, 12.8),
    ("map-water", "SCOUt-MW"): (40.2, 27.9, 13.3),
}
"""Experiment 1's published goal completion (%), EASY / MEDIUM / HARD (figures 5.11,
5.12, as the study of the 2018 software read them)."""
PUBLISHED_SCOUT_MW_EASY_HEALTH = 8.9
"""SCOUt-MW's published remaining health on EASY Map Water (5.4: "9 percent")."""


@dataclass(frozen=True)
class Paired:
    experiment: str
    a: str
    b: str
    experiment_b: str | None = None
    """B's experiment when it is another one on the identical operations."""
    scale: float = 1.0
    """The statistic is A − scale × B ("at most half the steps of B": scale 0.5,
    direction −1; "loses less than 10 % against B": scale 0.9, direction +1)."""


@dataclass(frozen=True)
class Across:
    experiment: str
    a: str
    b: str | None
    first: str
    second: str
    """(A − B) on `first` minus (A − B) on `second` (without B: A itself)."""


@dataclass(frozen=True)
class Curve:
    training: str
    statistic: Literal["level", "growth"]


@dataclass(frozen=True)
class CurveVs:
    training: str
    other: str


Comparison = Paired | Across | Curve | CurveVs


@dataclass(frozen=True)
class Claim:
    id: str
    section: str
    text: str
    comparison: Comparison
    measure: Measure = GC
    template: str | None = None
    """One difficulty, or None: all three together."""
    direction: int = 1
    margin: float | None = None
    """The equivalence margin (default: `MARGINS[measure]`)."""
    published: dict[str, float] = field(default_factory=dict)
    needs_tuning: bool = False
    construction: dict[str, str] = field(default_factory=dict)
    """Rule set → the switch that makes the two sides one computation there (their
    difference is then 0 on every operation: "same by construction")."""
    project: bool = False
    """A test of the project's own (not a thesis claim): reported apart, a family of
    its own, not counted with the thesis's claims."""
    published_difference: float | None = None
    """The size of A − B the thesis's words state ("by about 2 %"), where it printed
    no values for both sides."""


def _published(goal: str, label: str, template: str | None) -> float | None:
    values = PUBLISHED_EXPERIMENT_1.get((goal, label))
    if values is None:
        return None
    if template is None:
        return round(sum(values) / 3, 2)
    return values[TEMPLATES.index(template)]


def _vs(goal: str, a: str, b: str, template: str | None) -> dict[str, float]:
    found = {label: _published(goal, label, template) for label in (a, b)}
    return {label: v for label, v in found.items() if v is not None}


COMPARISONS = ("paired", "across", "curve", "curve_vs")
FIELDS = {
    "id",
    "section",
    "text",
    "experiment_b",
    "measure",
    "template",
    "direction",
    "margin",
    "published",
    "needs_tuning",
    "construction",
    "project",
    "published_difference",
    "scale",
}


def _comparison(entry: dict[str, Any]) -> Comparison:
    kinds = [k for k in COMPARISONS if k in entry]
    if len(kinds) != 1:
        raise ValueError(f"claim {entry.get('id')!r}: give exactly one of {', '.join(COMPARISONS)}")
    args = entry[kinds[0]]
    if kinds[0] == "paired":
        scale = entry.get("scale", 1.0)
        if isinstance(scale, bool) or not isinstance(scale, int | float) or not 0 < scale <= 10:
            raise ValueError(f"claim {entry.get('id')!r}: scale is a number in (0, 10]")
        return Paired(args[0], args[1], args[2], entry.get("experiment_b"), float(scale))
    if "scale" in entry:
        raise ValueError(f"claim {entry.get('id')!r}: scale is for a paired comparison")
    if kinds[0] == "across":
        return Across(args[0], args[1], args[2] or None, args[3], args[4])
    if kinds[0] == "curve":
        return Curve(args[0], args[1])
    return CurveVs(args[0], args[1])


def parse_claim(entry: dict[str, Any]) -> Claim:
    """A claim from its table in claims.toml; a bad table raises ValueError naming it."""
    unknown = set(entry) - FIELDS - set(COMPARISONS)
    if unknown:
        raise ValueError(f"claim {entry.get('id')!r}: unknown keys {', '.join(sorted(unknown))}")
    comparison = _comparison(entry)
    measure = entry.get("measure", GC)
    if measure not in (GC, ACTIONS, HEALTH, ENERGY, STEPS, COVERAGE):
        raise ValueError(f"claim {entry['id']!r}: unknown measure {measure!r}")
    if entry.get("direction", 1) not in (-1, 0, 1):
        raise ValueError(f"claim {entry['id']!r}: direction is 1, -1 or 0")
    published = entry.get("published", {})
    if isinstance(published, str):
        if not isinstance(comparison, Paired):
            raise ValueError(f"claim {entry['id']!r}: published = goal needs a paired comparison")
        published = _vs(published, comparison.a, comparison.b, entry.get("template"))
    return Claim(
        entry["id"],
        entry["section"],
        entry["text"],
        comparison,
        measure,
        entry.get("template"),
        entry.get("direction", 1),
        entry.get("margin"),
        {str(k): float(v) for k, v in published.items()},
        bool(entry.get("needs_tuning", False)),
        {str(k): str(v) for k, v in entry.get("construction", {}).items()},
        bool(entry.get("project", False)),
        float(entry["published_difference"]) if "published_difference" in entry else None,
    )


def load_claims(file: str = "claims.toml") -> tuple[Claim, ...]:
    """The claims of a shipped claims file (`claims.toml`: the thesis's;
    `scout2-claims.toml`: SCOUt-2's targets and ablations)."""
    text = resources.files("scoutsim.data").joinpath(file).read_text(encoding="utf-8")
    claims = tuple(parse_claim(entry) for entry in tomllib.loads(text)["claim"])
    ids = [c.id for c in claims]
    if len(set(ids)) != len(ids):
        raise ValueError(f"{file}: claim ids must be distinct")
    return claims


CLAIMS: tuple[Claim, ...] = load_claims()
"""Every claim, in the order the report lists them."""
