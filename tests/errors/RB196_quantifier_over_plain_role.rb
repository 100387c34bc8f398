# a quantifier over a plain role
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == kicker and all receiver.state == accept  # expect: RB196
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:    go
    kicker:    standBy
    receiver:  intercept
  }
}
