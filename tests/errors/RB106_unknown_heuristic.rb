# an unknown heuristic in 'request to'
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request to pass_partnr when has_ball  # expect: RB106 help: did you mean 'pass_partner'?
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
