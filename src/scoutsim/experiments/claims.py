"""The thesis's findings as checkable claims (chapter 5 and the conclusion).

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
those the thesis (or the study of its software, RULES-2018.md) printed; most of
chapter 5's findings are printed as words and bars only, so `published` is empty
for them and the claim's text carries what the thesis said.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

Measure = Literal["goal_completion", "actions", "remaining_health", "remaining_energy"]
GC: Measure = "goal_completion"
ACTIONS: Measure = "actions"
HEALTH: Measure = "remaining_health"
ENERGY: Measure = "remaining_energy"
E1FH, E1MW = "experiment-1-find-human", "experiment-1-map-water"
E1HFH, E1HMW = "experiment-1-hybrid-find-human", "experiment-1-hybrid-map-water"
GCFH, GCMW = "experiment-2-goal-change-find-human", "experiment-2-goal-change-map-water"
SNFH, SNMW = "experiment-2-sensors-find-human", "experiment-2-sensors-map-water"
ADFH, ADMW = "experiment-2-additional-find-human", "experiment-2-additional-map-water"
GAFH, GAMW = "experiment-ga-find-human", "experiment-ga-map-water"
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
5.12, as RULES-2018.md and issue 11 read them)."""
PUBLISHED_SCOUT_MW_EASY_HEALTH = 8.9
"""SCOUt-MW's published remaining health on EASY Map Water (5.4: "9 percent")."""


@dataclass(frozen=True)
class Paired:
    experiment: str
    a: str
    b: str
    experiment_b: str | None = None
    """B's experiment when it is another one on the identical operations."""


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


def _ranking(goal: str, experiment: str, a: str, b: str, short: str, section: str) -> list[Claim]:
    where = {"EASY": "on EASY", "MEDIUM": "on MEDIUM", "HARD": "on HARD"}
    return [
        Claim(
            f"{short}-{t.lower()}",
            section,
            f"{a} completes more of the goal than {b} {where[t]} ({goal})",
            Paired(experiment, a, b),
            template=t,
            published=_vs(goal, a, b, t),
        )
        for t in TEMPLATES
    ]


def _claims() -> list[Claim]:
    c: list[Claim] = [
        Claim(
            "headline-fh",
            "5.4, 6",
            "SCOUt-FH beats the specialised heuristic: more Find Human goal completion than HeuristicFH",
            Paired(E1FH, "SCOUt-FH", "HeuristicFH"),
            published=_vs("find-human", "SCOUt-FH", "HeuristicFH", None),
        ),
        Claim(
            "headline-mw",
            "5.4, 6",
            "SCOUt-MW beats the specialised heuristic: more Map Water goal completion than HeuristicMW",
            Paired(E1MW, "SCOUt-MW", "HeuristicMW"),
            published=_vs("map-water", "SCOUt-MW", "HeuristicMW", None),
        ),
        # 5.3.1 learning over iterations
        Claim(
            "train-fh-grows",
            "5.3.1",
            "SCOUt-FH learns: its goal-completion lead over Random grows over training",
            Curve("train-scout-fh", "growth"),
        ),
        Claim(
            "train-fh-level",
            "5.3.1",
            "By the last third of training SCOUt-FH completes more of the goal than Random",
            Curve("train-scout-fh", "level"),
        ),
        Claim(
            "train-fh-actions",
            "5.3.1",
            "SCOUt-FH takes fewer actions than Random in the iteration tests",
            Curve("train-scout-fh", "level"),
            ACTIONS,
            direction=-1,
        ),
        Claim(
            "train-fh-health",
            "5.3.1",
            "SCOUt-FH's remaining health is for the most part equivalent to Random's",
            Curve("train-scout-fh", "level"),
            HEALTH,
            direction=0,
            margin=5.0,
        ),
        Claim(
            "train-mw-level",
            "5.3.1",
            "SCOUt-MW's goal completion is consistently better than Random's",
            Curve("train-scout-mw", "level"),
        ),
        Claim(
            "train-mw-health",
            "5.3.1",
            "SCOUt-MW's remaining health is worse than Random's throughout the iteration tests",
            Curve("train-scout-mw", "level"),
            HEALTH,
            direction=-1,
        ),
        Claim(
            "train-mw-actions",
            "5.3.1",
            "SCOUt-MW takes fewer actions than Random",
            Curve("train-scout-mw", "level"),
            ACTIONS,
            direction=-1,
        ),
        Claim(
            "train-h-flat",
            "5.3.1",
            "SCOUt-H shows no major increasing trend over training (both goals)",
            Curve("train-scout-h", "growth"),
            direction=0,
            margin=5.0,
        ),
        Claim(
            "train-mw-plus-grows",
            "5.5.3",
            "SCOUt-MW+ shows major improvement in Find Human goal completion over its additional training",
            Curve("train-scout-mw-plus", "growth"),
        ),
    ]
    # 5.3.2 the effect of each training variation
    for short, name in (("fh", "SCOUt-FH"), ("mw", "SCOUt-MW"), ("h", "SCOUt-H")):
        c.append(
            Claim(
                f"variation-2-actions-{short}",
                "5.3.2",
                f"{name} trained with variation 2 takes fewer actions (relative to Random) than the original setup",
                CurveVs(f"train-scout-{short}", f"train-scout-{short}-original"),
                ACTIONS,
                direction=-1,
            )
        )
        c.append(
            Claim(
                f"variation-1-vs-2-{short}",
                "5.3.2",
                f"{name}: the difference between variations 1 and 2 is negligible (goal completion)",
                CurveVs(f"train-scout-{short}-v1", f"train-scout-{short}"),
                direction=0,
            )
        )
    # 5.4 Experiment 1
    c += _ranking("find-human", E1FH, "SCOUt-FH", "HeuristicFH", "e1-fh-scout-vs-heuristic", "5.4")
    c += _ranking("find-human", E1FH, "HeuristicFH", "Random", "e1-fh-heuristic-vs-random", "5.4")
    c += _ranking("map-water", E1MW, "SCOUt-MW", "HeuristicMW", "e1-mw-scout-vs-heuristic", "5.4")
    c += _ranking("map-water", E1MW, "HeuristicMW", "Random", "e1-mw-heuristic-vs-random", "5.4")
    c += [
        Claim(
            "e1-fh-scout-vs-random",
            "5.4",
            "SCOUt-FH completes more of the goal than Random (about triple)",
            Paired(E1FH, "SCOUt-FH", "Random"),
            published=_vs("find-human", "SCOUt-FH", "Random", None),
        ),
        Claim(
            "e1-fh-actions-heuristic",
            "5.4",
            "SCOUt-FH takes fewer actions than HeuristicFH",
            Paired(E1FH, "SCOUt-FH", "HeuristicFH"),
            ACTIONS,
            direction=-1,
        ),
        Claim(
            "e1-fh-actions-random",
            "5.4",
            "SCOUt-FH takes fewer actions than Random",
            Paired(E1FH, "SCOUt-FH", "Random"),
            ACTIONS,
            direction=-1,
        ),
        Claim(
            "e1-fh-energy",
            "5.4",
            "SCOUt-FH keeps more energy than HeuristicFH",
            Paired(E1FH, "SCOUt-FH", "HeuristicFH"),
            ENERGY,
        ),
        Claim(
            "e1-fh-health-hard",
            "5.4",
            "On HARD, SCOUt-FH keeps less health than HeuristicFH (last of the three, by about 2 %)",
            Paired(E1FH, "SCOUt-FH", "HeuristicFH"),
            HEALTH,
            "HARD",
            direction=-1,
        ),
        Claim(
            "e1-fh-heuristic-margin-shrinks",
            "5.4",
            "HeuristicFH's lead over Random shrinks as the difficulty increases (EASY lead above HARD lead)",
            Across(E1FH, "HeuristicFH", "Random", "EASY", "HARD"),
        ),
        Claim(
            "e1-fh-heuristic-actions",
            "5.4",
            "HeuristicFH uses more actions than Random to achieve the goal",
            Paired(E1FH, "HeuristicFH", "Random"),
            ACTIONS,
        ),
        Claim(
            "e1-mw-health-easy",
            "5.4",
            "SCOUt-MW suffers in remaining health on EASY: less than HeuristicMW (published 8.9)",
            Paired(E1MW, "SCOUt-MW", "HeuristicMW"),
            HEALTH,
            "EASY",
            direction=-1,
            published={"SCOUt-MW": PUBLISHED_SCOUT_MW_EASY_HEALTH},
        ),
        Claim(
            "e1-mw-health-rises",
            "5.4",
            "SCOUt-MW's remaining health increases with difficulty (HARD above EASY)",
            Across(E1MW, "SCOUt-MW", None, "HARD", "EASY"),
            HEALTH,
        ),
        Claim(
            "e1-mw-heuristic-health",
            "5.4",
            "HeuristicMW keeps more health than Random",
            Paired(E1MW, "HeuristicMW", "Random"),
            HEALTH,
        ),
        Claim(
            "e1-mw-heuristic-energy",
            "5.4",
            "HeuristicMW keeps less energy than Random (by a margin of about 2 %)",
            Paired(E1MW, "HeuristicMW", "Random"),
            ENERGY,
            direction=-1,
        ),
    ]
    for t in ("EASY", "MEDIUM"):
        c.append(
            Claim(
                f"e1-h-fh-{t.lower()}",
                "5.4",
                f"SCOUt-H completes more of Find Human than HeuristicFH on {t}",
                Paired(E1HFH, "SCOUt-H", "HeuristicFH"),
                template=t,
            )
        )
    c += [
        Claim(
            "e1-h-fh-hard",
            "5.4",
            "On HARD, SCOUt-H performs at the heuristic's level in Find Human",
            Paired(E1HFH, "SCOUt-H", "HeuristicFH"),
            template="HARD",
            direction=0,
            margin=3.0,
        ),
        Claim(
            "e1-h-dilution",
            "5.4",
            "The hybrid's mixed memory dilutes it: SCOUt-H completes less of Find Human than SCOUt-FH",
            Paired(E1HFH, "SCOUt-H", "SCOUt-FH", E1FH),
            direction=-1,
        ),
        Claim(
            "e1-h-mw-same",
            "5.4",
            "In Map Water SCOUt-H's results are nearly identical to SCOUt-MW's (goal completion)",
            Paired(E1HMW, "SCOUt-H", "SCOUt-MW", E1MW),
            direction=0,
            margin=3.0,
        ),
        Claim(
            "e1-h-mw-health-easy",
            "5.4",
            "On EASY Map Water SCOUt-H keeps more health than SCOUt-MW (21 % against 9 %)",
            Paired(E1HMW, "SCOUt-H", "SCOUt-MW", E1MW),
            HEALTH,
            "EASY",
            published={"SCOUt-H": 21.0, "SCOUt-MW": PUBLISHED_SCOUT_MW_EASY_HEALTH},
        ),
    ]
    c += _experiment_2()
    return c


def _experiment_2() -> list[Claim]:
    c = [
        # 5.5.1 goal change
        Claim("gc-fh-fh-leads", "5.5.1", "Find Human: SCOUt-FH leads SCOUt-H", Paired(GCFH, "SCOUt-FH", "SCOUt-H")),
        Claim(
            "gc-fh-h-second", "5.5.1", "Find Human: SCOUt-H comes before SCOUt-MW", Paired(GCFH, "SCOUt-H", "SCOUt-MW")
        ),
        Claim(
            "gc-fh-mw-like-heuristic",
            "5.5.1",
            "Untrained on Find Human, SCOUt-MW performs at HeuristicFH's level (1.5 % less goal completion)",
            Paired(GCFH, "SCOUt-MW", "HeuristicFH"),
            direction=0,
        ),
        Claim(
            "gc-fh-mw-beats-heuristic-mw",
            "5.5.1",
            "On Find Human SCOUt-MW completes more of the goal than HeuristicMW",
            Paired(GCFH, "SCOUt-MW", "HeuristicMW"),
        ),
        Claim(
            "gc-fh-mw-health",
            "5.5.1",
            "On Find Human SCOUt-MW keeps the least health, below SCOUt-H",
            Paired(GCFH, "SCOUt-MW", "SCOUt-H"),
            HEALTH,
            direction=-1,
        ),
        Claim(
            "gc-mw-fh-beats-heuristic",
            "5.5.1",
            "Untrained on Map Water, SCOUt-FH completes more of it than HeuristicMW",
            Paired(GCMW, "SCOUt-FH", "HeuristicMW"),
        ),
        Claim(
            "gc-mw-fh-leads",
            "5.5.1",
            "On Map Water SCOUt-FH takes the lead in goal completion, ahead of SCOUt-MW",
            Paired(GCMW, "SCOUt-FH", "SCOUt-MW"),
        ),
        Claim(
            "gc-mw-h-beats-heuristic",
            "5.5.1",
            "On Map Water SCOUt-H completes more of the goal than HeuristicMW",
            Paired(GCMW, "SCOUt-H", "HeuristicMW"),
        ),
        Claim(
            "gc-mw-fh-health",
            "5.5.1",
            "Even SCOUt-FH falls victim to poor hazard avoidance on Map Water: less health than HeuristicMW",
            Paired(GCMW, "SCOUt-FH", "HeuristicMW"),
            HEALTH,
            direction=-1,
        ),
        Claim(
            "gc-mw-heuristic-fh-health",
            "5.5.1",
            "On Map Water HeuristicFH takes the lead in remaining health, ahead of HeuristicMW",
            Paired(GCMW, "HeuristicFH", "HeuristicMW"),
            HEALTH,
        ),
        # 5.5.2 sensor removal
        Claim(
            "sensors-mw-no-elevation-gc",
            "5.5.2",
            "SCOUt-MW without its elevation sensor completes more of Map Water than with it",
            Paired(SNMW, "SCOUt-MW-NoElevation", "SCOUt-MW-All"),
        ),
        Claim(
            "sensors-mw-no-elevation-health",
            "5.5.2",
            "Without its elevation sensor SCOUt-MW keeps less health",
            Paired(SNMW, "SCOUt-MW-NoElevation", "SCOUt-MW-All"),
            HEALTH,
            direction=-1,
        ),
        Claim(
            "sensors-fh-no-decibel",
            "5.5.2",
            "Removing the decibel sensor hurts SCOUt-FH's goal completion",
            Paired(SNFH, "SCOUt-FH-NoDecibel", "SCOUt-FH-All"),
            direction=-1,
        ),
        Claim(
            "sensors-fh-no-decibel-beats-heuristic",
            "5.5.2",
            "Even without its decibel sensor SCOUt-FH completes more of the goal than HeuristicFH",
            Paired(SNFH, "SCOUt-FH-NoDecibel", "HeuristicFH"),
        ),
        Claim(
            "sensors-fh-no-decibel-beats-random",
            "5.5.2",
            "Even without its decibel sensor SCOUt-FH completes more of the goal than Random",
            Paired(SNFH, "SCOUt-FH-NoDecibel", "Random"),
        ),
        Claim(
            "sensors-fh-all-beats-heuristic",
            "5.5.2",
            "SCOUt-FH-All completes more of the goal than HeuristicFH (about double)",
            Paired(SNFH, "SCOUt-FH-All", "HeuristicFH"),
        ),
    ]
    for sensor in ("Elevation", "Water", "Temp"):
        c.append(
            Claim(
                f"sensors-fh-no-{sensor.lower()}",
                "5.5.2",
                f"Removing the {sensor.lower()} sensor has little to no effect on SCOUt-FH's goal completion",
                Paired(SNFH, f"SCOUt-FH-No{sensor}", "SCOUt-FH-All"),
                direction=0,
                margin=3.0,
            )
        )
    c += [
        # 5.5.3 additional training
        Claim(
            "additional-fh-plus",
            "5.5.3",
            "Additional training on Map Water improves SCOUt-FH: SCOUt-FH+ completes more of it",
            Paired(ADMW, "SCOUt-FH+", "SCOUt-FH"),
        ),
        Claim(
            "additional-fh-plus-heuristic",
            "5.5.3",
            "SCOUt-FH+ completes more of Map Water than HeuristicMW",
            Paired(ADMW, "SCOUt-FH+", "HeuristicMW"),
        ),
        Claim(
            "additional-mw-plus",
            "5.5.3",
            "Additional training on Find Human improves SCOUt-MW: SCOUt-MW+ completes more of it",
            Paired(ADFH, "SCOUt-MW+", "SCOUt-MW"),
        ),
        Claim(
            "additional-mw-plus-heuristic",
            "5.5.3",
            "SCOUt-MW+ completes more of Find Human than HeuristicFH",
            Paired(ADFH, "SCOUt-MW+", "HeuristicFH"),
        ),
        Claim(
            "additional-fh-still-leads",
            "5.5.3",
            "SCOUt-FH still takes the lead over SCOUt-MW+ in Find Human",
            Paired(ADFH, "SCOUt-FH", "SCOUt-MW+"),
        ),
        # 5.6 and 6: the health weakness
        Claim(
            "discussion-fh-health",
            "5.6, 6",
            "SCOUt's hazard avoidance is poor: SCOUt-FH keeps less health than HeuristicFH",
            Paired(E1FH, "SCOUt-FH", "HeuristicFH"),
            HEALTH,
            direction=-1,
        ),
        Claim(
            "discussion-mw-health",
            "5.6, 6",
            "SCOUt's hazard avoidance is poor: SCOUt-MW keeps less health than HeuristicMW",
            Paired(E1MW, "SCOUt-MW", "HeuristicMW"),
            HEALTH,
            direction=-1,
        ),
        # 4.2 GA weight tuning
        Claim(
            "ga-fh",
            "4.2",
            "GA weight tuning improves SCOUt-FH: its tuned weights complete more of Find Human than table 4.1's",
            Paired(GAFH, "SCOUt-FH-GA", "SCOUt-FH"),
            needs_tuning=True,
        ),
        Claim(
            "ga-mw",
            "4.2",
            "GA weight tuning improves SCOUt-MW: its tuned weights complete more of Map Water than table 4.1's",
            Paired(GAMW, "SCOUt-MW-GA", "SCOUt-MW"),
            needs_tuning=True,
        ),
    ]
    return c


CLAIMS: tuple[Claim, ...] = tuple(_claims())
"""Every claim, in the order the report lists them."""
