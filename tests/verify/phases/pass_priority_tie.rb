# Seeded bug: two overlapping rules of the same priority. The kick and a failure in one
# tick are still a conflict (completeness, RB601): a priority orders only different levels.
behaviour pass_priority_tie {
  doc "Simple pass between a defender (kicker) and an attacker (receiver), Tables 6.1/6.2"
  roles kicker, receiver
  initiator kicker

  params {
    contact.repeat = 0.4s
    contact.timeout = 1.5s
    repeat.max = 5
    request.timeout = 1.2s
    setup.minTimeDiff = 0.4s
  }

  setup {
    # Table 6.2, request: player role is defender, player has the ball, on own half
    request when player_role == defender and has_ball and on_own_half
    # Table 6.2, accept: pass.kicker.state is request, attacker, on the other half
    accept when kicker.state == request and player_role == attacker and not on_own_half
  }

  loop {
    preparing after accept
    intercept after preparing
  }

  switch {
    # Table 6.2: commitment role is kicker, pass.receiver.state is accept
    preparing when me == kicker and receiver.state == accept
    # Table 6.2: kicker, individual behaviour is aimAndPass, ball has been kicked
    intercept priority 1 when me == kicker and behaviour == aimAndPass and ball_kicked
    # Table 6.2: receiver, intercept behaviour done with success
    done from intercept when me == receiver and succeeded(intercept)
    # Table 6.2: any behaviour failure. Not in the thesis: split by source, and not
    # in the tick the ball was kicked -- `relbeh check` found `failed from *` and the
    # intercept rule holding at once (a conflict, so the kicker would not react)
    failed from preparing priority 1 when failed
    failed from intercept when failed
  }

  # Not in the thesis: `relbeh check` found the thesis' rules ending with the kicker in
  # failed and the receiver in done with no loss at all (both switch in one tick). When
  # the partners end in opposite states, done wins: done is only reached by the
  # receiver's successful interception, so the pass did happen.
  tiebreak done

  # Table 6.1
  table {
    states:   preparing,               intercept
    kicker:   aimAndPass(pass_target), standBy
    receiver: standBy,                 intercept
  }
}
