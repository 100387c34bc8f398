# a nested cell runs an unknown commitment (did-you-mean)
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
    done from play when failed
    failed from * when failed
  }

  table {
    states: play
    a:      commit hnad(giver = a, taker = b)  # expect: RB134 did you mean 'hand'?
    b:      commit hnad(giver = a, taker = b)
  }
}
