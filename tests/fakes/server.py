"""The scriptable HTTP server the three fake APIs share.

A test queues behaviours (``server.script(Answer("..."), Fail(500), ...)``); each request takes
the next one, and every request (path, headers, JSON body) is kept in ``server.requests`` for the
test to check what was sent. The server binds 127.0.0.1 on an ephemeral port; a request that finds
the queue empty gets HTTP 500 with "no scripted behaviour left", so a test that under-scripts fails
loudly rather than hanging.
"""

from __future__ import annotations

import json
import threading
from collections import deque
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any


@dataclass(frozen=True)
class Answer:
    """A normal reply (``thought``: a reasoning part the provider sends before the answer, if any)."""

    text: str
    tokens_in: int = 123
    tokens_out: int = 45
    thought: str | None = None


@dataclass(frozen=True)
class Fail:
    """An HTTP error with the provider's error body (``retry_after``: seconds, sent as the provider does)."""

    status: int
    retry_after: float | None = None
    message: str = "fake failure"


@dataclass(frozen=True)
class Stall:
    """Wait ``seconds`` before answering (longer than the client's time-out)."""

    seconds: float


@dataclass(frozen=True)
class Refuse:
    """A refusal, in one of the provider's ways of refusing (``variant``; see each fake)."""

    text: str = "I can't help with that."
    variant: str = "refusal"


@dataclass(frozen=True)
class Truncate:
    """A reply cut at the output-token limit."""

    text: str


@dataclass(frozen=True)
class Empty:
    """A reply with no text."""


Behaviour = Answer | Fail | Stall | Refuse | Truncate | Empty
# A conversation read back from a request body: (role, parts), roles as system/user/assistant,
# a part a text or a (mime, image bytes) pair.
Turn = tuple[str, list[str | tuple[str, bytes]]]


@dataclass(frozen=True)
class RecordedRequest:
    """One request as received: ``headers`` with lower-case names, ``body`` parsed from JSON."""

    method: str
    path: str
    headers: dict[str, str]
    body: dict[str, Any] = field(default_factory=dict)


class FakeAPIServer:
    """Base of the fake APIs: subclasses say which paths they serve and how each behaviour looks."""

    def __init__(self) -> None:
        self.requests: list[RecordedRequest] = []
        self._queue: deque[Behaviour] = deque()
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self._server = ThreadingHTTPServer(("127.0.0.1", 0), _handler_for(self))
        self._server.daemon_threads = True
        self._thread = threading.Thread(target=self._server.serve_forever, args=(0.02,), daemon=True)

    @property
    def url(self) -> str:
        """``http://127.0.0.1:PORT`` (no trailing slash)."""
        host, port = self._server.server_address[:2]
        return f"http://{host}:{port}"

    def script(self, *behaviours: Behaviour) -> None:
        """Queue behaviours for the next requests, in order."""
        with self._lock:
            self._queue.extend(behaviours)

    def __enter__(self) -> FakeAPIServer:
        self._thread.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self._stopping.set()
        self._server.shutdown()
        self._server.server_close()

    # What subclasses provide.

    def model_of(self, path: str) -> str | None:
        """The model a request path asks for, or None if this API has no such path."""
        raise NotImplementedError

    def render(
        self, behaviour: Behaviour, model: str, request: RecordedRequest
    ) -> tuple[int, dict[str, str], Any]:
        """(status, extra headers, JSON body) of a behaviour in this API's format."""
        raise NotImplementedError

    def error_body(self, status: int, message: str, retry_after: float | None) -> Any:
        """This API's JSON error body."""
        raise NotImplementedError

    @staticmethod
    def conversation(body: dict[str, Any]) -> list[Turn]:
        """The conversation a request body carries, read strictly by this API's rules (an
        AssertionError for anything the real API would not take)."""
        raise NotImplementedError

    # The request loop.

    def _respond(self, request: RecordedRequest) -> tuple[int, dict[str, str], Any]:
        with self._lock:
            self.requests.append(request)
        model = self.model_of(request.path)
        if model is None:
            return 404, {}, self.error_body(404, f"fake server: no route {request.path}", None)
        with self._lock:
            behaviour = self._queue.popleft() if self._queue else None
        if behaviour is None:
            return 500, {}, self.error_body(500, "fake server: no scripted behaviour left", None)
        if isinstance(behaviour, Stall):
            self._stopping.wait(behaviour.seconds)
            behaviour = Answer("too late")
        return self.render(behaviour, model, request)


def _handler_for(fake: FakeAPIServer) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"
        disable_nagle_algorithm = True  # headers and body go out in two writes: no 40 ms delayed-ACK stall

        def do_POST(self) -> None:  # noqa: N802 - http.server's name
            length = int(self.headers.get("Content-Length") or 0)
            raw = self.rfile.read(length) if length else b""
            body = json.loads(raw) if raw else {}
            headers = {name.lower(): value for name, value in self.headers.items()}
            status, extra, document = fake._respond(RecordedRequest("POST", self.path, headers, body))
            data = json.dumps(document).encode()
            try:
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                for name, value in extra.items():
                    self.send_header(name, value)
                self.end_headers()
                self.wfile.write(data)
            except (BrokenPipeError, ConnectionResetError):
                pass  # the client timed out and left

        def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - http.server's signature
            return

    return Handler
