# a role set tested without a quantifier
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
    go when me == kicker and receivers.state == accept  # expect: RB196 help: write 'all receivers.state == ...' or 'any receivers.state == ...'
    done when me == receivers and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:    go
    kicker:    standBy
    receivers: intercept
  }
}
