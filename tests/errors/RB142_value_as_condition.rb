# a quantity used as a condition
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when ball_distance  # expect: RB142
    accept when kicker.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == kicker and receiver.state == accept
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go
    kicker:   standBy
    receiver: intercept
  }
}
