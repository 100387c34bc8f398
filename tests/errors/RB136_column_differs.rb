# a bound role's cell in the column is not the same nested cell
import "lib/hand.rb"

behaviour duo {
  roles a, b
  initiator a

  setup {
    request when has_ball
    accept when a.state == request
  }

  loop {
    play after accept
  }

  switch {
    play when me == a and b.state == accept
    done from play when succeeded(hand)
    failed from * when failed
  }

  table {
    states: play
    a:      commit hand(giver = a, taker = b)  # expect: RB136
    b:      intercept
  }
}
