"""``relbeh run --live``: the page in a real browser (chromium), and who may control it.

The run is pass_dropout (seed 1), which loses its first messages at t = 1.0 s: the
breakpoint on a lost message must stop it there, a step must advance exactly one tick,
and the page must read back what the server says."""

from __future__ import annotations

import re

import pytest
from live_process import ROOT, Live

SCENARIO = ROOT / "scenarios" / "pass_dropout.toml"


@pytest.fixture
def live():
    proc = Live(SCENARIO)
    yield proc
    proc.stop()


def _ticks(page) -> int:
    return int(re.search(r"(\d+) ticks", page.text_content("#clock")).group(1))


def test_pause_step_breakpoint_and_the_end_in_the_browser(live, page):
    page.goto(live.url)
    status = page.locator("#status")
    status.filter(has_text="paused").wait_for()
    assert page.title() == "relbeh live: pass_dropout (seed 1)"
    page.wait_for_function("() => document.querySelectorAll('#tab tbody tr').length == 2")
    rows = page.eval_on_selector_all(
        "#tab tbody tr", "rs => rs.map(r => [...r.cells].map(c => c.textContent))"
    )
    assert [r[0] for r in rows] == ["defender", "attacker"] and len(rows[0]) == 9
    # step: exactly one tick, and still paused
    before = _ticks(page)
    page.click("#step")
    page.locator("#clock").filter(has_text=f" {before + 1} ticks").wait_for()
    assert live.status()["ticks"] == before + 1 and live.status()["paused"]
    # a breakpoint on a lost message, then play: it stops where the first loss is
    page.check("#bp-lost")
    page.wait_for_function("() => document.querySelector('#bp-lost').checked")
    live.wait(lambda s: s["breakpoints"] == ["lost"])
    page.click("#play")
    status.filter(has_text="break: lost message").wait_for(timeout=60_000)
    s = live.status()
    assert s["paused"] and s["t"] == pytest.approx(1.0)
    assert page.text_content("#clock").startswith("t = 1.00 s")
    log = page.eval_on_selector_all("#log li", "ls => ls.map(l => [l.className, l.textContent])")
    assert ["lost", "1.00 s  lost message: defender lost 1"] in log
    lost = [
        int(r[7])
        for r in page.eval_on_selector_all(
            "#tab tbody tr", "rs => rs.map(r => [...r.cells].map(c => c.textContent))"
        )
    ]
    assert sum(lost) >= 1
    # play in real time, then the same button pauses the running run
    page.uncheck("#bp-lost")
    live.wait(lambda s: s["breakpoints"] == [])
    page.select_option("#speed", "1")
    live.wait(lambda s: s["speed"] == 1.0)
    page.click("#play")
    status.filter(has_text="running").wait_for()
    page.locator("#play").filter(has_text="pause").click()
    status.filter(has_text="paused: paused").wait_for()
    paused = live.status()
    assert paused["paused"] and paused["reason"] == "paused" and not paused["ended"]
    # paused means no tick goes by (but the one running when the pause came)
    page.wait_for_timeout(300)
    ticks = live.status()["ticks"]
    assert ticks <= paused["ticks"] + 1
    page.wait_for_timeout(300)
    assert live.status()["ticks"] == ticks
    # no breakpoints, as fast as possible: the run ends and the page says so
    page.select_option("#speed", "0")
    live.wait(lambda s: s["speed"] == 0)
    page.click("#play")
    status.filter(has_text="ended").wait_for(timeout=60_000)
    assert "commitment pass [defender#1]: failed" in page.text_content("#summary")
    assert page.evaluate("window.relbehLive.draws") > 2
    assert page.errors == []
    code, out, err = live.stop()
    assert code == 0, err
    assert "stopped by commitment_end" in out


def test_control_needs_the_token_the_host_and_the_origin(live):
    tok = {"X-Relbeh-Token": live.token}
    assert live.url.startswith("http://127.0.0.1:")
    # the page and the stream need the token
    assert live.request("/")[0] == 403
    assert live.request("/status?token=wrong")[0] == 403
    assert live.request("/events")[0] == 403
    # a page of another site: wrong Host (DNS rebinding), or another Origin
    assert live.request(f"/status?token={live.token}", headers={"Host": "evil.example"})[0] == 403
    code, body = live.request(
        "/control", {"action": "play"}, {**tok, "Origin": "http://evil.example"}
    )
    assert code == 403 and "origin" in body["error"]
    assert live.request("/control", {"action": "play"})[0] == 403  # no token
    assert live.request("/control", {"action": "play"}, {"X-Relbeh-Token": "x"})[0] == 403
    assert (
        live.request("/control", {"action": "play"}, {**tok, "Content-Type": "text/plain"})[0]
        == 415
    )
    assert live.status()["paused"]  # none of those did anything
    for bad in (
        {"action": "fly"},
        {"action": "speed", "value": 3},
        {"action": "speed", "value": "1"},
        {"action": "breakpoints", "value": ["everything"]},
        {"value": 1},
    ):
        assert live.request("/control", bad, tok)[0] == 400, bad
    assert live.request("/assets/../cmd_run.py")[0] == 404
    # the page's own origin may
    origin = {"Origin": live.base}
    code, body = live.request("/control", {"action": "speed", "value": 0.5}, {**tok, **origin})
    assert code == 200 and body["status"]["speed"] == 0.5
    code, body = live.control("step")
    assert code == 200
    live.wait(lambda s: s["ticks"] == 2)
    code, _out, _err = live.stop("INT")
    assert code == 2  # interrupted mid-run: exit 2, like every interrupt (issue 10)
