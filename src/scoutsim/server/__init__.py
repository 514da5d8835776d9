"""The web platform: `create_app` builds the FastAPI app (JSON API + browser UI);
`scout serve` runs it with uvicorn."""

from scoutsim.server.app import ServerSettings, create_app

__all__ = ["ServerSettings", "create_app"]
