"""The live view's HTTP server: the page, its assets, a server-sent event stream and a
control endpoint, with the standard library's ``http.server``.

Who may do what:

* it listens on 127.0.0.1 unless told otherwise (``--live-host``);
* every request must name this server in its ``Host`` header (127.0.0.1, localhost,
  [::1] or the host it was told, with its port): a page of another site that got the
  browser to resolve its name to 127.0.0.1 is refused (DNS rebinding);
* the page and the stream need the run's token (a fresh random one per run, in the URL
  relbeh prints);
* a control request must be a ``POST`` of JSON with the token in ``X-Relbeh-Token`` and,
  when the browser sends an ``Origin``, this server's own: another origin's page can
  neither read the token nor send the header without a preflight this server never
  grants.

The page is served with a Content-Security-Policy that allows only its own scripts,
styles and stream; names reach it as JSON and are shown with ``textContent``.
"""

from __future__ import annotations

import contextlib
import json
import secrets
import threading
import time
from collections.abc import Iterator
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any
from urllib.parse import parse_qs, urlsplit

import orjson

from relbeh_cli.live.session import FPS, LiveSession
from relbeh_cli.render.html import asset, fill, script_json

ASSETS = {
    "field.js": "text/javascript; charset=utf-8",
    "live.js": "text/javascript; charset=utf-8",
    "live.css": "text/css; charset=utf-8",
}
CSP = (
    "default-src 'none'; script-src 'self'; style-src 'self'; connect-src 'self'; "
    "img-src 'none'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
)
MAX_BODY = 4096


class LiveServer(ThreadingHTTPServer):
    """A threading HTTP server bound to one :class:`LiveSession` and its token."""

    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, session: LiveSession, host: str, port: int) -> None:
        super().__init__((host, port), _Handler)
        self.session = session
        self.token = secrets.token_urlsafe(24)
        self.bound_host = host
        self.port = self.server_address[1]
        names = {"127.0.0.1", "localhost", "[::1]"}
        if host not in ("0.0.0.0", "::", ""):
            names.add(f"[{host}]" if ":" in host else host)
        self.hosts = {f"{n}:{self.port}" for n in names}
        self.any_host = host in ("0.0.0.0", "::", "")

    @property
    def url(self) -> str:
        shown = "127.0.0.1" if self.any_host else self.bound_host
        if ":" in shown:
            shown = f"[{shown}]"
        return f"http://{shown}:{self.port}/?token={self.token}"


class _Handler(BaseHTTPRequestHandler):
    server: LiveServer
    protocol_version = "HTTP/1.1"
    #: seconds a connection may block on one read or write (a kept-alive connection
    #: with no next request, an event stream whose reader stopped reading) before its
    #: thread gives up on it
    timeout = 20

    def log_message(self, format: str, *args: Any) -> None:  # quiet: the run prints
        pass

    # ------------------------------------------------------------------ checks

    def _host_ok(self) -> bool:
        host = self.headers.get("Host", "")
        return host in self.server.hosts or (self.server.any_host and bool(host))

    def _token_ok(self, given: str | None) -> bool:
        return given is not None and secrets.compare_digest(given, self.server.token)

    def _refuse(self, status: HTTPStatus, why: str) -> None:
        body = json.dumps({"ok": False, "error": why}).encode("utf-8")
        self.send_response(status)
        self._common_headers("application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def _common_headers(self, ctype: str) -> None:
        self.send_header("Content-Type", ctype)
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Referrer-Policy", "no-referrer")
        self.send_header("Cross-Origin-Resource-Policy", "same-origin")

    def _send(self, ctype: str, body: bytes, csp: bool = False) -> None:
        self.send_response(HTTPStatus.OK)
        self._common_headers(ctype)
        if csp:
            self.send_header("Content-Security-Policy", CSP)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    # ------------------------------------------------------------------ routes

    def do_GET(self) -> None:
        if not self._host_ok():
            return self._refuse(HTTPStatus.FORBIDDEN, "unknown Host")
        url = urlsplit(self.path)
        token = parse_qs(url.query).get("token", [None])[0]
        if url.path.startswith("/assets/"):
            name = url.path[len("/assets/") :]
            if name not in ASSETS:
                return self._refuse(HTTPStatus.NOT_FOUND, "no such asset")
            return self._send(ASSETS[name], asset(name).encode("utf-8"))
        if url.path not in ("/", "/events", "/status"):
            return self._refuse(HTTPStatus.NOT_FOUND, "no such page")
        if not self._token_ok(token):
            return self._refuse(HTTPStatus.FORBIDDEN, "open the URL relbeh printed (token)")
        session = self.server.session
        if url.path == "/status":
            return self._send("application/json", _dumps(session.status()))
        if url.path == "/events":
            return self._stream(session)
        data = {"token": self.server.token, "meta": session.meta}
        page = fill(asset("live.html"), {"DATA": script_json(data)})
        return self._send("text/html; charset=utf-8", page.encode("utf-8"), csp=True)

    def do_POST(self) -> None:
        if not self._host_ok():
            return self._refuse(HTTPStatus.FORBIDDEN, "unknown Host")
        if urlsplit(self.path).path != "/control":
            return self._refuse(HTTPStatus.NOT_FOUND, "no such endpoint")
        origin = self.headers.get("Origin")
        if origin is not None and origin != f"http://{self.headers.get('Host', '')}":
            return self._refuse(HTTPStatus.FORBIDDEN, "control from another origin")
        if not self._token_ok(self.headers.get("X-Relbeh-Token")):
            return self._refuse(HTTPStatus.FORBIDDEN, "missing or wrong X-Relbeh-Token")
        if self.headers.get_content_type() != "application/json":
            return self._refuse(HTTPStatus.UNSUPPORTED_MEDIA_TYPE, "send JSON")
        try:
            length = int(self.headers.get("Content-Length", "0"))
        except ValueError:
            length = -1
        if not 0 < length <= MAX_BODY:
            return self._refuse(HTTPStatus.BAD_REQUEST, f"a body of 1 to {MAX_BODY} bytes")
        try:
            body = json.loads(self.rfile.read(length))
        except (json.JSONDecodeError, UnicodeDecodeError):
            return self._refuse(HTTPStatus.BAD_REQUEST, "not JSON")
        if not isinstance(body, dict) or not isinstance(body.get("action"), str):
            return self._refuse(HTTPStatus.BAD_REQUEST, 'send {"action": ..., "value": ...}')
        problem = self.server.session.control(body["action"], body.get("value"))
        if problem is not None:
            return self._refuse(HTTPStatus.BAD_REQUEST, problem)
        out = {"ok": True, "status": self.server.session.status()}
        return self._send("application/json", _dumps(out))

    def do_OPTIONS(self) -> None:  # a CORS preflight: never granted
        self._refuse(HTTPStatus.FORBIDDEN, "no cross-origin requests")

    def _stream(self, session: LiveSession) -> None:
        self.send_response(HTTPStatus.OK)
        self._common_headers("text/event-stream")
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        cursor = (-1, 0, 0, 0)
        period = 1.0 / FPS
        due = time.monotonic()
        try:
            while not session.closing:
                update, cursor = session.updates_since(cursor, 10.0)
                if update is None:
                    self.wfile.write(b": keepalive\n\n")
                else:
                    self.wfile.write(b"data: " + _dumps(update) + b"\n\n")
                self.wfile.flush()
                # at most FPS updates a second, on a steady beat (not drifting late)
                now = time.monotonic()
                due = max(due + period, now - period)
                if due > now:
                    time.sleep(due - now)
        except (BrokenPipeError, ConnectionResetError, OSError):
            return  # the page went away


def _dumps(data: Any) -> bytes:
    """JSON of ``data`` (a NaN or an infinity as null). orjson: the server's threads
    hold the GIL, which the simulation's thread then waits for, a tenth as long as
    with the json module (1.4 against 16 us for an update of eight robots)."""
    try:
        return orjson.dumps(data)
    except TypeError:  # a foreign type, keys that are not strings
        from relbeh_cli.mcaplog.writer import finite

        return orjson.dumps(finite(data))  # (its keys are strings)


#: seconds the serving thread waits for a connection before it looks whether to stop
POLL = 0.5
#: seconds the process waits for the serving thread when it stops (Ctrl-C, the end)
SHUTDOWN = 2.0


@contextlib.contextmanager
def serving(session: LiveSession, host: str, port: int) -> Iterator[LiveServer]:
    """Serve ``session`` in a background thread while the block runs.

    Leaving the block never waits long: the session is closed (every stream ends at
    its next update), the serving thread is asked to stop and waited for at most
    :data:`SHUTDOWN` s, and the listening socket is closed. The connections' threads
    are daemons that no one waits for, and each gives up on a client that neither
    sends nor reads for :attr:`_Handler.timeout` s. (``serve_forever`` with
    ``shutdown()`` would wait for the serving thread without a bound.)"""
    server = LiveServer(session, host, port)
    server.timeout = POLL
    stop = threading.Event()

    def serve() -> None:
        with contextlib.suppress(OSError, ValueError):  # the socket closed under it
            while not stop.is_set():
                server.handle_request()

    thread = threading.Thread(target=serve, name="relbeh-live", daemon=True)
    thread.start()
    try:
        yield server
    finally:
        session.close()
        stop.set()
        thread.join(SHUTDOWN)
        server.server_close()
