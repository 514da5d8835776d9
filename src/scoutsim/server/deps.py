"""What routes are given (`Depends`): the settings, the workspace and the resolver the
app was made with (`app.state`)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Path, Request

from scoutsim.compose import Resolver
from scoutsim.server.schemas import NAME_MAX, NAME_PATTERN
from scoutsim.server.settings import ServerSettings
from scoutsim.store.workspace import Workspace


async def settings(request: Request) -> ServerSettings:
    return request.app.state.settings


async def workspace(request: Request) -> Workspace:
    return request.app.state.workspace


async def resolver(request: Request) -> Resolver:
    """Names only (`files=False`): memories and weights in the memories folder."""
    return request.app.state.resolver


SettingsDep = Annotated[ServerSettings, Depends(settings)]
WorkspaceDep = Annotated[Workspace, Depends(workspace)]
ResolverDep = Annotated[Resolver, Depends(resolver)]
NamePath = Annotated[
    str,
    Path(
        description="A name in the workspace",
        json_schema_extra={"pattern": NAME_PATTERN, "minLength": 1, "maxLength": NAME_MAX},
    ),
]
"""A name in a path: documented with its pattern, and checked by the workspace
(`check_name`, 400) rather than by the request model, so that it reads like a name
in a body."""
