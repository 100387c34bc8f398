# the binding leaves a role of the inner commitment unbound (arity)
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
    a:      commit hand(giver = a)  # expect: RB135
    b:      none
  }
}
