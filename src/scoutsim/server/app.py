"""The SCOUt web platform (thesis 3.6): a JSON API over the kernel and the workspace,
and the browser UI served from the same process.

Everything the API does goes through the same kernel as the CLI (templates,
builder, Simulation, controllers, workspace, reports); the server adds only input
checks, limits and JSON. Limits: grids are capped by the template rules
(`MAX_SIDE`, `MAX_CELLS`), request bodies by `ServerSettings.max_body_bytes`, and an
operation's actions by `ServerSettings.max_operation_actions`. A user-supplied name
is only ever a key in the workspace database or, checked by `check_name`, the stem of
a file in the memories folder.
"""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field, ValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException

from scoutsim import __version__
from scoutsim.errors import AlreadyExists, NotFound, ScoutError, TemplateError, WorkspaceError
from scoutsim.store.workspace import Workspace, check_name
from scoutsim.world.template import MAX_SIDE

DEFAULT_MAX_OPERATION_ACTIONS = 5000
"""Most actions one API operation may take; the thesis's operations end long before."""
DEFAULT_MAX_BODY_BYTES = 32 * 1024 * 1024
"""Largest request body; a 256 × 256 world with six layers is about 9 MB of JSON."""
MAX_SEED = 2**63 - 1


def served_controllers() -> list[str]:
    from scoutsim.controllers.base import CONTROLLERS

    return [e.name for e in CONTROLLERS.entries() if e.item.served]


"""Controllers the API runs. `policy:` and `sb3:` load Python code or files named by
the caller, so they stay on the command line."""
MEMORY_SUFFIX = ".scoutmem"
WEIGHTS_SUFFIX = ".weights.json"


@dataclass(frozen=True)
class ServerSettings:
    workspace: Path | None = None
    memories: Path | None = None
    """Folder of memory (NAME.scoutmem) and weights (NAME.weights.json) files; default:
    `memories/` beside the workspace, where `scout train` and the experiments put them."""
    max_operation_actions: int = DEFAULT_MAX_OPERATION_ACTIONS
    max_body_bytes: int = DEFAULT_MAX_BODY_BYTES


class ApiError(Exception):
    """An error answered as JSON: {"detail": message, "errors": [{"field", "message"}]}."""

    def __init__(self, status: int, message: str, errors: list[dict[str, str]] | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.message = message
        self.errors = errors or []


# ---------------- request models ----------------


class _Request(BaseModel):
    model_config = ConfigDict(extra="forbid")


TemplateRef = str | dict[str, Any]


class RandomWorldRequest(_Request):
    name: str = Field("Random", min_length=1, max_length=64, description="Name of the environment")
    height: int = Field(16, ge=1, le=MAX_SIDE, description="Rows of cells")
    width: int = Field(16, ge=1, le=MAX_SIDE, description="Columns of cells")
    seed: int = Field(0, ge=0, le=MAX_SEED, description="Seed of the random template and of the world")


class BuildWorldRequest(_Request):
    template: TemplateRef = Field(description="A built-in or saved template's name, or a template object")
    seed: int = Field(0, ge=0, le=MAX_SEED, description="World seed: the world is a pure function of (template, seed)")


class ValidateTemplateRequest(_Request):
    template: dict[str, Any]


class SaveTemplateRequest(_Request):
    name: str | None = Field(None, description="Name in the workspace (default: the template's name)")
    template: dict[str, Any]
    force: bool = Field(False, description="Replace a saved template of the same name")


class SaveWorldRequest(_Request):
    name: str = Field(description="Name in the workspace")
    world: dict[str, Any] = Field(description="A world object (format scoutsim.world)")
    force: bool = Field(False, description="Replace a saved world of the same name")


class RunOperationRequest(_Request):
    template: TemplateRef | None = Field(None, description="Build the world from this template (with seed)")
    world: str | None = Field(None, description="Or run in this saved world")
    seed: int = Field(0, ge=0, le=MAX_SEED, description="Seed of the world (from a template) and of the operation")
    goal: str = Field("find-human", description="find-human or map-water")
    controller: str = Field("random", description="A served controller (GET /api/components lists them)")
    memory: str | None = Field(None, description="scout only: name of a memory file in the memories folder")
    weights: str | None = Field(None, description="scout only: name of a weights file in the memories folder")
    sensors: list[str] = Field(["elevation", "water", "temperature", "decibel"], min_length=1, max_length=16)
    variation: int = Field(2, ge=0, le=2, description="Long-term reward set-up (thesis 5.3.2)")
    max_actions: int | None = Field(None, ge=1, description="Stop after this many actions (the server caps it)")
    save: str | None = Field(None, description="Save the operation log in the workspace under this name")
    force: bool = Field(False, description="Replace a saved operation of the same name")


# ---------------- helpers ----------------


def _json(body: Any, status: int = 200) -> Response:
    """JSON without FastAPI's per-element encoder (worlds hold up to 65,536 floats per layer)."""
    return Response(
        json.dumps(body, separators=(",", ":"), allow_nan=False), status_code=status, media_type="application/json"
    )


def _field(loc: tuple | list) -> str:
    return ".".join(str(part) for part in loc) or "body"


def _clean(message: str) -> str:
    return message[len("Value error, ") :] if message.startswith("Value error, ") else message


def _name(name: str) -> str:
    try:
        return check_name(name)
    except WorkspaceError as exc:
        raise ApiError(400, str(exc), [{"field": "name", "message": str(exc)}]) from None


def _workspace_error(exc: WorkspaceError) -> ApiError:
    text = str(exc)
    if isinstance(exc, NotFound):
        return ApiError(404, text)
    if isinstance(exc, AlreadyExists):
        return ApiError(409, f"{text} (send force: true to replace it)")
    return ApiError(400, text)


def _field_errors(exc: ValidationError, field: str) -> list[dict[str, str]]:
    """Each template error with the path of its field under `field` (the discriminated
    unions' tag names are left out of the path)."""
    from scoutsim.world.components import ANOMALIES, MODIFICATIONS

    errors = []
    for error in exc.errors():
        parts = [str(p) for p in error["loc"] if not (isinstance(p, str) and (p in MODIFICATIONS or p in ANOMALIES))]
        message = _clean(error["msg"])
        if not parts and ": " in message:  # a check on the whole template names its field first
            where, message = message.split(": ", 1)
            parts = [where]
        errors.append({"field": ".".join([field, *parts]), "message": message})
    return errors


def _parse_template(data: Any, field: str = "template"):
    """The validated template, or a 422 naming every bad field (one validation pass)."""
    from scoutsim.world.template import template_model

    if not isinstance(data, dict):
        raise ApiError(
            422,
            f"{field}: a template must be a JSON object",
            [{"field": field, "message": "a template must be a JSON object"}],
        )
    try:
        return template_model().model_validate(data)
    except ValidationError as exc:
        errors = _field_errors(exc, field)
        raise ApiError(
            422, "invalid template: " + "; ".join(f"{e['field']}: {e['message']}" for e in errors), errors
        ) from None


def _component(kind: str, name: str, cls: type[BaseModel], **extra: Any) -> dict[str, Any]:
    doc = (cls.__doc__ or "").strip()
    return {"kind": kind, "name": name, "description": doc, **extra, "schema": cls.model_json_schema(by_alias=True)}


# ---------------- the app ----------------


def create_app(settings: ServerSettings | None = None) -> FastAPI:
    """The FastAPI app for `settings` (workspace, memories folder, limits)."""
    settings = settings or ServerSettings()
    workspace = Workspace(settings.workspace)
    memories = Path(settings.memories) if settings.memories is not None else workspace.path.parent / "memories"
    static = resources.files("scoutsim.server").joinpath("static")

    app = FastAPI(
        title="SCOUt",
        version=__version__,
        description="Build worlds, run exploration operations and browse results (thesis 3.6). "
        'Errors are JSON: {"detail": message, "errors": [{"field", "message"}]}.',
        docs_url=None,  # Swagger UI loads from a CDN; the UI and /openapi.json are served here
        redoc_url=None,
    )
    app.state.settings = settings
    app.state.workspace = workspace

    @app.exception_handler(ApiError)
    async def _api_error(_: Request, exc: ApiError) -> JSONResponse:
        return JSONResponse({"detail": exc.message, "errors": exc.errors}, status_code=exc.status)

    @app.exception_handler(StarletteHTTPException)
    async def _http_error(_: Request, exc: StarletteHTTPException) -> JSONResponse:
        return JSONResponse(
            {"detail": str(exc.detail), "errors": []},
            status_code=exc.status_code,
            headers=getattr(exc, "headers", None),
        )

    @app.exception_handler(RequestValidationError)
    async def _invalid_request(_: Request, exc: RequestValidationError) -> JSONResponse:
        errors = [
            {"field": _field(e.get("loc", ())), "message": _clean(str(e.get("msg", "invalid")))} for e in exc.errors()
        ]
        if any(e.get("type") == "json_invalid" for e in exc.errors()):
            return JSONResponse({"detail": "malformed JSON in the request body", "errors": errors}, status_code=400)
        text = "; ".join(f"{e['field']}: {e['message']}" for e in errors)
        return JSONResponse({"detail": f"invalid request: {text}", "errors": errors}, status_code=422)

    app.add_middleware(BodyLimit, limit=settings.max_body_bytes)

    # ----- UI -----

    @app.get("/", include_in_schema=False)
    def index() -> Response:
        return HTMLResponse(static.joinpath("index.html").read_text(encoding="utf-8"))

    @app.get("/vendor/plotly.min.js", include_in_schema=False)
    def plotly_js() -> Response:
        import plotly

        path = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
        return FileResponse(path, media_type="text/javascript", headers={"Cache-Control": "max-age=86400"})

    app.mount("/static", StaticFiles(directory=str(static)), name="static")

    # ----- meta -----

    @app.get("/api/health", summary="Server status")
    def health() -> Response:
        return _json({"status": "ok", "version": __version__, "workspace": str(workspace.path)})

    # ----- components -----

    def components() -> dict[str, list[dict[str, Any]]]:
        from scoutsim.agent.sensors import SENSORS
        from scoutsim.controllers.base import CONTROLLERS
        from scoutsim.sim.goals import GOALS
        from scoutsim.world.components import ANOMALIES, MODIFICATIONS, SEEDS
        from scoutsim.world.elements import ELEMENTS

        return {
            "elements": [
                {
                    "kind": "elements",
                    "name": e.name,
                    "key": e.key,
                    "unit": e.unit,
                    "lower_bound": e.lower_bound,
                    "upper_bound": e.upper_bound,
                    "radial": e.radial,
                    "description": e.description,
                    "has_seed": e.name in SEEDS,
                }
                for e in ELEMENTS.values()
            ],
            "seeds": [_component("seeds", n, c, element=n) for n, c in SEEDS.items()],
            "modifications": [
                _component("modifications", n, c, elements=list(c.elements)) for n, c in MODIFICATIONS.items()
            ],
            "anomalies": [_component("anomalies", n, c) for n, c in ANOMALIES.items()],
            "sensors": [{"kind": "sensors", "name": s.name, **s.model_dump(mode="json")} for s in SENSORS.values()],
            "goals": [
                {"kind": "goals", "name": name, "description": (cls.__doc__ or "").strip()}
                for name, cls in GOALS.items()
            ],
            "controllers": [
                {"kind": "controllers", "name": e.name, "description": e.description, "served": e.item.served}
                for e in CONTROLLERS.entries()
            ],
        }

    @app.get("/api/components", summary="The component registry, with each component's JSON Schema")
    def list_components() -> Response:
        from scoutsim.world.template import BUILTIN_TEMPLATES, MAX_CELLS, MAX_SIDE

        return _json(
            {
                **components(),
                "limits": {
                    "max_side": MAX_SIDE,
                    "max_cells": MAX_CELLS,
                    "max_operation_actions": settings.max_operation_actions,
                },
                "builtin_templates": list(BUILTIN_TEMPLATES),
            }
        )

    @app.get(
        "/api/components/{kind}/{name}",
        summary="One component (elements, seeds, modifications, anomalies, sensors, goals, controllers)",
    )
    def get_component(kind: str, name: str) -> Response:
        registry = components()
        if kind not in registry:
            raise ApiError(404, f"unknown component kind {kind!r}; kinds: {', '.join(registry)}")
        for item in registry[kind]:
            if item["name"] == name:
                return _json(item)
        raise ApiError(404, f"unknown {kind[:-1]} {name!r}; known: {', '.join(i['name'] for i in registry[kind])}")

    # ----- templates -----

    def resolve(ref: Any, field: str = "template"):
        from scoutsim.world.template import BUILTIN_TEMPLATES, load_builtin_template

        if isinstance(ref, dict):
            return _parse_template(ref, field)
        if not isinstance(ref, str):
            raise ApiError(422, f"{field}: give a template name or a template object")
        if ref.upper() in BUILTIN_TEMPLATES:
            return load_builtin_template(ref)
        try:
            return _parse_template(workspace.load("template", _name(ref)), field)
        except WorkspaceError as exc:
            raise ApiError(
                404,
                f"{field}: {ref!r} is not a built-in template ({', '.join(BUILTIN_TEMPLATES)}) or a saved one: {exc}",
            ) from None

    @app.get("/api/templates/schema", summary="JSON Schema of the template format (all registered components)")
    def get_template_schema() -> Response:
        from scoutsim.world.template import template_schema

        return _json(template_schema())

    @app.get("/api/templates", summary="Built-in and saved templates")
    def list_templates() -> Response:
        from scoutsim.world.template import BUILTIN_TEMPLATES, load_builtin_template

        items = []
        for name in BUILTIN_TEMPLATES:
            t = load_builtin_template(name)
            items.append({"name": name, "source": "built-in", "summary": {"size": f"{t.height}x{t.width}"}})
        items += [
            {"name": e["name"], "source": "workspace", "created": e["created"], "summary": e["summary"]}
            for e in workspace.list("template")
        ]
        return _json(items)

    @app.get("/api/templates/{name}", summary="A built-in or saved template, every default filled in")
    def get_template(name: str) -> Response:
        return _json(resolve(name, "name").to_json_dict())

    @app.post("/api/templates/validate", summary="Check a template; errors name their field")
    def validate_template(request: ValidateTemplateRequest) -> Response:
        return _json({"valid": True, "template": _parse_template(request.template).to_json_dict()})

    @app.post("/api/templates", status_code=201, summary="Save a template in the workspace")
    def save_template(request: SaveTemplateRequest) -> Response:
        from scoutsim.world.template import BUILTIN_TEMPLATES

        template = _parse_template(request.template)
        name = _name(request.name if request.name is not None else template.name)
        if name.upper() in BUILTIN_TEMPLATES:
            raise ApiError(
                409,
                f"{name!r} is the name of a built-in template; save it under another name",
                [{"field": "name", "message": "the name of a built-in template"}],
            )
        summary = {
            "size": f"{template.height}x{template.width}",
            "modifications": [m.kind for m in template.terrain_modifications],
        }
        try:
            workspace.save("template", name, template.to_json_dict(), summary, overwrite=request.force)
        except WorkspaceError as exc:
            raise _workspace_error(exc) from None
        return _json({"saved": name, "kind": "template"}, 201)

    def stored(kind: str, name: str) -> Response:
        """A saved entry's JSON exactly as stored (no parse: logs run to megabytes)."""
        try:
            return Response(workspace.load_text(kind, _name(name)), media_type="application/json")
        except WorkspaceError as exc:
            raise _workspace_error(exc) from None

    # ----- worlds -----

    def world_reply(template, seed: int) -> Response:
        from scoutsim.world import build_world

        try:
            world = build_world(template, seed)
        except TemplateError as exc:
            raise ApiError(422, f"cannot build the world: {exc}") from None
        return _json({"template": template.to_json_dict(), "world": world.to_dict()})

    @app.post("/api/worlds/random", summary="A random world: name and size given, the rest chosen by the server")
    def random_world(request: RandomWorldRequest) -> Response:
        from scoutsim.world.random_template import random_template

        try:
            template = random_template(request.name, request.height, request.width, request.seed)
        except TemplateError as exc:
            raise ApiError(422, f"invalid random world: {exc}") from None
        return world_reply(template, request.seed)

    @app.post("/api/worlds/build", summary="Build a world from a template (name or object) and a seed")
    def build(request: BuildWorldRequest) -> Response:
        return world_reply(resolve(request.template), request.seed)

    @app.get("/api/worlds", summary="Saved worlds")
    def list_worlds() -> Response:
        return _json(workspace.list("world"))

    @app.get("/api/worlds/{name}", summary="A saved world")
    def get_world(name: str) -> Response:
        return stored("world", name)

    @app.post("/api/worlds", status_code=201, summary="Save a world in the workspace")
    def save_world(request: SaveWorldRequest) -> Response:
        from scoutsim.world import World

        name = _name(request.name)
        try:
            world = World.from_dict(request.world)
        except ScoutError as exc:
            raise ApiError(422, f"world: {exc}", [{"field": "world", "message": str(exc)}]) from None
        summary = {"template": world.template, "seed": world.seed, "size": f"{world.height}x{world.width}"}
        try:
            workspace.save("world", name, world.to_dict(), summary, overwrite=request.force)
        except WorkspaceError as exc:
            raise _workspace_error(exc) from None
        return _json({"saved": name, "kind": "world"}, 201)

    # ----- operations -----

    def named_file(name: str, suffix: str, what: str) -> Path:
        path = memories / f"{_name(name)}{suffix}"
        if not path.is_file():
            raise ApiError(404, f"no {what} named {name!r} in {memories}")
        return path

    @app.get("/api/memories", summary="Memory and weights files in the memories folder")
    def list_memories() -> Response:
        found = []
        if memories.is_dir():
            for path in sorted(memories.iterdir()):
                for suffix, kind in ((MEMORY_SUFFIX, "memory"), (WEIGHTS_SUFFIX, "weights")):
                    stem = path.name[: -len(suffix)]
                    if path.name.endswith(suffix) and path.is_file() and check_name_ok(stem):
                        found.append({"name": stem, "kind": kind, "bytes": path.stat().st_size})
        return _json(found)

    @app.post("/api/operations/run", summary="Run one operation; returns its log and what the agent knew")
    def run_operation_route(request: RunOperationRequest) -> Response:
        from scoutsim.sim import record_operation
        from scoutsim.sim.replay import knowledge
        from scoutsim.world import World, build_world

        if (request.template is None) == (request.world is None):
            raise ApiError(
                422,
                "give exactly one of template (with seed) or world (a saved world's name)",
                [{"field": "body.template", "message": "give template or world"}],
            )
        if request.save is not None:
            _name(request.save)
            if workspace.exists("operation", request.save) and not request.force:
                raise ApiError(
                    409, f"an operation named {request.save!r} already exists (send force: true to replace it)"
                )
        controller = request.controller.strip().lower()
        if controller not in served_controllers():
            raise ApiError(
                422,
                f"controller {request.controller!r} is not served; served: {', '.join(served_controllers())}",
                [{"field": "body.controller", "message": "unknown controller"}],
            )
        spec = controller
        if controller == "scout":
            if request.memory is None:
                raise ApiError(
                    422,
                    "the scout controller needs a memory (the name of a memory file)",
                    [{"field": "body.memory", "message": "required for scout"}],
                )
            spec = f"scout:{named_file(request.memory, MEMORY_SUFFIX, 'memory')}"
            if request.weights is not None:
                spec += f"@{named_file(request.weights, WEIGHTS_SUFFIX, 'weights file')}"
        elif request.memory is not None or request.weights is not None:
            raise ApiError(422, "memory and weights are for the scout controller only")
        if request.world is not None:
            try:
                world = World.from_dict(workspace.load("world", _name(request.world)))
            except WorkspaceError as exc:
                raise _workspace_error(exc) from None
        else:
            template = resolve(request.template)
            try:
                world = build_world(template, request.seed)
            except TemplateError as exc:
                raise ApiError(422, f"cannot build the world: {exc}") from None
        cap = settings.max_operation_actions
        if request.max_actions is not None and request.max_actions > cap:
            raise ApiError(
                422,
                f"max_actions {request.max_actions} is over this server's cap of {cap}",
                [{"field": "body.max_actions", "message": f"at most {cap}"}],
            )
        label = controller if controller != "scout" else f"scout:{request.memory}"
        try:
            result = record_operation(
                world,
                spec,
                goal=request.goal,
                sensors=",".join(request.sensors),
                seed=request.seed,
                variation=request.variation,
                max_actions=request.max_actions or cap,
                label=label,
            )
        except (ScoutError, ValueError) as exc:
            raise ApiError(422, str(exc)) from None
        body = result.to_log(world)
        if request.save is not None:
            try:
                workspace.save("operation", request.save, body, result.entry_summary, overwrite=request.force)
            except WorkspaceError as exc:
                raise _workspace_error(exc) from None
        return _json(
            {"name": request.save, "summary": result.summary, "log": body, "knowledge": knowledge(body, world)}
        )

    def load_log(name: str) -> dict[str, Any]:
        try:
            return workspace.load("operation", _name(name))
        except WorkspaceError as exc:
            raise _workspace_error(exc) from None

    @app.get("/api/operations", summary="Saved operations")
    def list_operations() -> Response:
        return _json(workspace.list("operation"))

    @app.get("/api/operations/{name}", summary="A saved operation's log (with its world)")
    def get_operation(name: str) -> Response:
        return stored("operation", name)

    @app.get(
        "/api/operations/{name}/knowledge",
        summary="What the agent knew at each event: per element, the event that first revealed each cell",
    )
    def get_knowledge(name: str) -> Response:
        from scoutsim.sim.replay import knowledge

        log = load_log(name)
        try:
            return _json(knowledge(log))
        except ScoutError as exc:
            raise ApiError(422, f"operation {name!r}: {exc}") from None

    # ----- experiment results -----

    def experiment(name: str) -> dict[str, Any]:
        entry = workspace.experiment(_name(name))
        if entry is None:
            raise ApiError(404, f"no experiment named {name!r} in the workspace")
        return entry

    @app.get("/api/experiments", summary="Experiments in the results store")
    def list_experiments() -> Response:
        return _json(
            [
                {
                    "name": e["name"],
                    "kind": e["kind"],
                    "status": e["status"],
                    "created": e["created"],
                    "finished": e["finished"],
                    "description": e["spec"].get("description", ""),
                }
                for e in workspace.experiments()
            ]
        )

    @app.get("/api/experiments/{name}", summary="An experiment's spec and results (tables, curves, GA history)")
    def get_experiment(name: str) -> Response:
        from scoutsim.experiments.batch import averages
        from scoutsim.reports.report import TEMPLATE_ORDER, overall

        entry = experiment(name)
        reply: dict[str, Any] = {
            k: entry[k] for k in ("name", "kind", "status", "created", "finished", "spec", "summary")
        }
        data = workspace.data(entry["name"])
        if entry["kind"] == "evaluate":
            rows = workspace.experiment_rows(entry["name"])
            table = averages(rows) if rows else []
            table.sort(key=lambda r: (TEMPLATE_ORDER.get(r["template"], 9), r["template"]))
            reply.update(operations=len(rows), table=table, overall=overall(table) if table else [])
        elif entry["kind"] == "train":
            reply["curves"] = data.get("curves", [])
        elif entry["kind"] == "tune":
            reply["ga"] = data.get("ga", {})
        return _json(reply)

    @app.get(
        "/api/experiments/{name}/report",
        summary="The experiment's report page (tables and plots, HTML)",
        response_class=HTMLResponse,
    )
    def get_report(name: str) -> Response:
        from scoutsim.reports.report import build_report

        entry = experiment(name)
        if entry["status"] != "done":
            raise ApiError(409, f"experiment {name!r} has not finished; its report is made when it has")
        with tempfile.TemporaryDirectory(prefix="scout-report-") as folder:
            page = build_report(workspace, [entry["name"]], Path(folder), title=f"SCOUt: {entry['name']}")
            return HTMLResponse(page.read_text(encoding="utf-8"))

    return app


class BodyLimit:
    """ASGI middleware: answer 413 to a request body over `limit` bytes, whether or
    not it declares its Content-Length, before a handler reads it."""

    def __init__(self, app, limit: int) -> None:
        self.app = app
        self.limit = limit

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = dict(scope.get("headers") or []).get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > self.limit):
            status = 400 if not declared.isdigit() else 413
            await self._refuse(
                send, status, "invalid Content-Length" if status == 400 else f"request body over {self.limit} bytes"
            )
            return
        seen = 0

        async def counted():
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.limit:
                    raise _BodyTooLarge(self.limit)
            return message

        started = False

        async def tracked_send(message):
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, counted, tracked_send)
        except _BodyTooLarge:
            if not started:
                await self._refuse(send, 413, f"request body over {self.limit} bytes")

    @staticmethod
    async def _refuse(send, status: int, message: str) -> None:
        body = json.dumps({"detail": message, "errors": []}).encode()
        await send(
            {
                "type": "http.response.start",
                "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())],
            }
        )
        await send({"type": "http.response.body", "body": body})


class _BodyTooLarge(StarletteHTTPException):
    """Raised while the body is read; FastAPI passes HTTP exceptions through."""

    def __init__(self, limit: int) -> None:
        super().__init__(413, f"request body over {limit} bytes")


def check_name_ok(name: str) -> bool:
    try:
        check_name(name)
    except WorkspaceError:
        return False
    return True
