# a parameter in metres instead of seconds
behaviour b {
  roles kicker, receiver
  initiator kicker

  params {
    contact.timeout = 1.5m  # expect: RB151
  }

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
