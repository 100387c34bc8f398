# an edge declared both forward and back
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
    shoot again after go  # expect: RB172
  }

  switch {
    go when me == kicker and receiver.state == accept
    shoot when me == kicker and has_ball
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go, shoot
    kicker:   standBy, standBy
    receiver: intercept, intercept
  }
}
