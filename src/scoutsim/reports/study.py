"""The study's report (`scout reproduce`, `scout demo`): the findings section first
(every claim decided under each rule set, `findings.json`), then the gap explained
(`ablation.csv`, a waterfall chart per goal), then every experiment of every rule
set (`scoutsim.reports.report`)."""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from scoutsim.experiments.claims import load_claims
from scoutsim.experiments.explain import AblationRow, ablation_csv, waterfall
from scoutsim.experiments.findings import (
    MIN_OPERATIONS,
    NOT_RUN,
    SAME,
    TOO_FEW,
    VERDICT_RULES,
    VERDICTS,
    Finding,
    decide_all,
    findings_json,
    verdict_counts,
)
from scoutsim.experiments.study import SPLIT_ENDS, study_files
from scoutsim.files import atomic_write_text
from scoutsim.reports.features import features_section
from scoutsim.reports.replicates import RL_TABLES, SCOUT2_TABLES, replicates_section
from scoutsim.reports.report import build_report
from scoutsim.reports.teams import teams_section
from scoutsim.store.workspace import Workspace


def _number(finding: Finding) -> str:
    d = finding.difference
    if d is None or finding.verdict == NOT_RUN:
        return finding.reason or "–"
    sides = " / ".join(f"{label} {v.mean:.1f}" for label, v in finding.sides.items())
    text = f"{d.mean:+.1f} [{d.low:+.1f}, {d.high:+.1f}]" + (f" ({sides})" if sides else "")
    return text + _cost(finding) + _magnitude(finding)


def _magnitude(finding: Finding) -> str:
    size = finding.magnitude
    if not size:
        return ""
    said = f"; published {size['published_difference']:+.1f}"
    if size["verdict"] == "matches":
        return said + f": matches (±{size['tolerance']:g})"
    if size["verdict"] == "inconclusive":
        return said + ": too wide to compare"
    return said + f": differs by {size['gap']:+.1f} (beyond ±{size['tolerance']:g})"


def _cost(finding: Finding) -> str:
    """What a goal-completion or health difference cost: actions (A's over B's) and
    the energy each side kept."""
    cost = finding.cost
    if not cost or finding.claim.measure in ("actions", "remaining_energy") or "actions_ratio" not in cost:
        return ""
    a, b = (label for label in cost if label != "actions_ratio")
    ratio = cost["actions_ratio"]["a_over_b"]
    return (
        f"; at {ratio:.1f}× the actions ({cost[a]['actions']:.0f} vs {cost[b]['actions']:.0f}), "
        f"energy {cost[a]['remaining_energy']:.0f} vs {cost[b]['remaining_energy']:.0f}"
    )


def _verdicts(finding: Finding) -> tuple[str, str]:
    """The raw and the Holm-adjusted verdict as the table shows them."""
    if finding.verdict == SAME:
        shown = f"{SAME} ({finding.reason.split(':')[0]})"
        return shown, shown
    if finding.verdict == TOO_FEW:
        return TOO_FEW, TOO_FEW
    return finding.verdict, finding.verdict_adjusted or finding.verdict


def _n(finding: Finding) -> str:
    if finding.verdict == NOT_RUN:
        return "–"
    if finding.replicates:
        return f"{finding.operations} × {finding.replicates} replicates"
    return str(finding.operations)


def _summary(counts: Mapping[str, Mapping[str, int]], rule_sets: Sequence[str]) -> str:
    shown = (*VERDICTS, TOO_FEW, SAME)
    return "; ".join(
        f"{r}: " + ", ".join(f"{counts.get(r, {}).get(v, 0)} {v}" for v in shown if counts.get(r, {}).get(v, 0))
        for r in rule_sets
    )


def findings_section(
    findings: Sequence[Finding],
    rule_sets: Sequence[str],
    how: str,
    heading: str = "Findings: which of the thesis's claims hold",
) -> tuple[str, str]:
    """The findings table: claim, thesis section, published, and per rule set our
    difference with its interval, n, and the raw and Holm-adjusted verdicts; the
    project's own tests (GA tuning) follow in a table of their own."""
    thesis = [f for f in findings if not f.claim.project]
    project = [f for f in findings if f.claim.project]
    raw = _summary(verdict_counts(findings), rule_sets)
    adjusted = _summary(verdict_counts(findings, adjusted=True), rule_sets)
    summary = f"Verdicts, each at 95 %: {raw}. Holm-adjusted within each rule set: {adjusted}."
    html_table, md_table, not_run = _claims_table(thesis, rule_sets)
    rules_list = "".join(f"<li><b>{html.escape(v)}</b>: {html.escape(t)}</li>" for v, t in VERDICT_RULES.items())
    caption = (
        f"Each difference is a mean over the operations n with its 95 % interval: for a replicated SCOUt a t "
        f"interval over the training replicates, otherwise a bootstrap over the worlds (iterations for training "
        f"curves), resampled within each difficulty or third for a contrast (findings.json's interval_over says "
        f"which). n: operations × training replicates; a verdict needs {MIN_OPERATIONS} operations. Holm: the "
        f"verdict from the interval at Holm's step-down level over the rule set's claims."
    )
    section = (
        f"<h2 id='findings'>{html.escape(heading)}</h2>"
        f"<p class='how'>{html.escape(how)}</p><p><b>{html.escape(summary)}</b></p>"
        f"<p class='how'>{html.escape(caption)}</p>{html_table}<ul class='how'>{rules_list}</ul>"
    )
    md = ["## Findings\n", how + "\n", summary + "\n", caption + "\n", md_table]
    if not_run:
        items = "".join(f"<li>{html.escape(text)}</li>" for text in not_run)
        section += f"<details><summary>{len(not_run)} claims this study did not run</summary><ul>{items}</ul></details>"
        md.append("\nNot run: " + "; ".join(not_run))
    if project:
        table, table_md, skipped = _claims_table(project, rule_sets)
        shown = len({f.claim.id for f in project}) > len(skipped)
        section += "<h3 id='project-tests'>Project tests (not thesis claims)</h3>" + (table if shown else "")
        if skipped:
            section += "<ul>" + "".join(f"<li>{html.escape(t)}</li>" for t in skipped) + "</ul>"
        md += ["\n### Project tests (not thesis claims)\n", table_md] + [f"- {t}" for t in skipped]
    return section, "\n".join(md) + "\n"


def _claims_table(findings: Sequence[Finding], rule_sets: Sequence[str]) -> tuple[str, str, list[str]]:
    by_claim: dict[str, dict[str, Finding]] = {}
    for f in findings:
        by_claim.setdefault(f.claim.id, {})[f.rule_set] = f
    head = "".join(
        f"<th>{html.escape(r)}: difference [95 % interval]</th><th>n</th><th>verdict</th><th>Holm</th>"
        for r in rule_sets
    )
    body = []
    md = [
        "| claim | section | published | " + " | ".join(f"{r} | n | verdict | Holm" for r in rule_sets) + " |",
        "|" + "---|" * (3 + 4 * len(rule_sets)),
    ]
    not_run = []
    for decided in by_claim.values():
        claim = next(iter(decided.values())).claim
        if all(f.verdict == NOT_RUN for f in decided.values()):
            not_run.append(f"{claim.text} ({claim.section}): {next(iter(decided.values())).reason}")
            continue
        published = ", ".join(f"{k} {v:g}" for k, v in claim.published.items()) or "–"
        where = f"{claim.measure.replace('_', ' ')}, {claim.template or 'all difficulties'}"
        cells = ""
        md_cells = []
        for r in rule_sets:
            found = decided.get(r)
            number = _number(found) if found else "–"
            n = _n(found) if found else "–"
            verdict, holm_verdict = _verdicts(found) if found else ("–", "–")
            cells += f"<td>{html.escape(number)}</td><td>{html.escape(n)}</td>" + "".join(
                f"<td class='{v.split(' (')[0].replace(' ', '-')}'>{html.escape(v)}</td>"
                for v in (verdict, holm_verdict)
            )
            md_cells += [number, n, verdict, holm_verdict]
        body.append(
            f"<tr><td title='{html.escape(claim.id)}'>{html.escape(claim.text)} <small>({html.escape(where)})</small></td>"
            f"<td>{html.escape(claim.section)}</td><td>{html.escape(published)}</td>{cells}</tr>"
        )
        md.append(f"| {claim.text} ({where}) | {claim.section} | {published} | " + " | ".join(md_cells) + " |")
    table = (
        f"<table class='findings'><thead><tr><th>claim</th><th>thesis</th><th>published</th>{head}</tr></thead>"
        f"<tbody>{''.join(body)}</tbody></table>"
    )
    return table, "\n".join(md), not_run


def _per_bar(rows: Sequence[AblationRow]) -> str:
    counts = sorted({r.operations for r in rows})
    return str(counts[0]) if len(counts) == 1 else f"{counts[0]}–{counts[-1]}"


def ablation_section(rows: Sequence[AblationRow], out: Path) -> tuple[str, str]:
    """`ablation.csv` and the waterfall charts, with a summary of each step's change
    to goal completion."""

    atomic_write_text(out / "ablation.csv", ablation_csv(rows))
    images = ""
    for goal in dict.fromkeys(r.goal for r in rows):
        path = waterfall(rows, goal, out / f"waterfall-{goal}.png")
        images += (
            f"<img alt='waterfall {goal}' src='data:image/png;base64,{base64.b64encode(path.read_bytes()).decode()}'>"
        )
    lines = [
        f"{r.goal} {r.controller} {r.template}: {r.step} {r.change:+.1f} [{r.change_low:+.1f}, {r.change_high:+.1f}]"
        for r in rows
        if r.measure == "goal_completion" and r.step != "thesis"
    ]
    section = (
        "<h2 id='gap'>The gap explained: thesis rules → scout-2018, one switch group at a time</h2>"
        "<p class='how'>Random and the heuristic on identical operations at each step; each bar a paired change "
        f"of goal completion with its 95 % interval over {_per_bar(rows)} operations (fewer than the experiment "
        "tables', so a bar's level can differ from the same cell there within both intervals); the dashed line is "
        "the published value. ablation.csv has every measure and each row's operations.</p>"
        + images
        + "<details><summary>every step's change</summary><pre>"
        + html.escape("\n".join(lines))
        + "</pre></details>"
    )
    return section, "## The gap explained\n\nSee ablation.csv and waterfall-*.png.\n\n" + "\n".join(lines) + "\n"


def build_study_report(
    workspace: Workspace,
    names: Sequence[str],
    suffixes: Mapping[str, str],
    out: Path,
    title: str,
    how: dict[str, Any],
    ablation: Sequence[AblationRow] = (),
    study: str = "thesis",
    split: str = "dev",
) -> Path:
    """The study's report in `out`: findings.json and the findings section, the
    ablation, then every experiment. `suffixes`: rule set label → name ending;
    `split`: the evaluations' seed split (`test`: names ending in "-test")."""

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    findings = decide_all(workspace, dict(suffixes), load_claims(study_files(study)[1]), SPLIT_ENDS[split])
    atomic_write_text(out / "findings.json", json.dumps(findings_json(findings, how), indent=1) + "\n")
    how_text = ", ".join(f"{k}: {v}" for k, v in how.items())
    heading = {
        "thesis": "Findings: which of the thesis's claims hold",
        "scout2": "Findings: SCOUt-2's targets",
        "teams": "Findings: what teams gain, and what coordination and communication add",
    }.get(study, "Findings: the compiled deep-RL baselines against the platform's controllers")
    preamble = [findings_section(findings, list(suffixes), how_text, heading)]
    if study == "teams":
        preamble += [teams_section(workspace, suffix + SPLIT_ENDS[split], out) for suffix in suffixes.values()]
    elif study != "thesis":
        tables = SCOUT2_TABLES if study == "scout2" else RL_TABLES
        preamble += [replicates_section(workspace, suffix, tables) for suffix in suffixes.values()]
    if study == "scout2":
        preamble.insert(1, features_section(findings))
    if ablation:
        preamble.append(ablation_section(ablation, out))
    return build_report(workspace, names, out, title, list(suffixes.values()), preamble)
