# the initiator is not one of the roles
behaviour b {
  roles kicker, receiver
  initiator kiker  # expect: RB191 help: did you mean 'kicker'?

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
