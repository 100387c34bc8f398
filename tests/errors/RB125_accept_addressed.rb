# 'to' on an accept rule
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept to pass_partner when kicker.state == request  # expect: RB125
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
