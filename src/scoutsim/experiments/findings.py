"""Deciding the thesis's findings (`scoutsim.experiments.claims`) from a study's
stored results, under each rule set it ran (`scout reproduce`).

A claim's statistic is a difference with its 95 % interval (`scoutsim.stats`,
resampling training replicates and the worlds within each; iteration-test curves
resample replicates and iterations). The verdict reads the interval against the
claimed direction and the measure's equivalence margin δ (`MARGINS`, or the claim's
own):

- a claimed difference (A more, or less, than B): *reproduced* when the interval
  lies wholly on the claimed side of 0, *reversed* when wholly on the other side,
  *not reproduced* when it contains 0 and lies within ±δ (no difference worth the
  name), *inconclusive* when it contains 0 and reaches beyond ±δ;
- a claimed equivalence (A about B): *reproduced* when the interval lies within
  ±δ, *not reproduced* when it lies wholly outside ±δ, *inconclusive* otherwise.

A claim whose experiments the study did not run (GA tuning without `--tune`) is
listed as *not run*; one whose statistic rests on fewer than `MIN_OPERATIONS`
operations is *too few* (a verdict there would claim more than its interval holds);
one whose two sides are one computation under the rule set (the claim's
`construction`, e.g. C7 makes the training variations one training) and whose
difference is exactly 0 on every operation is *same by construction*. Neither is
counted among the decided verdicts.

Multiplicity: the claims of one study under one rule set are a family. Each decided
claim has a p-value (two-sided, of no difference; for an "about the same" claim, of
a difference beyond ±δ, the two one-sided tests), Holm's adjustment of the family's
p-values (`p_adjusted`), the interval at Holm's step-down level
(`difference_adjusted`, which excludes 0 exactly when Holm rejects) and the verdict
read from it (`verdict_adjusted`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from scoutsim import defaults
from scoutsim.experiments.claims import CLAIMS, Across, Claim, Curve, CurveVs, Paired
from scoutsim.experiments.context import replicate_curves
from scoutsim.experiments.records import CurveRow, ResultRow
from scoutsim.stats import CONFIDENCE, Estimate, Interval, estimate, holm, holm_confidence, mean_interval
from scoutsim.store.workspace import Workspace

VERDICTS = ("reproduced", "reversed", "not reproduced", "inconclusive")
NOT_RUN = "not run"
TOO_FEW = "too few"
SAME = "same by construction"
MIN_OPERATIONS = 40
"""The fewest operations a verdict may rest on. Below 40, the percentile bootstrap of
a success-or-failure measure covers its truth less than 90 % of the time when
successes are rare (10 %: 0.62 at 10 operations, 0.87 at 20, 0.92 at 40; docs/findings.md,
`tests/test_stats.py`), so a "95 %" verdict there would overstate itself."""
Z95 = 1.959964
RUN_SPREAD = {"goal_completion": 1.45, "actions": 1.78, "remaining_health": 1.73, "remaining_energy": 1.13}
"""The standard deviation across runs of one controller's 1,000-operation mean on one
difficulty, when only the seed changes (percentage points; actions per operation):
measured by `benchmarks/run_spread.py` (5 runs each of Random and the heuristics on
both goals, the thesis's rules; docs/findings.md)."""
RUN_SPREAD_DIFFERENCE = {"goal_completion": 1.27, "actions": 2.35, "remaining_health": 1.81, "remaining_energy": 1.39}
"""The same for the paired difference heuristic − Random of one run: how far a
published difference may lie from its own truth."""
ACTIONS_RELATIVE_SPREAD = 0.027
"""`RUN_SPREAD["actions"]` relative to the controller's mean actions (the spread of
actions grows with their number: Random takes several times the heuristic's)."""
MARGINS = {m: round(Z95 * v, 1) for m, v in RUN_SPREAD.items()}
"""Equivalence margins δ: differences within ±δ count as none, δ the half-range of
one 1,000-operation run about its truth (1.96 × `RUN_SPREAD`). For actions the margin
is relative where a baseline is known (`ACTIONS_MARGIN` × the baseline's mean
actions), this absolute one otherwise. A team's steps take the actions' margin and
its coverage (a share, in points) goal completion's: their own run spread is not
measured (docs/teams.md)."""
ACTIONS_MARGIN = round(Z95 * ACTIONS_RELATIVE_SPREAD, 4)
"""An actions claim's margin as a fraction of its baseline's (B's, or Random's in the
iteration tests) mean actions."""
TOLERANCES = {m: round(Z95 * v, 1) for m, v in RUN_SPREAD_DIFFERENCE.items()}
"""How far outside our interval a published difference may lie and still match
(1.96 × `RUN_SPREAD_DIFFERENCE`): the published number is one run."""
VERDICT_RULES = {
    "reproduced": "the 95 % interval of the difference lies wholly on the claimed side of 0 "
    "(for an 'about the same' claim: wholly within ±margin)",
    "reversed": "the interval lies wholly on the other side of 0",
    "not reproduced": "the interval contains 0 and lies within ±margin: no difference worth the name "
    "(for an 'about the same' claim: the interval lies wholly outside ±margin)",
    "inconclusive": "the interval contains 0 (or, for 'about the same', straddles ±margin) and is too wide to say",
    TOO_FEW: f"the statistic rests on fewer than {MIN_OPERATIONS} operations: not decided",
    SAME: "under this rule set the two sides are one computation (the switch named) and every operation agrees",
    NOT_RUN: "the study did not run the experiments the claim needs",
}


def decide(difference: Interval, direction: int, margin: float) -> str:
    """The verdict on a claim from its difference's interval (see the module doc)."""
    low, high = difference.low, difference.high
    if direction == 0:
        if -margin <= low and high <= margin:
            return "reproduced"
        if low > margin or high < -margin:
            return "not reproduced"
        return "inconclusive"
    if direction < 0:
        low, high = -high, -low
    if low > 0:
        return "reproduced"
    if high < 0:
        return "reversed"
    if low >= -margin and high <= margin:
        return "not reproduced"
    return "inconclusive"


@dataclass
class Finding:
    """One claim decided under one rule set."""

    claim: Claim
    rule_set: str
    verdict: str
    statistic: str = ""
    difference: Interval | None = None
    sides: dict[str, Interval] = field(default_factory=dict)
    operations: int = 0
    replicates: int = 0
    reason: str = ""
    estimate: Estimate | None = None
    over: str = ""
    """What the interval is over ("replicates, then worlds", "worlds", ...)."""
    p_value: float | None = None
    p_adjusted: float | None = None
    confidence_adjusted: float | None = None
    difference_adjusted: Interval | None = None
    verdict_adjusted: str = ""
    cost: dict[str, dict[str, float]] = field(default_factory=dict)
    """A paired claim's cost beside it: per side, the mean actions and remaining
    energy on the same operations (`actions_ratio`: A's actions over B's)."""
    baseline: float | None = None
    """The baseline's mean of the claim's measure (B's; Random's in the iteration
    tests), which an actions claim's margin is relative to."""
    margin: float | None = None
    magnitude: dict[str, Any] | None = None
    """Against the published difference: `published_difference`, `tolerance`,
    `verdict` ("matches", "differs" or "inconclusive") and `gap` (published − ours)."""

    @property
    def decided(self) -> bool:
        return self.verdict in VERDICTS

    def to_dict(self) -> dict[str, Any]:
        claim = self.claim
        return {
            "id": claim.id,
            "text": claim.text,
            "section": claim.section,
            "rule_set": self.rule_set,
            "verdict": self.verdict,
            "measure": claim.measure,
            "template": claim.template or "all",
            "direction": {1: "more", -1: "less", 0: "about the same"}[claim.direction],
            "margin": self.margin if self.margin is not None else margin_of(claim),
            "statistic": self.statistic,
            "difference": _interval(self.difference),
            "ours": {label: _interval(value) for label, value in self.sides.items()},
            "published": dict(claim.published),
            "operations": self.operations,
            "replicates": self.replicates,
            "interval_over": self.over,
            "p_value": _significant(self.p_value),
            "p_adjusted": _significant(self.p_adjusted),
            "confidence_adjusted": _rounded(self.confidence_adjusted, 6),
            "difference_adjusted": _interval(self.difference_adjusted),
            "verdict_adjusted": self.verdict_adjusted or self.verdict,
            "project_test": claim.project,
            **({"cost": self.cost} if self.cost else {}),
            **({"magnitude": self.magnitude} if self.magnitude else {}),
            **({"reason": self.reason} if self.reason else {}),
        }


def _rounded(value: float | None, digits: int = 5) -> float | None:
    return None if value is None else round(value, digits)


def _significant(value: float | None) -> float | None:
    """A p-value to 3 significant digits (a tiny one stays above 0)."""
    return None if value is None else float(f"{value:.3g}")


def _interval(value: Interval | None) -> dict[str, float] | None:
    if value is None:
        return None
    return {"mean": round(value.mean, 3), "low": round(value.low, 3), "high": round(value.high, 3)}


def margin_of(claim: Claim, baseline: float | None = None) -> float:
    """The claim's equivalence margin: its own, or the measure's (`MARGINS`; for
    actions relative to `baseline`, the baseline's mean actions, when known)."""
    if claim.margin is not None:
        return claim.margin
    if claim.measure in ("actions", "steps") and baseline is not None and baseline > 0:
        return ACTIONS_MARGIN * baseline
    return MARGINS.get(claim.measure, MARGINS["goal_completion"] if claim.measure == "coverage" else MARGINS["actions"])


def published_difference(claim: Claim) -> float | None:
    """The difference the thesis printed: its published A − B, or the size its words
    state (`published_difference` in claims.toml); None when it printed neither."""
    if claim.published_difference is not None:
        return claim.published_difference
    comparison = claim.comparison
    if isinstance(comparison, Paired) and {comparison.a, comparison.b} <= set(claim.published):
        return claim.published[comparison.a] - claim.published[comparison.b]
    return None


def magnitude(difference: Interval, published: float, measure: str, baseline: float | None) -> dict[str, Any]:
    """Whether `published` lies inside our interval widened by the measure's
    tolerance (relative for actions, as the margins): "matches", "differs" (outside
    it), or "inconclusive" when our interval's half-width exceeds the published size
    (and the tolerance), too wide to tell that size from none or twice it; and the
    gap (published − ours)."""
    tolerance = TOLERANCES[measure]
    if measure == "actions" and baseline is not None and baseline > 0:
        tolerance = round(ACTIONS_MARGIN * baseline * TOLERANCES["actions"] / MARGINS["actions"], 2)
    low, high = difference.low - tolerance, difference.high + tolerance
    if not low <= published <= high:
        verdict = "differs"
    elif difference.half_width > max(abs(published), tolerance):
        verdict = "inconclusive"  # too wide to tell the published size from one twice or none
    else:
        verdict = "matches"
    return {
        "published_difference": round(published, 3),
        "tolerance": tolerance,
        "verdict": verdict,
        "gap": round(published - difference.mean, 3),
    }


class StudyResults:
    """A study's stored results under one rule set: experiments by their shipped
    name (the store holds them under `<name><suffix>`)."""

    def __init__(self, workspace: Workspace, suffix: str, split_end: str = "") -> None:
        self.workspace = workspace
        self.suffix = suffix
        self.split_end = split_end
        """The ending of the evaluations' names on the study's split ("-test"); the
        trainings are the same on either split."""
        self._rows: dict[str, list[ResultRow]] = {}

    def stored_name(self, name: str, evaluation: bool = True) -> str:
        return name + self.suffix + (self.split_end if evaluation else "")

    def has(self, name: str, evaluation: bool = True) -> bool:
        entry = self.workspace.experiment(self.stored_name(name, evaluation))
        return entry is not None and entry["status"] == "done"

    def rows(self, name: str) -> list[ResultRow]:
        if name not in self._rows:
            stored = self.workspace.experiment_rows(self.stored_name(name))
            self._rows[name] = [ResultRow.from_dict(r) for r in stored]
        return self._rows[name]

    def curves(self, name: str) -> dict[int, list[CurveRow]]:
        """The iteration-test curves of each replicate of a training."""
        stored = replicate_curves(self.workspace, name + self.suffix)
        return {k: [CurveRow.from_dict(r) for r in rows] for k, rows in stored.items()}

    def test_operations(self, name: str) -> int:
        """The operations of one iteration test of training `name`, all replicates
        together: `test_operations` per template and goal."""
        entry = self.workspace.experiment(name + self.suffix)
        spec = entry["spec"] if entry else {}
        templates = spec.get("templates") or defaults.TRAINING_TEMPLATES
        goals = 2 if spec.get("goal") == "both" else 1
        return int(spec.get("test_operations", defaults.TEST_OPERATIONS)) * len(templates) * goals


def _needed(claim: Claim) -> tuple[list[str], bool]:
    """The experiments a claim reads, and whether they are evaluations (else trainings)."""
    comparison = claim.comparison
    if isinstance(comparison, Paired):
        return [comparison.experiment] + ([comparison.experiment_b] if comparison.experiment_b else []), True
    if isinstance(comparison, Across):
        return [comparison.experiment], True
    if isinstance(comparison, Curve):
        return [comparison.training], False
    return [comparison.training, comparison.other], False


def decide_claim(claim: Claim, results: StudyResults, rule_set: str) -> Finding:
    """The finding on `claim` from `results` (a study under `rule_set`), before the
    family's adjustment (`decide_all` adds it)."""
    needed, evaluations = _needed(claim)
    missing = [results.stored_name(name, evaluations) for name in needed if not results.has(name, evaluations)]
    if missing:
        why = "needs GA tuning (--tune)" if claim.needs_tuning else "not in this study"
        return Finding(claim, rule_set, NOT_RUN, reason=f"{', '.join(missing)}: {why}")
    comparison = claim.comparison
    if isinstance(comparison, Paired):
        finding, values = _paired(claim, comparison, results)
    elif isinstance(comparison, Across):
        finding, values = _across(claim, comparison, results)
    elif isinstance(comparison, Curve):
        finding, values = _curve(claim, comparison, results)
    else:
        finding, values = _curve_vs(claim, comparison, results)
    finding.rule_set = rule_set
    if finding.estimate is None:
        return finding
    finding.difference = finding.estimate.interval(CONFIDENCE)
    switch = claim.construction.get(rule_set)
    if switch and values and all(v == 0.0 for v in values):
        finding.verdict = SAME
        finding.reason = switch
    elif finding.operations < MIN_OPERATIONS:
        finding.verdict = TOO_FEW
        finding.reason = f"{finding.operations} operations, fewer than the {MIN_OPERATIONS} a verdict needs"
    else:
        finding.margin = margin_of(claim, finding.baseline)
        finding.verdict = decide(finding.difference, claim.direction, finding.margin)
        finding.p_value = claim_p_value(finding.estimate, claim.direction, finding.margin)
        published = published_difference(claim)
        if published is not None:
            finding.magnitude = magnitude(finding.difference, published, claim.measure, finding.baseline)
    return finding


def claim_p_value(statistic: Estimate, direction: int, margin: float) -> float:
    """The p-value a claim's verdict is tested at: two-sided, of no difference, for a
    claimed difference; for a claimed equivalence, twice the larger of the two
    one-sided p-values of a difference at or beyond ±margin (so p < 0.05 exactly when
    the 95 % interval lies within ±margin)."""
    if direction == 0:
        return min(1.0, 2.0 * max(statistic.tail_below(-margin), statistic.tail_above(margin)))
    return statistic.p_value(0.0)


def _over(statistic: Estimate, clusters: str = "worlds") -> str:
    if statistic.method == "t over replicates":
        return f"t over {statistic.replicates} training replicates (each over its own {clusters})"
    if statistic.method == "exact":
        return "one value"
    return f"bootstrap over {statistic.clusters} {clusters}"


OperationKey = tuple[str, int, int]


def _key(row: ResultRow) -> OperationKey:
    return (row.template, row.world_index, row.operation_index)


def by_operation(rows: Sequence[ResultRow], label: str, template: str | None = None) -> dict[OperationKey, ResultRow]:
    """One controller's rows by operation (of one difficulty, if given)."""
    return {_key(r): r for r in rows if r.controller == label and (template is None or r.template == template)}


@dataclass(frozen=True)
class Pairing:
    """Two controllers' rows on the operations both ran, with what the intervals
    resample: each operation's world and the replicates of the two sides."""

    a: list[ResultRow]
    b: list[ResultRow]
    worlds: list[tuple[str, int]]
    replicates: list[tuple[int, int]]

    @classmethod
    def of(cls, a: dict[OperationKey, ResultRow], b: dict[OperationKey, ResultRow]) -> Pairing:
        keys = [k for k in a if k in b]
        return cls(
            [a[k] for k in keys],
            [b[k] for k in keys],
            [(k[0], k[1]) for k in keys],
            [(a[k].replicate, b[k].replicate) for k in keys],
        )

    def values(self, measure: str, scale: float = 1.0) -> list[float]:
        """A − scale × B on `measure`, operation by operation."""
        return [float(getattr(x, measure)) - scale * float(getattr(y, measure)) for x, y in zip(self.a, self.b)]

    def cost(self, a: str, b: str) -> dict[str, dict[str, float]]:
        """Each side's mean actions and remaining energy on these operations, and
        the ratio of A's actions to B's: what a difference in goal completion cost."""
        out: dict[str, dict[str, float]] = {}
        for label, rows in ((a, self.a), (b, self.b)):
            out[label] = {
                "actions": round(sum(r.actions for r in rows) / len(rows), 2),
                "remaining_energy": round(sum(r.remaining_energy for r in rows) / len(rows), 2),
            }
        if out[b]["actions"] > 0:
            out["actions_ratio"] = {"a_over_b": round(out[a]["actions"] / out[b]["actions"], 3)}
        return out

    def difference(self, measure: str) -> Interval:
        """A − B on `measure`, paired, with its 95 % interval."""
        return mean_interval(self.values(measure), self.worlds, self.replicates)


def _paired(claim: Claim, c: Paired, results: StudyResults) -> tuple[Finding, list[float]]:
    pairing = Pairing.of(
        by_operation(results.rows(c.experiment), c.a, claim.template),
        by_operation(results.rows(c.experiment_b or c.experiment), c.b, claim.template),
    )
    if not pairing.a:
        return Finding(claim, "", "inconclusive", reason=f"no operations of both {c.a} and {c.b}"), []
    sides = {
        label: mean_interval(
            [float(getattr(r, claim.measure)) for r in rows], pairing.worlds, [p[i] for p in pairing.replicates]
        )
        for i, (label, rows) in enumerate(((c.a, pairing.a), (c.b, pairing.b)))
    }
    replicates = len({r for pair in pairing.replicates for r in pair if r})
    values = pairing.values(claim.measure, c.scale)
    statistic = estimate(values, pairing.worlds, pairing.replicates)
    scaled = c.b if c.scale == 1.0 else f"{c.scale:g} × {c.b}"
    finding = Finding(claim, "", "", f"{c.a} − {scaled} (paired)", None, sides, len(values), replicates)
    finding.estimate, finding.over = statistic, _over(statistic)
    finding.cost = pairing.cost(c.a, c.b)
    finding.baseline = sides[c.b].mean
    return finding, values


def _across(claim: Claim, c: Across, results: StudyResults) -> tuple[Finding, list[float]]:
    rows = results.rows(c.experiment)
    a = by_operation(rows, c.a, None)
    b = by_operation(rows, c.b, None) if c.b else {}
    keys = [k for k in a if k[0] in (c.first, c.second) and (not c.b or k in b)]
    values = [float(getattr(a[k], claim.measure)) - (float(getattr(b[k], claim.measure)) if c.b else 0.0) for k in keys]
    strata = [k[0] for k in keys]
    if c.first not in strata or c.second not in strata:
        reason = f"needs operations on both {c.first} and {c.second}"
        return Finding(claim, "", "inconclusive", reason=reason), []
    worlds = [(k[0], k[1]) for k in keys]
    reps = [a[k].replicate for k in keys]
    statistic = estimate(values, worlds, reps, strata, {c.first: 1.0, c.second: -1.0})
    lead = f"({c.a} − {c.b})" if c.b else c.a
    sides = {}
    for t in (c.first, c.second):
        chosen = [i for i, s in enumerate(strata) if s == t]
        sides[f"{lead} on {t}"] = mean_interval(
            [values[i] for i in chosen], [worlds[i] for i in chosen], [reps[i] for i in chosen]
        )
    text = f"{lead} on {c.first} minus on {c.second}"
    finding = Finding(claim, "", "", text, None, sides, len(keys), len(set(reps) - {0}))
    finding.estimate = statistic
    finding.over = _over(statistic) + f", within each difficulty ({c.first}, {c.second})"
    return finding, []


def _thirds(iterations: int) -> tuple[int, int]:
    """The last iteration of the first third and the first of the last third."""
    third = max(1, math.ceil(iterations / 3))
    return third, iterations - third + 1


def _curve(claim: Claim, c: Curve, results: StudyResults) -> tuple[Finding, list[float]]:
    curves = results.curves(c.training)
    values, iterations, reps, strata, baselines = [], [], [], [], []
    for k, rows in curves.items():
        early, late = _thirds(len(rows))
        for row in rows:
            in_first, in_late = row.iteration <= early, row.iteration >= late
            if in_late or (c.statistic == "growth" and in_first):
                values.append(float(getattr(row.difference, claim.measure)))
                baselines.append(float(getattr(row.random, claim.measure)))
                iterations.append(row.iteration)
                reps.append(k)
                strata.append("last" if in_late else "first")
    if not values:
        return Finding(claim, "", "inconclusive", reason="no iteration tests"), []
    if c.statistic == "growth":
        if "first" not in strata:
            return Finding(claim, "", "inconclusive", reason="too few iterations for a first and a last third"), []
        statistic = estimate(values, iterations, reps, strata, {"last": 1.0, "first": -1.0})
    else:
        statistic = estimate(values, iterations, reps)
    what = "last third minus first third" if c.statistic == "growth" else "over the last third"
    operations = len(set(iterations)) * results.test_operations(c.training)
    text = f"SCOUt − Random in the iteration tests, {what}"
    finding = Finding(claim, "", "", text, None, {}, operations, len(curves))
    finding.estimate, finding.over = statistic, _over(statistic, "iterations")
    finding.baseline = sum(baselines) / len(baselines)
    return finding, values


def _curve_vs(claim: Claim, c: CurveVs, results: StudyResults) -> tuple[Finding, list[float]]:
    ours, others = results.curves(c.training), results.curves(c.other)
    values, iterations, reps, baselines = [], [], [], []
    for k in sorted(set(ours) & set(others)):
        a = {r.iteration: r for r in ours[k]}
        b = {r.iteration: r for r in others[k]}
        common = sorted(set(a) & set(b))
        if not common:
            continue
        _, late = _thirds(len(common))
        for i in common[late - 1 :]:
            values.append(float(getattr(a[i].difference, claim.measure) - getattr(b[i].difference, claim.measure)))
            baselines.append(float(getattr(b[i].random, claim.measure)))
            iterations.append(i)
            reps.append(k)
    if not values:
        return Finding(claim, "", "inconclusive", reason="no iteration tests in common"), []
    statistic = estimate(values, iterations, reps)
    text = f"{c.training} − {c.other}, SCOUt − Random over the last third"
    operations = len(set(iterations)) * results.test_operations(c.training)
    finding = Finding(claim, "", "", text, None, {}, operations, len(set(reps)))
    finding.estimate, finding.over = statistic, _over(statistic, "iterations")
    return finding, values


def adjust(findings: Sequence[Finding]) -> None:
    """Holm's adjustment over one family (a study under one rule set): every decided
    finding gets `p_adjusted`, its interval at Holm's step-down level and the verdict
    read from that; the others keep their verdict."""
    decided = [f for f in findings if f.decided and f.p_value is not None and f.estimate is not None]
    p_values = [f.p_value for f in decided if f.p_value is not None]
    for f, adjusted, level in zip(decided, holm(p_values), holm_confidence(p_values)):
        assert f.estimate is not None
        f.p_adjusted, f.confidence_adjusted = adjusted, level
        f.difference_adjusted = f.estimate.interval(level)
        margin = f.margin if f.margin is not None else margin_of(f.claim)
        f.verdict_adjusted = decide(f.difference_adjusted, f.claim.direction, margin)
    for f in findings:
        if not f.verdict_adjusted:
            f.verdict_adjusted = f.verdict


def decide_all(
    workspace: Workspace, suffixes: dict[str, str], claims: Sequence[Claim] = CLAIMS, split_end: str = ""
) -> list[Finding]:
    """Every claim under every rule set (its label → the study's name ending), the
    evaluations read under their split's ending (`split_end`)."""
    out = []
    for rule_set, suffix in suffixes.items():
        results = StudyResults(workspace, suffix, split_end)
        family = [decide_claim(claim, results, rule_set) for claim in claims]
        adjust([f for f in family if not f.claim.project])
        adjust([f for f in family if f.claim.project])
        out += family
    return out


def verdict_counts(findings: Sequence[Finding], adjusted: bool = False) -> dict[str, dict[str, int]]:
    """Per rule set, how many of the thesis's claims (not the project's own tests)
    got each verdict (raw, or Holm-adjusted)."""
    counts: dict[str, dict[str, int]] = {}
    for f in findings:
        if f.claim.project:
            continue
        verdict = f.verdict_adjusted or f.verdict if adjusted else f.verdict
        counts.setdefault(f.rule_set, {}).setdefault(verdict, 0)
        counts[f.rule_set][verdict] += 1
    return counts


def findings_json(findings: Sequence[Finding], how: dict[str, Any]) -> dict[str, Any]:
    """The document `report/findings.json` holds: how the study was made, the verdict
    rules, and every finding."""
    return {
        "study": how,
        "verdicts": {
            "margins": MARGINS,
            "actions_margin": f"{ACTIONS_MARGIN} × the baseline's mean actions, where known",
            "tolerances": TOLERANCES,
            "run_spread": RUN_SPREAD,
            "confidence": CONFIDENCE,
            "minimum_operations": MIN_OPERATIONS,
            "adjustment": "Holm, per rule set, over the thesis's claims (the project's own tests a family apart)",
            "rules": VERDICT_RULES,
        },
        "counts": verdict_counts(findings),
        "counts_adjusted": verdict_counts(findings, adjusted=True),
        "findings": [f.to_dict() for f in findings],
    }
