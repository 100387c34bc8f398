# an unknown player role
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when player_role == defnder  # expect: RB105 help: did you mean 'defender'?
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
