# a member latch of a role set outside a quantifier
behaviour b {
  roles kicker, receivers[2]
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == kicker and all receivers.state == accept
    done when receivers.succeeded(intercept)  # expect: RB196
    failed from * when failed
  }

  table {
    states:    go
    kicker:    standBy
    receivers: intercept
  }
}
