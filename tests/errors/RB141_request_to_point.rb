# 'request to' a heuristic that gives a point, not a robot
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request to pass_target when has_ball  # expect: RB141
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
