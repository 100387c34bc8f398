# two states each declared after the other
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept, back  # expect: RB162
    back after go
  }

  switch {
    go when me == kicker and receiver.state == accept
    back when me == kicker and has_ball
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go, back
    kicker:   standBy, standBy
    receiver: intercept, intercept
  }
}
