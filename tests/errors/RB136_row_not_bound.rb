# a row runs a nested cell that gives its own role no part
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
