# the binding names a role this behaviour does not have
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
    a:      commit hand(giver = a, taker = bb)  # expect: RB136 did you mean 'b'?
    b:      commit hand(giver = a, taker = b)
  }
}
