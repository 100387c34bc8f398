# The give-and-go (one-two, issue #13): a defender with the ball passes it out to an
# attacker, who passes it straight back. The two passes are not written again: each
# state of the attack runs the thesis' pass (pass.rb) as an inner commitment, with the
# roles bound the other way round the second time (docs/language.md, "Nested
# commitments"). The attack keeps its own contact and keep-alives while a pass runs,
# and a failed pass fails the attack.

import "pass.rb"

behaviour give_and_go {
  doc "One-two: a passes out to b, b passes back to a; both passes are inner pass commitments"
  roles a, b
  initiator a

  params {
    contact.repeat = 0.4s
    contact.timeout = 1.5s
    repeat.max = 5
    request.timeout = 1.2s
    setup.minTimeDiff = 0.4s
  }

  setup {
    request when player_role == defender and has_ball and on_own_half
    accept when a.state == request and player_role == attacker and not on_own_half
  }

  loop {
    out after accept
    back after out
  }

  switch {
    out when me == a and b.state == accept
    # the inner pass ended done for this robot: pass the ball back
    back from out when succeeded(pass)
    # the second pass ended done: the one-two is complete
    done from back when succeeded(pass)
    # a pass that failed (or never formed) fails the attack
    failed from out, back when failed
  }

  # the robots' passes may end differently for them (an inner lost contact under loss,
  # or a pass the outer left): then the attack failed for both
  tiebreak failed

  table {
    states: out,                                   back
    a:      commit pass(kicker = a, receiver = b), commit pass(kicker = b, receiver = a)
    b:      commit pass(kicker = a, receiver = b), commit pass(kicker = b, receiver = a)
  }
}
