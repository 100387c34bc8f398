"""The late joiner (issue 11): request.timeout runs from the instance's first request,
for the initiator and the acceptor alike, in the runtime and in the model.

Before, an acceptor measured it from the last keep-alive request's stamp while the
initiator gave up request.timeout after its first request, so a robot could join an
instance 0.8 s after its initiator had left (pass.rb, no loss). The ``late`` property
(RB611) finds exactly that run in a model that still measures from the stamp.
"""

from __future__ import annotations

import sys
from pathlib import Path

from v_helpers import SHIPPED, commitment_of

from relbeh_dsl.verify import CheckOptions, TeamModel, check_commitment
from relbeh_dsl.verify.explore import explore

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "runtime"))
from rt_fixtures import msg, unit_relational


class StampWindow(TeamModel):
    """The model as it was: an acceptor reads every request as the instance's first."""

    def msg(self, state, role, roles, ph=0, lat=0, since=-1):
        return super().msg(state, role, roles, ph, lat, 0 if since >= 0 else -1)


def test_the_late_property_catches_a_window_measured_from_the_stamp():
    c = commitment_of(SHIPPED["pass"])
    g = explore(StampWindow(c, CheckOptions(loss=0)))
    w = g.violations["late"]
    assert g.depth[w.parent] + 1 == 14  # the receiver joins at 1.3 s, the kicker left at 1.2 s


def test_shipped_pass_has_no_late_joiner():
    res = check_commitment(commitment_of(SHIPPED["pass"]), CheckOptions(loss=1))
    assert res.prop("late").status == "proved"


def test_a_late_joiner_is_reported_with_rb611():
    from relbeh_dsl.verify.properties import CODES

    assert CODES["late"] == "RB611"


def test_the_runtime_forgets_a_keep_alive_request_of_an_old_instance():
    """A keep-alive request sent 1.0 s into its instance is stale 0.3 s later
    (request.timeout 1.2 s from the first request), though its own stamp is fresh."""
    c = commitment_of(SHIPPED["pass"])
    rel, cc = unit_relational(c, "r", "attacker", {"self.on_own_half": False})
    keep_alive = msg(cc, "k#1", "k", "kicker", "request", ["k", None], 3, 1.0)._replace(opened=0.0)
    rel.receive(keep_alive, 1.1)
    assert rel.decide(1.3) is None and not rel.pending  # 1.3 s after the first request
    fresh = msg(cc, "k#2", "k", "kicker", "request", ["k", None], 4, 1.0)._replace(opened=0.9)
    rel.receive(fresh, 1.1)
    out = rel.decide(1.3)
    assert out is not None and out.state == "accept"


def test_the_initiator_stamps_every_request_with_the_instance_opening():
    c = commitment_of(SHIPPED["pass"])
    rel, _ = unit_relational(
        c,
        "k",
        "defender",
        {"ball.controlled": True, "self.on_own_half": True},
    )
    first = rel.decide(0.0)
    assert first is not None and first.state == "request" and first.opened == 0.0
    again = next(m for t in (0.1, 0.2, 0.3, 0.4) if (m := rel.decide(t)) is not None)
    assert again.state == "request" and again.stamp == 0.4 and again.opened == 0.0
