"""The API's routers, one per resource, in the order the app includes them."""

from scoutsim.server.routes import components, experiments, meta, operations, templates, ui, worlds

API_ROUTERS = (
    meta.router,
    components.router,
    templates.router,
    worlds.router,
    operations.router,
    experiments.router,
)
"""Every /api router; the UI's (`ui.router`, with the static files) comes first."""

__all__ = ["API_ROUTERS", "ui"]
