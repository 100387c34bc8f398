# a barrier over a partner's state
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
    shoot after go
    go again after shoot
  }

  switch {
    go when me == kicker and receiver.state == accept
    shoot when me == kicker and has_ball
    go from shoot when all (has_ball and receiver.state == shoot)  # expect: RB173
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go, shoot
    kicker:   standBy, standBy
    receiver: intercept, intercept
  }
}
