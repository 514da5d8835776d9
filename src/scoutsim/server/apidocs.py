"""`/docs`: the API reference as one HTML page rendered on the server from the
OpenAPI document itself, so it needs nothing from the network (Swagger UI loads
from a CDN, and the bundles on the package index are too old for OpenAPI 3.1).

Each operation, grouped by its first path segment after /api: method, path,
summary, description, parameters, request body, every status with its model, and
the links to the routes that read what it saved; then every model of the document
with its fields, types and constraints."""

from __future__ import annotations

import html
import json
from collections.abc import Mapping, Sequence
from typing import Any

CONSTRAINTS = ("pattern", "minLength", "maxLength", "minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum")


def _ref_name(ref: str) -> str:
    return ref.rsplit("/", 1)[-1]


def schema_text(schema: Mapping[str, Any] | None, depth: int = 0) -> str:
    """A one-line description of a JSON Schema: its type or model, and constraints."""
    if not schema:
        return "any"
    if "$ref" in schema:
        name = _ref_name(schema["$ref"])
        return f"<a href='#model-{html.escape(name)}'>{html.escape(name)}</a>"
    for key, joiner in (("anyOf", " or "), ("oneOf", " or "), ("allOf", " and ")):
        if key in schema and depth < 4:
            return joiner.join(schema_text(part, depth + 1) for part in schema[key])
    if "enum" in schema:
        return "one of " + ", ".join(html.escape(json.dumps(v)) for v in schema["enum"])
    if "const" in schema:
        return html.escape(json.dumps(schema["const"]))
    kind = schema.get("type", "object" if "properties" in schema else "any")
    text = html.escape(" or ".join(kind) if isinstance(kind, list) else str(kind))
    if kind == "array" and depth < 4:
        text += " of " + schema_text(schema.get("items"), depth + 1)
    limits = [f"{key} {html.escape(json.dumps(schema[key]))}" for key in CONSTRAINTS if key in schema]
    return text + (f" ({'; '.join(limits)})" if limits else "")


def _table(head: tuple[str, ...], rows: Sequence[tuple[str, ...]]) -> str:
    if not rows:
        return ""
    top = "".join(f"<th>{h}</th>" for h in head)
    body = "".join("<tr>" + "".join(f"<td>{cell}</td>" for cell in row) + "</tr>" for row in rows)
    return f"<table><tr>{top}</tr>{body}</table>"


def _operation(path: str, method: str, op: Mapping[str, Any]) -> str:
    anchor = html.escape(str(op.get("operationId", f"{method}-{path}")))
    parts = [
        f"<h3 id='op-{anchor}'><span class='method {method}'>{method.upper()}</span> <code>{html.escape(path)}</code>"
        f" — {html.escape(str(op.get('summary', '')))}</h3>"
    ]
    if op.get("description"):
        parts.append(f"<p>{html.escape(str(op['description']))}</p>")
    parameters = [
        (
            f"<code>{html.escape(p['name'])}</code>",
            html.escape(p.get("in", "")),
            "yes" if p.get("required") else "no",
            schema_text(p.get("schema")),
        )
        for p in op.get("parameters", [])
    ]
    parts.append(_table(("parameter", "in", "required", "schema"), parameters))
    body = op.get("requestBody", {}).get("content", {})
    for media, content in body.items():
        parts.append(f"<p>Request body ({html.escape(media)}): {schema_text(content.get('schema'))}</p>")
    answers = []
    for status, answer in op.get("responses", {}).items():
        contents = answer.get("content", {})
        model = "; ".join(f"{html.escape(m)}: {schema_text(c.get('schema'))}" for m, c in contents.items()) or "—"
        links = ", ".join(
            f"<a href='#op-{html.escape(str(link.get('operationId', '')))}'>{html.escape(name)}</a>"
            for name, link in answer.get("links", {}).items()
        )
        answers.append((html.escape(status), html.escape(str(answer.get("description", ""))), model, links))
    parts.append(_table(("status", "meaning", "body", "links"), answers))
    return "<section class='operation'>" + "".join(parts) + "</section>"


def _model(name: str, schema: Mapping[str, Any]) -> str:
    required = set(schema.get("required", ()))
    rows = [
        (
            f"<code>{html.escape(field)}</code>",
            "yes" if field in required else "no",
            schema_text(spec),
            html.escape(str(spec.get("description", ""))),
        )
        for field, spec in schema.get("properties", {}).items()
    ]
    what = html.escape(str(schema.get("description", ""))) if schema.get("description") else ""
    shape = "" if rows else f"<p>{schema_text({k: v for k, v in schema.items() if k != 'description'})}</p>"
    return (
        f"<section class='model'><h3 id='model-{html.escape(name)}'>{html.escape(name)}</h3>"
        f"<p>{what}</p>{shape}{_table(('field', 'required', 'schema', 'description'), rows)}</section>"
    )


def render(document: Mapping[str, Any]) -> str:
    """The reference page of an OpenAPI document."""
    info = document.get("info", {})
    groups: dict[str, list[str]] = {}
    for path, item in document.get("paths", {}).items():
        segments = [s for s in path.split("/") if s]
        group = segments[1] if len(segments) > 1 and segments[0] == "api" else segments[0] if segments else "/"
        for method, op in item.items():
            if isinstance(op, dict) and method in ("get", "post", "put", "patch", "delete"):
                groups.setdefault(group, []).append(_operation(path, method, op))
    models = document.get("components", {}).get("schemas", {})
    contents = "".join(f"<li><a href='#group-{html.escape(g)}'>{html.escape(g)}</a></li>" for g in groups)
    sections = "".join(
        f"<h2 id='group-{html.escape(g)}'>{html.escape(g)}</h2>" + "".join(ops) for g, ops in groups.items()
    )
    model_sections = "".join(_model(name, schema) for name, schema in sorted(models.items()))
    style = (
        "body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
        "table{border-collapse:collapse;margin:.5em 0;font-size:.9em}td,th{border:1px solid #ccc;padding:3px 8px;"
        "text-align:left;vertical-align:top}th{background:#f2f2f2}.method{font-family:monospace;padding:1px 6px;"
        "border-radius:3px;color:#fff}.get{background:#2b6cb0}.post{background:#2f855a}.delete{background:#c53030}"
        "section.operation,section.model{border-bottom:1px solid #eee;padding-bottom:.5em}"
        # a phone: wide tables and long paths scroll or wrap inside themselves, not the page
        "table{display:block;max-width:100%;overflow-x:auto}code,h3{overflow-wrap:anywhere}"
        "@media (max-width:640px){body{margin:1em auto}}"
    )
    title = html.escape(f"{info.get('title', 'API')} {info.get('version', '')} — API reference")
    return (
        "<!doctype html><html><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>{title}</title><style>{style}</style></head>"
        f"<body><h1>{title}</h1><p>{html.escape(str(info.get('description', '')))}</p>"
        "<p>The machine-readable document is <a href='/openapi.json'>/openapi.json</a>.</p>"
        f"<nav><ol>{contents}<li><a href='#models'>models</a></li></ol></nav>{sections}"
        f"<h2 id='models'>models</h2>{model_sections}</body></html>\n"
    )
