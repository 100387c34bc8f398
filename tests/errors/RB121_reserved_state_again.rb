# a loop state named 'again', the keyword of a repeatable phase
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
    again after go  # expect: RB121 starts a new phase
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
