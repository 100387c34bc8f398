"""Issue 10: the HTML replay must not run a script a user file smuggles in.

Robot ids, the scenario name and the IR's role names are the user's strings that the
replay shows. Each hostile case is run through the real CLI (``relbeh run --replay``)
and the page is opened in a real browser (chromium): no injected element or handler
may exist or run, every name must read back as the literal text, and a scenario named
like a template placeholder must stay a name.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from relbeh_cli.render.html import fill, script_json
from relbeh_dsl.compiler import compile_file

ROOT = Path(__file__).resolve().parents[2]

IMG = "<img src=x onerror=window.__pwned=(window.__pwned||0)+1>"
SCRIPT = "</script><script>window.__pwned=(window.__pwned||0)+1</script>"
SVG = "<svg onload=window.__pwned=1>&amp;'\""


def _hostile_module(tmp_path: Path, role: str) -> Path:
    """behaviours/pass.rb compiled to IR JSON, its role ``kicker`` renamed to ``role``."""
    compiled = compile_file(ROOT / "behaviours" / "pass.rb")
    assert compiled.ok, compiled.diagnostics
    ir = compiled.module.model_dump_json().replace('"kicker"', json.dumps(role))
    assert json.dumps(role) in ir
    out = tmp_path / "pass.json"
    out.write_text(ir, encoding="utf-8")
    return out


def _scenario(tmp_path: Path, name: str, kicker: str, receiver: str, role: str) -> Path:
    module = _hostile_module(tmp_path, role)
    policies = (ROOT / "behaviours" / "soccer_policies.rb").as_posix()
    text = f"""
name = {json.dumps(name)}
behaviours = [{json.dumps(module.as_posix())}, {json.dumps(policies)}]
duration = 3.0
seed = 1
decision_rate = 10.0

[ball]
held_by = {json.dumps(kicker)}

[[robots]]
id = {json.dumps(kicker)}
team = "blue"
player_role = "defender"
pose = [-1.5, 0.6, "0deg"]
home = [-2.5, 0.0]

[[robots]]
id = {json.dumps(receiver)}
team = "blue"
player_role = "attacker"
pose = [2.0, -0.8, "180deg"]
home = [2.5, 0.0]
"""
    p = tmp_path / "hostile.toml"
    p.write_text(text, encoding="utf-8")
    return p


def _replay(tmp_path: Path, scenario: Path) -> Path:
    page = tmp_path / "replay.html"
    done = subprocess.run(
        [sys.executable, "-m", "relbeh_cli", "run", str(scenario), "--replay", str(page)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    return page


CASES = {
    "img-in-ids": ("<b>pass</b> " + IMG, IMG, SCRIPT, SVG),
    "placeholder-name": ("__DATA__ __SCRIPT__ __TITLE__", "kick&er", "recv>er", "__HASH__"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_replay_page_shows_hostile_names_as_text(tmp_path, page, case):
    name, kicker, receiver, role = CASES[case]
    html_file = _replay(tmp_path, _scenario(tmp_path, name, kicker, receiver, role))
    page.goto(html_file.as_uri())
    page.wait_for_selector("#tab tbody tr")
    # scrub to the end: the kicker has taken its role by then, so the role column shows it
    page.eval_on_selector("#t", "s => { s.value = s.max; s.dispatchEvent(new Event('input')); }")
    assert page.evaluate("window.__pwned") is None
    assert page.errors == []
    # no element the names could have smuggled in, and exactly the page's own scripts
    assert page.evaluate("document.querySelectorAll('img, svg, b').length") == 0
    assert page.evaluate("document.scripts.length") == 2
    assert page.title() == f"relbeh replay: {name} (seed 1)"
    assert page.text_content("#heading") == f"{name} (seed 1)"
    cells = page.eval_on_selector_all(
        "#tab tbody tr", "rows => rows.map(r => [...r.cells].map(c => c.textContent))"
    )
    assert [c[0] for c in cells] == [kicker, receiver]
    assert cells[0][2] == role  # the IR's role name, as the kicker's role


def test_script_json_has_no_markup_characters():
    blob = script_json({"id": "</script><!--&\u2028", "n": [1, 2.5]})
    assert not set(blob) & set("<>&\u2028")
    assert json.loads(blob) == {"id": "</script><!--&\u2028", "n": [1, 2.5]}
    with pytest.raises(ValueError):
        script_json({"x": float("nan")})


def test_placeholders_are_filled_in_one_pass():
    page = fill("<t>__TITLE__</t>__DATA__", {"TITLE": "__DATA__", "DATA": "{}"})
    assert page == "<t>__DATA__</t>{}"
