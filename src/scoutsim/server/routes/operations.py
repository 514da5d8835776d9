"""Operations: run one (through the composition layer), alone or as a team, the saved
logs, what the agent (or each agent of a team) knew at each event, and the memories a
`scout` controller may use."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

from fastapi import APIRouter
from fastapi.responses import Response

from scoutsim import defaults
from scoutsim.agent.sensors import SENSORS
from scoutsim.compose import (
    MEMORY_SUFFIX,
    WEIGHTS_SUFFIX,
    OperationConfig,
    Resolver,
    TeamConfig,
    build_operation,
    build_team_operation,
    simulation,
)
from scoutsim.compose.replay import is_team_log, knowledge, team_knowledge
from scoutsim.controllers.base import served_controllers
from scoutsim.errors import EntryExists, InvalidName, ScoutError
from scoutsim.server.deps import NamePath, ResolverDep, SettingsDep, WorkspaceDep
from scoutsim.server.errors import ApiError
from scoutsim.server.knowledge import compact, compact_team, keep, kept
from scoutsim.server.middleware import StrictJsonRoute
from scoutsim.server.models import RunOperationRequest, TeamRequest
from scoutsim.server.openapi import answers
from scoutsim.server.responses import json_response
from scoutsim.server.schemas import Entry, Knowledge, MemoryFile, OperationLog, OperationRun, TeamLog
from scoutsim.server.settings import ServerSettings
from scoutsim.server.validation import built_world, check_world_size, resolve_template, template_field
from scoutsim.store.workspace import Workspace, check_name
from scoutsim.world import World

if TYPE_CHECKING:
    from scoutsim.world.world import World

router = APIRouter(route_class=StrictJsonRoute)


def _is_name(name: str) -> bool:
    try:
        check_name(name)
    except InvalidName:
        return False
    return True


@router.get("/api/memories", summary="Memory and weights files in the memories folder", response_model=list[MemoryFile])
def list_memories(resolver: ResolverDep) -> Response:
    found = []
    memories = resolver.memories
    if memories is not None and memories.is_dir():
        for path in sorted(memories.iterdir()):
            for suffix, kind in ((MEMORY_SUFFIX, "memory"), (WEIGHTS_SUFFIX, "weights")):
                stem = path.name[: -len(suffix)]
                if path.name.endswith(suffix) and path.is_file() and _is_name(stem):
                    found.append({"name": stem, "kind": kind, "bytes": path.stat().st_size})
    return json_response(found)


# ----- running one -----


def _check_place(request: RunOperationRequest) -> None:
    if (request.template is None) == (request.world is None):
        raise ApiError(
            422,
            "give exactly one of template (with seed) or world (a saved world's name)",
            [{"field": "body.template", "message": "give template or world"}],
        )


def _check_free(workspace: Workspace, name: str, force: bool) -> None:
    """Refuse a taken save name before the operation runs, not after."""
    check_name(name)
    if workspace.exists("operation", name) and not force:
        raise EntryExists(f"an operation named {name!r} already exists")


def _controller(request: RunOperationRequest, resolver: Resolver) -> tuple[str, str]:
    """The controller spec (a scout's memory and weights by name, checked to be in
    the memories folder) and the label its log records."""
    served = served_controllers()
    controller = request.controller.strip().lower()
    if controller not in served:
        raise ApiError(
            422,
            f"controller {request.controller!r} is not served; served: {', '.join(served)}",
            [{"field": "body.controller", "message": "unknown controller"}],
        )
    return _spec(request, resolver, [controller], "scout controller")[0]


def _spec(request: RunOperationRequest, resolver: Resolver, controllers: list[str], who: str) -> list[tuple[str, str]]:
    """Each of `controllers` (served names) as (spec, label): a scout's with the body's
    memory and weights, which only a scout may be given and a scout must have."""
    if "scout" not in controllers:
        if request.memory is not None or request.weights is not None:
            raise ApiError(422, "memory and weights are for the scout controller only")
        return [(name, name) for name in controllers]
    if request.memory is None:
        raise ApiError(
            422,
            f"the {who} needs a memory (the name of a memory file)",
            [{"field": "body.memory", "message": "required for scout"}],
        )
    resolver.memory(request.memory)  # refused now, before the world is built
    label = spec = f"scout:{request.memory}"
    if request.weights is not None:
        resolver.weights(request.weights)
        spec += f"@{request.weights}"
    return [(spec, label) if name == "scout" else (name, name) for name in controllers]


def _world(request: RunOperationRequest, workspace: Workspace, limit: int) -> World:
    """The world to run in, no bigger than the server's `max_world_cells` (`limit`)."""

    if request.world is not None:
        world = World.from_dict(workspace.load("world", request.world))
        check_world_size(world.height, world.width, limit, "body.world")
        return world
    template = resolve_template(workspace, request.template)
    check_world_size(template.height, template.width, limit, template_field(request.template))
    return built_world(template, request.seed, request.rules)


def _sensors(request: RunOperationRequest, world: World) -> list[str]:
    """The sensors asked for; not given, those of the default four whose element the
    world has (a world without a Decibel layer runs without the decibel sensor)."""
    if "sensors" in request.model_fields_set:
        return list(request.sensors)
    measured = [name for name in defaults.SENSORS if SENSORS[name].element_type in world.layers]
    if not measured:
        raise ApiError(
            422,
            "the world has none of the default sensors' elements; give sensors",
            [{"field": "body.sensors", "message": "required for this world"}],
        )
    return measured


def _config(request: RunOperationRequest, world: World, controller: str, label: str, cap: int) -> OperationConfig:
    """The operation's description, its action cap no higher than the server's."""
    if request.max_actions is not None and request.max_actions > cap:
        raise ApiError(
            422,
            f"max_actions {request.max_actions} is over this server's cap of {cap}",
            [{"field": "body.max_actions", "message": f"at most {cap}"}],
        )
    return OperationConfig.of(
        goal=request.goal,
        sensors=",".join(_sensors(request, world)),
        seed=request.seed,
        variation=request.variation,
        max_actions=request.max_actions or cap,
        controller=controller,
        label=label,
        rules=request.rules,
    )


# ----- teams -----


def _team_controllers(request: RunOperationRequest, team: TeamRequest, resolver: Resolver) -> list[tuple[str, str]]:
    """The team's controllers as (spec, label): one for every agent, or one per agent."""
    if team.controllers is None:
        return [_controller(request, resolver)]
    served = served_controllers()
    for k, name in enumerate(team.controllers):
        if name not in served:
            raise ApiError(
                422,
                f"body.team.controllers.{k}: controller {name!r} is not served; served: {', '.join(served)}",
                [{"field": f"body.team.controllers.{k}", "message": "unknown controller"}],
            )
    count = len(team.controllers)
    if count not in (1, team.agents):
        message = f"{count} controllers for {team.agents} agents: give one controller for every agent or one per agent"
        raise ApiError(
            422, f"body.team.controllers: {message}", [{"field": "body.team.controllers", "message": message}]
        )
    return _spec(request, resolver, list(team.controllers), "scout controller of the team")


def _team_steps(request: RunOperationRequest, team: TeamRequest, settings: ServerSettings) -> int:
    """The team's step cap: the body's max_actions (each agent's actions), held to
    agents × steps ≤ max_team_actions; not given, the server's cap or the most steps
    the team's work allows, whichever is less."""
    cap, work = settings.max_operation_actions, settings.max_team_actions
    if request.max_actions is None:
        return max(1, min(cap, work // team.agents))
    if request.max_actions > cap:
        raise ApiError(
            422,
            f"max_actions {request.max_actions} is over this server's cap of {cap}",
            [{"field": "body.max_actions", "message": f"at most {cap}"}],
        )
    if request.max_actions * team.agents > work:
        message = (
            f"{team.agents} agents × {request.max_actions} max_actions is {team.agents * request.max_actions} "
            f"agent actions, over this server's team limit of {work} (at most {max(1, work // team.agents)} "
            f"max_actions for {team.agents} agents)"
        )
        raise ApiError(422, f"body.max_actions: {message}", [{"field": "body.max_actions", "message": message}])
    return request.max_actions


def _team_fits(team: TeamRequest, config: OperationConfig, world: World, settings: ServerSettings) -> None:
    """A team no bigger than the server serves: agents × world cells within
    `max_world_cells` (each agent's knowledge is a map of its own), and a free start
    cell for every agent."""
    cells = world.height * world.width
    if team.agents * cells > settings.max_world_cells:
        most = max(1, settings.max_world_cells // cells)
        message = (
            f"{team.agents} agents in a {world.height} × {world.width} world are {team.agents * cells} agent cells, "
            f"over this server's limit of {settings.max_world_cells} (at most {most} agents in this world)"
        )
        raise ApiError(422, f"body.team.agents: {message}", [{"field": "body.team.agents", "message": message}])
    free = free_starts(config, world)
    if team.agents > free:
        message = (
            f"{team.agents} agents but world {world.name!r} has {free} free start "
            f"cell{'' if free == 1 else 's'}: use at most {free} agents"
        )
        raise ApiError(422, f"body.team.agents: {message}", [{"field": "body.team.agents", "message": message}])


def free_starts(config: OperationConfig, world: World) -> int:
    """How many agents of `config`'s body the world has start cells for (the cells a
    team draws its starts from, `TeamSimulation`)."""
    try:
        sim = simulation(config, world, config.seed)
    except ScoutError:
        return 0  # no cell an agent can start on: the operation itself says so
    preferred = sim.start_candidates()[1]
    return int(preferred[0].size) if preferred else 0


def _run_team(
    request: RunOperationRequest,
    team: TeamRequest,
    workspace: Workspace,
    resolver: Resolver,
    settings: ServerSettings,
) -> Response:
    """A team operation: the team's summary, its log and each agent's knowledge and the team's."""
    pairs = _team_controllers(request, team, resolver)
    world = _world(request, workspace, settings.max_world_cells)
    steps = _team_steps(request, team, settings)
    specs = [spec for spec, _ in pairs]
    label = ",".join(dict.fromkeys(label for _, label in pairs))
    config = OperationConfig.of(
        goal=request.goal,
        sensors=",".join(_sensors(request, world)),
        seed=request.seed,
        variation=request.variation,
        max_actions=steps,
        controller=specs[0],
        label=label,
        rules=request.rules,
        team=TeamConfig(agents=team.agents, communication=team.communication, budget=team.budget, controllers=specs),
    )
    _team_fits(team, config, world, settings)
    try:
        result = build_team_operation(config, resolver, world=world).run()
    except ValueError as exc:
        raise ApiError(422, str(exc)) from None
    body = result.to_log(world)
    known = compact_team(team_knowledge(body, world), world.height, world.width)
    reply = json_response({"name": request.save, "summary": result.summary, "log": body, "knowledge": known})
    if request.save is not None:
        workspace.save(
            "operation", request.save, body, team_entry(result.metadata, result.summary), overwrite=request.force
        )
        keep(workspace.load_text("operation", request.save), known)
    return reply


def team_entry(metadata: dict[str, Any], summary: dict[str, Any]) -> dict[str, Any]:
    """What the workspace lists of a team operation (as `scout run --agents --save` saves it)."""
    entry = {k: metadata[k] for k in ("template", "seed", "goal", "controller")}
    return {**entry, **{k: v for k, v in summary.items() if k != "agents"}, "agents": len(summary["agents"])}


@router.post(
    "/api/operations/run",
    summary="Run one operation; returns its log and what the agent knew",
    response_model=OperationRun,
    responses=answers(400, 404, 409, 413, 422, 501),
)
def run_operation_route(
    request: RunOperationRequest, workspace: WorkspaceDep, resolver: ResolverDep, settings: SettingsDep
) -> Response:

    _check_place(request)
    if request.save is not None and settings.read_only:
        raise ApiError(
            403, "this server is read-only: run without save", [{"field": "body.save", "message": "read-only"}]
        )
    if request.save is not None:
        _check_free(workspace, request.save, request.force)
    if request.team is not None:
        return _run_team(request, request.team, workspace, resolver, settings)
    controller, label = _controller(request, resolver)
    world = _world(request, workspace, settings.max_world_cells)
    config = _config(request, world, controller, label, settings.max_operation_actions)
    try:
        result = build_operation(config, resolver, world=world).run()
    except ValueError as exc:
        raise ApiError(422, str(exc)) from None
    body = result.to_log(world)
    known = compact(knowledge(body, world), world.height, world.width)
    # the reply is made whole before anything is saved: a run never saves and then fails
    reply = json_response({"name": request.save, "summary": result.summary, "log": body, "knowledge": known})
    if request.save is not None:
        workspace.save("operation", request.save, body, result.entry_summary, overwrite=request.force)
        keep(workspace.load_text("operation", request.save), known)
    return reply


# ----- saved logs -----


@router.get("/api/operations", summary="Saved operations", response_model=list[Entry])
def list_operations(workspace: WorkspaceDep) -> Response:
    return json_response(workspace.list("operation"))


@router.get(
    "/api/operations/{name}",
    summary="A saved operation's log (with its world): one agent's, or a team's",
    response_model=OperationLog | TeamLog,
    responses=answers(400, 404, 409),
)
def get_operation(name: NamePath, workspace: WorkspaceDep) -> Response:
    return Response(workspace.load_text("operation", name), media_type="application/json")  # as stored: logs are big


@router.get(
    "/api/operations/{name}/knowledge",
    summary="What the agent knew at each event: per element, the event that first revealed each cell "
    "(a team's: by step, merged and per agent)",
    response_model=Knowledge,
    responses=answers(400, 404, 409, 422),
)
def get_knowledge(name: NamePath, workspace: WorkspaceDep) -> Response:

    text = workspace.load_text("operation", name)
    known = kept(text)
    if known is None:
        log = json.loads(text)
        team = is_team_log(log)
        try:
            replayed = team_knowledge(log) if team else knowledge(log)
        except ScoutError as exc:
            raise ApiError.of(exc, f"operation {name!r}: ") from None
        height, width = int(log["world"]["height"]), int(log["world"]["width"])  # a world: it replayed
        known = compact_team(replayed, height, width) if team else compact(replayed, height, width)
        keep(text, known)
    return json_response(known)
