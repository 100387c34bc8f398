# A three-robot attack (issue 13): the defender with the ball commits two attackers, a
# role set receivers[2]; each member takes one of the two free positions, and once both
# are there the kicker passes to whichever is open. The attack succeeds as soon as any
# receiver holds the ball, and fails only when every receiver lost it. The pass software
# is pass_beyond.rb's (softPass, receive); docs/results/attack3 compares the two.

vocabulary attack extends soccer {
  heuristic free_position: point "the receive position this member of the set takes (by member order)"
  heuristic open_receiver: point "the believed position of the receiver whose lane is furthest from an opponent"
}

use attack

behaviour attack3 {
  doc "Three-robot attack: two receivers take the free positions, the kicker passes to the open one"
  roles kicker, receivers[2]
  initiator kicker

  params {
    contact.repeat = 0.4s
    contact.timeout = 1.5s
    repeat.max = 5
    request.timeout = 1.2s
    setup.minTimeDiff = 0.4s
  }

  setup {
    request when player_role == defender and has_ball and on_own_half
    accept when kicker.state == request and player_role == attacker and not on_own_half
  }

  loop {
    positioning after accept
    preparing after positioning
    intercept after preparing
  }

  switch {
    positioning when me == kicker and all receivers.state == accept
    # a barrier over the set: every receiver is at its position
    preparing from positioning when all receivers.succeeded(goTo)
    intercept when me == kicker and behaviour == softPass and ball_kicked
    # whichever receiver gets the ball ends the attack; it fails only if all lost it
    done from intercept priority 1 when any receivers.succeeded(receive)
    failed from intercept when all receivers.failed(receive)
    failed from positioning, preparing priority 1 when failed and not ball_kicked
  }

  tiebreak done

  table {
    states:    positioning,         preparing,               intercept
    kicker:    standBy,             softPass(open_receiver), standBy
    receivers: goTo(free_position), standBy,                 receive
  }
}
