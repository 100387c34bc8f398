# attack3 (behaviours/attack3.rb) with its role set receivers[2] written out by hand as
# two plain roles a, b: the quantifiers become conjunctions, barriers over [a, b] and
# their 'any' dual. tests/verify/test_v_rolesets.py checks that the verifier gives it
# exactly attack3's verdicts and state counts: the fixed-size expansion is the baseline.
# (Not a variant: a variant cannot drop its base's table row for the set.)
import "../../../behaviours/attack3.rb"
use attack

behaviour attack3_plain_roles {
  roles kicker, a, b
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
    positioning when me == kicker and a.state == accept and b.state == accept
    preparing from positioning when all[a, b] succeeded(goTo)
    intercept when me == kicker and behaviour == softPass and ball_kicked
    done from intercept priority 1 when any[a, b] succeeded(receive)
    failed from intercept when all[a, b] failed(receive)
    failed from positioning, preparing priority 1 when failed and not ball_kicked
  }

  tiebreak done

  table {
    states: positioning,         preparing,               intercept
    kicker: standBy,             softPass(open_receiver), standBy
    a:      goTo(free_position), standBy,                 receive
    b:      goTo(free_position), standBy,                 receive
  }
}
