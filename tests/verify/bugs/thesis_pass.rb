# The thesis' simple pass exactly as first shipped (Tables 6.1, 6.2): a conflict between
# the intercept and failed rules, and a done/failed split with no loss.
#
# The simple pass (thesis §6.2.1): a defender with the ball on its own half passes to
# an attacker on the other half. States: Fig 6.1. Setup and switch conditions:
# Table 6.2. Lookup table: Table 6.1. Communication parameters: Table 8.1.

behaviour thesis_pass {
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
    intercept when me == kicker and behaviour == aimAndPass and ball_kicked
    # Table 6.2: receiver, intercept behaviour done with success
    done from intercept when me == receiver and succeeded(intercept)
    # Table 6.2: any behaviour failure
    failed from * when failed
  }

  # Table 6.1
  table {
    states:   preparing,               intercept
    kicker:   aimAndPass(pass_target), standBy
    receiver: standBy,                 intercept
  }
}
