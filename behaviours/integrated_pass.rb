# The integrated pass (thesis §6.2.2): the simple pass with the kicker choosing its
# partner by the pass-partner heuristic (§7.4) and addressing the request to it, and
# the receiver moving to a receive position while the kicker prepares. Declared as a
# change of `pass`: only what differs is written here.
# Setup and switch conditions: Table 6.4. Lookup table: Table 6.3. States: Fig 6.2.

import "pass.rb"

behaviour integrated_pass extends pass {
  doc "Integrated pass: partner chosen by heuristic, receiver moves to a receive position, Tables 6.3/6.4"

  setup {
    # Table 6.4, request: defender, has the ball, own half, a partner was selected
    request to pass_partner when player_role == defender and has_ball and on_own_half
    # Table 6.4, accept: pass.kicker.state is request, the request is addressed to me
    accept when kicker.state == request and addressed_to_me
  }

  switch {
    # Table 6.4, done: commitment role is receiver, individual behaviour is intercept.
    # Not in the thesis: "and not failed" -- `relbeh check` found the thesis' rule and
    # `failed` both holding when intercept fails (a conflict: no reaction at all)
    done from intercept when me == receiver and behaviour == intercept and not failed
  }

  # Table 6.3: the receiver goes to its receive position instead of standing by
  table {
    states:   preparing
    receiver: goTo(receive_position)
  }
}
