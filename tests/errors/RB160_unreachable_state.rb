# a state no switch rule leads into
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
    lost after go  # expect: RB160
  }

  switch {
    go when me == kicker and receiver.state == accept
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go, lost
    kicker:   standBy, standBy
    receiver: intercept, intercept
  }
}
