# a zero keep-alive period
behaviour b {  # expect: RB181
  roles kicker, receiver
  initiator kicker

  params {
    contact.repeat = 0s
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
