# contact.timeout must exceed contact.repeat (§5.4)
behaviour b {
  roles kicker, receiver
  initiator kicker

  params {
    contact.repeat = 2s
    contact.timeout = 1.5s  # expect: RB180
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
