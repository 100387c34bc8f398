# a row runs a nested cell that gives its own role no part
import "lib/hand.rb"

behaviour trio {
  roles a, b, c
  initiator a

  setup {
    request when has_ball
    accept when a.state == request
  }

  loop {
    play after accept
  }

  switch {
    play when me == a and b.state == accept and c.state == accept
    done from play when succeeded(hand)
    failed from * when failed
  }

  table {
    states: play
    a:      commit hand(giver = a, taker = b)
    b:      commit hand(giver = a, taker = b)
    c:      commit hand(giver = a, taker = b)  # expect: RB136
  }
}
