# a table column for something that is not a loop state
behaviour b {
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
    go when me == kicker and receiver.state == accept
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go, gone  # expect: RB131 help: did you mean 'go'?
    kicker:   standBy, standBy
    receiver: intercept, intercept
  }
}
