"""The report page: its contents list, the caveat under a table of paired
differences whose intervals include zero, and the HTML around the sections."""

from __future__ import annotations

import html
import re
from collections.abc import Mapping, Sequence
from typing import Any

from scoutsim.experiments.batch import MEASURES
from scoutsim.reports.plots import LABELS

_INTERVAL = re.compile(r"([+-]?\d+(?:\.\d+)?) \[([+-]?\d+(?:\.\d+)?), ([+-]?\d+(?:\.\d+)?)\]")


def noise_caveat(pairs: Sequence[Mapping[str, Any]]) -> str:
    """A caveat naming each paired difference whose 95 % interval includes zero: no
    difference is shown there, however the means compare."""
    within = []
    for pair in pairs:
        for m in MEASURES:
            match = _INTERVAL.fullmatch(str(pair.get(LABELS[m], "")))
            if match and float(match.group(2)) <= 0.0 <= float(match.group(3)):
                within.append(f"{pair['difference']}: {LABELS[m]}")
    if not within:
        return ""
    return (
        "<p class='caveat'>Within noise — the 95 % interval includes zero, so these differences are not shown "
        f"by this run, whatever their sign: {html.escape('; '.join(within))}.</p>"
    )


_HEADING = re.compile(r"<h2(?: id='([^']*)')?>(.*?)</h2>", re.S)


def _contents(sections: Sequence[str]) -> tuple[list[str], str]:
    """The sections with an id on every h2, and the contents list linking them."""
    entries: list[tuple[str, str]] = []
    taken: set[str] = set()

    def name(match: re.Match[str]) -> str:
        title = re.sub(r"<[^>]+>", "", match.group(2))
        key = match.group(1) or re.sub(r"[^a-z0-9]+", "-", html.unescape(title).lower()).strip("-") or "section"
        while key in taken:
            key += "-2"
        taken.add(key)
        entries.append((key, title))
        return f"<h2 id='{html.escape(key)}'>{match.group(2)}</h2>"

    named = [_HEADING.sub(name, section) for section in sections]
    if len(entries) < 2:
        return named, ""
    items = "".join(f"<li><a href='#{html.escape(key)}'>{title}</a></li>" for key, title in entries)
    return named, f"<nav class='contents'><h2>Contents</h2><ol>{items}</ol></nav>"


def page(title: str, sections: Sequence[str], scripts: Sequence[str] = ()) -> str:
    """The report's HTML: `sections` after a contents list; `scripts` (files beside
    the page) loaded in its head."""
    style = (
        "body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}"
        "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}td,th{border:1px solid #ccc;padding:3px 8px;"
        "text-align:right}th{background:#f2f2f2}td:first-child,td:nth-child(2){text-align:left}"
        "img{max-width:100%;display:block;margin:1em 0}h2{border-bottom:1px solid #ddd;padding-top:1em}"
        ".how{color:#555;font-size:0.9em}.reproduced{background:#e3f4e3}.reversed{background:#f8dcdc}"
        ".not-reproduced{background:#fbeed5}.inconclusive{background:#eee}.not-run{color:#888}"
    )
    style += (
        "figure{margin:1em 0}figcaption{color:#555;font-size:0.85em}.caveat{background:#fbeed5;padding:4px 8px}"
        "nav.contents ol{columns:2;font-size:0.9em}"
        # a phone: wide tables scroll inside themselves, the page does not scroll sideways
        "table{display:block;max-width:100%;overflow-x:auto}.chart{max-width:100%}"
        "@media (max-width:640px){body{margin:1em auto}nav.contents ol{columns:1}}"
    )
    named, contents = _contents(sections)
    loaded = "".join(f"<script src='{html.escape(name)}'></script>" for name in scripts)
    body = "\n".join(f"<section>{s}</section>" for s in named)
    return (
        f"<!doctype html><html><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>{html.escape(title)}</title>"
        f"<style>{style}</style>{loaded}</head><body><h1>{html.escape(title)}</h1>{contents}{body}</body></html>\n"
    )
