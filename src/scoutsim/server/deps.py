"""What routes are given (`Depends`): the settings, the workspace and the resolver the
app was made with (`app.state`)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from scoutsim.compose import Resolver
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
