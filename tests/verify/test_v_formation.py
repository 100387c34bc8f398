"""Formation with three robots and a lost radio message, and the phantom property with a
crash (docs/protocol.md step 3.2, "an accept that lapses"; docs/verification.md).

Before the rule, an acceptor that lost contact while still in ``accept`` failed and sent
``failed`` once. With three robots that is reachable without any fault beyond the loss
budget: the initiator's request expires while one acceptor has accepted, the other
accepts in that tick, and the first one's single ``failed`` is lost, so ``inform`` was
violated in 22 ticks at L = 1 (trio_tiebreak.rb, attack3.rb).
"""

from __future__ import annotations

import pytest
from v_helpers import BUGS, HERE, ROOT, commitment_of

from relbeh_dsl.verify import CheckOptions, check_commitment
from relbeh_dsl.verify.team import TeamModel

TRIO_TIEBREAK = HERE / "trio" / "trio_tiebreak.rb"
TRIO_PHANTOM = HERE / "trio" / "trio_phantom.rb"
CARRY = ROOT / "behaviours" / "carry.rb"
ATTACK3 = ROOT / "behaviours" / "attack3.rb"


def _verdicts(path, opts) -> dict[str, str]:
    res = check_commitment(commitment_of(path), opts, str(path))
    assert res.complete
    return {p.name: p.status for p in res.properties}


@pytest.mark.slow  # ~8 s quiet: the three-role formation gap needs a lost message
def test_the_trio_with_a_tiebreak_is_proved_at_loss_1():
    v = _verdicts(TRIO_TIEBREAK, CheckOptions(loss=1))
    assert set(v.values()) == {"proved"}, v


@pytest.mark.slow  # ~40 s quiet (1.29 M states): the shipped three-robot attack
def test_attack3_is_proved_at_loss_1():
    v = _verdicts(ATTACK3, CheckOptions(loss=1))
    assert set(v.values()) == {"proved"}, v


@pytest.mark.slow  # ~5 s quiet
def test_carry_with_a_crash_has_no_phantom():
    """A crashed robot runs nothing: frozen in a Loop state beside a partner whose
    accept lapsed is not a phantom commitment (the report before the fix)."""
    v = _verdicts(CARRY, CheckOptions(loss=1, crash=True))
    assert set(v.values()) == {"proved"}, v


def test_seeded_phantoms_are_still_caught_with_a_crash():
    for path, opts, length in (
        (BUGS["phantom"], CheckOptions(loss=1), 3),
        (BUGS["phantom"], CheckOptions(loss=1, crash=True), 3),
        (TRIO_PHANTOM, CheckOptions(loss=0), 14),
        (TRIO_PHANTOM, CheckOptions(loss=0, crash=True), 7),
    ):
        p = check_commitment(commitment_of(path), opts, str(path)).prop("phantom")
        assert (p.status, p.length) == ("violated", length), (path.name, opts)


def test_phantom_asks_whether_the_commitment_formed_and_skips_the_crashed():
    m = TeamModel(commitment_of(TRIO_TIEBREAK), CheckOptions(loss=0))
    go = m.index["go"]
    work = m.idle_loc(1)._replace(st=go, role=1)
    lapsed = m.left_loc(m.Q_NONE, 2)
    committed = m.idle_loc(0)._replace(st=go, role=0, bind=(0, 1, 2))
    requesting = m.idle_loc(0)._replace(st=m.REQ, role=0, bind=(0, 1, -1))
    expired = m.left_loc(m.Q_NONE, 0)
    # the initiator committed: an acceptor whose accept lapsed makes no phantom
    assert m.phantom((committed, work, lapsed)) == 0
    # the initiator never committed: a robot at work is a phantom, unless it crashed
    for init in (requesting, expired, m.idle_loc(0)):
        assert m.phantom((init, work, lapsed)) == 2
        assert m.phantom((init, work, lapsed), crashed=2) == 0


def test_a_lapsed_accept_is_reachable_and_silent():
    """Some run of the trio at L = 1 has an acceptor leave with no outcome by lost
    contact, sending nothing: the rule is exercised, not just declared."""
    from relbeh_dsl.verify.model import F_LOST, F_SEND

    m = TeamModel(commitment_of(TRIO_TIEBREAK), CheckOptions(loss=1))
    acc = m.idle_loc(1)._replace(
        st=m.ACC,
        role=1,
        kn=(m.REQ, m.NONE, m.NONE),
        hd=(m.timers.timeout + 1, 0, 0),
        bind=(0, 1, -1),
        order=(0,),
    )
    ((loc, sent, _to, flags, _rx),) = m.robot_options(1, acc, ((), (), ()))
    assert loc.st == m.Q_NONE and sent == -1
    assert flags & F_LOST and not flags & F_SEND
    # heard the initiator committed (in accept): fail, and say so
    told = acc._replace(kn=(m.ACC, m.NONE, m.NONE))
    ((loc, sent, _to, flags, _rx),) = m.robot_options(1, told, ((), (), ()))
    assert loc.st == m.Q_FAILED and sent >= 0 and flags & F_SEND
