"""Issue 10's hostile names, in the live view: robot ids and a scenario name made of
markup are shown as text, and no script of theirs runs (real chromium)."""

from __future__ import annotations

import json

from live_process import ROOT, Live

IMG = "<img src=x onerror=window.__pwned=1>"
SCRIPT = "</script><script>window.__pwned=2</script>"


def test_live_page_shows_hostile_names_as_text(tmp_path, page):
    name = "__DATA__ <b>" + IMG
    rb = [(ROOT / "behaviours" / f).as_posix() for f in ("pass.rb", "soccer_policies.rb")]
    scenario = tmp_path / "hostile.toml"
    scenario.write_text(
        f"""
name = {json.dumps(name)}
behaviours = {json.dumps(rb)}
duration = 2.0

[ball]
held_by = {json.dumps(IMG)}

[[robots]]
id = {json.dumps(IMG)}
team = "blue"
player_role = "defender"
pose = [-1.5, 0.6, "0deg"]

[[robots]]
id = {json.dumps(SCRIPT)}
team = "blue"
player_role = "attacker"
pose = [2.0, -0.8, "180deg"]
""",
        encoding="utf-8",
    )
    live = Live(scenario)
    try:
        page.goto(live.url)
        page.wait_for_function("() => document.querySelectorAll('#tab tbody tr').length == 2")
        live.control("speed", 0)
        page.click("#play")
        page.locator("#status").filter(has_text="ended").wait_for(timeout=60_000)
        assert page.evaluate("window.__pwned") is None
        assert page.evaluate("document.querySelectorAll('img, b').length") == 0
        assert page.evaluate("document.scripts.length") == 3
        assert page.title() == f"relbeh live: {name} (seed 0)"
        cells = page.eval_on_selector_all(
            "#tab tbody tr", "rs => rs.map(r => r.cells[0].textContent)"
        )
        assert cells == [IMG, SCRIPT]
        assert page.errors == []
    finally:
        live.stop()
