# a role set whose minimum exceeds its maximum
behaviour b {
  roles kicker, receivers[3..1]  # expect: RB193 help: write 'receivers[1..3]'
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
    done when me == receivers and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:    go
    kicker:    standBy
    receivers: intercept
  }
}
