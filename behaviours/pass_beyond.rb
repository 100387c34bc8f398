# The simple pass (behaviours/pass.rb, thesis §6.2.1) with software beyond the thesis
# for the thesis' hardware (issue 16): the same commitment, states, setup, switch
# conditions and communication parameters; only Table 6.1's lookup table names other
# primitives and a heuristic. Not in the thesis:
#   softPass(pass_target_direct)  kick from a reversing base so that the fixed 2.2 m/s
#                                 kick arrives at the receiver at about 0.35 m/s
#   receive                       active reception: onto the ball's path, closing speed
#                                 under the springs' 0.55 m/s, hold 1 s before success
# runtime/field/primitives/softpass.py, reception.py; runtime/field/pass_planning.py.

behaviour pass {
  doc "Simple pass, kicker to receiver, with softPass and receive (not in the thesis)"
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
    request when player_role == defender and has_ball and on_own_half
    accept when kicker.state == request and player_role == attacker and not on_own_half
  }

  loop {
    preparing after accept
    intercept after preparing
  }

  switch {
    preparing when me == kicker and receiver.state == accept
    intercept when me == kicker and behaviour == softPass and ball_kicked
    done from intercept when me == receiver and succeeded(receive)
    failed from preparing when failed and not ball_kicked
    failed from intercept when failed
  }

  tiebreak done

  table {
    states:   preparing,                    intercept
    kicker:   softPass(pass_target_direct), standBy
    receiver: standBy,                      receive
  }
}
