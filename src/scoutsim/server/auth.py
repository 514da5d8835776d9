"""Who may use the API: a bearer token on every API request when the server has one,
and no writes at all on a read-only server. Both are checked before a route runs (and
before a body is read).

The browser UI's page and static files are public: they hold no workspace data, and a
browser cannot send a header when it loads a page. The page asks for the token once
when the API answers 401. There is no CORS middleware, so another site's page cannot
read an answer, and it cannot send the Authorization header either."""

from __future__ import annotations

import hmac
import json

from starlette.types import ASGIApp, Receive, Scope, Send

from scoutsim.server.openapi import WRITE_ROUTES

PROTECTED = ("/api/", "/openapi.json")
"""Paths that need the token: the API and its document."""


class Gate:
    """ASGI middleware: 401 to an API request without `Authorization: Bearer TOKEN`
    (compared in constant time), 403 to a write on a read-only server."""

    def __init__(self, app: ASGIApp, token: str | None, read_only: bool) -> None:
        self.app = app
        self.token = token.encode() if token is not None else None
        self.read_only = read_only

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http":
            path = scope.get("path", "")
            if self.token is not None and path.startswith(PROTECTED) and not self._authorized(scope):
                await refuse(send, 401, "this server needs a token: send Authorization: Bearer TOKEN", True)
                return
            if self.read_only and scope.get("method") == "POST" and path in WRITE_ROUTES:
                await refuse(send, 403, "this server is read-only: it saves nothing")
                return
        await self.app(scope, receive, send)

    def _authorized(self, scope: Scope) -> bool:
        assert self.token is not None
        given = dict(scope.get("headers") or []).get(b"authorization", b"")
        scheme, _, credentials = given.partition(b" ")
        return scheme.lower() == b"bearer" and hmac.compare_digest(credentials.strip(), self.token)


async def refuse(send: Send, status: int, message: str, challenge: bool = False) -> None:
    """Answer `status` with the API's error body (before any route has run)."""
    body = json.dumps({"detail": message, "errors": []}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    if challenge:
        headers.append((b"www-authenticate", b"Bearer"))
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
