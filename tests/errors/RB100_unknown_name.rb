# an unknown value name, with a did-you-mean
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when ball_distanse < 1m  # expect: RB100 help: did you mean 'ball_distance'?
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
