# the binding names a role the inner commitment does not have
behaviour hand {
  roles giver, taker
  initiator giver

  setup {
    request when has_ball
    accept when giver.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == giver and taker.state == accept
    done when me == taker and succeeded(intercept)
    failed from * when failed
  }

  table {
    states: go
    giver:  standBy
    taker:  intercept
  }
}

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
    a:      commit hand(giver = a, takr = b)  # expect: RB135 did you mean 'taker'?
    b:      commit hand(giver = a, takr = b)
  }
}
