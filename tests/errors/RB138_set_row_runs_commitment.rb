# a role set's row cannot run a nested commitment (not supported)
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
    go when me == kicker
    done when succeeded(pass)
    failed from * when failed
  }

  table {
    states:    go
    kicker:    standBy
    receivers: commit pass(kicker = kicker, receiver = kicker)  # expect: RB138
  }
}

behaviour pass {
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
    go when me == kicker
    done when succeeded(intercept)
    failed from * when failed
  }

  table {
    states:    go
    kicker:    standBy
    receiver:  intercept
  }
}
