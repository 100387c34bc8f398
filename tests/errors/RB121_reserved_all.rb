# a role named 'all', the keyword of a barrier
behaviour b {
  roles kicker, receiver, all  # expect: RB121 starts a barrier
  initiator kicker

  setup {
    request when has_ball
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
