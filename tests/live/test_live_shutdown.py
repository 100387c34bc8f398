"""Ctrl-C of ``relbeh run --live`` stops the process promptly whatever the clients do: a
page's event stream that stopped reading, a kept-alive connection with no next request,
a connection that never sent one, and a CPU hog beside it (issue 15: once, under load,
a SIGINT was not followed by an exit within 60 s)."""

from __future__ import annotations

import socket
import subprocess
import sys
import time

from live_process import ROOT, Live

SCENARIO = ROOT / "scenarios" / "pass_dropout.toml"


def _connect(base: str) -> socket.socket:
    host, port = base.removeprefix("http://").rsplit(":", 1)
    return socket.create_connection((host, int(port)), timeout=10)


def test_sigint_mid_run_exits_promptly_with_stuck_clients_beside_a_cpu_hog():
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    live = Live(SCENARIO)
    clients: list[socket.socket] = []
    try:
        host = live.base.removeprefix("http://")
        # a stream whose reader takes the first bytes and then reads no more
        stream = _connect(live.base)
        stream.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        stream.sendall(f"GET /events?token={live.token} HTTP/1.1\r\nHost: {host}\r\n\r\n".encode())
        assert stream.recv(64).startswith(b"HTTP/1.1 200")
        # a kept-alive connection (HTTP/1.1, no "Connection: close") after one request
        kept = _connect(live.base)
        kept.sendall(f"GET /status?token={live.token} HTTP/1.1\r\nHost: {host}\r\n\r\n".encode())
        assert kept.recv(64).startswith(b"HTTP/1.1 200")
        # a connection that never sends a request
        idle = _connect(live.base)
        clients += [stream, kept, idle]
        # run in real time, so the stream has updates to send and its buffers fill
        assert live.control("play")[0] == 200
        live.wait(lambda s: s["t"] >= 1.5)
        assert not live.status()["ended"]
        t0 = time.monotonic()
        code, _out, err = live.stop("INT", timeout=30)
        took = time.monotonic() - t0
    finally:
        for c in clients:
            c.close()
        hog.kill()
        hog.wait()
    assert code == 2, err  # interrupted mid-run (a kill would be -9)
    assert "interrupted" in err
    assert took < 10, f"{took:.1f} s from SIGINT to exit"


def test_leaving_serving_is_bounded_even_with_the_serving_thread_stuck(monkeypatch):
    """The serving thread stuck in a request (here: forever, in verify_request) does not
    hold up the process: leaving ``serving`` waits for it at most SHUTDOWN s."""
    import threading

    from relbeh_cli.live import server as live_server
    from relbeh_cli.live.session import LiveSession

    never = threading.Event()
    entered = threading.Event()

    def stuck(self, request, client_address):
        entered.set()
        never.wait()
        return False

    monkeypatch.setattr(live_server.LiveServer, "verify_request", stuck)
    session = LiveSession({"robots": ["r1"]}, lambda rec, world: {})
    with live_server.serving(session, "127.0.0.1", 0) as srv:
        client = socket.create_connection(("127.0.0.1", srv.port), timeout=10)
        assert entered.wait(10)
        t0 = time.monotonic()
    took = time.monotonic() - t0
    client.close()
    never.set()
    assert session.closing
    assert took < live_server.SHUTDOWN + 1.0, f"{took:.1f} s"
