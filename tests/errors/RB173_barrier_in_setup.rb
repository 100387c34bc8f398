# a barrier in a setup rule: only switch rules wait for partners
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when all has_ball  # expect: RB173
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
