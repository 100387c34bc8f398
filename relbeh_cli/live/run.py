"""``relbeh run --live``: start the server for a run and keep it up after the run."""

from __future__ import annotations

import contextlib
import signal
import sys
import time
from typing import Any

from relbeh_cli.live.server import serving
from relbeh_cli.live.session import LiveSession


def open_live(where: tuple[str, int], scenario: Any, seed: int, stack: contextlib.ExitStack):
    """Serve a live view of ``scenario`` on ``where`` = (host, port) until ``stack``
    closes; prints its URL on stderr. SIGTERM stops it as Ctrl-C does."""
    from relbeh_cli.render.html import field_meta
    from runtime.field.run import build_world, frame_of

    world = build_world(scenario, 0)
    meta = {**field_meta(world), "title": f"{scenario.name} (seed {seed})"}
    session = LiveSession(meta, frame_of)
    host, port = where
    try:
        server = stack.enter_context(serving(session, host, port))
    except OSError as exc:
        raise ValueError(f"--live: cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    previous = signal.getsignal(signal.SIGTERM)
    signal.signal(signal.SIGTERM, _interrupt)
    stack.callback(signal.signal, signal.SIGTERM, previous)
    sys.stderr.write(f"relbeh: live view at {server.url}\n")
    sys.stderr.write("relbeh: the run starts paused; press play in the page\n")
    sys.stderr.flush()
    return session


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def linger() -> None:
    """After the run: keep the page up until Ctrl-C (or SIGTERM), then return."""
    sys.stderr.write("relbeh: the run is over; the live view stays up until Ctrl-C\n")
    sys.stderr.flush()
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        return
