# a state from which neither done nor failed can be reached
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
    stuck after go  # expect: RB161
  }

  switch {
    go when me == kicker and receiver.state == accept
    stuck when me == kicker and failed(intercept)
    done from go when me == receiver and succeeded(intercept)
    failed from go when failed
  }

  table {
    states:   go, stuck
    kicker:   standBy, standBy
    receiver: intercept, intercept
  }
}
