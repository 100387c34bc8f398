"""The radio a proof covers: stated in `relbeh check`'s output, and `relbeh run` warns
when a scenario's radio is outside every proof."""

from __future__ import annotations

import json

from test_v_cli import cli
from v_helpers import ROOT, SHIPPED

from relbeh_cli.cmd_run import _radio_outside_proofs, prepare
from relbeh_dsl.proof_radio import covered, outside
from relbeh_dsl.verify import CheckOptions


def test_the_covered_radio_follows_the_options():
    plain = covered(CheckOptions(loss=1))
    assert "1 decision tick" in plain and "<= 0.1s" in plain and "at most 1 lost" in plain
    wide = covered(CheckOptions(loss=None, dup=True, crash=True))
    assert "2 decision ticks" in wide and "any number lost" in wide and "crash" in wide


def test_outside_every_proof_beyond_two_decision_ticks():
    assert outside(0.2, 0.0, 0.6, 0.1) == ""  # the default latency: --dup covers it
    assert "0.8s" in outside(0.2, 0.3, 0.6, 0.1)  # the default reordering: nothing does
    assert "0.3s" in outside(0.3, 0.0, 0.0, 0.1)
    assert outside(0.3, 0.0, 0.0, 0.2) == ""  # at 5 Hz two ticks are 0.4 s


def test_check_states_the_radio_in_text_and_json(capsys):
    code, out, _ = cli(capsys, "check", str(SHIPPED["pass"]), "--loss", "0")
    assert code == 0 and "radio covered: each message is read 1 decision tick" in out
    _, out, _ = cli(
        capsys, "check", str(SHIPPED["pass"]), "--loss", "0", "--dup", "--output-format", "json"
    )
    (r,) = json.loads(out)["results"]
    assert "2 decision ticks" in r["radio"]


def test_run_warns_when_the_scenario_radio_is_outside_every_proof():
    sc, _, _ = prepare(ROOT / "scenarios" / "pass.toml", ("radio.reorder=0.3",))
    (w,) = _radio_outside_proofs(sc)
    assert "latency plus reorder delay up to 0.8s" in w
    sc, _, _ = prepare(ROOT / "scenarios" / "pass.toml")
    assert _radio_outside_proofs(sc) == []
