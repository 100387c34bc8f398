# an unknown parameter type in a vocabulary
vocabulary v extends soccer {
  predicate near2(target: pointt)  # expect: RB100 help: did you mean 'point'?
}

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
    states:   go
    kicker:   standBy
    receiver: intercept
  }
}
