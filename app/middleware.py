"""HEAD on the API's GET routes: answered as the GET would be (status and headers), without the body.

FastAPI routes a HEAD request only where a route names HEAD, and naming it on every GET route would add an
operation per route to the OpenAPI document; this middleware runs HEAD /api/... as GET and drops the body
instead (RFC 9110 9.3.2). Event streams are left out (run as a GET, a HEAD would wait for the stream to end):
their HEAD has its own route (app/api/routes/solves.py, head_solve_events).
"""

from __future__ import annotations

from starlette.types import ASGIApp, Message, Receive, Scope, Send


class HeadAsGetMiddleware:
    def __init__(self, app: ASGIApp, prefix: str = "/api/") -> None:
        self.app, self.prefix = app, prefix

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        path = scope.get("path", "")
        if (
            scope["type"] != "http"
            or scope["method"] != "HEAD"
            or not path.startswith(self.prefix)
            or path.endswith("/events")
        ):
            await self.app(scope, receive, send)
            return
        done = False

        async def send_headers_only(message: Message) -> None:
            nonlocal done
            if message["type"] == "http.response.start":
                await send(message)
            elif message["type"] == "http.response.body" and not done:
                if not message.get("more_body", False):
                    done = True
                    await send({"type": "http.response.body", "body": b"", "more_body": False})

        await self.app({**scope, "method": "GET"}, receive, send_headers_only)
