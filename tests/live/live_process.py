"""Start ``relbeh run --live`` as a real process and find its URL (for the live tests)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


class Live:
    """A running ``relbeh run SCENARIO --live --port 0``; stop it with :meth:`stop`."""

    def __init__(self, scenario: str | Path, *args: str) -> None:
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "relbeh_cli",
                "run",
                str(scenario),
                "--live",
                "--port",
                "0",
                *args,
            ],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        deadline = time.monotonic() + 120
        self.err_lines: list[str] = []
        while True:
            line = self.proc.stderr.readline()
            if not line or time.monotonic() > deadline:
                self.stop()
                raise AssertionError("no live URL printed: " + "".join(self.err_lines))
            self.err_lines.append(line)
            m = re.search(r"(http://\S+)/\?token=(\S+)", line)
            if m:
                self.base, self.token = m.group(1), m.group(2)
                self.url = f"{self.base}/?token={self.token}"
                return

    def request(
        self, path: str, body: dict | None = None, headers: dict | None = None
    ) -> tuple[int, dict]:
        data = None if body is None else json.dumps(body).encode("utf-8")
        h = {"Content-Type": "application/json", **(headers or {})} if body is not None else {}
        h.update(headers or {})
        req = urllib.request.Request(self.base + path, data=data, headers=h)
        try:
            with urllib.request.urlopen(req, timeout=30) as r:
                return r.status, json.loads(r.read())
        except urllib.error.HTTPError as e:
            return e.code, json.loads(e.read() or b"{}")

    def control(self, action: str, value=None) -> tuple[int, dict]:
        return self.request(
            "/control", {"action": action, "value": value}, {"X-Relbeh-Token": self.token}
        )

    def status(self) -> dict:
        code, body = self.request(f"/status?token={self.token}")
        assert code == 200, body
        return body

    def wait(self, what, timeout: float = 120) -> dict:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            s = self.status()
            if what(s):
                return s
            time.sleep(0.1)
        raise AssertionError(f"timed out; last status {s}")

    def stop(self, signal_: str = "TERM", timeout: float = 60) -> tuple[int, str, str]:
        if self.proc.poll() is None:
            self.proc.send_signal(getattr(__import__("signal"), f"SIG{signal_}"))
        try:
            out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
        return self.proc.returncode, out, "".join(self.err_lines) + err
