"""The API's HTTP protocol: uvicorn's, with a deadline on reading each request.

uvicorn closes an idle kept-alive connection after `--timeout-keep-alive`, but nothing bounds how long a client
may take to send a request's headers or body: slow-header and slow-body connections (and connections that send
nothing) were held open for good, each one a file descriptor and, for a body, a request task. This protocol gives
every request STS_REQUEST_READ_TIMEOUT_S from its first byte (or from the connection's opening) until its last:
headers still incomplete then are answered `408 Request Timeout` and closed; a body still incomplete is closed
(the route sees the client disconnect). What the route then takes to answer is not bounded here (event streams
run for minutes). `sts serve`, the compose file and the tests start uvicorn with `--http app.server:DeadlineProtocol`
(worker.serve.api_cmd).
"""

from __future__ import annotations

import asyncio
import logging
from typing import Any

from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

from app.config import get_settings

log = logging.getLogger("sts.api")
_408 = b"HTTP/1.1 408 Request Timeout\r\nconnection: close\r\ncontent-length: 0\r\n\r\n"


class DeadlineProtocol(HttpToolsProtocol):
    _deadline: asyncio.TimerHandle | None = None

    def connection_made(self, transport: Any) -> None:
        super().connection_made(transport)
        self._arm()

    def _arm(self) -> None:
        if self._deadline is None:
            self._deadline = self.loop.call_later(get_settings().request_read_timeout_s, self._timed_out)

    def _disarm(self) -> None:
        if self._deadline is not None:
            self._deadline.cancel()
            self._deadline = None

    def data_received(self, data: bytes) -> None:
        self._arm()  # the first bytes of a request on a kept-alive connection start its deadline
        super().data_received(data)

    def on_message_complete(self) -> None:
        self._disarm()
        super().on_message_complete()

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)

    def _timed_out(self) -> None:
        self._deadline = None
        if self.transport.is_closing():
            return
        waiting_for_headers = self.cycle is None or self.cycle.response_complete
        log.warning(
            "closed a connection from %s: the request's %s did not arrive within %g s",
            self.client[0] if self.client else "?",
            "headers" if waiting_for_headers else "body",
            get_settings().request_read_timeout_s,
        )
        if self.cycle is None:  # nothing was answered on this connection yet: say why it closes
            self.transport.write(_408)
        self.transport.close()
